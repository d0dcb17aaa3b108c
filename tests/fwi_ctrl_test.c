/* fwi_ctrl: every state transition, validation reasons, sequence/replay rules, cost, outputs. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_ctrl.h"
#include "fwi_ctrl_rig.h"

/* What the controller sent, decoded (one sink per test: no global fixture). */
typedef struct sink {
    int count[8];
    gtmsg_ack_t acks[32];
    int n_acks;
    gtmsg_report_t reports[16];
    int n_reports;
    gtmsg_rig_state_t last_state;
    gtmsg_rig_status_t last_status;
    int fail_sends;
    int resets, reset_rc;
    double reset_x0[FWI_MAX_NX];
} sink;

static int sink_send(void *user, uint8_t type, const uint8_t *p, size_t len)
{
    sink *s = (sink *)user;
    assert_true(type >= 1 && type <= 7);
    assert_int_equal((int)len, fwi_msg_size(type));
    s->count[type]++;
    if (type == FWI_MSG_ACK) {
        assert_true(s->n_acks < 32);
        assert_int_equal(fwi_msg_decode(type, p, len, &s->acks[s->n_acks++]), FWI_OK);
    } else if (type == FWI_MSG_REPORT) {
        assert_true(s->n_reports < 16);
        assert_int_equal(fwi_msg_decode(type, p, len, &s->reports[s->n_reports++]), FWI_OK);
    } else if (type == FWI_MSG_RIG_STATE) {
        assert_int_equal(fwi_msg_decode(type, p, len, &s->last_state), FWI_OK);
    } else if (type == FWI_MSG_RIG_STATUS) {
        assert_int_equal(fwi_msg_decode(type, p, len, &s->last_status), FWI_OK);
    } else {
        fail_msg("controller sent a host-side type %d", type);
    }
    return s->fail_sends;
}

static int sink_reset(void *user, const double *x0, int n_x)
{
    sink *s = (sink *)user;
    s->resets++;
    for (int i = 0; i < n_x; i++) s->reset_x0[i] = x0[i];
    return s->reset_rc;
}

static void start(fwi_ctrl *c, const fwi_ctrl_config *cfg, sink *s, int with_reset)
{
    memset(s, 0, sizeof *s);
    fwi_ctrl_io io = {sink_send, with_reset ? sink_reset : NULL, s};
    assert_int_equal(fwi_ctrl_init(c, cfg, &io, 0), FWI_OK);
}

static void test_config_defaults_validate_and_bad_fields_are_named(void **st)
{
    (void)st;
    fwi_ctrl_config c;
    const char *what = NULL;
    fwi_ctrl_config_default(&c);
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_OK);
    c.n_x = 0;
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_E_ARG);
    assert_string_equal(what, "n_x");
    fwi_ctrl_config_default(&c); c.Q[5] = NAN;
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_E_ARG);
    assert_string_equal(what, "Q");
    fwi_ctrl_config_default(&c); c.u_min[0] = 10.0;
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_E_ARG);
    assert_string_equal(what, "u_min/u_max");
    fwi_ctrl_config_default(&c); c.auth_required = 1;
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_E_ARG);
    assert_string_equal(what, "key_len");
    fwi_ctrl_config_default(&c); c.has_safe = 1; c.K_safe[2] = INFINITY;
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_E_ARG);
    assert_string_equal(what, "K_safe");
    fwi_ctrl_config_default(&c); c.x_min[1] = NAN;
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_E_ARG);
    assert_string_equal(what, "x_min/x_max");
    /* init refuses and leaves the object as it was */
    fwi_ctrl ctrl;
    memset(&ctrl, 0x5A, sizeof ctrl);
    sink s = {0};
    fwi_ctrl_io io = {sink_send, NULL, &s};
    assert_int_equal(fwi_ctrl_init(&ctrl, &c, &io, 0), FWI_E_ARG);
    assert_int_equal(((unsigned char *)&ctrl)[0], 0x5A);
    assert_int_equal(((unsigned char *)&ctrl)[sizeof ctrl - 1], 0x5A);
    fwi_ctrl_config_default(&c);
    fwi_ctrl_io no_send = {NULL, NULL, NULL};
    assert_int_equal(fwi_ctrl_init(&ctrl, &c, &no_send, 0), FWI_E_ARG);
}

static void test_boots_safe_until_a_heartbeat_and_refuses_gains_meanwhile(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000);
    cfg.has_safe = 1; cfg.K_safe[0] = 0.5; cfg.K_safe[1] = 0.25;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_SAFE);
    const double x[2] = {0.4, -0.8};
    double u[1] = {99};
    assert_int_equal(fwi_ctrl_step(&c, x, 1000, u), FWI_MODE_SAFE);
    assert_true(fabs(u[0] - -(0.5 * 0.4 + 0.25 * -0.8)) < 1e-15); /* safe controller holds */
    gtmsg_gains_t g; rig_gains(&g, 1, 1.0, 0.5, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 2000), FWI_REASON_NO_HEARTBEAT);
    assert_int_equal(s.n_acks, 1);
    assert_false(s.acks[0].accepted);
    assert_int_equal(s.acks[0].reason, FWI_REASON_NO_HEARTBEAT);
    rig_heartbeat(&c, 3000);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    assert_int_equal(fwi_ctrl_step(&c, x, 4000, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0); /* idle outputs zero */
    /* the watchdog-off rig starts idle */
    cfg.heartbeat_timeout_us = 0;
    start(&c, &cfg, &s, 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
}

static void test_full_episode_with_reset_hook_costs_and_reports_exactly(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000);
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    rig_heartbeat(&c, 0);
    gtmsg_gains_t g; rig_gains(&g, 5, 0.8, -0.4, 3);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 10), 0);
    assert_int_equal(s.n_acks, 1);
    assert_true(s.acks[0].accepted);
    assert_true(s.acks[0].seq == 5 && s.acks[0].episode_id == 105);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    assert_true(fwi_ctrl_active_seq(&c) == 5);

    /* A linear test plant x+ = A x + B u; the controller sees it exactly. */
    double x[2] = {3.0, 3.0}, u[1];
    double J = 0.0;
    uint64_t t = 1000;
    /* tick 0: the teleport hook puts the plant at x0, running tick 0 from x0 */
    assert_int_equal(fwi_ctrl_step(&c, x, t, u), FWI_MODE_RUNNING);
    assert_int_equal(s.resets, 1);
    assert_true(s.reset_x0[0] == 1.0 && s.reset_x0[1] == -0.5);
    assert_true(s.last_state.x[0] == 1.0 && s.last_state.x[1] == -0.5);
    x[0] = 1.0; x[1] = -0.5;
    for (int k = 0; k < 3; k++) {
        if (k > 0) { t += 2000; assert_int_equal(fwi_ctrl_step(&c, x, t, u), FWI_MODE_RUNNING); }
        double want = -(0.8 * x[0] - 0.4 * x[1]);
        if (want > 1.0) want = 1.0;
        if (want < -1.0) want = -1.0;
        assert_true(fabs(u[0] - want) < 1e-15);
        assert_true(s.last_state.u[0] == u[0]);
        assert_int_equal(s.last_state.mode, FWI_MODE_RUNNING);
        assert_true(s.last_state.active_seq == 5);
        J += 2.0 * x[0] * x[0] + 3.0 * x[1] * x[1] + 0.5 * u[0] * u[0];
        double x0n = x[0] + 0.1 * x[1], x1n = x[1] + 0.2 * u[0];
        x[0] = x0n; x[1] = x1n;
    }
    assert_int_equal(s.n_reports, 0);
    t += 2000;
    u[0] = 42;
    assert_int_equal(fwi_ctrl_step(&c, x, t, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0); /* zero output at the end of the episode */
    assert_int_equal(s.n_reports, 1);
    const gtmsg_report_t *r = &s.reports[0];
    assert_true(r->seq == 5 && r->episode_id == 105 && r->rig_id == 7);
    assert_int_equal(r->steps, 3);
    assert_int_equal(r->abort_reason, FWI_REASON_NONE);
    assert_true(fabs(r->cost - J) <= 1e-12 * J);
    assert_true(r->x_final[0] == x[0] && r->x_final[1] == x[1]);
    assert_true(r->tick_start == 0 && r->tick_end == 3);
    assert_int_equal(r->homing_ticks, 0);
    assert_int_equal(s.count[FWI_MSG_RIG_STATE], 4);
    assert_int_equal(s.last_state.mode, FWI_MODE_IDLE);
    assert_true(s.last_state.tick == 3);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_completed, 1);
    /* idle afterwards */
    assert_int_equal(fwi_ctrl_step(&c, x, t + 2000, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0);
    assert_int_equal(s.n_reports, 1);
}

static void test_homing_with_safe_controller_settles_then_runs(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000);
    cfg.has_safe = 1; cfg.K_safe[0] = 2.0; cfg.K_safe[1] = 0.0;
    cfg.homing_tol[0] = 0.01; cfg.homing_tol[1] = 10.0; /* x1 is free in this 1-input test */
    cfg.homing_settle_ticks = 3;
    cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 0);
    gtmsg_gains_t g; rig_gains(&g, 1, 0.0, 0.0, 2); /* zero gain: running outputs 0 */
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {0.0, 0.0}, u[1];
    int homing = 0, running_at = -1;
    for (int k = 0; k < 200 && running_at < 0; k++) {
        int m = fwi_ctrl_step(&c, x, (uint64_t)k * 2000, u);
        if (m == FWI_MODE_HOMING) {
            homing++;
            assert_true(fabs(u[0] - (-2.0 * (x[0] - 1.0) > 1.0 ? 1.0 : -2.0 * (x[0] - 1.0))) < 1e-12);
            x[0] += 0.3 * u[0]; /* first-order plant driven by u */
        } else {
            assert_int_equal(m, FWI_MODE_RUNNING);
            running_at = k;
        }
    }
    assert_true(running_at > 3);
    assert_true(fabs(x[0] - 1.0) <= 0.01);
    assert_int_equal(s.n_reports, 0);
    fwi_ctrl_step(&c, x, 1000000, u);
    fwi_ctrl_step(&c, x, 1002000, u);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_NONE);
    assert_int_equal(s.reports[0].homing_ticks, homing);
    assert_int_equal(s.reports[0].steps, 2);
}

static void test_homing_times_out_without_safe_controller(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000);
    cfg.heartbeat_timeout_us = 0;
    cfg.homing_timeout_us = 10000;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 0);
    gtmsg_gains_t g; rig_gains(&g, 1, 1.0, 1.0, 5);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    const double x[2] = {-2.0, 2.0};
    double u[1];
    uint64_t t = 0;
    while (fwi_ctrl_step(&c, x, t, u) == FWI_MODE_HOMING) {
        assert_true(u[0] == 0.0); /* no safe controller: zero output while homing */
        t += 2000;
        assert_true(t < 100000);
    }
    assert_true(t > 10000);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_HOMING_TIMEOUT);
    assert_int_equal(s.reports[0].steps, 0);
    assert_true(s.reports[0].tick_start == -1);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
}

static void test_teleport_failure_aborts_with_homing_failed(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    s.reset_rc = -1;
    gtmsg_gains_t g; rig_gains(&g, 1, 1.0, 1.0, 5);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    const double x[2] = {0, 0};
    double u[1] = {5};
    assert_int_equal(fwi_ctrl_step(&c, x, 10, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_HOMING_FAILED);
}

static void test_watchdog_expiry_mid_episode_aborts_to_safe_controller(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000);
    cfg.has_safe = 1; cfg.K_safe[0] = 0.5; cfg.K_safe[1] = 0.1;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    rig_heartbeat(&c, 0);
    gtmsg_gains_t g; rig_gains(&g, 3, 0.2, 0.2, 1000);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {0.5, 0.5}, u[1];
    uint64_t t = 0;
    for (int k = 0; k < 10; k++, t += 2000) {
        if (k % 4 == 0) rig_heartbeat(&c, t);
        assert_int_equal(fwi_ctrl_step(&c, x, t, u), FWI_MODE_RUNNING);
    }
    /* last heartbeat at t = 16 ms; silence until > 116 ms */
    while (t <= 16000 + 100000) {
        assert_int_equal(fwi_ctrl_step(&c, x, t, u), FWI_MODE_RUNNING);
        t += 2000;
    }
    assert_int_equal(fwi_ctrl_step(&c, x, t, u), FWI_MODE_SAFE);
    assert_true(fabs(u[0] - -(0.5 * 0.5 + 0.1 * 0.5)) < 1e-15);
    assert_int_equal(s.last_state.mode, FWI_MODE_SAFE);
    assert_true(s.last_state.active_seq == 0);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_WATCHDOG);
    assert_true(s.reports[0].seq == 3);
    assert_true(s.reports[0].steps > 10 && s.reports[0].steps < 1000);
    /* gains refused while safe; a heartbeat brings the rig back to idle */
    gtmsg_gains_t g2; rig_gains(&g2, 4, 0.2, 0.2, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g2, t), FWI_REASON_NO_HEARTBEAT);
    rig_heartbeat(&c, t + 1);
    assert_int_equal(fwi_ctrl_step(&c, x, t + 2000, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0);
    /* without a safe controller the watchdog output is zero */
    cfg.has_safe = 0;
    start(&c, &cfg, &s, 1);
    rig_heartbeat(&c, 0);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    assert_int_equal(fwi_ctrl_step(&c, x, 1000, u), FWI_MODE_RUNNING);
    assert_true(u[0] != 0.0);
    assert_int_equal(fwi_ctrl_step(&c, x, 200000, u), FWI_MODE_SAFE);
    assert_true(u[0] == 0.0);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_WATCHDOG);
}

static void test_watchdog_in_idle_and_during_homing_and_limits_while_homing(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000);
    cfg.has_safe = 1; cfg.K_safe[0] = 1.0; cfg.K_safe[1] = 0.0;
    cfg.homing_tol[0] = cfg.homing_tol[1] = 0.001;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 0);
    double x[2] = {0.2, 0.0}, u[1];
    /* IDLE -> SAFE when heartbeats stop with no episode: no report */
    rig_heartbeat(&c, 0);
    assert_int_equal(fwi_ctrl_step(&c, x, 50000, u), FWI_MODE_IDLE);
    assert_int_equal(fwi_ctrl_step(&c, x, 100001, u), FWI_MODE_SAFE);
    assert_true(u[0] == -0.2);
    assert_int_equal(s.n_reports, 0);
    /* HOMING -> SAFE on watchdog: report WATCHDOG with 0 steps */
    rig_heartbeat(&c, 200000);
    gtmsg_gains_t g; rig_gains(&g, 1, 0.5, 0.5, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 200000), 0);
    assert_int_equal(fwi_ctrl_step(&c, x, 202000, u), FWI_MODE_HOMING);
    assert_true(fabs(u[0] - 0.8) < 1e-15); /* -K_safe (x - x0) = -(0.2 - 1.0) */
    assert_int_equal(s.last_state.mode, FWI_MODE_HOMING);
    assert_true(s.last_state.active_seq == 1);
    assert_int_equal(fwi_ctrl_step(&c, x, 300001, u), FWI_MODE_SAFE);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_WATCHDOG);
    assert_int_equal(s.reports[0].steps, 0);
    assert_int_equal(s.reports[0].homing_ticks, 1);
    /* HOMING -> IDLE when the state leaves its limits: a homing failure, not the gain's (it
     * never ran) */
    rig_heartbeat(&c, 400000);
    rig_gains(&g, 2, 0.5, 0.5, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 400000), 0);
    assert_int_equal(fwi_ctrl_step(&c, x, 401000, u), FWI_MODE_HOMING);
    x[1] = 6.0;
    assert_int_equal(fwi_ctrl_step(&c, x, 402000, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0);
    assert_int_equal(s.n_reports, 2);
    assert_int_equal(s.reports[1].abort_reason, FWI_REASON_HOMING_FAILED);
    assert_int_equal(s.reports[1].steps, 0);
    assert_true(s.reports[1].seq == 2);
}

static void test_state_limit_aborts_with_reason_and_zero_output(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g; rig_gains(&g, 2, 1.0, 0.0, 100);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {1.0, -0.5}, u[1];
    assert_int_equal(fwi_ctrl_step(&c, x, 0, u), FWI_MODE_RUNNING);
    x[0] = 4.9;
    assert_int_equal(fwi_ctrl_step(&c, x, 2000, u), FWI_MODE_RUNNING);
    x[1] = -5.01;
    assert_int_equal(fwi_ctrl_step(&c, x, 4000, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_STATE_LIMIT);
    assert_int_equal(s.reports[0].steps, 2);
    assert_true(s.reports[0].x_final[1] == -5.01);
    double j = 2.0 * 1.0 + 3.0 * 0.25 + 0.5 * 1.0 + 2.0 * 4.9 * 4.9 + 3.0 * 0.25 + 0.5 * 1.0;
    assert_true(fabs(s.reports[0].cost - j) < 1e-12);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_aborted, 1);
}

static void test_non_finite_measurement_aborts_the_episode(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g; rig_gains(&g, 2, 1.0, 0.0, 100);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {1.0, -0.5}, u[1];
    assert_int_equal(fwi_ctrl_step(&c, x, 0, u), FWI_MODE_RUNNING);
    x[0] = NAN;
    assert_int_equal(fwi_ctrl_step(&c, x, 2000, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_BAD_MEASUREMENT);
    assert_true(isfinite(s.reports[0].cost));
}

static void test_device_fault_bits_abort_with_their_own_reason(void **st)
{
    (void)st;
    static const struct { int32_t bits; int reason; } cases[] = {
        {FWI_STATUS_AMP_FAULT, FWI_REASON_AMP_FAULT},
        {FWI_STATUS_STALL_DETECTED, FWI_REASON_STALL_DETECTED},
        {FWI_STATUS_STALL_ERROR, FWI_REASON_STALL_ERROR},
        {FWI_STATUS_STALL_DETECTED | FWI_STATUS_STALL_ERROR, FWI_REASON_STALL_ERROR},
        {FWI_STATUS_FAULT_MASK, FWI_REASON_AMP_FAULT},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
        fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
        gtmsg_gains_t g; rig_gains(&g, 2, 1.0, 0.0, 100);
        assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
        double x[2] = {1.0, -0.5}, u[1];
        fwi_ctrl_raw raw; memset(&raw, 0, sizeof raw);
        raw.status = 0x10; /* a bit that is no fault: streamed only */
        assert_int_equal(fwi_ctrl_step_raw(&c, x, &raw, 0, u), FWI_MODE_RUNNING);
        raw.status |= cases[k].bits;
        assert_int_equal(fwi_ctrl_step_raw(&c, x, &raw, 2000, u), FWI_MODE_IDLE);
        assert_true(u[0] == 0.0);
        assert_int_equal(s.reports[0].abort_reason, cases[k].reason);
        assert_int_equal(s.reports[0].steps, 1);
        assert_true(s.reports[0].x_final[0] == 1.0); /* the measurement, not a NaN */
        /* while the bit stays set the output is 0, and nothing else is reported */
        assert_int_equal(fwi_ctrl_step_raw(&c, x, &raw, 4000, u), FWI_MODE_IDLE);
        assert_true(u[0] == 0.0);
        assert_int_equal(s.count[FWI_MSG_REPORT], 1);
    }
}

static void test_status_carries_the_loop_timing_and_homing_counters(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    cfg.status_period_us = 10000;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    double x[2] = {0.0, 0.0}, u[1];
    fwi_ctrl_step(&c, x, 0, u);
    assert_int_equal(s.last_status.loop_overruns, 0);
    assert_int_equal(s.last_status.loop_latency_max_us, 0);
    fwi_ctrl_loop_stats ls = {3, 1234};
    fwi_ctrl_set_loop_stats(&c, &ls);
    fwi_ctrl_set_loop_stats(&c, NULL); /* no-op */
    fwi_ctrl_set_loop_stats(NULL, &ls);
    fwi_ctrl_step(&c, x, 20000, u);
    /* the sink decodes the status as a host does */
    assert_int_equal(s.last_status.loop_overruns, 3);
    assert_int_equal(s.last_status.loop_latency_max_us, 1234);
    assert_int_equal(s.last_status.n_swingups, 0);
    assert_int_equal(s.last_status.homing_last_us, 0);
}

static void expect_reject(fwi_ctrl *c, sink *s, gtmsg_gains_t *g, int reason)
{
    int n = s->n_acks;
    assert_int_equal(rig_deliver(c, FWI_MSG_GAINS, g, 0), reason);
    assert_int_equal(s->n_acks, n + 1);
    assert_false(s->acks[n].accepted);
    assert_int_equal(s->acks[n].reason, reason);
    assert_true(s->acks[n].seq == g->seq);
    assert_int_equal(fwi_ctrl_mode(c), FWI_MODE_IDLE);
}

static void test_invalid_gains_are_rejected_with_the_right_reason(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g;
    int64_t seq = 1;
    rig_gains(&g, seq++, NAN, 0.0, 10); expect_reject(&c, &s, &g, FWI_REASON_NOT_FINITE);
    rig_gains(&g, seq++, 1.0, INFINITY, 10); expect_reject(&c, &s, &g, FWI_REASON_NOT_FINITE);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.x0[1] = NAN; expect_reject(&c, &s, &g, FWI_REASON_NOT_FINITE);
    rig_gains(&g, seq++, 50.5, 0.0, 10); expect_reject(&c, &s, &g, FWI_REASON_GAIN_BOUND);
    rig_gains(&g, seq++, 1.0, -51.0, 10); expect_reject(&c, &s, &g, FWI_REASON_GAIN_BOUND);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.n_x = 3; expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.n_u = 2; expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.n_x = 13; expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.K[0][2] = 0.1; expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.K[1][0] = 0.1; expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.x0[5] = 1.0; expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.0, 10); g.x0[0] = 5.5; expect_reject(&c, &s, &g, FWI_REASON_X0_LIMIT);
    rig_gains(&g, seq++, 1.0, 0.0, 0); expect_reject(&c, &s, &g, FWI_REASON_HORIZON);
    rig_gains(&g, seq++, 1.0, 0.0, cfg.horizon_max + 1); expect_reject(&c, &s, &g, FWI_REASON_HORIZON);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_rejected, 14);
    /* the host-side pre-check gives the same answers */
    rig_gains(&g, 99, 1.0, 0.0, 10); assert_int_equal(fwi_gains_check(&cfg, &g), FWI_REASON_NONE);
    g.K[0][1] = NAN; assert_int_equal(fwi_gains_check(&cfg, &g), FWI_REASON_NOT_FINITE);
    g.K[0][1] = -50.5; assert_int_equal(fwi_gains_check(&cfg, &g), FWI_REASON_GAIN_BOUND);
    g.K[0][1] = 0.0; g.K[2][3] = 1.0; assert_int_equal(fwi_gains_check(&cfg, &g), FWI_REASON_DIMENSION);
    g.K[2][3] = 0.0; g.x0[1] = -6.0; assert_int_equal(fwi_gains_check(&cfg, &g), FWI_REASON_X0_LIMIT);
    g.x0[1] = 0.0; g.horizon = -1; assert_int_equal(fwi_gains_check(&cfg, &g), FWI_REASON_HORIZON);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_accepted, 0);
    /* a good one after all that is accepted; another during the episode is BUSY */
    rig_gains(&g, seq++, 1.0, 0.0, 10);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    gtmsg_gains_t g2; rig_gains(&g2, seq++, 1.0, 0.0, 10);
    int n = s.n_acks;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g2, 0), FWI_REASON_BUSY);
    assert_int_equal(s.acks[n].reason, FWI_REASON_BUSY);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    assert_true(fwi_ctrl_active_seq(&c) == g.seq);
}

/* Every tick from x = (1, -0.5) with K = (1, 0) costs 2 + 0.75 + 0.5 = 3.25 (u = -1). */
static int run_constant(fwi_ctrl *c, int ticks, uint64_t *t, double *u)
{
    double x[2] = {1.0, -0.5};
    int mode = FWI_MODE_RUNNING;
    for (int k = 0; k < ticks && mode != FWI_MODE_IDLE; k++, *t += 2000)
        mode = fwi_ctrl_step(c, x, *t, u);
    return mode;
}

static void test_cost_budget_stops_the_episode_the_tick_after_the_cost_passes_it(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 0);
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g; rig_gains(&g, 1, 1.0, 0.0, 100);
    g.cost_budget = 7.0; /* passed after tick 2 (J = 9.75): tick 3 stops */
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double u[1];
    uint64_t t = 0;
    assert_int_equal(run_constant(&c, 3, &t, u), FWI_MODE_RUNNING);
    assert_int_equal(s.n_reports, 0);
    u[0] = 42.0;
    assert_int_equal(run_constant(&c, 1, &t, u), FWI_MODE_IDLE);
    assert_true(u[0] == 0.0);
    assert_int_equal(s.n_reports, 1);
    const gtmsg_report_t *r = &s.reports[0];
    assert_int_equal(r->abort_reason, FWI_REASON_COST_BUDGET);
    assert_int_equal(r->steps, 3);
    assert_true(r->cost == 3.25 * 3);
    assert_true(r->x_final[0] == 1.0 && r->x_final[1] == -0.5);
    assert_true(r->tick_start == 0 && r->tick_end == 3);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_aborted, 1);
    gtmsg_rig_status_t rs; fwi_ctrl_fill_status(&c, t, &rs);
    assert_int_equal(rs.last_reason, FWI_REASON_COST_BUDGET);
    assert_string_equal(fwi_reason_str(FWI_REASON_COST_BUDGET), "cost budget passed");
    /* the rig takes the next gains and homes as after any abort */
    rig_gains(&g, 2, 1.0, 0.0, 2);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, t), 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    assert_int_equal(run_constant(&c, 3, &t, u), FWI_MODE_IDLE);
    assert_int_equal(s.reports[1].abort_reason, FWI_REASON_NONE);
    assert_int_equal(s.reports[1].steps, 2);
}

static void test_cost_budget_is_strict_and_off_when_not_positive_or_infinite(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 0);
    const double none[] = {0.0, -1.0, -INFINITY, INFINITY};
    for (int i = 0; i < 5; i++) {
        fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
        gtmsg_gains_t g; rig_gains(&g, 1, 1.0, 0.0, 6);
        g.cost_budget = i < 4 ? none[i] : 9.75; /* J = 9.75 after tick 2 does not pass 9.75 */
        assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
        double u[1];
        uint64_t t = 0;
        assert_int_equal(run_constant(&c, 10, &t, u), FWI_MODE_IDLE);
        assert_int_equal(s.n_reports, 1);
        assert_int_equal(s.reports[0].abort_reason, i < 4 ? FWI_REASON_NONE : FWI_REASON_COST_BUDGET);
        assert_int_equal(s.reports[0].steps, i < 4 ? 6 : 4);
    }
    /* the horizon is checked first: a completed episode above its budget is completed */
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g; rig_gains(&g, 1, 1.0, 0.0, 1);
    g.cost_budget = 1.0;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double u[1];
    uint64_t t = 0;
    assert_int_equal(run_constant(&c, 3, &t, u), FWI_MODE_IDLE);
    assert_int_equal(s.reports[0].abort_reason, FWI_REASON_NONE);
    assert_true(s.reports[0].cost == 3.25);
    /* NaN is a bad gains message (NOT_FINITE), also for the host-side pre-check */
    rig_gains(&g, 2, 1.0, 0.0, 5);
    g.cost_budget = NAN;
    assert_int_equal(fwi_gains_check(&cfg, &g), FWI_REASON_NOT_FINITE);
    expect_reject(&c, &s, &g, FWI_REASON_NOT_FINITE);
    assert_true(fwi_cost_budget_passed(2.0, 2.5) && !fwi_cost_budget_passed(2.0, 2.0));
    assert_true(!fwi_cost_budget_passed(NAN, 1e300) && !fwi_cost_budget_passed(INFINITY, INFINITY));
}

static void test_duplicate_sequence_is_reacked_never_rerun_and_report_resent(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g; rig_gains(&g, 10, 0.5, 0.5, 2);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {0.1, 0.1}, u[1];
    fwi_ctrl_step(&c, x, 0, u);
    /* duplicate mid-episode: the same ack again, the episode is not restarted */
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 1), 0);
    assert_int_equal(s.n_acks, 2);
    assert_true(s.acks[1].accepted && s.acks[1].seq == 10 && s.acks[1].tick == s.acks[0].tick);
    assert_int_equal(s.n_reports, 0);
    fwi_ctrl_step(&c, x, 2000, u);
    assert_int_equal(fwi_ctrl_step(&c, x, 4000, u), FWI_MODE_IDLE);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].steps, 2);
    /* duplicate after the report: ack + the same report again, still no episode */
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 5000), 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    assert_int_equal(s.n_reports, 2);
    assert_memory_equal(&s.reports[0], &s.reports[1], sizeof s.reports[0]);
    assert_int_equal(fwi_ctrl_step(&c, x, 6000, u), FWI_MODE_IDLE);
    assert_int_equal(s.resets, 1);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_accepted, 1);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_duplicates, 2);
    /* a rejected seq re-sent gets the same rejection */
    gtmsg_gains_t bad; rig_gains(&bad, 11, NAN, 0.0, 2);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &bad, 7000), FWI_REASON_NOT_FINITE);
    bad.K[0][0] = 0.5; /* even if fixed: that seq is answered for good */
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &bad, 7001), FWI_REASON_NOT_FINITE);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
}

static void test_old_sequence_and_floor_are_rejected_as_stale(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0; cfg.seq_floor = 20;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g;
    rig_gains(&g, 20, 0.5, 0.5, 1); expect_reject(&c, &s, &g, FWI_REASON_STALE_SEQ);
    rig_gains(&g, 0, 0.5, 0.5, 1); expect_reject(&c, &s, &g, FWI_REASON_STALE_SEQ);
    rig_gains(&g, -3, 0.5, 0.5, 1); expect_reject(&c, &s, &g, FWI_REASON_STALE_SEQ);
    rig_gains(&g, 30, 0.5, 0.5, 1);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {0, 0}, u[1];
    fwi_ctrl_step(&c, x, 0, u);
    fwi_ctrl_step(&c, x, 1, u);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    rig_gains(&g, 25, 0.5, 0.5, 1); expect_reject(&c, &s, &g, FWI_REASON_STALE_SEQ);
    /* a stale reject does not move the sequence state: 30 is still "the last" */
    rig_gains(&g, 30, 0.5, 0.5, 1);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_duplicates, 1);
    gtmsg_rig_status_t rs; fwi_ctrl_fill_status(&c, 0, &rs);
    assert_true(rs.last_seq == 30 && rs.last_report_seq == 30);
}

static void test_foreign_and_malformed_messages_are_ignored_without_ack(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g; rig_gains(&g, 1, 0.5, 0.5, 1);
    g.rig_id = 8;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), FWI_E_NOT_MINE);
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = 8; hb.seq = 1;
    assert_int_equal(rig_deliver(&c, FWI_MSG_HOST_HEARTBEAT, &hb, 0), FWI_E_NOT_MINE);
    hb.rig_id = -1;
    assert_int_equal(rig_deliver(&c, FWI_MSG_HOST_HEARTBEAT, &hb, 0), 0); /* broadcast */
    gtmsg_ack_t a = {0};
    assert_int_equal(rig_deliver(&c, FWI_MSG_ACK, &a, 0), FWI_E_NOT_MINE);
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    g.rig_id = 7;
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    assert_int_equal(fwi_ctrl_on_message(&c, FWI_MSG_GAINS, buf, (size_t)n - 1, 0),
                     FWI_E_DECODE); /* 1 short */
    assert_int_equal(fwi_ctrl_on_message(&c, FWI_MSG_GAINS, buf, 0, 0), FWI_E_DECODE);
    assert_int_equal(fwi_ctrl_on_message(&c, FWI_MSG_GAINS, NULL, 0, 0), FWI_E_DECODE);
    buf[1] ^= 1; /* fingerprint */
    assert_int_equal(fwi_ctrl_on_message(&c, FWI_MSG_GAINS, buf, (size_t)n, 0), FWI_E_DECODE);
    assert_int_equal(fwi_ctrl_on_message(&c, 0x42, buf, (size_t)n, 0), FWI_E_TYPE);
    assert_int_equal(fwi_ctrl_on_message(&c, 0x00, buf, (size_t)n, 0), FWI_E_TYPE);
    const uint32_t bad = fwi_ctrl_get_stats(&c)->n_bad_messages;
    assert_int_equal(fwi_ctrl_on_message(&c, FWI_MSG_GAINS, NULL, 10, 0), FWI_E_ARG);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_bad_messages, bad); /* a caller bug, not input */
    assert_int_equal(fwi_ctrl_on_message(NULL, FWI_MSG_GAINS, buf, 10, 0), FWI_E_ARG);
    double x[2] = {0, 0}, u[1];
    assert_int_equal(fwi_ctrl_step(&c, NULL, 0, u), FWI_E_ARG);
    assert_int_equal(fwi_ctrl_step(&c, x, 0, NULL), FWI_E_ARG);
    assert_true(fwi_ctrl_tick(&c) == 0);
    assert_int_equal(s.n_acks, 0);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_bad_messages, 9);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
}

static void test_state_decimation_and_status_period_are_honoured(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    cfg.state_decimation = 5; cfg.status_period_us = 10000;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    double x[2] = {0.25, 0.5}, u[1];
    for (int k = 0; k < 100; k++) fwi_ctrl_step(&c, x, (uint64_t)k * 1000, u); /* 1 kHz, 100 ms */
    assert_int_equal(s.count[FWI_MSG_RIG_STATE], 20);
    assert_true(s.last_state.tick == 95);
    assert_true(s.last_state.x[0] == 0.25 && s.last_state.x[1] == 0.5);
    assert_int_equal(s.count[FWI_MSG_RIG_STATUS], 10);
    assert_true(s.last_status.seq == 10 && s.last_status.rig_id == 7);
    assert_int_equal(s.last_status.mode, FWI_MODE_IDLE);
    assert_true(s.last_status.heartbeat_age_us == -1);
    cfg.state_decimation = 0; cfg.status_period_us = 0;
    start(&c, &cfg, &s, 1);
    for (int k = 0; k < 10; k++) fwi_ctrl_step(&c, x, (uint64_t)k * 1000, u);
    assert_int_equal(s.count[FWI_MSG_RIG_STATE] + s.count[FWI_MSG_RIG_STATUS], 0);
}

static void test_send_failures_are_counted_and_the_loop_goes_on(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 100000); cfg.heartbeat_timeout_us = 0;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    s.fail_sends = -1;
    gtmsg_gains_t g; rig_gains(&g, 1, 0.5, 0.5, 2);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {0, 0}, u[1];
    for (int k = 0; k < 3; k++) fwi_ctrl_step(&c, x, (uint64_t)k, u);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_send_errors, 1 + 3 + 1); /* ack, states, report */
    /* the host retransmits; the report comes again */
    s.fail_sends = 0;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 10), 0);
    assert_int_equal(s.n_reports, 2);
}

static void test_footprint_is_as_documented(void **st)
{
    (void)st;
    /* fwi_ctrl.h states ~5.5 kB (1.4 kB of it the excitation generator, 0.2 kB the session
     * state, 0.4 kB homing configuration and state); keep it honest. */
    assert_true(sizeof(fwi_ctrl) < 5700); /* 5600 on x86-64 */
    assert_true(sizeof(fwi_ctrl) > 5450);
    assert_true(sizeof(fwi_home) + sizeof(fwi_home_config) < 450);
    assert_true(sizeof(fwi_excite_gen) > 1350 && sizeof(fwi_excite_gen) < 1450);
}




int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_defaults_validate_and_bad_fields_are_named),
        cmocka_unit_test(test_boots_safe_until_a_heartbeat_and_refuses_gains_meanwhile),
        cmocka_unit_test(test_full_episode_with_reset_hook_costs_and_reports_exactly),
        cmocka_unit_test(test_homing_with_safe_controller_settles_then_runs),
        cmocka_unit_test(test_homing_times_out_without_safe_controller),
        cmocka_unit_test(test_teleport_failure_aborts_with_homing_failed),
        cmocka_unit_test(test_watchdog_expiry_mid_episode_aborts_to_safe_controller),
        cmocka_unit_test(test_watchdog_in_idle_and_during_homing_and_limits_while_homing),
        cmocka_unit_test(test_state_limit_aborts_with_reason_and_zero_output),
        cmocka_unit_test(test_non_finite_measurement_aborts_the_episode),
        cmocka_unit_test(test_cost_budget_stops_the_episode_the_tick_after_the_cost_passes_it),
        cmocka_unit_test(test_cost_budget_is_strict_and_off_when_not_positive_or_infinite),
        cmocka_unit_test(test_invalid_gains_are_rejected_with_the_right_reason),
        cmocka_unit_test(test_duplicate_sequence_is_reacked_never_rerun_and_report_resent),
        cmocka_unit_test(test_old_sequence_and_floor_are_rejected_as_stale),
        cmocka_unit_test(test_foreign_and_malformed_messages_are_ignored_without_ack),
        cmocka_unit_test(test_state_decimation_and_status_period_are_honoured),
        cmocka_unit_test(test_device_fault_bits_abort_with_their_own_reason),
        cmocka_unit_test(test_status_carries_the_loop_timing_and_homing_counters),
        cmocka_unit_test(test_send_failures_are_counted_and_the_loop_goes_on),
        cmocka_unit_test(test_footprint_is_as_documented),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
