/* fwi_excite: the excitation signals are deterministic from the seed, within their amplitude,
 * and have the spectrum and statistics their header states. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_excite.h"

static const double PI = 3.14159265358979323846;

static void msg(gtmsg_excite_t *e, int signal, int64_t seed)
{
    memset(e, 0, sizeof *e);
    e->n_x = 4; e->n_u = 2;
    e->signal = signal;
    e->amplitude[0] = 2.0; e->amplitude[1] = 0.5;
    e->seed = seed;
    e->hold_ticks = 1;
    e->n_sines = 8;
    e->f_min_hz = 0.5; e->f_max_hz = 20.0;
    e->duration = 1000;
}

#define N 20000

static void series(int signal, int64_t seed, int hold, double *out /* N x 2 */)
{
    gtmsg_excite_t e;
    msg(&e, signal, seed);
    e.hold_ticks = hold;
    fwi_excite_gen g;
    assert_int_equal(fwi_excite_gen_init(&g, &e, 0.004), FWI_OK);
    for (int k = 0; k < N; k++) fwi_excite_gen_next(&g, out + 2 * k);
}

static void test_signals_repeat_exactly_for_a_seed_and_differ_between_seeds(void **st)
{
    (void)st;
    static double a[2 * N], b[2 * N], c[2 * N];
    for (int sig = FWI_EXCITE_WHITE; sig <= FWI_EXCITE_MULTISINE; sig++) {
        series(sig, 7, 1, a);
        series(sig, 7, 1, b);
        series(sig, 8, 1, c);
        assert_memory_equal(a, b, sizeof a);
        assert_true(memcmp(a, c, sizeof a) != 0);
        /* the two inputs are different streams: uncorrelated */
        double s01 = 0, s00 = 0, s11 = 0;
        for (int k = 0; k < N; k++) {
            s01 += a[2 * k] * a[2 * k + 1];
            s00 += a[2 * k] * a[2 * k];
            s11 += a[2 * k + 1] * a[2 * k + 1];
        }
        assert_true(fabs(s01) / sqrt(s00 * s11) < 0.05);
    }
}

static void test_white_noise_has_the_amplitude_as_std_and_is_clipped_at_three(void **st)
{
    (void)st;
    static double a[2 * N];
    series(FWI_EXCITE_WHITE, 3, 1, a);
    double m = 0, v = 0, lag = 0;
    for (int k = 0; k < N; k++) {
        const double x = a[2 * k] / 2.0;
        assert_true(fabs(x) <= 3.0);
        assert_true(fabs(a[2 * k + 1]) <= 3.0 * 0.5);
        m += x; v += x * x;
        if (k) lag += x * a[2 * (k - 1)] / 2.0;
    }
    m /= N; v = v / N - m * m; lag /= N;
    assert_true(fabs(m) < 0.03);
    assert_true(fabs(sqrt(v) - 1.0) < 0.03);
    assert_true(fabs(lag) < 0.03); /* white: no correlation from tick to tick */
}

static void test_prbs_is_plus_minus_amplitude_balanced_and_held(void **st)
{
    (void)st;
    static double a[2 * N];
    series(FWI_EXCITE_PRBS, 11, 3, a);
    int plus = 0, changes = 0;
    for (int k = 0; k < N; k++) {
        assert_true(a[2 * k] == 2.0 || a[2 * k] == -2.0);
        assert_true(a[2 * k + 1] == 0.5 || a[2 * k + 1] == -0.5);
        plus += a[2 * k] > 0;
        if (k && a[2 * k] != a[2 * (k - 1)]) {
            changes++;
            assert_int_equal(k % 3, 0); /* a new bit only every hold_ticks ticks */
        }
    }
    assert_true(abs(plus - N / 2) < N / 20);
    assert_true(changes > N / 3 / 2 - N / 30 && changes < N / 3 / 2 + N / 30);
}

static void test_multisine_stays_within_amplitude_and_puts_power_in_its_band(void **st)
{
    (void)st;
    static double a[2 * N];
    series(FWI_EXCITE_MULTISINE, 5, 1, a);
    double peak = 0;
    for (int k = 0; k < N; k++) peak = fmax(peak, fabs(a[2 * k]) / 2.0);
    assert_true(peak <= 1.0 + 1e-9);
    assert_true(peak > 0.3);
    /* the DFT at each component frequency: amplitude a/n = 0.25 each; off-band nearly 0 */
    const double dt = 0.004, df = (20.0 - 0.5) / 7;
    for (int k = 0; k < 8; k++) {
        const double f = 0.5 + k * df;
        double re = 0, im = 0;
        for (int t = 0; t < N; t++) {
            re += a[2 * t] * cos(2 * PI * f * t * dt);
            im += a[2 * t] * sin(2 * PI * f * t * dt);
        }
        const double amp = 2 * sqrt(re * re + im * im) / N;
        assert_true(fabs(amp - 0.25) < 0.02);
    }
    double re = 0, im = 0;
    for (int t = 0; t < N; t++) {
        re += a[2 * t] * cos(2 * PI * 40.0 * t * dt);
        im += a[2 * t] * sin(2 * PI * 40.0 * t * dt);
    }
    assert_true(2 * sqrt(re * re + im * im) / N < 0.01);
}

static void test_bad_signal_fields_leave_a_zero_generator(void **st)
{
    (void)st;
    gtmsg_excite_t e;
    fwi_excite_gen g;
    double out[2] = {1, 1};
    msg(&e, 9, 1);
    assert_int_equal(fwi_excite_gen_init(&g, &e, 0.004), FWI_E_ARG);
    fwi_excite_gen_next(&g, out);
    assert_true(out[0] == 0.0);
    msg(&e, FWI_EXCITE_PRBS, 1);
    e.hold_ticks = 0;
    assert_int_equal(fwi_excite_gen_init(&g, &e, 0.004), FWI_E_ARG);
    msg(&e, FWI_EXCITE_MULTISINE, 1);
    e.f_max_hz = 125.0; /* Nyquist at 4 ms */
    assert_int_equal(fwi_excite_gen_init(&g, &e, 0.004), FWI_E_ARG);
    assert_int_equal(fwi_excite_gen_init(NULL, &e, 0.004), FWI_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_signals_repeat_exactly_for_a_seed_and_differ_between_seeds),
        cmocka_unit_test(test_white_noise_has_the_amplitude_as_std_and_is_clipped_at_three),
        cmocka_unit_test(test_prbs_is_plus_minus_amplitude_balanced_and_held),
        cmocka_unit_test(test_multisine_stays_within_amplitude_and_puts_power_in_its_band),
        cmocka_unit_test(test_bad_signal_fields_leave_a_zero_generator),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
