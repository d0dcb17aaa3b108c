/* fwi_ctrl: the excitation experiment as an episode — validation reasons, streaming of every
 * tick with raw readings, duration end, state-limit stop, watchdog, duplicates, shared seq. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_ctrl.h"
#include "fwi_ctrl_rig.h"

#define MAX_STATES 64

typedef struct sink {
    gtmsg_ack_t acks[32];
    int n_acks;
    gtmsg_report_t reports[8];
    int n_reports;
    gtmsg_rig_state_t states[MAX_STATES];
    int n_states;
    int resets;
} sink;

static int sink_send(void *user, uint8_t type, const uint8_t *p, size_t len)
{
    sink *s = (sink *)user;
    assert_int_equal((int)len, fwi_msg_size(type));
    if (type == FWI_MSG_ACK) {
        assert_true(s->n_acks < 32);
        assert_int_equal(fwi_msg_decode(type, p, len, &s->acks[s->n_acks++]), FWI_OK);
    } else if (type == FWI_MSG_REPORT) {
        assert_true(s->n_reports < 8);
        assert_int_equal(fwi_msg_decode(type, p, len, &s->reports[s->n_reports++]), FWI_OK);
    } else if (type == FWI_MSG_RIG_STATE) {
        assert_true(s->n_states < MAX_STATES);
        assert_int_equal(fwi_msg_decode(type, p, len, &s->states[s->n_states++]), FWI_OK);
    } else if (type != FWI_MSG_RIG_STATUS) {
        fail_msg("controller sent type %d", type);
    }
    return 0;
}

static int sink_reset(void *user, const double *x0, int n_x)
{
    (void)x0; (void)n_x;
    ((sink *)user)->resets++;
    return 0;
}

/* The shared rig with a watchdog of 100 ms, dt 10 ms, no periodic rig_state. */
static void config(fwi_ctrl_config *c)
{
    rig_config(c, 100000);
    c->dt = 0.01;
    c->state_decimation = 0; /* an experiment must stream anyway */
}

static void start(fwi_ctrl *c, const fwi_ctrl_config *cfg, sink *s)
{
    memset(s, 0, sizeof *s);
    fwi_ctrl_io io = {sink_send, sink_reset, s};
    assert_int_equal(fwi_ctrl_init(c, cfg, &io, 0), FWI_OK);
}

/* A signed heartbeat under (nh, nr) (fwi_auth.h); returns what the controller says. */
static int signed_heartbeat(fwi_ctrl *c, const uint8_t *key, size_t kl, const uint8_t *nh,
                            const uint8_t *nr, int64_t seq, uint64_t now)
{
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = 7; hb.seq = seq;
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_HOST_HEARTBEAT, &hb, buf, sizeof buf);
    assert_int_equal(fwi_auth_seal(FWI_MSG_HOST_HEARTBEAT, buf, (size_t)n, key, kl, nh, nr),
                     FWI_OK);
    return fwi_ctrl_on_message(c, FWI_MSG_HOST_HEARTBEAT, buf, (size_t)n, now);
}

static void excite(gtmsg_excite_t *e, const fwi_ctrl_config *cfg, int64_t seq, int32_t duration)
{
    fwi_excite_fill(e, cfg);
    e->seq = seq;
    e->experiment_id = 500 + seq;
    e->signal = FWI_EXCITE_WHITE;
    e->amplitude[0] = 0.4;
    e->seed = 42;
    e->duration = duration;
    e->has_gain = 1;
    e->K[0][0] = 1.0; e->K[0][1] = 0.5;
    assert_int_equal(fwi_excite_check(cfg, e), FWI_REASON_NONE);
}

static void test_fill_gives_a_message_the_rig_accepts_once_amplitude_is_set(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    config(&cfg);
    gtmsg_excite_t e;
    fwi_excite_fill(&e, &cfg);
    assert_int_equal(e.rig_id, 7);
    assert_int_equal(e.n_x, 2);
    assert_true(isinf(e.x_limit[0]) && isinf(e.x_limit[1]) && e.x_limit[2] == 0.0);
    assert_true(e.f_max_hz <= 0.25 / cfg.dt && e.f_min_hz > 0.0);
    e.amplitude[0] = 0.5;
    e.duration = 100;
    assert_int_equal(fwi_excite_check(&cfg, &e), FWI_REASON_NONE);
    e.signal = FWI_EXCITE_MULTISINE;
    assert_int_equal(fwi_excite_check(&cfg, &e), FWI_REASON_NONE);
    e.signal = FWI_EXCITE_PRBS;
    assert_int_equal(fwi_excite_check(&cfg, &e), FWI_REASON_NONE);
}

/* Runs ticks with a fixed measurement and raw readings; returns the last u. */
static double run(fwi_ctrl *c, const double *x, int ticks, uint64_t *now)
{
    fwi_ctrl_raw raw = {2, {123, -456, 0, 0}, 0x809C40u, 0x50}; /* no fault bit: streamed only */
    double u[FWI_MAX_NU] = {0};
    for (int k = 0; k < ticks; k++) {
        *now += 10000;
        if (k % 5 == 0) rig_heartbeat(c, *now);
        assert_true(fwi_ctrl_step_raw(c, x, &raw, *now, u) >= 0);
    }
    return u[0];
}

static void test_excitation_streams_every_tick_with_raw_counts_and_reports_at_duration(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    config(&cfg);
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    uint64_t now = 1000;
    rig_heartbeat(&c, now);
    gtmsg_excite_t e;
    excite(&e, &cfg, 3, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), 0);
    assert_int_equal(s.n_acks, 1);
    assert_true(s.acks[0].accepted);
    assert_int_equal(s.acks[0].seq, 3);
    assert_int_equal(s.acks[0].episode_id, 503);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    const double x[2] = {0.1, 0.2};
    fwi_excite_gen ref;
    assert_int_equal(fwi_excite_gen_init(&ref, &e, cfg.dt), FWI_OK);
    double last = run(&c, x, 10, &now);
    assert_int_equal(s.resets, 1);
    assert_int_equal(s.n_states, 10);
    assert_int_equal(s.n_reports, 0);
    double cost = 0.0;
    for (int k = 0; k < 10; k++) {
        const gtmsg_rig_state_t *r = &s.states[k];
        double ex;
        fwi_excite_gen_next(&ref, &ex);
        /* tick 0 runs from x0 (the teleport hook), then the measurement */
        const double *xk = k == 0 ? e.x0 : x;
        double want = ex - (1.0 * xk[0] + 0.5 * xk[1]);
        want = want > 1.0 ? 1.0 : (want < -1.0 ? -1.0 : want);
        assert_int_equal(r->mode, FWI_MODE_EXCITING);
        assert_int_equal(r->active_seq, 3);
        assert_int_equal(r->experiment_id, 503);
        assert_true(r->u[0] == want);
        assert_int_equal(r->n_enc, 2);
        assert_int_equal(r->enc[0], 123);
        assert_int_equal(r->enc[1], -456);
        assert_int_equal(r->tach, 0x809C40);
        assert_int_equal(r->sensor_status, 0x50);
        cost += 2 * xk[0] * xk[0] + 3 * xk[1] * xk[1] + 0.5 * want * want;
    }
    assert_true(last == s.states[9].u[0]);
    /* duration done: the next tick reports, outputs 0 and is still streamed */
    last = run(&c, x, 1, &now);
    assert_true(last == 0.0);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].seq, 3);
    assert_int_equal(s.reports[0].episode_id, 503);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_NONE);
    assert_int_equal(s.reports[0].steps, 10);
    assert_true(fabs(s.reports[0].cost - cost) < 1e-12);
    assert_int_equal(s.n_states, 11);
    assert_int_equal(s.states[10].mode, FWI_MODE_IDLE);
    assert_int_equal(s.states[10].active_seq, 3);
    assert_int_equal(s.states[10].experiment_id, 503);
    assert_true(s.states[10].u[0] == 0.0);
    assert_int_equal(s.states[10].tick, s.states[9].tick + 1);
    /* after the experiment the rig's own decimation (0 = never) applies again */
    run(&c, x, 3, &now);
    assert_int_equal(s.n_states, 11);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
}

static void test_excitation_stops_at_its_state_limit_with_zero_output(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    config(&cfg);
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    uint64_t now = 1000;
    rig_heartbeat(&c, now);
    gtmsg_excite_t e;
    excite(&e, &cfg, 1, 1000);
    e.has_gain = 0;
    memset(e.K, 0, sizeof e.K);
    e.signal = FWI_EXCITE_PRBS;
    e.x_limit[1] = 0.3; /* the pendulum's 30 degrees, say */
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), 0);
    double x[2] = {0.0, 0.0};
    const double path[5] = {0.0, 0.1, 0.2, 0.3, 0.4}; /* the last one is out */
    for (int k = 0; k < 5; k++) {
        x[1] = path[k];
        const double u = run(&c, x, 1, &now);
        if (k < 4) assert_true(fabs(u) == 0.4);
        else assert_true(u == 0.0);
    }
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_STATE_LIMIT);
    assert_int_equal(s.reports[0].steps, 4);
    assert_true(s.reports[0].x_final[1] == 0.4);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    const gtmsg_rig_state_t *end = &s.states[s.n_states - 1];
    assert_int_equal(end->experiment_id, 501);
    assert_int_equal(end->active_seq, 1);
    assert_true(end->u[0] == 0.0 && end->x[1] == 0.4);
    /* the rig's own limits stop it too */
    excite(&e, &cfg, 2, 1000);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), 0);
    x[1] = 0.0;
    run(&c, x, 3, &now);
    x[0] = 5.5;
    assert_true(run(&c, x, 1, &now) == 0.0);
    assert_int_equal(s.n_reports, 2);
    assert_int_equal(s.reports[1].abort_reason, FWI_REASON_STATE_LIMIT);
}

static void test_watchdog_during_excitation_goes_safe_and_reports(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    config(&cfg);
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    uint64_t now = 1000;
    rig_heartbeat(&c, now);
    gtmsg_excite_t e;
    excite(&e, &cfg, 4, 1000);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), 0);
    const double x[2] = {0.0, 0.0};
    run(&c, x, 5, &now);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_EXCITING);
    assert_int_equal(fwi_ctrl_active_seq(&c), 4);
    double u[1];
    now += 150000; /* no heartbeat for 150 ms > 100 ms */
    assert_int_equal(fwi_ctrl_step(&c, x, now, u), FWI_MODE_SAFE);
    assert_true(u[0] == 0.0); /* no safe controller configured */
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_WATCHDOG);
    assert_int_equal(s.reports[0].steps, 5);
    assert_int_equal(fwi_ctrl_active_seq(&c), 0);
    assert_int_equal(s.states[s.n_states - 1].mode, FWI_MODE_SAFE);
    assert_int_equal(s.states[s.n_states - 1].experiment_id, 504);
    /* in SAFE a new experiment is refused */
    excite(&e, &cfg, 5, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), FWI_REASON_NO_HEARTBEAT);
}

static void test_duplicate_excite_is_reacked_never_rerun_and_shares_the_gains_seq_space(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    config(&cfg);
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    uint64_t now = 1000;
    rig_heartbeat(&c, now);
    gtmsg_excite_t e;
    excite(&e, &cfg, 9, 3);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), 0);
    const double x[2] = {0.0, 0.0};
    run(&c, x, 4, &now);
    assert_int_equal(s.n_reports, 1);
    const int states = s.n_states;
    /* the same message again: the stored ack and report, no second run */
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), 0);
    assert_int_equal(s.n_acks, 2);
    assert_memory_equal(&s.acks[0], &s.acks[1], sizeof s.acks[0]);
    assert_int_equal(s.n_reports, 2);
    assert_memory_equal(&s.reports[0], &s.reports[1], sizeof s.reports[0]);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    run(&c, x, 3, &now);
    assert_int_equal(s.n_states, states);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_duplicates, 1);
    /* one sequence space: gains with seq 9 is that duplicate, seq 8 is stale */
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = 7; g.seq = 8; g.n_x = 2; g.n_u = 1; g.horizon = 5;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, now), FWI_REASON_STALE_SEQ);
    g.seq = 9;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, now), 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    /* a gains episode after an experiment runs as before (mode RUNNING, no experiment id) */
    g.seq = 10;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, now), 0);
    run(&c, x, 2, &now);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_RUNNING);
    /* ...and an experiment while it runs is BUSY */
    excite(&e, &cfg, 11, 3);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), FWI_REASON_BUSY);
}

/* A real rig (no teleport hook) homes with its safe controller, then excites from there. */
static void test_without_a_reset_hook_the_rig_homes_first_then_excites(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    config(&cfg);
    cfg.has_safe = 1;
    cfg.K_safe[0] = 0.5; cfg.K_safe[1] = 0.0;
    cfg.homing_settle_ticks = 3;
    fwi_ctrl c;
    sink s;
    memset(&s, 0, sizeof s);
    fwi_ctrl_io io = {sink_send, NULL, &s};
    assert_int_equal(fwi_ctrl_init(&c, &cfg, &io, 0), FWI_OK);
    uint64_t now = 1000;
    rig_heartbeat(&c, now);
    gtmsg_excite_t e;
    excite(&e, &cfg, 1, 4);
    e.x0[0] = 1.0;
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, now), 0);
    double x[2] = {2.0, 0.0};
    double u = run(&c, x, 1, &now);
    assert_true(u == -0.5);  /* sat(-K_safe (x - x0)) */
    assert_int_equal(s.states[0].mode, FWI_MODE_HOMING);
    assert_int_equal(s.states[0].experiment_id, 501); /* homing ticks are streamed too */
    x[0] = 1.01;
    run(&c, x, 3, &now);  /* the third tick at x0 is excitation tick 0 */
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_EXCITING);
    assert_int_equal(s.states[s.n_states - 1].mode, FWI_MODE_EXCITING);
    run(&c, x, 4, &now);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_NONE);
    assert_int_equal(s.reports[0].steps, 4);
    assert_int_equal(s.reports[0].homing_ticks, 3);
    assert_int_equal(s.n_states, 8); /* 3 homing + 4 exciting + the ending tick */
}

static void expect_reason(const fwi_ctrl_config *cfg, const gtmsg_excite_t *e, int reason)
{
    fwi_ctrl c;
    sink s;
    start(&c, cfg, &s);
    rig_heartbeat(&c, 10);
    assert_int_equal(fwi_excite_check(cfg, e), reason);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, e, 20), reason);
    assert_int_equal(s.n_acks, 1);
    assert_false(s.acks[0].accepted);
    assert_int_equal(s.acks[0].reason, reason);
    assert_int_equal(s.acks[0].episode_id, e->experiment_id);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
}

static void test_invalid_experiments_are_rejected_with_the_right_reason(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    config(&cfg);
    gtmsg_excite_t e;
#define CASE(reason, stmt) do { excite(&e, &cfg, 1, 100); stmt; expect_reason(&cfg, &e, reason); } while (0)
    CASE(FWI_REASON_DIMENSION, e.n_x = 3);
    CASE(FWI_REASON_DIMENSION, e.n_u = 2);
    CASE(FWI_REASON_DIMENSION, e.x_limit[2] = 1.0);
    CASE(FWI_REASON_DIMENSION, e.amplitude[1] = 1.0);
    CASE(FWI_REASON_DIMENSION, e.x0[5] = 1.0);
    CASE(FWI_REASON_DIMENSION, e.has_gain = 0);          /* K non-zero without a gain */
    CASE(FWI_REASON_DIMENSION, e.K[1][0] = 1.0);
    CASE(FWI_REASON_NOT_FINITE, e.amplitude[0] = NAN);
    CASE(FWI_REASON_NOT_FINITE, e.K[0][1] = INFINITY);
    CASE(FWI_REASON_NOT_FINITE, e.x_limit[0] = NAN);
    CASE(FWI_REASON_NOT_FINITE, e.x0[1] = NAN);
    CASE(FWI_REASON_GAIN_BOUND, e.K[0][0] = 51.0);
    CASE(FWI_REASON_LIMITS, e.x_limit[1] = 0.0);
    CASE(FWI_REASON_LIMITS, e.x_limit[0] = -1.0);
    CASE(FWI_REASON_X0_LIMIT, e.x0[0] = 6.0);                        /* rig limit 5 */
    CASE(FWI_REASON_X0_LIMIT, (e.x_limit[1] = 0.2, e.x0[1] = 0.25)); /* experiment limit */
    CASE(FWI_REASON_HORIZON, e.duration = 0);
    CASE(FWI_REASON_HORIZON, e.duration = cfg.horizon_max + 1);
    CASE(FWI_REASON_SIGNAL, e.signal = 0);
    CASE(FWI_REASON_SIGNAL, e.signal = 4);
    CASE(FWI_REASON_SIGNAL, e.hold_ticks = 0);
    CASE(FWI_REASON_SIGNAL, (e.signal = FWI_EXCITE_MULTISINE, e.n_sines = 17));
    CASE(FWI_REASON_SIGNAL, (e.signal = FWI_EXCITE_MULTISINE, e.f_min_hz = 0.0));
    CASE(FWI_REASON_SIGNAL, (e.signal = FWI_EXCITE_MULTISINE, e.f_max_hz = 50.0)); /* Nyquist */
    CASE(FWI_REASON_SIGNAL, (e.signal = FWI_EXCITE_MULTISINE, e.f_max_hz = 0.1));  /* < f_min */
    CASE(FWI_REASON_AMPLITUDE, e.amplitude[0] = -0.1);
    CASE(FWI_REASON_AMPLITUDE, e.amplitude[0] = 1.5);                 /* |u| <= 1 */
#undef CASE
    /* a multisine ignores hold_ticks, white and PRBS ignore the band */
    excite(&e, &cfg, 1, 100);
    e.signal = FWI_EXCITE_MULTISINE; e.hold_ticks = 0;
    assert_int_equal(fwi_excite_check(&cfg, &e), FWI_REASON_NONE);
    excite(&e, &cfg, 1, 100);
    e.f_max_hz = 1e9;
    assert_int_equal(fwi_excite_check(&cfg, &e), FWI_REASON_NONE);
    /* a zero amplitude is allowed (a baseline run); unlimited states too */
    e.amplitude[0] = 0.0;
    assert_int_equal(fwi_excite_check(&cfg, &e), FWI_REASON_NONE);
}

static void test_authenticated_rig_takes_signed_experiments_only(void **st)
{
    (void)st;
    static const uint8_t key[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    fwi_ctrl_config cfg;
    config(&cfg);
    cfg.auth_required = 1;
    memcpy(cfg.key, key, sizeof key);
    cfg.key_len = sizeof key;
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    /* a signed session: hello, the rig's nonce (read from its pending session here, where a
     * host reads the answering rig_status), a heartbeat under the pair */
    static const uint8_t nh[FWI_NONCE_LEN] = {0x42}, zero[FWI_NONCE_LEN] = {0};
    assert_int_equal(signed_heartbeat(&c, key, sizeof key, nh, zero, 1, 10), 0);
    uint8_t nr[FWI_NONCE_LEN];
    memcpy(nr, c.auth.pending.nr, sizeof nr);
    assert_int_equal(signed_heartbeat(&c, key, sizeof key, nh, nr, 2, 10), 0);
    gtmsg_excite_t e;
    excite(&e, &cfg, 2, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, 20), FWI_REASON_AUTH_MISSING);
    assert_int_equal(fwi_auth_sign_excite(&e, key, sizeof key, nh, zero), FWI_OK);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, 20), FWI_REASON_AUTH_BAD); /* no session */
    assert_int_equal(fwi_auth_sign_excite(&e, key, sizeof key, nh, nr), FWI_OK);
    gtmsg_excite_t forged = e;
    forged.amplitude[0] = 0.9; /* tampered after signing */
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &forged, 20), FWI_REASON_AUTH_BAD);
    assert_int_equal(rig_deliver(&c, FWI_MSG_EXCITE, &e, 20), 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    /* the tag covers the fingerprint and every field but itself */
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_EXCITE, &e, buf, sizeof buf);
    assert_int_equal(n, 718);
    assert_int_equal(fwi_auth_check(FWI_MSG_EXCITE, buf, (size_t)n, key, sizeof key, nh, nr),
                     FWI_OK);
    for (int i = 0; i < n - 32; i += 7) {
        buf[i] ^= 0x10;
        assert_int_not_equal(
            fwi_auth_check(FWI_MSG_EXCITE, buf, (size_t)n, key, sizeof key, nh, nr), FWI_OK);
        buf[i] ^= 0x10;
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fill_gives_a_message_the_rig_accepts_once_amplitude_is_set),
        cmocka_unit_test(test_excitation_streams_every_tick_with_raw_counts_and_reports_at_duration),
        cmocka_unit_test(test_excitation_stops_at_its_state_limit_with_zero_output),
        cmocka_unit_test(test_watchdog_during_excitation_goes_safe_and_reports),
        cmocka_unit_test(test_duplicate_excite_is_reacked_never_rerun_and_shares_the_gains_seq_space),
        cmocka_unit_test(test_without_a_reset_hook_the_rig_homes_first_then_excites),
        cmocka_unit_test(test_invalid_experiments_are_rejected_with_the_right_reason),
        cmocka_unit_test(test_authenticated_rig_takes_signed_experiments_only),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
