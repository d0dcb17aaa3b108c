// sim_plant's real-Qube effects: the motor dead zone, Coulomb friction as ODE joint motors, the
// one-tick input delay, the variants that switch them on, and the paper's plants left as they were.
#include <cmath>
#include <cstdio>
#include <cstring>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
}
#include "sim_plant.h"
#include "sim_rig.h"
#include "sim_task.h"

namespace {
sim_plant *make(const char *name, double deadband, double fc_arm, double fc_pend, int delay) {
    sim_plant_settings s;
    sim_plant_settings_default(&s);
    s.noise_scale = 0;
    s.deadband = deadband;
    s.coulomb[0] = fc_arm;
    s.coulomb[1] = fc_pend;
    s.input_delay = delay;
    sim_plant *p = nullptr;
    assert_int_equal(sim_plant_create(name, &s, &p), GT_OK);
    return p;
}

void run(sim_plant *p, const double *u, int n, double dt, double *x_end) {
    for (int k = 0; k < n; ++k) assert_int_equal(sim_plant_step(p, &u[k], dt), GT_OK);
    sim_plant_state(p, x_end);
}
}  // namespace

static void test_input_inside_the_dead_zone_gives_no_torque(void **) {
    sim_plant *p = make("disk", 0.25, 0, 0, 0);
    double u[100], x[2];
    for (double &v : u) v = 0.24;
    run(p, u, 100, 0.01, x);
    std::printf("# disk, 0.25 V dead zone, 0.24 V for 1 s: theta = %g, rate = %g\n", x[0], x[1]);
    assert_true(x[0] == 0 && x[1] == 0);
    for (double &v : u) v = -0.24;
    run(p, u, 100, 0.01, x);
    assert_true(x[0] == 0 && x[1] == 0);
    sim_plant_destroy(p);
}

static void test_input_beyond_the_dead_zone_acts_reduced_by_it(void **) {
    // V_eff = V − 0.25 for V > 0.25: 1 V through the dead zone moves the disk as 0.75 V without it.
    sim_plant *p = make("disk", 0.25, 0, 0, 0), *q = make("disk", 0, 0, 0, 0);
    double u[50], v[50], a[2], b[2];
    for (int k = 0; k < 50; ++k) u[k] = (k % 10 < 5) ? 1.0 : -1.0, v[k] = u[k] * 0.75;
    run(p, u, 50, 0.01, a);
    run(q, v, 50, 0.01, b);
    assert_true(a[0] != 0);
    assert_memory_equal(a, b, sizeof a);
    double ua[1];
    sim_plant_applied_input(p, ua);
    assert_true(ua[0] == -1.0);  // the amplifier's command, before the dead zone
    sim_plant_destroy(p);
    sim_plant_destroy(q);
}

static void test_coulomb_friction_holds_the_disk_against_a_small_torque(void **) {
    // 0.05 V stalls at kt·0.05/Rm = 2.5e-4 N·m, below the 4e-4 N·m of friction.
    sim_plant *p = make("disk", 0, 4e-4, 0, 0), *q = make("disk", 0, 0, 0, 0);
    double u[200], x[2], y[2];
    for (double &v : u) v = 0.05;
    run(p, u, 200, 0.01, x);
    run(q, u, 200, 0.01, y);
    std::printf("# disk, 4e-4 N*m friction, 0.05 V for 2 s: theta = %.3g rad (free: %.3g rad)\n", x[0], y[0]);
    assert_true(std::fabs(x[0]) < 1e-9 && std::fabs(x[1]) < 1e-9);
    assert_true(y[0] > 0.1);
    sim_plant_destroy(p);
    sim_plant_destroy(q);
}

static void test_a_sliding_joint_feels_the_coulomb_torque(void **) {
    // Above it, friction is a constant −Fc while the disk turns forward: 0.2 V with 4e-4 N·m of
    // friction is 0.2 − Fc·Rm/kt = 0.12 V without (the back-EMF law is the same).
    sim_plant *p = make("disk", 0, 4e-4, 0, 0), *q = make("disk", 0, 0, 0, 0);
    double u[100], v[100], x[2], y[2];
    for (int k = 0; k < 100; ++k) u[k] = 0.2, v[k] = 0.2 - 4e-4 * 8.4 / 0.042;
    run(p, u, 100, 0.01, x);
    run(q, v, 100, 0.01, y);
    std::printf("# sliding: theta %.9g vs %.9g, rate %.9g vs %.9g\n", x[0], y[0], x[1], y[1]);
    assert_true(x[1] > 0.1);
    assert_true(std::fabs(x[0] - y[0]) < 1e-6 * std::fabs(y[0]) && std::fabs(x[1] - y[1]) < 1e-6 * std::fabs(y[1]));
    sim_plant_destroy(p);
    sim_plant_destroy(q);
}

static void test_pendulum_friction_holds_it_only_near_upright(void **) {
    // Gravity on the pendulum: ½ mp g Lp sin α = 0.0152 sin α N·m; 5e-5 N·m holds it below ≈ 0.19°.
    const double x_small[] = {0, 0.002, 0, 0}, x_big[] = {0, 0.01, 0, 0}, zero = 0.0;
    double x[4];
    for (int big = 0; big < 2; ++big) {
        sim_plant *p = make("furuta", 0, 0, 5e-5, 0);
        assert_int_equal(sim_plant_reset(p, big ? x_big : x_small), GT_OK);
        for (int k = 0; k < 250; ++k) assert_int_equal(sim_plant_step(p, &zero, 0.004), GT_OK);
        sim_plant_state(p, x);
        std::printf("# furuta, 5e-5 N*m pendulum friction, from alpha = %g: alpha after 1 s = %g\n", big ? 0.01 : 0.002, x[1]);
        if (big) assert_true(std::fabs(x[1]) > 0.1);
        else assert_true(std::fabs(x[1] - 0.002) < 1e-9 && std::fabs(x[3]) < 1e-9);
        sim_plant_destroy(p);
    }
}

static void test_the_input_delay_shifts_the_input_by_one_tick(void **) {
    sim_plant *p = make("furuta", 0, 0, 0, 1), *q = make("furuta", 0, 0, 0, 0);
    double u[60], v[60], a[4], b[4];
    for (int k = 0; k < 60; ++k) u[k] = 3 * std::sin(0.3 * k), v[k] = k ? u[k - 1] : 0.0;
    const double x0[] = {0, 0.05, 0, 0};
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    assert_int_equal(sim_plant_reset(q, x0), GT_OK);
    for (int k = 0; k < 60; ++k) {
        assert_int_equal(sim_plant_step(p, &u[k], 0.004), GT_OK);
        assert_int_equal(sim_plant_step(q, &v[k], 0.004), GT_OK);
        sim_plant_state(p, a);
        sim_plant_state(q, b);
        assert_memory_equal(a, b, sizeof a);
        double ua[1];
        sim_plant_applied_input(p, ua);
        assert_true(ua[0] == v[k]);
    }
    // A reset forgets the pending command.
    const double zero = 0.0;
    assert_int_equal(sim_plant_reset(p, x0), GT_OK);
    assert_int_equal(sim_plant_reset(q, x0), GT_OK);
    assert_int_equal(sim_plant_step(p, &u[5], 0.004), GT_OK);
    assert_int_equal(sim_plant_step(q, &zero, 0.004), GT_OK);
    sim_plant_state(p, a);
    sim_plant_state(q, b);
    assert_memory_equal(a, b, sizeof a);
    sim_plant_destroy(p);
    sim_plant_destroy(q);
}

static void test_variants_switch_the_documented_effects_on(void **) {
    const char *const *v = sim_plant_variant_names();
    int n = 0;
    for (; v[n]; ++n) {
        sim_plant *p = nullptr;
        assert_int_equal(sim_plant_create(v[n], nullptr, &p), GT_OK);
        assert_string_equal(sim_plant_name(p), v[n]);
        assert_true(sim_plant_is_qube(p));
        sim_task t;
        assert_int_equal(sim_task_get(v[n], &t), GT_OK);
        sim_task b;
        assert_int_equal(sim_task_get(sim_plant_base_name(v[n]), &b), GT_OK);
        assert_string_equal(t.name, v[n]);
        assert_true(t.horizon == b.horizon && t.dt == b.dt && std::memcmp(t.x0, b.x0, sizeof t.x0) == 0 &&
                    std::memcmp(t.Q, b.Q, sizeof t.Q) == 0);
        // Inside the dead zone nothing moves (0.135 V alone would overcome the friction).
        sim_plant_settings s;
        sim_plant_settings_default(&s);
        sim_plant_settings_real(&s);
        assert_true(s.deadband == SIM_REAL_DEADBAND_V && s.coulomb[0] == SIM_REAL_COULOMB_ARM);
        assert_int_equal(sim_plant_set_noise_scale(p, 0), GT_OK);
        const double u = 0.9 * SIM_REAL_DEADBAND_V;
        double x[4];
        for (int k = 0; k < 20; ++k) assert_int_equal(sim_plant_step(p, &u, 0.01), GT_OK);
        sim_plant_state(p, x);
        assert_true(std::fabs(x[0]) < 1e-9);
        sim_plant_destroy(p);
    }
    assert_int_equal(n, 4);
    assert_null(sim_plant_base_name("segway-real"));
}

static void test_the_linearisation_is_the_smooth_model(void **) {
    // Dead zone, friction and delay off: furuta-real-spi linearises exactly as furuta.
    sim_plant *p = nullptr, *q = nullptr;
    assert_int_equal(sim_plant_create("furuta-real-spi", nullptr, &p), GT_OK);
    assert_int_equal(sim_plant_create("furuta", nullptr, &q), GT_OK);
    double A[16], B[4], A2[16], B2[4];
    assert_int_equal(sim_plant_linearize(p, nullptr, nullptr, 0.004, A, B), GT_OK);
    assert_int_equal(sim_plant_linearize(q, nullptr, nullptr, 0.004, A2, B2), GT_OK);
    assert_memory_equal(A, A2, sizeof A);
    assert_memory_equal(B, B2, sizeof B);
    // ... and leaves the effects on: 0.1 V (5e-4 N·m at stall, above the friction) is inside the
    // dead zone afterwards.
    const double u = 0.1;
    double x[4];
    assert_int_equal(sim_plant_set_noise_scale(p, 0), GT_OK);
    for (int k = 0; k < 10; ++k) assert_int_equal(sim_plant_step(p, &u, 0.004), GT_OK);
    sim_plant_state(p, x);
    assert_true(std::fabs(x[0]) < 1e-9 && std::fabs(x[2]) < 1e-9);
    sim_plant_destroy(p);
    sim_plant_destroy(q);
}

static void test_effects_are_refused_where_they_do_not_belong(void **) {
    sim_plant_settings s;
    sim_plant_settings_default(&s);
    s.deadband = 0.1;
    sim_plant *p = nullptr;
    assert_int_equal(sim_plant_create("cartpole", &s, &p), GT_E_INVALID_ARG);
    sim_plant_settings_default(&s);
    s.coulomb[0] = 1e-3;
    assert_int_equal(sim_plant_create("quadcopter", &s, &p), GT_E_INVALID_ARG);
    sim_plant_settings_default(&s);
    s.input_delay = 2;
    assert_int_equal(sim_plant_settings_validate(&s), GT_E_INVALID_ARG);
    sim_plant_settings_default(&s);
    s.coulomb[1] = -1e-4;
    assert_int_equal(sim_plant_settings_validate(&s), GT_E_INVALID_ARG);
    s.coulomb[1] = NAN;
    assert_int_equal(sim_plant_settings_validate(&s), GT_E_NOT_FINITE);
    sim_plant_settings_default(&s);
    s.deadband = 11;
    assert_int_equal(sim_plant_settings_validate(&s), GT_E_INVALID_ARG);
    assert_null(p);
}

// The variants run through the simulated rig (fwi_ctrl, its reset hook) exactly as the task's
// reference rollout does: the delay's pending command is forgotten at homing in both.
static void test_variant_episodes_through_the_firmware_equal_the_rollout(void **) {
    for (const char *const *n = sim_plant_variant_names(); *n; ++n) {
        sim_rig_settings s;
        sim_rig_settings_default(&s);
        sim_rig *r = nullptr;
        char detail[SIM_RIG_DETAIL_CAP] = "";
        assert_int_equal(sim_rig_create(*n, &s, nullptr, &r, detail), GT_OK);
        const sim_task *t = sim_rig_task(r);
        sim_episode_result a, b, ref;
        assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 3, &a, detail), GT_OK);
        assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 3, &b, detail), GT_OK);
        sim_plant *p = nullptr;
        assert_int_equal(sim_task_make_plant(t, nullptr, &p), GT_OK);
        assert_int_equal(sim_task_rollout(t, p, sim_rig_nominal_K(r), 3, &ref), GT_OK);
        std::printf("# %s: firmware J = %.6f, rollout J = %.6f, steps %d\n", *n, a.cost, ref.cost, a.steps);
        assert_true(a.cost == ref.cost && b.cost == ref.cost && a.steps == ref.steps);
        assert_memory_equal(a.x_final, ref.x_final, sizeof(double) * t->nx);
        sim_plant_destroy(p);
        sim_rig_destroy(r);
    }
}

// The paper's plants are as they were before the effects existed: the nominal LQR's episode on
// noise seed 4, bit for bit (%.17g of main 0aaef69's `gaintune-sim --system NAME --episode
// --gains K_LQR --seed 4`).
static void test_the_paper_plants_are_unchanged(void **) {
    const struct { const char *name; double cost; } ref[] = {
        {"disk", 10.757195697526113},
        {"furuta", 80.910797482330793},
        {"cartpole", 29601.040122097173},
        {"quadcopter", 392.46369957820161},
    };
    for (const auto &r : ref) {
        sim_task t;
        assert_int_equal(sim_task_get(r.name, &t), GT_OK);
        sim_plant *p = nullptr;
        assert_int_equal(sim_task_make_plant(&t, nullptr, &p), GT_OK);
        double K[48];
        assert_int_equal(sim_task_nominal_lqr(&t, p, K, nullptr), GT_OK);
        sim_episode_result e;
        assert_int_equal(sim_task_rollout(&t, p, K, 4, &e), GT_OK);
        std::printf("# %s: J = %.17g (main: %.17g)\n", r.name, e.cost, r.cost);
        assert_true(e.cost == r.cost);
        sim_plant_destroy(p);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_input_inside_the_dead_zone_gives_no_torque),
        cmocka_unit_test(test_input_beyond_the_dead_zone_acts_reduced_by_it),
        cmocka_unit_test(test_coulomb_friction_holds_the_disk_against_a_small_torque),
        cmocka_unit_test(test_a_sliding_joint_feels_the_coulomb_torque),
        cmocka_unit_test(test_pendulum_friction_holds_it_only_near_upright),
        cmocka_unit_test(test_the_input_delay_shifts_the_input_by_one_tick),
        cmocka_unit_test(test_variants_switch_the_documented_effects_on),
        cmocka_unit_test(test_the_linearisation_is_the_smooth_model),
        cmocka_unit_test(test_effects_are_refused_where_they_do_not_belong),
        cmocka_unit_test(test_variant_episodes_through_the_firmware_equal_the_rollout),
        cmocka_unit_test(test_the_paper_plants_are_unchanged),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
