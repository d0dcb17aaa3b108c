/* daemon: whole sessions against an in-process rig (firmware_iface's fwi_ctrl + a linear plant)
 * over LCM loopback: completion, crash at every point of an episode then resume (same result as
 * an uninterrupted run), retries and clear stops, pre-check and validation never reaching the
 * rig, foreign journals refused, SIGTERM-style stop with the rig in SAFE, a session over CAN.
 * The posterior scale c and the one pipeline with the studies: daemon_calib_test.c. */
#include <sys/socket.h>

#include "daemon_fixture.h"

/* ---- tests --------------------------------------------------------------------------------- */

static void test_session_completes_and_starts_from_the_map_lqr(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    check_journal_sane(8);
    assert_int_equal(jr.ended, 1);
    assert_int_equal(jr.evals[0].status, JOURNAL_OK);
    /* the rig ran what the journal says: one gains message per sent evaluation and per
     * confirmation episode (the default: the MAP LQR and the 2 cheapest others, 3 each) */
    int sent = 0;
    for (int i = 0; i < 8; ++i) sent += jr.evals[i].seq != 0;
    assert_int_equal(jr.n_confirm, 3 * 3);
    assert_int_equal(r.n_gains_msgs, sent + jr.n_confirm);
    /* the rig is noise-free: a confirmation episode costs what its candidate's episode did */
    for (int i = 0; i < jr.n_confirm; ++i) {
        const journal_confirm *v = &jr.confirm[i];
        int at = journal_find_eval(&jr, v->eval);
        assert_true(at >= 0 && v->status == JOURNAL_OK && v->J == jr.evals[at].J);
        assert_true(v->seq > jr.last_seq - (uint32_t)jr.n_confirm);
    }
    FILE *f = fopen(cfg.best_k, "r");
    assert_non_null(f);
    double k1, k2;
    assert_int_equal(fscanf(f, "%lf,%lf", &k1, &k2), 2);
    fclose(f);
    int b = journal_best(&jr);
    assert_true(k1 == jr.evals[b].K[0] && k2 == jr.evals[b].K[1]);
    /* a completed session run again does not touch the rig: it only prints the summary */
    static rig r2;
    rig_start(&r2);
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_DONE);
    rig_stop(&r2);
    assert_int_equal(r2.n_gains_msgs, 0);
}

/* I records of an evaluation written after its E record (a journaled outcome run again). */
static int intents_after_outcome(void) {
    FILE *f = fopen(journal_path, "r");
    assert_non_null(f);
    static char line[20000];
    unsigned char told[64] = {0};
    int n = 0;
    unsigned ev;
    while (fgets(line, sizeof line, f)) {
        if (sscanf(line, "GTJ1 E eval=%u ", &ev) == 1 && ev < 64) told[ev] = 1;
        if (sscanf(line, "GTJ1 I eval=%u ", &ev) == 1 && ev < 64) n += told[ev];
    }
    fclose(f);
    return n;
}

static void test_crash_at_every_point_then_resume_matches_the_uninterrupted_session(void **s) {
    (void)s;
    static rig r;
    char err[DAEMON_ERR_MAX] = "";
    rig_start(&r);
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_DONE);
    rig_stop(&r);
    read_journal();
    static journal ref;
    ref = jr;
    const daemon_crash_point points[] = {DAEMON_CRASH_AFTER_INTENT, DAEMON_CRASH_AFTER_SEND,
                                         DAEMON_CRASH_AFTER_REPORT, DAEMON_CRASH_AFTER_JOURNAL,
                                         DAEMON_CRASH_AFTER_EVAL};
    for (int p = 0; p < 5; ++p) {
        unlink(journal_path);
        rig_start(&r);
        /* two crashes in one session, at evaluations 1 and 4 */
        assert_int_equal(run(points[p], 1, err), DAEMON_STOPPED);
        assert_int_equal(run(points[p], 4, err), DAEMON_STOPPED);
        daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
        rig_stop(&r);
        if (res != DAEMON_DONE) fail_msg("crash point %d: %s", points[p], err);
        check_journal_sane(8);
        for (int i = 0; i < 8; ++i) {
            /* resumed exactly: same points, same costs as the session that never crashed */
            assert_memory_equal(jr.evals[i].z, ref.evals[i].z, sizeof(double) * (size_t)jr.h.dim);
            assert_true(jr.evals[i].cost == ref.evals[i].cost);
        }
        /* an episode in flight at a crash was re-requested with a new sequence: one intent more
         * per crash than sent evaluations; once its outcome is journaled the resume tells it
         * from the journal and never runs it again (no intent of an evaluation after its E) */
        int sent = 0;
        for (int i = 0; i < 8; ++i) sent += jr.evals[i].seq != 0;
        int extra = count_lines(journal_path, "GTJ1 I ") - sent;
        if (points[p] == DAEMON_CRASH_AFTER_EVAL || points[p] == DAEMON_CRASH_AFTER_JOURNAL)
            assert_int_equal(intents_after_outcome(), 0);
        else
            assert_true(extra >= 2);
        /* every outcome has its told cost, once */
        assert_int_equal(count_lines(journal_path, "GTJ1 T "), 8);
    }
}

/* The initial policy refused by the rig: its outcome is journaled before the tuner is told, the
 * tell is refused (no penalty can be derived from it), and a resume tells the journaled outcome
 * again — the rig is not asked twice. */
static void test_a_refused_tell_after_journaling_loses_nothing(void **s) {
    (void)s;
    static rig r;
    rig_opts o;
    rig_opts_default(&o);
    o.k_abs_max = 0.01; /* the rig refuses every gain: GAIN_BOUND */
    rig_start_on(&r, url, &o);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    assert_int_equal(res, DAEMON_FAILED);
    if (!strstr(err, "the initial policy (MAP LQR) was rejected-rig")) fail_msg("%s", err);
    read_journal();
    assert_int_equal(jr.n_evals, 1);
    assert_int_equal(jr.evals[0].status, JOURNAL_REJECTED_RIG);
    assert_true(jr.evals[0].seq == (uint32_t)r.seqs[0]);
    assert_true(isnan(jr.evals[0].cost)); /* journaled, never told */
    assert_int_equal(count_lines(journal_path, "GTJ1 T "), 0);
    assert_int_equal(r.n_gains_msgs, 1);
    static rig r2;
    rig_start(&r2);
    res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r2);
    assert_int_equal(res, DAEMON_FAILED);
    if (!strstr(err, "replaying evaluation 1: the initial policy (MAP LQR) was rejected-rig"))
        fail_msg("%s", err);
    assert_int_equal(r2.n_gains_msgs, 0);
    read_journal();
    assert_int_equal(jr.n_evals, 1);
}

/* A rig whose input saturates at 0.5 cannot hold the plant: every episode reaches the state
 * limit. The tuner hears the steps run and the final state, so the aborted initial policy's
 * penalty is its cost completed at the abort state, J + (H - steps) x_f' Q x_f; the failures
 * shrink the box (journaled as shrink events); no episode completed, so there is no best. */
static void test_aborted_episodes_tell_steps_and_final_state_and_have_no_best(void **s) {
    (void)s;
    static rig r;
    rig_opts o;
    rig_opts_default(&o);
    o.u_max = 0.5;
    rig_start_on(&r, url, &o);
    char err[DAEMON_ERR_MAX] = "";
    char out_path[300];
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    daemon_result res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    check_journal_sane(8);
    int aborted = 0;
    for (int i = 0; i < jr.n_evals; ++i) {
        const journal_eval *e = &jr.evals[i];
        if (e->status != JOURNAL_ABORTED) continue;
        aborted++;
        assert_true(e->steps > 0 && e->steps < HORIZON);
        assert_true(fabs(e->x_final[0]) > 20 || fabs(e->x_final[1]) > 20);
    }
    assert_true(aborted >= 1);
    const journal_eval *e0 = &jr.evals[0];
    assert_int_equal(e0->status, JOURNAL_ABORTED);
    double l = 0;
    for (int a = 0; a < NX; ++a)
        for (int b = 0; b < NX; ++b) l += e0->x_final[a] * TQ[a * NX + b] * e0->x_final[b];
    assert_true(e0->cost == e0->J + (double)(HORIZON - e0->steps) * l);
    int shrinks = 0;
    for (int i = 0; i < jr.n_domain; ++i) shrinks += !strcmp(jr.domain[i].kind, "shrink");
    assert_true(shrinks >= 1);
    assert_int_equal(journal_best(&jr), -1);
    assert_int_not_equal(access(cfg.best_k, F_OK), 0); /* no K to call best */
    /* no candidate to confirm; every episode that ran aborted: each is hard */
    assert_int_equal(jr.n_confirm, 0);
    char want[200];
    snprintf(want, sizeof want, "best_cost=nan best_episodes=0 best_sd=nan nominal_cost=nan "
             "noise=nan eta=nan evaluations=8 hard=%d", aborted);
    if (count_lines(out_path, want) != 1) fail_msg("no line '%s'", want);
    assert_int_equal(count_lines(out_path, "summary: no episode completed (no best K); "), 1);
}

/* No [task] lqr_cost, a [sysid] gain (the rig's balance gain): it runs once on the rig before
 * evaluation 1 (the N record), eta is measured against its cost, and a resume never runs it
 * again. */
static void test_without_lqr_cost_the_sysid_gain_is_measured_once_as_etas_reference(void **s) {
    (void)s;
    char kpath[300], extra[400], out_path[300];
    snprintf(kpath, sizeof kpath, "%s/K_nominal.csv", dir);
    FILE *f = fopen(kpath, "w");
    assert_non_null(f);
    fprintf(f, "60,10\n");
    fclose(f);
    snprintf(extra, sizeof extra, "[sysid]\ngain = %s\n", kpath);
    write_config(extra);
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_AFTER_EVAL, 2, err), DAEMON_STOPPED);
    rig_stop(&r);
    read_journal();
    assert_true(jr.nominal.present && jr.nominal.status == JOURNAL_OK && jr.nominal.J > 0);
    assert_true(jr.nominal.K[0] == 60 && jr.nominal.K[1] == 10);
    assert_true(jr.nominal.seq < jr.evals[0].seq);
    assert_true(r.seqs[0] == (int64_t)jr.nominal.seq);
    const double Jn = jr.nominal.J;
    static rig r2;
    rig_start(&r2);
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    daemon_result res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r2);
    if (res != DAEMON_DONE) fail_msg("resume: %s", err);
    check_journal_sane(8);
    assert_int_equal(count_lines(journal_path, "GTJ1 N "), 1);
    assert_false(rig_saw_seq(&r2, (int64_t)jr.nominal.seq));
    assert_true(jr.nominal.J == Jn);
    /* the nominal candidate is the [sysid] gain (its V records: eval=0), eta its mean's */
    char want[300];
    uint32_t best_eval;
    confirmed_line(&jr, 0, Jn, want, sizeof want, &best_eval);
    if (count_lines(out_path, want) != 1) fail_msg("no line '%s'", want);
    int nominal_v = 0;
    for (int i = 0; i < jr.n_confirm; ++i) nominal_v += jr.confirm[i].eval == 0;
    assert_int_equal(nominal_v, 3);
    assert_int_equal(count_lines(out_path, "summary: best "), 1);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "grep -q \"eta relative to the confirmed mean of the \\[sysid\\] gain\" %s", out_path);
    assert_int_equal(system(cmd), 0);
}

/* [tuner] cost_budget = 1: every evaluation after the initial policy carries a cost budget of
 * once eta's reference (here the initial policy's J); the rig stops a dearer episode with
 * COST_BUDGET, returns to the next homing as after any abort, the journal has it as an abort
 * with that reason, and the tuner is told its censored cost (at least the budget, never the
 * partial J). A crash right after that journal record resumes to the same told costs. */
static double budget_seen[RIG_MAX_SEQS];
static int n_budget_seen;
static void note_budget(rig *r, const gtmsg_gains_t *g) {
    (void)r;
    if (n_budget_seen < RIG_MAX_SEQS) budget_seen[n_budget_seen++] = g->cost_budget;
}

static void test_a_cost_budget_stops_dear_episodes_and_they_are_told_censored(void **s) {
    (void)s;
    write_config2("evaluations = 8\nseed = 3\nbeta = 0.5\ncost_budget = 1\nconfirm_top = 0", NULL);
    static rig r;
    n_budget_seen = 0;
    rig_start(&r);
    r.on_gains = note_budget; /* before any gains: the session identifies its model first */
    char err[DAEMON_ERR_MAX] = "", out_path[300];
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    daemon_result res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    check_journal_sane(8);
    const double J1 = jr.evals[0].J;
    assert_int_equal(jr.evals[0].status, JOURNAL_OK);
    /* the initial policy (the reference) has no budget, every later gains message has J1 */
    int sent = 0, stopped = -1;
    for (int i = 0; i < 8; ++i) {
        const journal_eval *e = &jr.evals[i];
        if (!e->seq) continue;
        assert_true(sent < n_budget_seen);
        assert_true(budget_seen[sent] == (i == 0 ? 0.0 : J1));
        sent++;
        if (e->status == JOURNAL_ABORTED) {
            assert_string_equal(e->reason, "cost-budget-passed");
            assert_true(e->J > J1 && e->steps > 0 && e->steps < HORIZON);
            assert_true(isfinite(e->cost) && e->cost >= J1);
            if (stopped < 0) stopped = i;
        }
    }
    assert_int_equal(sent, n_budget_seen);
    if (stopped < 0) fail_msg("no evaluation passed its budget (J1 = %g)", J1);
    /* the rig took every later gains message: it went back to homing after the stop */
    assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_accepted, sent);
    assert_true(fwi_ctrl_get_stats(&r.ctrl)->n_aborted >= 1);
    int n_stopped = 0, ran_after = 0;
    for (int i = 0; i < 8; ++i) {
        n_stopped += jr.evals[i].status == JOURNAL_ABORTED;
        ran_after += i > stopped && jr.evals[i].seq && jr.evals[i].steps > 0;
    }
    printf("# J1 %g: %d of %d sent evaluations stopped on the budget, the first at evaluation %d\n",
           J1, n_stopped, sent, stopped + 1);
    assert_true(ran_after >= 1); /* a later gain homed and ran after the stop */
    assert_true(count_lines(out_path, "eval ") == 8);
    char want[64];
    snprintf(want, sizeof want, "eval %d/8 seq=", stopped + 1);
    assert_int_equal(count_lines(out_path, want), 1);
    static journal ref;
    ref = jr;
    /* crash right after the stopped evaluation's E record: the resume tells it from the journal */
    unlink(journal_path);
    static rig r2;
    rig_start(&r2);
    assert_int_equal(run(DAEMON_CRASH_AFTER_JOURNAL, (int)stopped + 1, err), DAEMON_STOPPED);
    res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r2);
    if (res != DAEMON_DONE) fail_msg("resume: %s", err);
    check_journal_sane(8);
    for (int i = 0; i < 8; ++i) {
        assert_true(jr.evals[i].cost == ref.evals[i].cost);
        assert_int_equal(jr.evals[i].status, ref.evals[i].status);
    }
}

static void test_rig_silent_stops_with_a_clear_reason(void **s) {
    (void)s;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    assert_non_null(strstr(err, "silent"));
}

static void test_lost_reports_resend_the_same_sequence_then_stop(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.drop_reports = 1;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    rig_stop(&r);
    assert_non_null(strstr(err, "no episode report for gains seq"));
    /* 1 send + retries (2) re-sends, all the same sequence; the rig ran one episode */
    assert_int_equal(r.n_gains_msgs, 3);
    assert_true(r.seqs[0] == r.seqs[1] && r.seqs[1] == r.seqs[2]);
    assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_accepted, 1);
    read_journal();
    assert_int_equal(jr.n_evals, 0); /* nothing counted */
}

static void test_lost_acks_resend_the_same_sequence_then_stop(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.drop_acks = 1;
    r.drop_reports = 1;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    rig_stop(&r);
    assert_non_null(strstr(err, "did not acknowledge gains seq"));
    assert_int_equal(r.n_gains_msgs, 3);
}

static void test_gains_outside_the_absolute_bound_never_reach_the_rig(void **s) {
    (void)s;
    write_config2("evaluations = 4\nseed = 3\npenalty = 1000\nk_abs_max = 0.001", NULL);
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    read_journal();
    assert_int_equal(r.n_gains_msgs, 0);
    for (int i = 0; i < jr.n_evals; ++i) {
        assert_int_equal(jr.evals[i].status, JOURNAL_REJECTED_INVALID);
        assert_true(jr.evals[i].cost == 1000);
    }
}

static void test_precheck_rejections_are_never_sent_and_get_the_penalty(void **s) {
    (void)s;
    /* a huge box makes the optimiser propose gains the model predicts unstable */
    write_config2("evaluations = 8\nseed = 3\nbeta = 60\nmethod = k-ind",
                  "[precheck]\nthreshold = 0.2\n");
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    read_journal();
    int rejected = 0, sent = 0;
    for (int i = 0; i < jr.n_evals; ++i) {
        const journal_eval *e = &jr.evals[i];
        if (e->status == JOURNAL_REJECTED_PRECHECK) {
            ++rejected;
            /* P[unstable] above the threshold, or P[hard] of the predicted episode from [rig]
             * x0 (which counts every unstable model too) */
            if (strcmp(e->reason, "predicted-hard")) {
                assert_string_equal(e->reason, "predicted-unstable");
                assert_true(e->p_unstable > 0.2);
            }
            assert_int_equal(e->seq, 0);
            assert_true(e->cost == jr.evals[0].J); /* default penalty: the initial cost */
        } else {
            assert_true(e->p_unstable <= 0.2);
            ++sent;
        }
    }
    assert_true(rejected > 0);
    assert_int_equal(r.n_gains_msgs, sent + jr.n_confirm);
}

static void test_journal_of_another_config_is_refused(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_AFTER_EVAL, 2, err), DAEMON_STOPPED);
    long before;
    FILE *f = fopen(journal_path, "r");
    fseek(f, 0, SEEK_END);
    before = ftell(f);
    fclose(f);
    write_config2("evaluations = 8\nseed = 4\nbeta = 0.5", NULL); /* the seed changes the meaning */
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    rig_stop(&r);
    assert_non_null(strstr(err, "different config"));
    f = fopen(journal_path, "r");
    fseek(f, 0, SEEK_END);
    assert_int_equal(ftell(f), before);
    fclose(f);
}

static void test_stop_request_puts_the_rig_in_safe_and_the_session_resumes(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.stop_flag = &stop_flag;
    r.stop_after_reports = 3;
    char err[DAEMON_ERR_MAX] = "";
    /* run() clears stop_flag first; the rig sets it after its third report */
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    assert_int_equal(res, DAEMON_STOPPED);
    for (int i = 0; i < 300 && r.final_mode != FWI_MODE_SAFE; ++i) sleep_us(10000); /* up to 3 s */
    assert_int_equal(r.final_mode, FWI_MODE_SAFE);
    r.stop_after_reports = 0;
    res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(8);
}

/* GTJ1 Q records in the journal file whose reason is `reason`. */
static int requeues_with(const char *reason) {
    FILE *f = fopen(journal_path, "r");
    assert_non_null(f);
    static char line[20000];
    int n = 0;
    while (fgets(line, sizeof line, f))
        n += !strncmp(line, "GTJ1 Q ", 7) && strstr(line, reason) != NULL;
    fclose(f);
    return n;
}

static void test_homing_failures_run_the_same_gain_again_and_are_never_told(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.fail_homings = 2; /* the first evaluation's first two homings */
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    assert_int_equal(r.n_homing_failures, 2);
    check_journal_sane(8); /* once each: the failed homings are not evaluations */
    for (int i = 0; i < 8; ++i) {
        assert_int_equal(jr.evals[i].status, JOURNAL_OK);
        assert_null(strstr(jr.evals[i].reason, "homing"));
    }
    /* journaled: evaluation 1 run again twice, the same K under three sequences */
    assert_int_equal(requeues_with("reason=homing-failed"), 2);
    assert_int_equal(jr.n_rig_events, 2);
    assert_int_equal(jr.rig_events[0].eval, 1);
    assert_int_equal(r.n_gains_msgs, 8 + 2 + jr.n_confirm);
    assert_true(r.seqs[0] < r.seqs[1] && r.seqs[1] < r.seqs[2]);
    assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_completed, 8 + jr.n_confirm);
}

static void test_consecutive_homing_failures_stop_the_session_and_it_resumes(void **s) {
    (void)s;
    write_config("[rig]\nhoming_retries = 1\n");
    static rig r;
    rig_start(&r);
    r.fail_homings = 1000;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    assert_non_null(strstr(err, "rig 1: homing failed 2 times in a row"));
    assert_non_null(strstr(err, "homing failed, seq"));
    assert_int_equal(r.n_homing_failures, 2);
    assert_int_equal(r.n_gains_msgs, 2); /* then nothing more */
    read_journal();
    assert_int_equal(jr.n_evals, 0);     /* nothing told */
    assert_int_equal(requeues_with("reason=homing-failed"), 1);
    /* the rig is fixed: the same journal resumes and completes */
    r.fail_homings = 0;
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(8);
    assert_int_equal(jr.evals[0].status, JOURNAL_OK);
}

static void test_a_device_fault_stops_the_session_naming_it(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.fault_status = FWI_STATUS_STALL_ERROR;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    rig_stop(&r);
    assert_non_null(strstr(err, "rig 1: device fault: stall error"));
    assert_non_null(strstr(err, "no further gains are sent"));
    assert_int_equal(r.n_gains_msgs, 1);
    assert_int_equal(r.ctrl.last_report.abort_reason, FWI_REASON_STALL_ERROR);
    read_journal();
    assert_int_equal(jr.n_evals, 0); /* not the gain's outcome */
}

static void test_two_rigs_with_one_id_stop_the_session(void **s) {
    (void)s;
    static rig a, b;
    rig_start(&a);
    sleep_us(50000); /* the second rig's counters trail the first one's */
    rig_start(&b);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&a);
    rig_stop(&b);
    assert_int_equal(res, DAEMON_FAILED);
    if (!strstr(err, "two rigs answer as rig 1")) fail_msg("%s", err);
    read_journal();
    assert_true(jr.n_evals < 8); /* stopped before the session could finish */
}

static void test_session_over_a_can_socketpair(void **s) {
    (void)s;
    /* struct can_frame records over socketpair(AF_UNIX, SOCK_SEQPACKET): ISO-TP both ways */
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    char daemon_url[64];
    snprintf(url, sizeof url, "can+fd://%d", sv[0]);
    snprintf(daemon_url, sizeof daemon_url, "can+fd://%d", sv[1]);
    static rig r;
    rig_start(&r);
    snprintf(url, sizeof url, "%s", daemon_url);
    write_config2("evaluations = 4\nseed = 3\nbeta = 0.5", NULL);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(4);
    assert_int_equal(r.n_gains_msgs, 4 + jr.n_confirm);
    assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_completed, 4 + jr.n_confirm);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_session_completes_and_starts_from_the_map_lqr, setup, teardown),
        cmocka_unit_test_setup_teardown(test_crash_at_every_point_then_resume_matches_the_uninterrupted_session, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_refused_tell_after_journaling_loses_nothing, setup, teardown),
        cmocka_unit_test_setup_teardown(test_aborted_episodes_tell_steps_and_final_state_and_have_no_best, setup, teardown),
        cmocka_unit_test_setup_teardown(test_without_lqr_cost_the_sysid_gain_is_measured_once_as_etas_reference, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_cost_budget_stops_dear_episodes_and_they_are_told_censored, setup, teardown),
        cmocka_unit_test_setup_teardown(test_rig_silent_stops_with_a_clear_reason, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lost_reports_resend_the_same_sequence_then_stop, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lost_acks_resend_the_same_sequence_then_stop, setup, teardown),
        cmocka_unit_test_setup_teardown(test_gains_outside_the_absolute_bound_never_reach_the_rig, setup, teardown),
        cmocka_unit_test_setup_teardown(test_precheck_rejections_are_never_sent_and_get_the_penalty, setup, teardown),
        cmocka_unit_test_setup_teardown(test_journal_of_another_config_is_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_stop_request_puts_the_rig_in_safe_and_the_session_resumes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_homing_failures_run_the_same_gain_again_and_are_never_told, setup, teardown),
        cmocka_unit_test_setup_teardown(test_consecutive_homing_failures_stop_the_session_and_it_resumes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_device_fault_stops_the_session_naming_it, setup, teardown),
        cmocka_unit_test_setup_teardown(test_two_rigs_with_one_id_stop_the_session, setup, teardown),
        cmocka_unit_test_setup_teardown(test_session_over_a_can_socketpair, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
