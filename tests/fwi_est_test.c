/* fwi_est: counts and tachometer → the Qube plants' measured state (angles, wrap, rate filters). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_est.h"
#include "fwi_qube.h"

static const double PI = 3.14159265358979323846;
static const double R = 2 * 3.14159265358979323846 / 2048; /* rad per count */

static void init_furuta(fwi_est *e, double dt, double filter_hz)
{
    fwi_est_settings s;
    fwi_est_settings_qube(&s, 2, dt);
    s.velocity_filter_hz = filter_hz;
    assert_int_equal(fwi_est_init(e, &s), FWI_OK);
}

static void test_qube_angles_follow_the_documented_signs_and_zeros(void **st)
{
    (void)st;
    fwi_est_settings s;
    fwi_est_settings_qube(&s, 2, 0.004);
    /* arm: negated counts, zero where reset */
    assert_true(fabs(fwi_est_angle(&s, 0, 512) + PI / 2) < 1e-15);
    assert_true(fabs(fwi_est_angle(&s, 0, -1024) - PI) < 1e-15);
    assert_true(fabs(fwi_est_angle(&s, 0, 4096) + 4 * PI) < 1e-14); /* multi-turn */
    /* pendulum: reset hanging down, 0 = upright, wrapped to [-pi, pi) */
    assert_true(fabs(fwi_est_angle(&s, 1, 0) + PI) < 1e-15);
    assert_true(fabs(fwi_est_angle(&s, 1, 1024)) < 1e-15);
    assert_true(fabs(fwi_est_angle(&s, 1, 1024 + 512) - PI / 2) < 1e-15);
    assert_true(fabs(fwi_est_angle(&s, 1, 1024 - 100) + 100 * R) < 1e-15);
    assert_true(fabs(fwi_est_angle(&s, 1, 1024 + 2048 + 10) - 10 * R) < 1e-15);  /* one turn on */
    assert_true(fabs(fwi_est_angle(&s, 1, 1024 - 3 * 2048 - 7) + 7 * R) < 1e-15); /* three back */
    assert_true(fabs(fwi_est_angle(&s, 1, 2048) + PI) < 1e-15); /* hanging, the other side */
    assert_true(fabs(fwi_est_angle(&s, 1, 2047) - (PI - R)) < 1e-15);
}

static void test_counts_of_an_angle_invert_the_angle_to_the_nearest_count(void **st)
{
    (void)st;
    fwi_est_settings s;
    fwi_est_settings_qube(&s, 2, 0.004);
    for (double a = -3.1; a < 3.1; a += 0.0137) {
        for (int c = 0; c < 2; c++) {
            int32_t n = fwi_est_counts(&s, c, a);
            double back = fwi_est_angle(&s, c, n);
            assert_true(fabs(back - a) <= 0.5 * R + 1e-12);
            assert_true(fabs(back - nearbyint(a / R) * R) < 1e-12);
        }
    }
    assert_int_equal(fwi_est_counts(&s, 0, PI / 2), -512);
    assert_int_equal(fwi_est_counts(&s, 1, 0.0), 1024);
    assert_int_equal(fwi_est_counts(&s, 1, -PI), 0);
    /* a simulated counter rolls over in 24 bits like the device */
    assert_int_equal(fwi_est_counts(&s, 0, -8388608.0 * R), -8388608);
    assert_int_equal(fwi_est_counts(&s, 0, -8388609.0 * R), -8388607); /* 8388609 wraps */
}

static void test_rate_of_a_counter_rolling_over_24_bits_is_one_count(void **st)
{
    (void)st;
    fwi_est e;
    init_furuta(&e, 0.001, 0.0);
    int32_t c0[2] = {8388607, 1024}, c1[2] = {-8388608, 1024 - 8388607};
    double x[4];
    fwi_est_reset(&e, c0, NULL);
    fwi_est_update(&e, c1, 0.0, x);
    assert_true(fabs(x[2] - (-R / 0.001)) < 1e-9);      /* arm: +1 count, negated */
    /* the largest step a 24-bit difference can still tell apart */
    assert_true(fabs(x[3] - (-8388607.0 * R / 0.001)) < 1e-3);
}

static void test_velocity_filter_step_response_is_first_order(void **st)
{
    (void)st;
    const double dt = 0.004, fc = 20.0;
    const double a = 1.0 - exp(-2 * PI * fc * dt);
    fwi_est e;
    init_furuta(&e, dt, fc);
    int32_t c[2] = {0, 1024};
    fwi_est_reset(&e, c, NULL);
    double x[4];
    const int w = 3; /* pendulum counts per tick: a rate step of 3 r / dt */
    const double target = w * R / dt;
    for (int k = 1; k <= 50; k++) {
        c[1] += w;
        fwi_est_update(&e, c, 0.0, x);
        const double want = target * (1.0 - pow(1.0 - a, k));
        assert_true(fabs(x[3] - want) < 1e-9 * target);
        assert_true(fabs(x[2]) == 0.0);
    }
    /* one time constant 1/(2 pi fc) = 7.96 ms = 2 ticks: 1 - e^-1 of the step at t = tau */
    fwi_est_reset(&e, c, NULL);
    const int ticks = 25; /* 0.1 s = 12.6 tau */
    for (int k = 0; k < ticks; k++) { c[1] += w; fwi_est_update(&e, c, 0.0, x); }
    assert_true(fabs(x[3] - target) < 1e-5 * target);
    /* raw difference: cutoff 0 */
    init_furuta(&e, dt, 0.0);
    fwi_est_reset(&e, c, NULL);
    c[0] -= 7;
    fwi_est_update(&e, c, 0.0, x);
    assert_true(fabs(x[2] - 7 * R / dt) < 1e-12);
}

static void test_reset_sets_the_rates_and_an_unanchored_first_update_reads_zero(void **st)
{
    (void)st;
    fwi_est e;
    init_furuta(&e, 0.004, 20.0);
    int32_t c[2] = {100, 1500};
    double x[4];
    fwi_est_update(&e, c, 0.0, x); /* unanchored: anchors here */
    assert_true(x[2] == 0.0 && x[3] == 0.0);
    assert_true(fabs(x[0] + 100 * R) < 1e-15 && fabs(x[1] - 476 * R) < 1e-15);
    const double v0[2] = {1.5, -2.0};
    fwi_est_reset(&e, c, v0);
    fwi_est_update(&e, c, 0.0, x); /* no motion: the estimates decay from v0 */
    const double a = 1.0 - exp(-2 * PI * 20.0 * 0.004);
    assert_true(fabs(x[2] - 1.5 * (1 - a)) < 1e-12);
    assert_true(fabs(x[3] + 2.0 * (1 - a)) < 1e-12);
}

static void test_tachometer_gives_the_arm_rate_in_the_state_convention(void **st)
{
    (void)st;
    fwi_est_settings s;
    fwi_est_settings_qube(&s, 2, 0.001);
    s.ch[0].vel = FWI_EST_VEL_TACH;
    fwi_est e;
    assert_int_equal(fwi_est_init(&e, &s), FWI_OK);
    int32_t c[2] = {0, 1024};
    fwi_est_reset(&e, c, NULL);
    double x[4];
    /* 00 9C 40: +4000 counts/s; the arm angle is the negated count, so theta_dot < 0 */
    fwi_est_update(&e, c, fwi_qube_tach_counts_per_s(0x009C40), x);
    assert_true(fabs(x[2] + 4000 * R) < 1e-12);
    fwi_est_update(&e, c, fwi_qube_tach_counts_per_s(0x809C40), x);
    assert_true(fabs(x[2] - 4000 * R) < 1e-12);
    fwi_est_update(&e, c, fwi_qube_tach_counts_per_s(0x7FFFFF), x);
    assert_true(x[2] == 0.0);
    fwi_est_update(&e, c, NAN, x); /* a broken reading is 0, never NaN in the state */
    assert_true(x[2] == 0.0);
    /* the counts do not matter for the tach channel, the pendulum still differences */
    c[0] += 50; c[1] += 2;
    fwi_est_update(&e, c, 0.0, x);
    assert_true(x[2] == 0.0);
    assert_true(fabs(x[3] - 2 * R / 0.001 * (1 - exp(-2 * PI * 20 * 0.001))) < 1e-9);
    /* tach_sign flips the reading; tach_filter_hz low-passes it */
    s.tach_sign = -1;
    s.tach_filter_hz = 50.0;
    assert_int_equal(fwi_est_init(&e, &s), FWI_OK);
    fwi_est_reset(&e, c, NULL);
    fwi_est_update(&e, c, 4000.0, x);
    const double a = 1.0 - exp(-2 * PI * 50.0 * 0.001);
    assert_true(fabs(x[2] - 4000 * R * a) < 1e-12);
}

static void test_invalid_settings_are_named(void **st)
{
    (void)st;
    fwi_est_settings s;
    const char *what = NULL;
    fwi_est e;
#define EXPECT_BAD(field, stmt)                                   \
    fwi_est_settings_qube(&s, 2, 0.004);                          \
    stmt;                                                         \
    assert_int_equal(fwi_est_settings_validate(&s, &what), FWI_E_ARG); \
    assert_string_equal(what, field);                             \
    assert_int_equal(fwi_est_init(&e, &s), FWI_E_ARG)
    EXPECT_BAD("n_ch", s.n_ch = 0);
    EXPECT_BAD("n_ch", s.n_ch = FWI_EST_MAX_CH + 1);
    EXPECT_BAD("counts_per_rev", s.counts_per_rev = 2047);
    EXPECT_BAD("dt", s.dt = 0.0);
    EXPECT_BAD("dt", s.dt = INFINITY);
    EXPECT_BAD("velocity_filter_hz", s.velocity_filter_hz = -1.0);
    EXPECT_BAD("velocity_filter_hz", s.velocity_filter_hz = NAN);
    EXPECT_BAD("tach_filter_hz", s.tach_filter_hz = -1.0);
    EXPECT_BAD("tach_sign", s.tach_sign = 0);
    EXPECT_BAD("ch.sign", s.ch[1].sign = 2);
    EXPECT_BAD("ch.wrap", s.ch[0].wrap = 3);
    EXPECT_BAD("ch.vel", s.ch[1].vel = FWI_EST_VEL_TACH); /* the tachometer is on encoder 0 */
#undef EXPECT_BAD
    fwi_est_settings_qube(&s, 1, 0.01);
    assert_int_equal(fwi_est_settings_validate(&s, &what), FWI_OK);
    assert_int_equal(fwi_est_settings_validate(NULL, &what), FWI_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_qube_angles_follow_the_documented_signs_and_zeros),
        cmocka_unit_test(test_counts_of_an_angle_invert_the_angle_to_the_nearest_count),
        cmocka_unit_test(test_rate_of_a_counter_rolling_over_24_bits_is_one_count),
        cmocka_unit_test(test_velocity_filter_step_response_is_first_order),
        cmocka_unit_test(test_reset_sets_the_rates_and_an_unanchored_first_update_reads_zero),
        cmocka_unit_test(test_tachometer_gives_the_arm_rate_in_the_state_convention),
        cmocka_unit_test(test_invalid_settings_are_named),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
