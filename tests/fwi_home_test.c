/* fwi_home through fwi_ctrl without a plant: the configuration's checks, the energy, the
 * swing-up law and its switches (catch, fall, limits, timeout), position homing without
 * actuation (NONE), the reference ramp, the hold and the SAFE mode of a swing-up rig. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_ctrl.h"

#define PI 3.14159265358979323846

typedef struct sink {
    int n_reports;
    gtmsg_report_t report;
} sink;

static int sink_send(void *user, uint8_t type, const uint8_t *p, size_t len)
{
    sink *s = (sink *)user;
    if (type == FWI_MSG_REPORT) {
        assert_int_equal(fwi_msg_decode(type, p, len, &s->report), FWI_OK);
        s->n_reports++;
    }
    return 0;
}

/* A Furuta-like rig: x = [θ, α, θ̇, α̇], 1 input |u| <= 10, swing-up homing (the defaults),
 * K_safe = [-1, 20, -1, 2], arm limits ±2.5 rad, α ±0.7 rad, no watchdog. */
static void pend_config(fwi_ctrl_config *c)
{
    fwi_ctrl_config_default(c);
    c->n_x = 4;
    c->n_u = 1;
    c->heartbeat_timeout_us = 0;
    c->status_period_us = 0;
    c->state_decimation = 0;
    c->has_safe = 1;
    const double K[4] = {-1.0, 20.0, -1.0, 2.0};
    memcpy(c->K_safe, K, sizeof K);
    c->x_min[0] = -2.5; c->x_max[0] = 2.5;
    c->x_min[1] = -0.7; c->x_max[1] = 0.7;
    c->home.kind = FWI_HOME_SWINGUP;
    c->homing_timeout_us = 1000000;
    c->homing_settle_ticks = 2;
}

static void start(fwi_ctrl *c, const fwi_ctrl_config *cfg, sink *s)
{
    memset(s, 0, sizeof *s);
    fwi_ctrl_io io = {sink_send, NULL, s};
    assert_int_equal(fwi_ctrl_init(c, cfg, &io, 0), FWI_OK);
}

static void request(fwi_ctrl *c, int64_t seq, double x0_arm, uint64_t now)
{
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = 1; g.seq = seq; g.episode_id = seq;
    g.n_x = 4; g.n_u = 1;
    g.x0[0] = x0_arm;
    g.horizon = 3;
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    const int n = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    assert_true(n > 0);
    assert_int_equal(fwi_ctrl_on_message(c, FWI_MSG_GAINS, buf, (size_t)n, now), 0);
}

static double step(fwi_ctrl *c, double th, double al, double thd, double ald, uint64_t now)
{
    const double x[4] = {th, al, thd, ald};
    double u[1] = {NAN};
    assert_true(fwi_ctrl_step(c, x, now, u) >= 0);
    return u[0];
}

static void expect_invalid(void (*edit)(fwi_ctrl_config *), const char *field)
{
    fwi_ctrl_config c;
    pend_config(&c);
    edit(&c);
    const char *what = NULL;
    assert_int_equal(fwi_ctrl_config_validate(&c, &what), FWI_E_ARG);
    assert_non_null(what);
    assert_string_equal(what, field);
}

static void e_kind(fwi_ctrl_config *c) { c->home.kind = 3; }
static void e_nosafe(fwi_ctrl_config *c) { c->has_safe = 0; }
static void e_nu(fwi_ctrl_config *c) { c->n_u = 2; }
static void e_rate(fwi_ctrl_config *c) { c->home.rate = c->home.angle; }
static void e_angle(fwi_ctrl_config *c) { c->home.angle = 4; }
static void e_arm(fwi_ctrl_config *c) { c->home.arm = c->home.rate; }
static void e_arm_rate(fwi_ctrl_config *c) { c->home.arm_rate = c->home.arm; }
static void e_kp(fwi_ctrl_config *c) { c->home.arm_kp = -1.0; }
static void e_omega(fwi_ctrl_config *c) { c->home.omega0 = 0.0; }
static void e_gain(fwi_ctrl_config *c) { c->home.swing_gain = NAN; }
static void e_umax(fwi_ctrl_config *c) { c->home.swing_u_max = INFINITY; }
static void e_energy(fwi_ctrl_config *c) { c->home.swing_energy = 1.5; }
static void e_catch(fwi_ctrl_config *c) { c->home.catch_angle = 1.6; }
static void e_hold(fwi_ctrl_config *c) { c->home.hold = 2; }
static void e_hold_none(fwi_ctrl_config *c) { c->home.kind = FWI_HOME_NONE; c->home.hold = 1; }
static void e_ramp(fwi_ctrl_config *c) { c->home.ramp_rate[3] = -0.1; }

static void test_configuration_is_checked_field_by_field(void **st)
{
    (void)st;
    fwi_ctrl_config c;
    pend_config(&c);
    assert_int_equal(fwi_ctrl_config_validate(&c, NULL), FWI_OK);
    fwi_ctrl_config_default(&c);
    assert_int_equal(c.home.kind, FWI_HOME_POSITION); /* today's homing unless told */
    assert_int_equal(c.home.hold, 0);
    expect_invalid(e_kind, "home.kind");
    expect_invalid(e_nosafe, "home.kind");
    expect_invalid(e_nu, "home.kind");
    expect_invalid(e_rate, "home.rate");
    expect_invalid(e_angle, "home.angle");
    expect_invalid(e_arm, "home.arm");
    expect_invalid(e_arm_rate, "home.arm_rate");
    expect_invalid(e_kp, "home.arm_kp");
    expect_invalid(e_omega, "home.omega0");
    expect_invalid(e_gain, "home.swing_gain");
    expect_invalid(e_umax, "home.swing_u_max");
    expect_invalid(e_energy, "home.swing_energy");
    expect_invalid(e_catch, "home.catch_angle");
    expect_invalid(e_hold, "home.hold");
    expect_invalid(e_hold_none, "home.hold");
    expect_invalid(e_ramp, "home.ramp_rate");
    fwi_ctrl f;
    sink s;
    fwi_ctrl_io io = {sink_send, NULL, &s};
    pend_config(&c);
    c.home.omega0 = -1.0;
    assert_int_equal(fwi_ctrl_init(&f, &c, &io, 0), FWI_E_ARG);
}

static void test_energy_is_normalised_to_upright_zero_hanging_minus_two(void **st)
{
    (void)st;
    fwi_home_config h;
    fwi_home_config_default(&h);
    const double hang[4] = {0, PI, 0, 0}, up[4] = {0.3, 0, 5, 0}, wrapped[4] = {0, -PI, 0, 0};
    assert_true(fabs(fwi_home_energy(&h, hang) + 2.0) < 1e-12);
    assert_true(fabs(fwi_home_energy(&h, up)) < 1e-12); /* the arm's motion is not its energy */
    assert_true(fabs(fwi_home_energy(&h, wrapped) + 2.0) < 1e-12);
    const double moving[4] = {0, PI, 0, sqrt(2.0) * FWI_HOME_DEFAULT_OMEGA0};
    assert_true(fabs(fwi_home_energy(&h, moving) + 1.0) < 1e-12);
}

static void test_swing_law_kicks_pumps_and_centres_the_arm(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    pend_config(&cfg);
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    request(&c, 1, 0.0, 0);
    /* hanging at rest: s = +1, far below the energy aimed at: a full kick with its own limit,
       above the episode's |u| <= 10 */
    assert_true(step(&c, 0, PI, 0, 0, 1000) == FWI_HOME_DEFAULT_SWING_U_MAX);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    /* α̇ cos α < 0 reverses it (hanging: cos α = −1, α̇ > 0) */
    assert_true(step(&c, 0, PI - 0.2, 0, 1.0, 2000) == -FWI_HOME_DEFAULT_SWING_U_MAX);
    /* near the energy aimed at the law is proportional, and the arm term pulls towards x0 */
    const double al = 0.5, ald = -11.4; /* α̇ cos α < 0, E just under the energy aimed at */
    const double e = 0.5 * (ald / FWI_HOME_DEFAULT_OMEGA0) * (ald / FWI_HOME_DEFAULT_OMEGA0)
                     + cos(al) - 1.0;
    const double want = FWI_HOME_DEFAULT_SWING_GAIN * (FWI_HOME_DEFAULT_SWING_ENERGY - e) * -1.0
                        - FWI_HOME_DEFAULT_ARM_KP * 0.3;
    assert_true(fabs(want) < FWI_HOME_DEFAULT_SWING_U_MAX);
    assert_true(fabs(step(&c, 0.3, al, 0, ald, 3000) - want) < 1e-12);
    const fwi_home_stats *h = fwi_ctrl_home_stats(&c);
    assert_int_equal(h->n_swingups, 1);
    assert_true(h->last_peak_u == FWI_HOME_DEFAULT_SWING_U_MAX);
}

static void test_catch_balances_about_the_ramped_reference_then_runs(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    pend_config(&cfg);
    cfg.home.ramp_rate[0] = 1.0; /* the arm reference moves 1 rad/s */
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    request(&c, 1, 0.5, 0);
    (void)step(&c, 0, PI, 0, 0, 0);
    /* inside the catch angle: u = −K_safe (x − r), r = (θ at the catch, 0, 0, 0) */
    const double u0 = step(&c, -0.2, 0.1, 0, 0, 100000);
    assert_true(fabs(u0 - (-20.0 * 0.1)) < 1e-12);
    /* 0.1 s later r_θ = −0.1: u = −(−1 · (−0.2 − (−0.1)) + 20 · 0.1) */
    const double u1 = step(&c, -0.2, 0.1, 0, 0, 200000);
    assert_true(fabs(u1 - (-(-1.0 * -0.1) - 2.0)) < 1e-12);
    /* at x0 but the reference still on its way: not done */
    assert_true(fwi_ctrl_mode(&c) == FWI_MODE_HOMING);
    (void)step(&c, 0.5, 0.0, 0, 0, 700000); /* r_θ = 0.4: reaches 0.5 at 0.8 s */
    assert_true(fwi_ctrl_mode(&c) == FWI_MODE_HOMING);
    (void)step(&c, 0.5, 0.0, 0, 0, 900000);
    assert_true(fwi_ctrl_mode(&c) == FWI_MODE_HOMING);
    (void)step(&c, 0.5, 0.0, 0, 0, 910000); /* second tick at x0 with r = x0: episode tick 0 */
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_RUNNING);
    const fwi_home_stats *h = fwi_ctrl_home_stats(&c);
    assert_int_equal(h->n_homed, 1);
    assert_true(h->last_homing_us == 910000);
}

static void test_a_fall_while_balancing_swings_up_again(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    pend_config(&cfg);
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    request(&c, 1, 0.0, 0);
    (void)step(&c, 0, PI, 0, 0, 0);
    (void)step(&c, 0, 0.2, 0, 0, 1000);                 /* caught (17.5°) */
    (void)step(&c, 0, 0.3054326 + 0.05, 0, 0, 2000);    /* inside the 5° margin: still balancing */
    assert_int_equal(fwi_ctrl_home_stats(&c)->n_falls, 0);
    const double u = step(&c, 0, 0.5, 0, 2.0, 3000);     /* beyond it: fallen, swinging */
    assert_int_equal(fwi_ctrl_home_stats(&c)->n_falls, 1);
    assert_int_equal(fwi_ctrl_home_stats(&c)->n_swingups, 2);
    assert_true(u == FWI_HOME_DEFAULT_SWING_U_MAX); /* α̇ cos α > 0, far below E_up */
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
}

static void test_homing_limits_and_timeout_have_their_own_reasons(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    pend_config(&cfg);
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    request(&c, 1, 0.0, 0);
    (void)step(&c, 0, PI, 0, 0, 0); /* hanging: far outside α's ±0.7, no abort */
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    (void)step(&c, 2.6, PI, 0, 0, 1000); /* the arm beyond its limit */
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.report.abort_reason, FWI_REASON_HOMING_FAILED);
    assert_int_equal(s.report.steps, 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    request(&c, 2, 0.0, 10000);
    double u = 0;
    for (uint64_t t = 10000; t <= 1010000; t += 100000) u = step(&c, 0, PI, 0, 0, t);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    assert_true(u != 0.0);
    u = step(&c, 0, PI, 0, 0, 1010001); /* just past the timeout from the ack */
    assert_true(u == 0.0);
    assert_int_equal(s.n_reports, 2);
    assert_int_equal(s.report.abort_reason, FWI_REASON_HOMING_TIMEOUT);
    assert_int_equal(s.report.steps, 0);
    assert_int_equal(fwi_ctrl_home_stats(&c)->n_homed, 0);
    /* a homing that begins with the arm beyond its limit (left there by an aborted episode)
     * goes on (the swing-up's arm term pulls it towards x0), no abort while it is out; once
     * inside, leaving again ends the homing */
    request(&c, 3, 0.0, 2000000);
    u = step(&c, 2.7, PI, 0, 0, 2000000);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    assert_true(u != 0.0);
    u = step(&c, 2.6, PI, 0, 0, 2001000);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    (void)step(&c, 2.4, PI, 0, 0, 2002000); /* inside again */
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    (void)step(&c, 2.6, PI, 0, 0, 2003000); /* and out again: it left the limits */
    assert_int_equal(s.n_reports, 3);
    assert_int_equal(s.report.abort_reason, FWI_REASON_HOMING_FAILED);
}

static void test_hold_balances_between_episodes_and_lets_go_when_fallen(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    pend_config(&cfg);
    cfg.home.hold = 1;
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    request(&c, 1, 0.0, 0);
    (void)step(&c, 0, 0.0, 0, 0, 0);
    (void)step(&c, 0, 0.0, 0, 0, 1000); /* at x0 twice: running */
    for (int k = 0; k < 4; k++) (void)step(&c, 0, 0.0, 0, 0, 2000 + 1000 * (uint64_t)k);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.report.abort_reason, FWI_REASON_NONE);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    /* IDLE with a hold: u = −K_safe (x − x0) */
    assert_true(fabs(step(&c, 0, 0.1, 0, 0, 10000) - (-2.0)) < 1e-12);
    /* fallen: zero, for good */
    assert_true(step(&c, 0, 0.6, 0, 0, 11000) == 0.0);
    assert_true(step(&c, 0, 0.1, 0, 0, 12000) == 0.0);
    assert_int_equal(fwi_ctrl_home_stats(&c)->n_falls, 1);
    /* without a hold IDLE is zero */
    cfg.home.hold = 0;
    start(&c, &cfg, &s);
    request(&c, 1, 0.0, 0);
    (void)step(&c, 0, 0.0, 0, 0, 0);
    for (int k = 0; k < 5; k++) (void)step(&c, 0, 0.0, 0, 0, 1000 + 1000 * (uint64_t)k);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_IDLE);
    assert_true(step(&c, 0, 0.1, 0, 0, 10000) == 0.0);
}

static void test_safe_mode_of_a_swing_up_rig_leaves_a_hanging_pendulum_alone(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    pend_config(&cfg);
    cfg.heartbeat_timeout_us = 100000; /* no heartbeat yet: SAFE */
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_SAFE);
    assert_true(step(&c, 0, PI, 0, 0, 0) == 0.0);
    assert_true(step(&c, 0, 0.1, 0, 0, 1000) == -2.0);
    cfg.home.kind = FWI_HOME_POSITION; /* any other rig: the safe gain as before */
    start(&c, &cfg, &s);
    assert_true(step(&c, 0, 0.3, 0, 0, 0) == -6.0);
}

static void test_kind_none_waits_at_zero_output_for_x0(void **st)
{
    (void)st;
    fwi_ctrl_config cfg;
    pend_config(&cfg);
    cfg.home.kind = FWI_HOME_NONE;
    fwi_ctrl c;
    sink s;
    start(&c, &cfg, &s);
    request(&c, 1, 0.5, 0);
    assert_true(step(&c, 0.0, 0.0, 0, 0, 0) == 0.0);
    assert_true(step(&c, 0.0, 0.0, 0, 0, 1000) == 0.0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_HOMING);
    (void)step(&c, 0.5, 0.0, 0, 0, 2000);
    (void)step(&c, 0.5, 0.0, 0, 0, 3000);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_RUNNING);
    assert_int_equal(fwi_ctrl_home_stats(&c)->n_swingups, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_configuration_is_checked_field_by_field),
        cmocka_unit_test(test_energy_is_normalised_to_upright_zero_hanging_minus_two),
        cmocka_unit_test(test_swing_law_kicks_pumps_and_centres_the_arm),
        cmocka_unit_test(test_catch_balances_about_the_ramped_reference_then_runs),
        cmocka_unit_test(test_a_fall_while_balancing_swings_up_again),
        cmocka_unit_test(test_homing_limits_and_timeout_have_their_own_reasons),
        cmocka_unit_test(test_hold_balances_between_episodes_and_lets_go_when_fallen),
        cmocka_unit_test(test_safe_mode_of_a_swing_up_rig_leaves_a_hanging_pendulum_alone),
        cmocka_unit_test(test_kind_none_waits_at_zero_output_for_x0),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
