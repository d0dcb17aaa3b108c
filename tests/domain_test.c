/* gt_domain: DDA, VD, REMBO and affine maps. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <cmocka.h>
#include "gaintune/gt_domain.h"

static void test_dda_grows_only_the_face_where_the_optimum_sits(void **state) {
    (void)state;
    double lo[3] = {0, 0, 0}, hi[3] = {1, 2, 4};
    double ts[3] = {1.0, 0.7};    /* dim 0 on the upper face, dim 1 inside, dim 2 on the lower */
    double dmu[3] = {-0.8, 3.0, 0.5};  /* ∂μ/∂u: dim 1's large gradient must not matter */
    double ls[3] = {0.25, 0.5, 0.1};
    gt_dda_params p = {2.0, 1.0, 0.01};
    uint64_t ml, mh;
    assert_int_equal(gt_domain_dda(3, lo, hi, ts, dmu, ls, &p, NULL, NULL, &ml, &mh), 2);
    /* Δ_0 = 2 · 0.8 · 0.25 · 1 = 0.4 upward; Δ_2 = 2 · 0.5 · 0.1 · 4 = 0.4 downward */
    assert_true(fabs(hi[0] - 1.4) < 1e-15 && lo[0] == 0);
    assert_true(lo[1] == 0 && hi[1] == 2);
    assert_true(fabs(lo[2] + 0.4) < 1e-15 && hi[2] == 4);
    assert_true(ml == 4u && mh == 1u);
}

static void test_dda_face_tolerance_is_a_fraction_of_the_width(void **state) {
    (void)state;
    double lo[1] = {0}, hi[1] = {10}, dmu[1] = {1}, ls[1] = {0.1};
    gt_dda_params p = {1.0, 1.0, 0.01};
    double in[1] = {9.85}, on[1] = {9.95};
    assert_int_equal(gt_domain_dda(1, lo, hi, in, dmu, ls, &p, NULL, NULL, NULL, NULL), 0);
    assert_true(hi[0] == 10);
    assert_int_equal(gt_domain_dda(1, lo, hi, on, dmu, ls, &p, NULL, NULL, NULL, NULL), 1);
    assert_true(fabs(hi[0] - 11) < 1e-12);
}

static void test_dda_step_is_capped_and_clamped(void **state) {
    (void)state;
    double lo[2] = {0, 0}, hi[2] = {1, 1}, ts[2] = {1, 0}, dmu[2] = {100, 100}, ls[2] = {1, 1};
    double clo[2] = {-0.3, -0.3}, chi[2] = {10, 10};
    gt_dda_params p = {1.0, 0.5, 0.01};
    assert_int_equal(gt_domain_dda(2, lo, hi, ts, dmu, ls, &p, clo, chi, NULL, NULL), 2);
    assert_true(fabs(hi[0] - 1.5) < 1e-15); /* capped at 0.5 · width */
    assert_true(lo[1] == -0.3);              /* clamped */
    /* at the clamp a face no longer moves and is not reported */
    double ts2[2] = {0.2, -0.3};
    uint64_t ml, mh;
    assert_int_equal(gt_domain_dda(2, lo, hi, ts2, dmu, ls, &p, clo, chi, &ml, &mh), 0);
    assert_true(ml == 0 && mh == 0 && lo[1] == -0.3);
}

static void test_vd_doubles_the_volume_about_the_centre(void **state) {
    (void)state;
    double lo[3] = {0, -1, 2}, hi[3] = {1, 1, 5};
    double v0 = 1 * 2 * 3;
    assert_int_equal(gt_domain_vd(3, lo, hi, NULL, NULL), 6);
    double v1 = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    assert_true(fabs(v1 / v0 - 2.0) < 1e-12);
    assert_true(fabs(0.5 * (lo[0] + hi[0]) - 0.5) < 1e-15);
    assert_true(fabs(0.5 * (lo[2] + hi[2]) - 3.5) < 1e-15);
    double l0 = lo[0], clo[3] = {l0, -10, -10}, chi[3] = {10, 10, 10};
    assert_int_equal(gt_domain_vd(3, lo, hi, clo, chi), 5); /* lo[0] sits on its clamp */
    assert_true(lo[0] == l0);
}

static void test_rembo_maps_into_the_parameter_box(void **state) {
    (void)state;
    enum { D = 20, DE = 3 };
    double A[D * DE], c[D], h[D], y[DE], th[D];
    gt_rng r;
    gt_rng_seed(&r, 5);
    gt_domain_rembo_matrix(D, DE, &r, A);
    double s = 0, s2 = 0;
    for (int i = 0; i < D * DE; ++i) { s += A[i]; s2 += A[i] * A[i]; }
    assert_true(fabs(s / (D * DE)) < 0.5 && fabs(s2 / (D * DE) - 1) < 0.6);
    for (int i = 0; i < D; ++i) { c[i] = i; h[i] = 0.1 + i; }
    int clipped = 0;
    for (int t = 0; t < 200; ++t) {
        for (int j = 0; j < DE; ++j) y[j] = (2 * gt_rng_uniform(&r) - 1) * sqrt((double)DE);
        gt_domain_rembo_map(D, DE, A, c, h, y, th);
        for (int i = 0; i < D; ++i) {
            assert_true(th[i] >= c[i] - h[i] - 1e-12 && th[i] <= c[i] + h[i] + 1e-12);
            double ay = 0;
            for (int j = 0; j < DE; ++j) ay += A[i * DE + j] * y[j];
            if (fabs(ay) <= 1) assert_true(fabs(th[i] - (c[i] + h[i] * ay)) < 1e-12);
            else { assert_true(fabs(fabs(th[i] - c[i]) - h[i]) < 1e-12); ++clipped; }
        }
    }
    assert_true(clipped > 0); /* the test exercised the clip */
    double zero[DE] = {0, 0, 0};
    gt_domain_rembo_map(D, DE, A, c, h, zero, th);
    for (int i = 0; i < D; ++i) assert_true(th[i] == c[i]);
}

static void test_affine_map_is_c_plus_T_z(void **state) {
    (void)state;
    double c[3] = {1, 2, 3}, T[6] = {1, 2, 0, -1, 0.5, 0.5}, z[2] = {2, -4}, th[3];
    gt_domain_affine_map(3, 2, c, T, z, th);
    assert_true(th[0] == 1 + 2 - 8 && th[1] == 2 + 0 + 4 && th[2] == 3 + 1 - 2);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dda_grows_only_the_face_where_the_optimum_sits),
        cmocka_unit_test(test_dda_face_tolerance_is_a_fraction_of_the_width),
        cmocka_unit_test(test_dda_step_is_capped_and_clamped),
        cmocka_unit_test(test_vd_doubles_the_volume_about_the_centre),
        cmocka_unit_test(test_rembo_maps_into_the_parameter_box),
        cmocka_unit_test(test_affine_map_is_c_plus_T_z),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
