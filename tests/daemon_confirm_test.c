/* gaintuned's confirmation of the best and its hard-episode count (host/daemon/daemon_confirm.c,
 * daemon_report.c) against the in-process rig (daemon_fixture.h): the best is the candidate of
 * least mean over its confirmation episodes, not the luckiest single episode; a crash in the
 * confirmation phase resumes without running or counting an episode twice; with the
 * confirmation off the summary is the single-episode one; aborts and episodes above 3 J_ref
 * are hard, confirmation episodes included. The rig is noise-free: a gain run again costs what
 * it cost before, unless the test's x0_scale hook changes where an episode starts. */
#include "daemon_fixture.h"

/* ---- the rig's luck ------------------------------------------------------------------------ */

#define MAX_IDS 64
static int homings[MAX_IDS];  /* homings so far, by gains episode id (= evaluation, or the
                                 candidate's evaluation for a confirmation episode) */
static double factor[MAX_IDS][8]; /* x0 factor of the n-th homing of an id (0 = 1) */

static void luck_reset(void) {
    memset(homings, 0, sizeof homings);
    memset(factor, 0, sizeof factor);
}

static double scale_by_table(rig *r) {
    int64_t id = r->ctrl.g.episode_id;
    if (id < 0 || id >= MAX_IDS) return 1;
    int n = homings[id]++;
    return n < 8 && factor[id][n] != 0 ? factor[id][n] : 1;
}

static char out_path[300];

/* ---- a monitor on the status URL: the last tuner status heard ------------------------------ */

static gtmsg_tuner_status_t last_status;

static void keep_last(status_monitor *mo, const gtmsg_tuner_status_t *ts) {
    (void)mo;
    last_status = *ts;
}


/* The summary line (the last best_cost= line) of out_path. */
static void last_line(char *dst, size_t cap) {
    FILE *f = fopen(out_path, "r");
    assert_non_null(f);
    static char line[4096];
    dst[0] = 0;
    while (fgets(line, sizeof line, f)) {
        if (getenv("GT_TEST_VERBOSE")) fputs(line, stdout);
        if (!strncmp(line, "best_cost=", 10)) snprintf(dst, cap, "%s", line);
    }
    fclose(f);
    dst[strcspn(dst, "\n")] = 0;
}

static int sent_evals(void) {
    int n = 0;
    for (int i = 0; i < jr.n_evals; ++i) n += jr.evals[i].seq != 0;
    return n;
}

#define TUNER_OFF "evaluations = 8\nseed = 3\nbeta = 0.5\nconfirm_episodes = 0"
#define TUNER_ON "evaluations = 8\nseed = 3\nbeta = 0.5"

/* ---- tests --------------------------------------------------------------------------------- */

/* Confirmation off: no V record, no confirmation episode on the rig, and the summary is the
 * single cheapest episode's, then hard=. A second run of the same session, confirmation on,
 * gives evaluation w (completed, costlier than the MAP LQR) a lucky first episode from 0.3 x0:
 * it becomes the single cheapest, is confirmed at its true cost, and the best is another. */
static void test_the_best_is_the_least_mean_not_the_luckiest_episode(void **s) {
    (void)s;
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    char err[DAEMON_ERR_MAX] = "", want[400], got[4096];
    static rig r;
    write_config2(TUNER_OFF, NULL);
    rig_start(&r);
    daemon_result res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(8);
    assert_int_equal(jr.n_confirm, 0);
    assert_int_equal(count_lines(journal_path, "GTJ1 V "), 0);
    assert_int_equal(r.n_gains_msgs, sent_evals());
    int b = journal_best(&jr);
    const double J1 = jr.evals[0].J;
    snprintf(want, sizeof want, "best_cost=%.6g eta=%.4f evaluations=8 hard=%d", jr.evals[b].J,
             (jr.evals[b].J - J1) / J1, hard_of(&jr, J1));
    last_line(got, sizeof got);
    assert_string_equal(got, want);
    snprintf(want, sizeof want, "summary: best evaluation %u (J=%.6g, status ok); ", jr.evals[b].eval,
             jr.evals[b].J);
    assert_int_equal(count_lines(out_path, want), 1);
    assert_int_equal(count_lines(out_path, "confirm"), 0);
    /* w: the cheapest completed evaluation after 1 that costs more than evaluation 1 */
    int w = -1;
    double Jmin = INFINITY;
    for (int i = 0; i < 8; ++i) {
        const journal_eval *e = &jr.evals[i];
        if (e->status != JOURNAL_OK) continue;
        if (e->J < Jmin) Jmin = e->J;
        if (i > 0 && e->J > J1 && (w < 0 || e->J < jr.evals[w].J)) w = i;
    }
    assert_true(w > 0);
    const uint32_t w_eval = jr.evals[w].eval;
    const double Jw = jr.evals[w].J;
    assert_true(0.2 * Jw < Jmin); /* 0.3 x0 makes it the cheapest by far */

    unlink(journal_path);
    write_config2(TUNER_ON, NULL);
    luck_reset();
    factor[w_eval][0] = 0.3;
    rig_start(&r);
    r.x0_scale = scale_by_table;
    res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(8);
    /* the lucky episode is the single cheapest ... */
    assert_int_equal(jr.evals[journal_best(&jr)].eval, w_eval);
    assert_true(jr.evals[w].J < 0.5 * Jmin);
    /* ... confirmed 3 times at its true cost (the selection episode is not in its mean) */
    int nw = 0;
    for (int i = 0; i < jr.n_confirm; ++i) {
        const journal_confirm *v = &jr.confirm[i];
        assert_int_equal(v->status, JOURNAL_OK);
        if (v->eval == w_eval) { nw++; assert_true(v->J == Jw); }
        if (v->eval == 1) assert_true(v->J == J1);
    }
    assert_int_equal(nw, 3);
    assert_int_equal(jr.n_confirm, 9);
    assert_int_equal(r.n_gains_msgs, sent_evals() + 9);
    /* the best is chosen by the mean, the MAP LQR (evaluation 1) the nominal candidate */
    uint32_t best_eval;
    confirmed_line(&jr, 1, J1, want, sizeof want, &best_eval);
    assert_int_not_equal(best_eval, w_eval);
    last_line(got, sizeof got);
    assert_string_equal(got, want);
    assert_non_null(strstr(got, " best_episodes=3 best_sd=0 "));
    assert_non_null(strstr(got, " noise=0 "));
    /* the best K written is the confirmed best's */
    FILE *f = fopen(cfg.best_k, "r");
    assert_non_null(f);
    double k1, k2;
    assert_int_equal(fscanf(f, "%lf,%lf", &k1, &k2), 2);
    fclose(f);
    int at = journal_find_eval(&jr, best_eval);
    assert_true(k1 == jr.evals[at].K[0] && k2 == jr.evals[at].K[1]);
    assert_int_equal(count_lines(out_path, "confirm "), 9);
    assert_int_equal(count_lines(out_path, "confirmed: "), 3);
    /* the X record counts the hard episodes as the summary does */
    assert_int_equal(jr.end_hard, hard_of(&jr, J1));
}

/* A kill in the confirmation phase (gains of the 2nd and the 5th confirmation episode sent, or
 * their V record on disk), then resumes: 9 V records, 3 per candidate, the same summary line as
 * the session that never crashed; an episode already journaled is never run again, one in
 * flight is run again with a new sequence. */
static void test_a_crash_in_the_confirmation_resumes_without_running_or_counting_twice(void **s) {
    (void)s;
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    char err[DAEMON_ERR_MAX] = "", want[400], got[4096];
    static rig r;
    write_config2(TUNER_ON, NULL);
    rig_start(&r);
    daemon_result res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    read_journal();
    assert_int_equal(jr.n_confirm, 9);
    last_line(want, sizeof want);
    const int sent = sent_evals();
    const daemon_crash_point points[] = {DAEMON_CRASH_CONFIRM_AFTER_SEND,
                                         DAEMON_CRASH_CONFIRM_AFTER_RECORD};
    for (int p = 0; p < 2; ++p) {
        unlink(journal_path);
        rig_start(&r);
        assert_int_equal(run(points[p], 2, err), DAEMON_STOPPED);
        read_journal();
        assert_int_equal(jr.n_confirm, points[p] == DAEMON_CRASH_CONFIRM_AFTER_SEND ? 1 : 2);
        assert_false(jr.ended);
        assert_int_equal(run(points[p], 5, err), DAEMON_STOPPED);
        res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
        rig_stop(&r);
        if (res != DAEMON_DONE) fail_msg("crash point %d: %s", points[p], err);
        check_journal_sane(8);
        assert_int_equal(jr.n_confirm, 9);
        assert_int_equal(count_lines(journal_path, "GTJ1 V "), 9);
        vgroup g[16];
        int n = vgroups(&jr, g, 16);
        assert_int_equal(n, 3);
        for (int k = 0; k < n; ++k) assert_int_equal(g[k].n, 3);
        last_line(got, sizeof got);
        assert_string_equal(got, want);
        assert_int_equal(count_lines(out_path, "journal: 4 confirmation episodes journaled"),
                         points[p] == DAEMON_CRASH_CONFIRM_AFTER_SEND ? 1 : 0);
        /* episodes the rig accepted: the evaluations and 9 confirmation episodes, and one more
         * per crash with an episode sent but not journaled (run again: a new sequence) */
        assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_accepted,
                         sent + 9 + (points[p] == DAEMON_CRASH_CONFIRM_AFTER_SEND ? 2 : 0));
    }
}

/* Hard episodes: evaluation 3 starts at 100 x0 (aborted on the state limit), evaluation 5 at
 * 3 x0 (about 9x its cost, above 3 J_ref), and the first confirmation episode of evaluation 1
 * (the nominal candidate) at 100 x0: it aborts, evaluation 1 is out (nominal_cost=inf, eta
 * relative to J_ref) and runs no more confirmation episodes. hard= counts all of them. */
static void test_aborts_and_costs_above_three_references_are_hard_confirmations_included(void **s) {
    (void)s;
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    char err[DAEMON_ERR_MAX] = "", want[400], got[4096];
    static rig r;
    static status_monitor mo;
    char status_url[96], extra[160];
    snprintf(status_url, sizeof status_url, "udpm://239.255.76.67:%d?ttl=0",
             40000 + (int)(getpid() % 20000));
    snprintf(extra, sizeof extra, "status_url = %s\n", status_url);
    write_config2(TUNER_ON "\ncost_budget = 0", extra); /* evaluation 5 completes above 3 J_ref */
    status_monitor_start(&mo, status_url, keep_last, NULL);
    luck_reset();
    factor[3][0] = 100;
    factor[5][0] = 3;
    factor[1][1] = 100;
    rig_start(&r);
    r.x0_scale = scale_by_table;
    daemon_result res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    status_monitor_stop(&mo);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(8);
    const double J1 = jr.evals[0].J;
    assert_int_equal(jr.evals[0].status, JOURNAL_OK);
    assert_int_equal(jr.evals[2].status, JOURNAL_ABORTED);
    assert_int_equal(jr.evals[4].status, JOURNAL_OK);
    assert_true(jr.evals[4].J > 3 * J1);
    int v1 = 0, v1_aborted = 0;
    for (int i = 0; i < jr.n_confirm; ++i)
        if (jr.confirm[i].eval == 1) {
            v1++;
            v1_aborted += jr.confirm[i].status == JOURNAL_ABORTED;
        }
    assert_int_equal(v1, 1);
    assert_int_equal(v1_aborted, 1);
    const int hard = hard_of(&jr, J1);
    assert_true(hard >= 3);
    uint32_t best_eval;
    confirmed_line(&jr, 1, J1, want, sizeof want, &best_eval);
    last_line(got, sizeof got);
    assert_string_equal(got, want);
    assert_non_null(strstr(got, " nominal_cost=inf "));
    char tail[32];
    snprintf(tail, sizeof tail, " hard=%d", hard);
    assert_string_equal(got + strlen(got) - strlen(tail), tail);
    assert_int_equal(jr.end_hard, hard);
    /* the tuner status: the last one (done) carries the count and the confirmed best */
    assert_true(mo.n > 0);
    assert_int_equal(last_status.state, 4);
    assert_int_equal(last_status.n_hard, hard);
    char best[32];
    snprintf(best, sizeof best, "best_cost=%.6g ", last_status.best_cost);
    assert_int_equal(strncmp(got, best, strlen(best)), 0);
    /* the journal printer shows the V and X records */
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "%s journal %s | grep -c '^V eval=1 .* status=aborted ' | grep -qx 1 && "
             "%s journal %s | grep -q '^X evaluations=8 reason=done hard=%d$'",
             getenv("GAINTUNE") ? getenv("GAINTUNE") : "build/bin/gaintune", journal_path,
             getenv("GAINTUNE") ? getenv("GAINTUNE") : "build/bin/gaintune", journal_path, hard);
    assert_int_equal(system(cmd), 0);
}

/* A journal without V records (written before the confirmation existed, or with it off) whose
 * evaluations are all done resumes into the confirmation and completes it. */
static void test_a_finished_journal_without_confirmations_resumes_into_them(void **s) {
    (void)s;
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    char err[DAEMON_ERR_MAX] = "", got[4096], want[400];
    static rig r;
    write_config2(TUNER_OFF, NULL);
    rig_start(&r);
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_DONE);
    read_journal();
    assert_int_equal(jr.n_confirm, 0);
    write_config2(TUNER_ON, NULL);
    int before = r.n_gains_msgs;
    daemon_result res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(8);
    assert_int_equal(jr.n_confirm, 9);
    assert_int_equal(r.n_gains_msgs - before, 9);
    uint32_t best_eval;
    confirmed_line(&jr, 1, jr.evals[0].J, want, sizeof want, &best_eval);
    last_line(got, sizeof got);
    assert_string_equal(got, want);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_the_best_is_the_least_mean_not_the_luckiest_episode, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_crash_in_the_confirmation_resumes_without_running_or_counting_twice, setup, teardown),
        cmocka_unit_test_setup_teardown(test_aborts_and_costs_above_three_references_are_hard_confirmations_included, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_finished_journal_without_confirmations_resumes_into_them, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
