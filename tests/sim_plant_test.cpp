// sim_plant: each ODE plant against RK4 of its closed-form equations, energy conservation,
// linearisation against the published one (sim/README.md), encoders, noise reproducibility and bad input.
#include <cmath>
#include <cstdio>
#include <cstring>
// Eigen's unsupported matrix logarithm trips gcc 12's -Wmaybe-uninitialized at instantiation.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <unsupported/Eigen/MatrixFunctions>
#include <Eigen/Dense>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
}
#include "fwi_qube.h"
#include "sim_plant.h"
#include "sim_sensor.h"
#include "sim_reference.h"

namespace {
sim_plant *make(const char *name, double substep, double noise = 0.0) {
    sim_plant_settings s;
    sim_plant_settings_default(&s);
    s.substep = substep;
    s.noise_scale = noise;
    sim_plant *p = nullptr;
    assert_int_equal(sim_plant_create(name, &s, &p), GT_OK);
    return p;
}

// Max over states of |x_ode − x_ref| / scale_i after t_end under a constant input.
double max_error(const char *name, double substep, const double *x0, const double *u,
                 const ref::rhs &f, const double *scale, double t_end) {
    sim_plant *p = make(name, substep);
    const int nx = sim_plant_nx(p);
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    const double dt = 0.01;
    const int n = (int)std::lround(t_end / dt);
    for (int k = 0; k < n; ++k) assert_int_equal(sim_plant_step(p, u, dt), GT_OK);
    double x[12], xr[12];
    sim_plant_state(p, x);
    std::memcpy(xr, x0, sizeof(double) * nx);
    ref::rk4(f, xr, nx, 1e-5, (int)std::lround(t_end / 1e-5));
    double e = 0;
    for (int i = 0; i < nx; ++i) e = std::fmax(e, std::fabs(x[i] - xr[i]) / scale[i]);
    sim_plant_destroy(p);
    return e;
}

// ODE's world step is first-order (semi-implicit Euler): the error against RK4 must be small
// at a fine step and halve when the step halves (which only holds if both solve the same ODE).
void check_converges(const char *name, const double *x0, const double *u, const ref::rhs &f,
                     const double *scale, double t_end, double tol) {
    const double e1 = max_error(name, 2e-4, x0, u, f, scale, t_end);
    const double e2 = max_error(name, 1e-4, x0, u, f, scale, t_end);
    std::printf("# %s: error %.3g at h=2e-4, %.3g at h=1e-4 (ratio %.2f)\n", name, e1, e2, e2 / e1);
    assert_true(e1 < tol);
    assert_true(e2 / e1 > 0.35 && e2 / e1 < 0.65);
}
}  // namespace

static void test_disk_matches_its_motor_equation(void **) {
    // 3 V spins the disk up to ~71 rad/s and ~60 rad in 1 s: errors relative to 100.
    const double x0[] = {M_PI / 2, 0}, u[] = {3.0}, scale[] = {100, 100};
    check_converges("disk", x0, u, ref::disk(3.0), scale, 1.0, 1e-3);
}

static void test_furuta_matches_the_lagrangian_model_in_a_large_swing(void **) {
    const double x0[] = {0.2, 0.8, 1.0, -2.0}, u[] = {2.0}, scale[] = {1, 1, 10, 10};
    check_converges("furuta", x0, u, ref::furuta(2.0), scale, 1.0, 2e-3);
}

static void test_cartpole_matches_the_gym_equations(void **) {
    const double x0[] = {0, 0.7, 1.0, 0.5}, u[] = {5.0}, scale[] = {1, 1, 10, 10};
    check_converges("cartpole", x0, u, ref::cartpole(5.0), scale, 1.0, 2e-3);
}

static void test_quadcopter_matches_newton_euler(void **) {
    const double x0[] = {0.1, -0.2, 0.3, 0.5, 0, -0.3, 0.3, -0.2, 0.4, 1.0, -0.5, 0.8};
    const double u[] = {30, -10, 5, 20};
    const double scale[] = {1, 1, 1, 10, 10, 10, 1, 1, 1, 10, 10, 10};
    check_converges("quadcopter", x0, u, ref::quadcopter(u), scale, 1.0, 2e-3);
}

// Cart-pole without force, noise or friction: total energy must stay put (ODE's step is not
// symplectic with constraints: the drift is first order in the step; at 1 ms it stays below
// 0.5 % of the swing energy over 10 s, 1.3 % at the task's 4 ms step).
static void test_undamped_cartpole_conserves_energy(void **) {
    sim_plant *p = make("cartpole", 1e-3);
    const double x0[] = {0, 1.2, 0.5, -1.0}, u[] = {0};
    auto energy = [](const double *x) {
        const double mc = SIM_CARTPOLE_MC, m = SIM_CARTPOLE_MP, l = SIM_CARTPOLE_L;
        const double vx = x[2] + l * std::cos(x[1]) * x[3], vz = -l * std::sin(x[1]) * x[3];
        const double J = m * 4 * l * l / 12;
        return 0.5 * mc * x[2] * x[2] + 0.5 * m * (vx * vx + vz * vz) + 0.5 * J * x[3] * x[3] +
               m * 9.81 * l * std::cos(x[1]);
    };
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    const double e0 = energy(x0);
    double x[4], worst = 0;
    for (int k = 0; k < 500; ++k) {
        assert_int_equal(sim_plant_step(p, u, 0.02), GT_OK);
        sim_plant_state(p, x);
        worst = std::fmax(worst, std::fabs(energy(x) - e0));
    }
    // Swing energy scale: the potential drop from upright to down, 2 m g l.
    const double rel = worst / (2 * SIM_CARTPOLE_MP * 9.81 * SIM_CARTPOLE_L);
    std::printf("# cartpole energy drift %.3g of 2mgl over 10 s\n", rel);
    assert_true(rel < 5e-3);
    sim_plant_destroy(p);
}

// The undamped, unactuated Furuta pendulum conserves energy too (motor and damping off in the
// reference; the ODE plant has them, so compare the ODE plant with zero volts against the damped
// reference instead and check the undamped reference conserves its own energy as a sanity check
// of the equations used above).
static void test_undamped_furuta_equations_conserve_energy(void **) {
    const double Jr = ref::mr * ref::Lr * ref::Lr / 12, Jp = ref::mp * ref::Lp * ref::Lp / 12,
                 Ja = 0.5 * ref::mp * ref::rp * ref::rp, l = 0.5 * ref::Lp;
    auto energy = [&](const double *x) {
        const double s = std::sin(x[1]), c = std::cos(x[1]);
        const double E = ref::mp * l * l + Jp - Ja;
        const double M11 = Jr + ref::mp * ref::Lr * ref::Lr + E * s * s + Ja,
                     M12 = -ref::mp * ref::Lr * l * c, M22 = Jp + ref::mp * l * l;
        return 0.5 * (M11 * x[2] * x[2] + 2 * M12 * x[2] * x[3] + M22 * x[3] * x[3]) +
               ref::mp * ref::g * l * c;
    };
    double x[] = {0, 0.5, 2.0, 0};
    const double e0 = energy(x);
    ref::rk4(ref::furuta(0, false, false), x, 4, 1e-4, 20000);
    assert_true(std::fabs(energy(x) - e0) < 1e-9 * std::fabs(e0) + 1e-12);
}

// Linearisation at upright against the published continuous A rows 3–4 and B: A_c, B_c recovered from
// the discrete FD model by the matrix logarithm of [[A_d, B_d], [0, I]] over a 1 ms period with a
// 1e-4 s ODE step (ODE's first-order step then adds ~0.1 % at most).
static void test_furuta_linearisation_matches_facts(void **) {
    sim_plant *p = make("furuta", 1e-4);
    double A[16], B[4];
    const double dt = 1e-3;
    assert_int_equal(sim_plant_linearize(p, nullptr, nullptr, dt, A, B), GT_OK);
    Eigen::Matrix<double, 5, 5> Md = Eigen::Matrix<double, 5, 5>::Identity();
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) Md(i, j) = A[i * 4 + j];
        Md(i, 4) = B[i];
    }
    Eigen::Matrix<double, 5, 5> Mc = Md.log() / dt;
    const double facts_A[2][4] = {{0, 149.28, -17.01, -4.91}, {0, 261.61, -16.81, -8.61}};
    const double facts_B[2] = {49.73, 49.15};
    double worst = 0;
    for (int r = 0; r < 2; ++r) {
        for (int j = 1; j < 4; ++j) {
            const double e = std::fabs(Mc(2 + r, j) - facts_A[r][j]) / std::fabs(facts_A[r][j]);
            std::printf("# A[%d][%d] = %.3f (published %.2f, %.2f %%)\n", 3 + r, j + 1, Mc(2 + r, j),
                        facts_A[r][j], 100 * e);
            worst = std::fmax(worst, e);
        }
        assert_true(std::fabs(Mc(2 + r, 0)) < 1e-3);
        const double e = std::fabs(Mc(2 + r, 4) - facts_B[r]) / facts_B[r];
        std::printf("# B[%d] = %.3f (published %.2f, %.2f %%)\n", 3 + r, Mc(2 + r, 4), facts_B[r], 100 * e);
        worst = std::fmax(worst, e);
    }
    // Rows 1–2 are the kinematics θ̇, α̇.
    assert_true(std::fabs(Mc(0, 2) - 1) < 1e-3 && std::fabs(Mc(1, 3) - 1) < 1e-3);
    assert_true(worst < 0.02);
    sim_plant_destroy(p);
}

static void test_reset_puts_every_plant_in_the_requested_state(void **) {
    const double xs[4][12] = {{1.0, -2.0},
                              {0.3, -0.6, 1.5, -2.5},
                              {0.4, 0.9, -1.0, 2.0},
                              {1, 2, 3, -0.5, 0.2, 0.1, 0.4, -0.5, 2.5, 0.3, -0.2, 0.9}};
    const char *names[] = {"disk", "furuta", "cartpole", "quadcopter"};
    for (int n = 0; n < 4; ++n) {
        sim_plant *p = make(names[n], 0.0);
        assert_int_equal(sim_plant_reset(p, xs[n]), GT_OK);
        double x[12];
        sim_plant_state(p, x);
        for (int i = 0; i < sim_plant_nx(p); ++i) assert_true(std::fabs(x[i] - xs[n][i]) < 1e-9);
        sim_plant_destroy(p);
    }
}

static void test_angles_are_unwrapped_across_full_turns(void **) {
    sim_plant *p = make("disk", 0.0);
    const double x0[] = {0, 0}, u[] = {10};
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    double x[2], last = 0;
    for (int k = 0; k < 100; ++k) {  // ~200 rad/s: several turns
        assert_int_equal(sim_plant_step(p, u, 0.01), GT_OK);
        sim_plant_state(p, x);
        assert_true(x[0] >= last);
        last = x[0];
    }
    assert_true(last > 20 * M_PI);
    sim_plant_destroy(p);
}

static void test_qube_encoders_quantise_angles_to_2048_counts(void **) {
    sim_plant *p = make("furuta", 0.0, 0.0);
    const double x0[] = {0.1, 0.2, 0, 0}, u[] = {1.0};
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    sim_sensor_settings ss;
    sim_sensor_settings_default(&ss);
    ss.velocity_filter_hz = 0;  // raw difference
    sim_sensor sens;
    assert_int_equal(sim_sensor_init(&sens, p, 0.004, &ss), GT_OK);
    sim_sensor_reset(&sens, p, x0);
    const double res = 2 * M_PI / 2048;
    double y[4], yprev[4], x[4];
    std::memcpy(yprev, sens.y, sizeof yprev);
    for (int k = 0; k < 20; ++k) {
        assert_int_equal(sim_plant_step(p, u, 0.004), GT_OK);
        assert_int_equal(sim_sensor_read(&sens, p, y), GT_OK);
        sim_plant_state(p, x);
        for (int i = 0; i < 2; ++i) {
            const double c = y[i] / res;
            assert_true(std::fabs(c - std::nearbyint(c)) < 1e-9);
            assert_true(std::fabs(y[i] - x[i]) <= 0.5 * res + 1e-12);
            assert_true(std::fabs(y[2 + i] - (y[i] - yprev[i]) / 0.004) < 1e-9);
        }
        std::memcpy(yprev, y, sizeof y);
    }
    sim_plant_destroy(p);
}

// The plant's SPI frame is the Qube's: module id, the counts in the Qube's convention (arm
// negated, pendulum 1024 at upright), the tachometer word of the arm rate, the motor current.
static void test_qube_plant_frame_carries_counts_tachometer_and_current(void **) {
    sim_plant *p = make("furuta", 0.0, 0.0);
    const double res = 2 * M_PI / 2048;
    const double x0[] = {100.4 * res, -10.2 * res, 4000 * res, 0};  // arm at 4000 counts/s
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    assert_true(sim_plant_is_qube(p));
    uint8_t f[17];
    assert_int_equal(sim_plant_qube_frame(p, f, sizeof f), GT_OK);
    fwi_qube_status s;
    assert_int_equal(fwi_qube_unpack(f, sizeof f, &s), FWI_OK);
    assert_int_equal(s.module_id, 777);
    assert_int_equal(s.enc[0], -100);
    assert_int_equal(s.enc[1], 1024 - 10);
    // positive arm rate = counts decreasing: direction bit set, T = 1.6e8 / 4000
    assert_int_equal(s.tach, 0x800000u | 40000u);
    assert_int_equal(s.status, 0);
    // zero volts at 4000 counts/s: I = -km w / Rm, raw = 8190 + 9828 I
    const double amps = -0.042 * 4000 * res / 8.4;
    assert_true(std::fabs(s.current_raw - (8190 + 9828 * amps)) <= 0.5);
    assert_int_equal(sim_plant_qube_frame(p, f, 16), GT_E_INVALID_ARG);
    sim_plant *c = make("cartpole", 0.0);
    assert_false(sim_plant_is_qube(c));
    assert_int_equal(sim_plant_qube_frame(c, f, sizeof f), GT_E_INVALID_ARG);
    sim_plant_destroy(c);
    sim_plant_destroy(p);
}

static void test_seeded_noise_repeats_exactly_and_seeds_differ(void **) {
    auto run = [](uint64_t seed, double *x) {
        sim_plant_settings s;
        sim_plant_settings_default(&s);
        s.seed = seed;
        sim_plant *p = nullptr;
        assert_int_equal(sim_plant_create("quadcopter", &s, &p), GT_OK);
        const double u[4] = {0};
        for (int k = 0; k < 100; ++k) assert_int_equal(sim_plant_step(p, u, 0.01), GT_OK);
        sim_plant_state(p, x);
        sim_plant_destroy(p);
    };
    double a[12], b[12], c[12];
    run(5, a);
    run(5, b);
    run(6, c);
    assert_memory_equal(a, b, sizeof a);
    assert_true(std::memcmp(a, c, sizeof a) != 0);
}

static void test_inputs_saturate_at_the_actuator_limits(void **) {
    sim_plant *p = make("furuta", 0.0);
    const double u[] = {50.0};
    double ua[1], lo[1], hi[1];
    assert_int_equal(sim_plant_step(p, u, 0.004), GT_OK);
    sim_plant_applied_input(p, ua);
    sim_plant_input_limits(p, lo, hi);
    assert_true(ua[0] == hi[0] && hi[0] == 15.0 && lo[0] == -15.0); /* the amplifier range */
    sim_plant_destroy(p);
}

static void test_bad_input_is_rejected_and_leaves_the_state(void **) {
    sim_plant *p = make("cartpole", 0.0);
    const double x0[] = {0.1, 0.2, 0.3, 0.4};
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    const double nan_u[] = {NAN}, u[] = {1.0}, bad_x[] = {0, INFINITY, 0, 0};
    assert_int_equal(sim_plant_step(p, nan_u, 0.02), GT_E_NOT_FINITE);
    assert_int_equal(sim_plant_step(p, u, 0.0), GT_E_INVALID_ARG);
    assert_int_equal(sim_plant_step(p, u, NAN), GT_E_NOT_FINITE);
    assert_int_equal(sim_plant_reset(p, bad_x), GT_E_NOT_FINITE);
    double x[4];
    sim_plant_state(p, x);
    for (int i = 0; i < 4; ++i) assert_true(std::fabs(x[i] - x0[i]) < 1e-12);
    sim_plant *q = nullptr;
    assert_int_equal(sim_plant_create("segway", nullptr, &q), GT_E_INVALID_ARG);
    assert_null(q);
    sim_plant_settings s;
    sim_plant_settings_default(&s);
    s.noise_scale = -1;
    assert_int_equal(sim_plant_create("disk", &s, &q), GT_E_INVALID_ARG);
    s.noise_scale = NAN;
    assert_int_equal(sim_plant_create("disk", &s, &q), GT_E_NOT_FINITE);
    sim_plant *quad = make("quadcopter", 0.0);
    double xq[12] = {0};
    xq[7] = M_PI / 2;
    assert_int_equal(sim_plant_reset(quad, xq), GT_E_INVALID_ARG);
    sim_plant_destroy(quad);
    sim_plant_destroy(p);
}

static void test_nominal_parameters_and_noise_are_exposed(void **) {
    sim_plant *p = make("furuta", 0.0);
    const sim_param *tab = nullptr;
    const int n = sim_plant_params(p, &tab);
    assert_true(n > 10 && tab);
    int seen = 0;
    for (int i = 0; i < n; ++i) {
        if (!std::strcmp(tab[i].name, "Rm")) assert_true(tab[i].value == 8.4), seen++;
        if (!std::strcmp(tab[i].name, "Lp")) assert_true(tab[i].value == 0.129), seen++;
        assert_non_null(tab[i].unit);
    }
    assert_int_equal(seen, 2);
    double sigma[12];
    assert_int_equal(sim_plant_noise_std(p, sigma), 2);
    assert_true(sigma[0] > 0 && sigma[1] > 0);
    sim_plant_destroy(p);
}

// The encoder velocity of a disk spinning steadily stays within a count per tick of the true
// rate, and the 20 Hz filter shrinks the raw difference's count chatter.
static double encoder_velocity_error(double filter_hz) {
    sim_plant_settings s;
    sim_plant_settings_default(&s);
    s.noise_scale = 0;
    sim_plant *p = nullptr;
    assert_int_equal(sim_plant_create("disk", &s, &p), GT_OK);
    sim_sensor_settings ss;
    sim_sensor_settings_default(&ss);
    ss.velocity_filter_hz = filter_hz;
    sim_sensor sens;
    assert_int_equal(sim_sensor_init(&sens, p, 0.01, &ss), GT_OK);
    const double zero[2] = {0, 0};
    sim_sensor_reset(&sens, p, zero);
    const double u[] = {0.5};  // steady state 0.5 · 239.3 / 10.05 ≈ 11.9 rad/s
    double y[2], x[2], worst = 0;
    for (int k = 0; k < 300; ++k) {
        assert_int_equal(sim_plant_step(p, u, 0.01), GT_OK);
        assert_int_equal(sim_sensor_read(&sens, p, y), GT_OK);
        sim_plant_state(p, x);
        if (k >= 200) worst = std::fmax(worst, std::fabs(y[1] - x[1]));
    }
    sim_plant_destroy(p);
    return worst;
}

static void test_filtered_encoder_velocity_tracks_a_steady_rate(void **) {
    const double count_rate = 2 * M_PI / 2048 / 0.01;  // one count per 10 ms tick: 0.31 rad/s
    const double raw = encoder_velocity_error(0), filtered = encoder_velocity_error(20);
    std::printf("# disk at 11.9 rad/s: encoder velocity error raw %.3f, 20 Hz filter %.3f rad/s\n",
                raw, filtered);
    assert_true(raw <= count_rate * 1.01);
    assert_true(filtered < 0.75 * raw);
}

static void test_linearize_rejects_bad_arguments(void **) {
    sim_plant *p = make("disk", 0.0);
    double A[4], B[2];
    const double nan_x[] = {NAN, 0};
    assert_int_equal(sim_plant_linearize(p, nullptr, nullptr, 0.0, A, B), GT_E_INVALID_ARG);
    assert_int_equal(sim_plant_linearize(p, nan_x, nullptr, 0.01, A, B), GT_E_NOT_FINITE);
    assert_int_equal(sim_plant_linearize(p, nullptr, nullptr, 0.01, nullptr, B), GT_E_INVALID_ARG);
    sim_plant_destroy(p);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_disk_matches_its_motor_equation),
        cmocka_unit_test(test_furuta_matches_the_lagrangian_model_in_a_large_swing),
        cmocka_unit_test(test_cartpole_matches_the_gym_equations),
        cmocka_unit_test(test_quadcopter_matches_newton_euler),
        cmocka_unit_test(test_undamped_cartpole_conserves_energy),
        cmocka_unit_test(test_undamped_furuta_equations_conserve_energy),
        cmocka_unit_test(test_furuta_linearisation_matches_facts),
        cmocka_unit_test(test_reset_puts_every_plant_in_the_requested_state),
        cmocka_unit_test(test_angles_are_unwrapped_across_full_turns),
        cmocka_unit_test(test_qube_encoders_quantise_angles_to_2048_counts),
        cmocka_unit_test(test_qube_plant_frame_carries_counts_tachometer_and_current),
        cmocka_unit_test(test_seeded_noise_repeats_exactly_and_seeds_differ),
        cmocka_unit_test(test_inputs_saturate_at_the_actuator_limits),
        cmocka_unit_test(test_bad_input_is_rejected_and_leaves_the_state),
        cmocka_unit_test(test_nominal_parameters_and_noise_are_exposed),
        cmocka_unit_test(test_filtered_encoder_velocity_tracks_a_steady_rate),
        cmocka_unit_test(test_linearize_rejects_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
