/* daemon: the posterior scale c — gaintuned calibrates the system-ID posterior on its log as the
 * studies do (one pipeline: a session's journal replays entry by entry through
 * study_tune_calibrated with the same calibration data), journals c (C record), reports it on
 * stdout and in the tuner status, reproduces it on resume and refuses a journal of another c.
 * The log has a nonlinearity the linear model cannot fit, so c > 1 and a tuner that did not
 * calibrate would ask other points. */
#include "daemon_fixture.h"

#include "bench/study_pipeline.h"
#include "gaintune/gt_calib.h"

#define BIAS 0.002 /* write_sysid_log's nonlinearity */

static int setup_biased(void **s) {
    if (setup(s)) return -1;
    write_sysid_log(BIAS);
    return 0;
}

/* ---- the daemon and the studies run one pipeline -------------------------------------------- */

typedef struct replay_ctx {
    const journal *j;
    int horizon;
    int n, mismatches;            /* entries seen; entries that differ from the journal */
    int verdicts[4];              /* gt_tuner_verdict counts */
    double c;                     /* the study tuner's posterior scale */
    int calibrated;
} replay_ctx;

/* The outcome of an episode as gaintuned told it: the journaled J when it completed, else an
 * abort after 0 steps (the rig's refusals too). */
static int journaled_episode(void *user, const gt_tuner_query *q, study_outcome *o) {
    replay_ctx *c = user;
    if (q->index >= c->j->n_evals) return 1;
    const journal_eval *e = &c->j->evals[q->index];
    o->J = e->status == JOURNAL_OK ? e->J : 0.0;
    o->steps = e->status == JOURNAL_OK ? c->horizon : 0;
    o->has_x_final = 0;
    return 0;
}

static int verdict_fits(const gt_tuner_query *q, const journal_eval *e) {
    const char *name = gt_tuner_reason_name(q->reason);
    switch (q->verdict) {
    case GT_TUNER_RUN:
        return e->status == JOURNAL_OK || e->status == JOURNAL_ABORTED ||
               e->status == JOURNAL_REJECTED_RIG;
    case GT_TUNER_REJECT_PRECHECK:
        return e->status == JOURNAL_REJECTED_PRECHECK && !strcmp(e->reason, name);
    case GT_TUNER_REJECT_INFEASIBLE:
        return e->status == JOURNAL_REJECTED_INVALID && !strncmp(e->reason, "dlqr-", 5);
    case GT_TUNER_REJECT_INVALID:
        return e->status == JOURNAL_REJECTED_INVALID && !strcmp(e->reason, name);
    }
    return 0;
}

/* Same gains, verdict, GP observation (z, told cost) and pre-check fraction as the journal. */
static int same_as_journal(void *user, const gt_tuner *t, const gt_tuner_query *q,
                           const study_outcome *o, double told) {
    (void)o;
    replay_ctx *c = user;
    gt_tuner_info ti;
    gt_tuner_get_info(t, &ti);
    c->c = ti.posterior_scale;
    c->calibrated = ti.calibrated;
    const journal_eval *e = &c->j->evals[q->index];
    int same = e->eval == (uint32_t)q->index + 1 && e->dim == q->d &&
               !memcmp(e->z, q->z, sizeof(double) * (size_t)q->d) &&
               !memcmp(e->K, q->K, sizeof(double) * NX * NU) && told == e->cost &&
               verdict_fits(q, e) &&
               (isnan(e->p_unstable) ? isnan(q->unstable_fraction)
                                     : e->p_unstable == q->unstable_fraction);
    if (!same && getenv("GT_TEST_VERBOSE"))
        print_message("entry %d differs: verdict %s, told %.17g, journal %s cost %.17g\n",
                      q->index + 1, gt_tuner_verdict_name(q->verdict), told,
                      journal_status_name(e->status), e->cost);
    c->n++;
    c->mismatches += !same;
    c->verdicts[q->verdict]++;
    return 0;
}

/* The studies' path: the session's log read as the studies read theirs (with its calibration
 * data), its settings, the daemon's episode (daemon_tuner_episode) and the journaled outcomes
 * through study_tune_calibrated (calibrate = 0: no calibration data, c = 1). */
static replay_ctx replay_through_the_study(const gt_tuner_settings *ts, int calibrate) {
    static gt_sysid id;
    static gt_sysid_post post;
    char err[512];
    gt_status st;
    gt_calib *cal = gt_calib_create(NX, NU, 1000, &ts->calib, &st);
    assert_non_null(cal);
    assert_int_equal(gt_sysid_init(&id, NX, NU, NULL), GT_OK);
    int calibratable = 0;
    if (study_identify_log_calib(log_path, NX, RIG_LOG_AUTO, &id, cal, &calibratable, err,
                                 sizeof err))
        fail_msg("%s", err);
    assert_true(calibratable); /* a face-value log */
    assert_int_equal(gt_sysid_posterior(&id, &post), GT_OK);
    replay_ctx c;
    memset(&c, 0, sizeof c);
    c.j = &jr;
    c.horizon = cfg.horizon;
    gt_tuner_episode ep;
    daemon_tuner_episode(&cfg, &ep);
    int rc = study_tune_calibrated(ts, &post, calibrate ? cal : NULL, &ep, cfg.Q, cfg.R,
                                   jr.n_evals, cfg.horizon, journaled_episode, same_as_journal,
                                   &c, err, sizeof err);
    gt_calib_destroy(cal);
    if (rc) fail_msg("study pipeline: %s", err);
    return c;
}

static void test_a_daemon_journal_replays_through_the_calibrated_study_pipeline_entry_by_entry(void **s) {
    (void)s;
    /* plain runs with DDA; pre-check rejections; gains over k_abs_max rejected as invalid */
    const char *tuners[] = {"evaluations = 8\nseed = 3\nbeta = 0.5",
                            "evaluations = 8\nseed = 3\nbeta = 60\nmethod = k-ind",
                            "evaluations = 4\nseed = 3\npenalty = 1000\nk_abs_max = 0.001"};
    const char *extras[] = {NULL, "[precheck]\nthreshold = 0.2\n", NULL};
    int verdicts[4] = {0, 0, 0, 0};
    for (int k = 0; k < 3; ++k) {
        unlink(journal_path);
        write_config2(tuners[k], extras[k]);
        static rig r;
        rig_start(&r);
        char err[DAEMON_ERR_MAX] = "";
        daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
        rig_stop(&r);
        if (res != DAEMON_DONE) fail_msg("session %d: %s", k, err);
        read_journal();
        gt_tuner_settings ts;
        daemon_tuner_settings(&cfg, &ts);
        replay_ctx c = replay_through_the_study(&ts, 1);
        assert_int_equal(c.n, jr.n_evals);
        if (c.mismatches) fail_msg("session %d: %d of %d entries differ", k, c.mismatches, c.n);
        for (int v = 0; v < 4; ++v) verdicts[v] += c.verdicts[v];
        /* both calibrated the same c, and journaled it */
        assert_true(c.calibrated && c.c > 1);
        assert_true(jr.scale.present && jr.scale.source == JOURNAL_SCALE_CALIBRATED);
        assert_true(jr.scale.c == c.c);
        /* the comparison can fail: the same path with another seed differs, and so does the
         * pipeline that does not calibrate (c = 1) */
        gt_tuner_settings other = ts;
        other.seed += 1;
        assert_true(replay_through_the_study(&other, 1).mismatches > 0);
        assert_true(replay_through_the_study(&ts, 0).mismatches > 0);
    }
    assert_true(verdicts[GT_TUNER_RUN] > 0);
    assert_true(verdicts[GT_TUNER_REJECT_PRECHECK] > 0);
    assert_true(verdicts[GT_TUNER_REJECT_INVALID] > 0);
}

/* ---- c journaled, reported and reproduced ----------------------------------------------------- */

/* The posterior_scale of every tuner status a monitor heard. */
typedef struct scales {
    int n_scale; /* statuses with a finite posterior_scale */
    double scale; /* the first finite one */
    int n_other; /* finite ones that differ from it */
} scales;

static void note_scale(status_monitor *mo, const gtmsg_tuner_status_t *ts) {
    scales *sc = mo->user;
    if (!isfinite(ts->posterior_scale)) return;
    if (sc->n_scale++ && ts->posterior_scale != sc->scale) sc->n_other++;
    if (sc->n_scale == 1) sc->scale = ts->posterior_scale;
}

/* The whole output of a file (static buffer). */
static const char *slurp(const char *path) {
    static char buf[1 << 16];
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    return buf;
}

static void test_the_session_journals_c_reports_it_and_a_resume_reproduces_it(void **s) {
    (void)s;
    char status_url[96], extra[160], out_path[300];
    snprintf(status_url, sizeof status_url, "udpm://239.255.76.67:%d?ttl=0",
             40000 + (int)(getpid() % 20000));
    snprintf(extra, sizeof extra, "status_url = %s\n", status_url);
    write_config(extra);
    snprintf(out_path, sizeof out_path, "%s/out.txt", dir);
    static rig r;
    static status_monitor mo;
    static scales sc;
    memset(&sc, 0, sizeof sc);
    status_monitor_start(&mo, status_url, note_scale, &sc);
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run_into(out_path, DAEMON_CRASH_AFTER_EVAL, 3, err);
    assert_int_equal(res, DAEMON_STOPPED);
    read_journal();
    assert_true(jr.scale.present);
    assert_int_equal(jr.scale.source, JOURNAL_SCALE_CALIBRATED);
    const double c = jr.scale.c;
    assert_true(isfinite(c) && c > 1);
    assert_true(jr.scale.coverage > 0 && jr.scale.coverage <= 1);
    char line[96];
    snprintf(line, sizeof line, "posterior scale c=%.6g (calibrated), coverage ", c);
    if (!strstr(slurp(out_path), line)) fail_msg("no '%s' in the output", line);
    /* resumed: c recomputed from the same log, the same; the C record is not written again */
    res = run_into(out_path, DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    status_monitor_stop(&mo);
    if (res != DAEMON_DONE) fail_msg("resume: %s", err);
    check_journal_sane(8);
    assert_true(jr.scale.c == c);
    assert_int_equal(count_lines(journal_path, "GTJ1 C "), 1);
    snprintf(line, sizeof line, "posterior scale c=%.6g (calibrated); eta", c);
    if (!strstr(slurp(out_path), line)) fail_msg("no '%s' in the summary", line);
    /* the tuner status carries c once the domain is set up, and nothing else */
    assert_true(mo.n > 8);
    assert_true(sc.n_scale > 8);
    assert_true(sc.scale == c);
    assert_int_equal(sc.n_other, 0);
}

/* Replaces the journal's C record by one with c (a valid checksum). */
static void rewrite_scale(double c) {
    static char text[1 << 20], line[20000];
    FILE *f = fopen(journal_path, "r");
    assert_non_null(f);
    size_t n = 0;
    int found = 0;
    while (fgets(line, sizeof line, f)) {
        if (!strncmp(line, "GTJ1 C ", 7)) {
            char body[200];
            snprintf(body, sizeof body, "GTJ1 C c=%.17g source=calibrated coverage=0.9", c);
            snprintf(line, sizeof line, "%s *%08X\n", body,
                     (unsigned)journal_crc32(body, strlen(body)));
            found = 1;
        }
        n += (size_t)snprintf(text + n, sizeof text - n, "%s", line);
    }
    fclose(f);
    assert_true(found);
    f = fopen(journal_path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static long file_size(const char *path) {
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fclose(f);
    return n;
}

/* err names the journal and both values (as %.17g). */
static void assert_refused_for_c(const char *err, double journaled, double now) {
    char a[64], b[64];
    snprintf(a, sizeof a, "posterior scale c=%.17g", journaled);
    snprintf(b, sizeof b, "tuner has c=%.17g", now);
    if (!strstr(err, journal_path) || !strstr(err, a) || !strstr(err, b))
        fail_msg("not the refusal of another c (%s and %s): %s", a, b, err);
}

static void test_a_journal_of_another_c_is_refused_and_the_journaled_c_resumes_it(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_AFTER_EVAL, 2, err), DAEMON_STOPPED);
    read_journal();
    const double c = jr.scale.c;
    const long before = file_size(journal_path);
    /* the config fixes another c */
    char tuner[128];
    snprintf(tuner, sizeof tuner, "evaluations = 8\nseed = 3\nbeta = 0.5\nposterior_scale = %.17g",
             2 * c);
    write_config2(tuner, NULL);
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    assert_refused_for_c(err, c, 2 * c);
    assert_int_equal(file_size(journal_path), before);
    /* the journal holds another c than the log calibrates to (e.g. a changed calibration) */
    write_config(NULL);
    rewrite_scale(1.5 * c);
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    assert_refused_for_c(err, 1.5 * c, c);
    rewrite_scale(c);
    /* the journaled c set in the config resumes it: the same box, the same session */
    snprintf(tuner, sizeof tuner, "evaluations = 8\nseed = 3\nbeta = 0.5\nposterior_scale = %.17g", c);
    write_config2(tuner, NULL);
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("resume with the journaled c: %s", err);
    check_journal_sane(8);
    assert_true(jr.scale.c == c);
    assert_int_equal(jr.scale.source, JOURNAL_SCALE_CALIBRATED); /* the record of the start */
}

static void test_a_fixed_c_is_used_and_journaled_as_fixed(void **s) {
    (void)s;
    write_config2("evaluations = 2\nseed = 3\nbeta = 0.5\nposterior_scale = 3", NULL);
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    read_journal();
    assert_true(jr.scale.present && jr.scale.c == 3);
    assert_int_equal(jr.scale.source, JOURNAL_SCALE_FIXED);
    assert_true(isnan(jr.scale.coverage));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_the_session_journals_c_reports_it_and_a_resume_reproduces_it, setup_biased, teardown),
        cmocka_unit_test_setup_teardown(test_a_journal_of_another_c_is_refused_and_the_journaled_c_resumes_it, setup_biased, teardown),
        cmocka_unit_test_setup_teardown(test_a_fixed_c_is_used_and_journaled_as_fixed, setup_biased, teardown),
        cmocka_unit_test_setup_teardown(test_a_daemon_journal_replays_through_the_calibrated_study_pipeline_entry_by_entry, setup_biased, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
