/* One experiment definition: every gaintuned config that records on a simulated rig states the
 * studies' rig experiment (sim_record_rig_experiment_of, sim/include/sim_record.h), read here
 * through the daemon's own parser. The daemon never includes the sim: only this test sees both.
 * Run from the repository root (the configs' paths are relative to it). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "daemon/config.h"
#include "fwi_excite.h"
#include "sim_record.h"
#include "sim_task.h"

/* The configs that record and the plant whose rig experiment each must state. */
static const struct {
    const char *file, *plant;
} followers[] = {
    {"configs/furuta_lcm.ini", "furuta"},  {"configs/furuta_loop.ini", "furuta"},
    {"configs/furuta_can.ini", "furuta"},  {"configs/furuta_serial.ini", "furuta"},
    {"configs/rig_furuta_host.ini", "furuta"}, {"configs/rig_disk_host.ini", "disk"},
};

/* Appends one "key: config has A, the sim B" line to out for every difference between the
 * config's [sysid] experiment and x; returns the number of differences. */
static int differences(const config *c, const sim_record_rig_experiment *x, char *out, size_t cap) {
    int n = 0;
    size_t len = strlen(out);
#define DIFF(...)                                                                \
    do {                                                                         \
        ++n;                                                                     \
        if (len < cap) len += (size_t)snprintf(out + len, cap - len, __VA_ARGS__); \
    } while (0)
    if (!c->record) DIFF("  [sysid] record: false, the sim's experiment is recorded on the rig\n");
    if (c->nx != x->nx) DIFF("  [rig] nx: %d, the sim's plant has %d\n", c->nx, x->nx);
    if (c->experiments != x->runs)
        DIFF("  [sysid] experiments: %d, the sim's %d\n", c->experiments, x->runs);
    if (c->excite_ticks != x->ticks)
        DIFF("  [sysid] ticks: %d, the sim's %d\n", c->excite_ticks, x->ticks);
    if (c->excite_signal != x->signal)
        DIFF("  [sysid] signal: %s (%d), the sim's signal %d\n", c->excite_signal_name,
             c->excite_signal, x->signal);
    for (int i = 0; i < c->nu; ++i)
        if (c->excite_amplitude[i] != x->amplitude)
            DIFF("  [sysid] amplitude of input %d: %.17g, the sim's %.17g\n", i + 1,
                 c->excite_amplitude[i], x->amplitude);
    if (c->excite_hold != x->hold_ticks)
        DIFF("  [sysid] hold_ticks: %d, the sim's %d\n", c->excite_hold, x->hold_ticks);
    for (int i = 0; i < c->nx && i < x->nx; ++i) {
        if (c->excite_x0[i] != x->x0[i])
            DIFF("  [sysid] x0 (default [rig] x0) state %d: %.17g, the sim's %.17g\n", i + 1,
                 c->excite_x0[i], x->x0[i]);
        if (c->excite_limit[i] != x->x_limit[i])
            DIFF("  [sysid] x_limit state %d: %g, the sim's %g (inf: the rig's own limits)\n",
                 i + 1, c->excite_limit[i], x->x_limit[i]);
    }
    if (c->excite_has_gain != x->closed_loop)
        DIFF("  [sysid] gain: %s, the sim's experiment is %s\n",
             c->excite_has_gain ? "given" : "none",
             x->closed_loop ? "closed loop around the nominal LQR" : "open loop");
#undef DIFF
    return n;
}

static void test_every_recording_config_states_the_sims_rig_experiment(void **s) {
    (void)s;
    char report[4096] = "";
    int bad = 0;
    for (size_t k = 0; k < sizeof followers / sizeof followers[0]; ++k) {
        config c;
        char err[CONFIG_ERR_MAX], detail[160] = "";
        if (config_load(&c, followers[k].file, err, sizeof err)) fail_msg("%s", err);
        sim_record_rig_experiment x;
        if (sim_record_rig_experiment_of(followers[k].plant, &x, detail) != GT_OK)
            fail_msg("%s", detail);
        char one[1024] = "";
        const int n = differences(&c, &x, one, sizeof one);
        if (n) {
            bad += n;
            snprintf(report + strlen(report), sizeof report - strlen(report),
                     "%s differs from sim_record_rig_experiment_of(\"%s\"):\n%s", followers[k].file,
                     followers[k].plant, one);
        }
    }
    if (bad) {
        fprintf(stderr, "%s", report); /* whole: cmocka cuts a long message */
        fail_msg("%d differences from the sim's rig experiment (above)", bad);
    }
}

/* The configs of the simulated Furuta rig also state its task's episode — [rig] x0 and horizon,
 * [task] x_limit and u_limit — so gaintuned's pre-check predicts the episode the studies'
 * does (gt_tuner_set_episode). */
static void test_the_sim_rig_configs_state_the_tasks_episode(void **s) {
    (void)s;
    static const char *const files[] = {"configs/furuta_lcm.ini", "configs/furuta_loop.ini",
                                        "configs/furuta_can.ini", "configs/furuta_serial.ini"};
    sim_task t;
    assert_int_equal(sim_task_get("furuta", &t), GT_OK);
    for (size_t k = 0; k < sizeof files / sizeof files[0]; ++k) {
        config c;
        char err[CONFIG_ERR_MAX];
        if (config_load(&c, files[k], err, sizeof err)) fail_msg("%s", err);
        assert_int_equal(c.nx, t.nx);
        assert_int_equal(c.nu, t.nu);
        for (int i = 0; i < t.nx; ++i) {
            if (c.x0[i] != t.x0[i]) fail_msg("%s: [rig] x0 state %d: %.17g, the task's %.17g", files[k], i + 1, c.x0[i], t.x0[i]);
            if (c.task_x_limit[i] != t.x_max[i] || -c.task_x_limit[i] != t.x_min[i])
                fail_msg("%s: [task] x_limit state %d: %.17g, the task's [%.17g, %.17g]", files[k], i + 1,
                         c.task_x_limit[i], t.x_min[i], t.x_max[i]);
        }
        for (int i = 0; i < t.nu; ++i)
            if (c.task_u_limit[i] != t.u_max[i] || -c.task_u_limit[i] != t.u_min[i])
                fail_msg("%s: [task] u_limit input %d: %.17g, the task's [%.17g, %.17g]", files[k], i + 1,
                         c.task_u_limit[i], t.u_min[i], t.u_max[i]);
    }
}

/* The check finds a changed value: the make-run config with one key changed at a time. */
static char *slurp(const char *path) {
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char buf[16384];
    const size_t n = fread(buf, 1, sizeof buf - 1, f);
    assert_true(n < sizeof buf - 1);
    buf[n] = 0;
    fclose(f);
    return buf;
}

static int differences_after(const char *from, const char *to, char *out, size_t cap) {
    const char *text = slurp("configs/furuta_lcm.ini");
    const char *at = strstr(text, from);
    assert_non_null(at);
    static char t[16384];
    snprintf(t, sizeof t, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
    config c;
    char err[CONFIG_ERR_MAX];
    if (config_load_string(&c, t, "furuta_lcm.ini", err, sizeof err)) fail_msg("%s", err);
    sim_record_rig_experiment x;
    assert_int_equal(sim_record_rig_experiment_of("furuta", &x, NULL), GT_OK);
    out[0] = 0;
    return differences(&c, &x, out, cap);
}

static void test_a_changed_key_is_a_difference(void **s) {
    (void)s;
    char out[1024];
    static const struct {
        const char *from, *to, *names;
    } cases[] = {
        {"amplitude = 3.0\n", "amplitude = 2.0\n", "[sysid] amplitude of input 1: 2,"},
        {"hold_ticks = 5\n", "", "[sysid] hold_ticks: 1,"},
        {"x0 = [0, 0, 0, 0]\n", "", "[sysid] x0 (default [rig] x0) state 1: 0.785"},
        {"ticks = 285\n", "ticks = 400\n", "[sysid] ticks: 400,"},
        {"experiments = 5\n", "experiments = 4\n", "[sysid] experiments: 4,"},
        {"signal = white\n", "signal = prbs\n", "[sysid] signal: prbs"},
        {"x0 = [0, 0, 0, 0]\n", "x0 = [0, 0, 0, 0]\nx_limit = [3, 0.5236, 100, 100]\n",
         "[sysid] x_limit state 1: 3,"},
        {"gain = build/run/furuta_K_nominal.csv\n", "gain = none\n", "[sysid] gain: none"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        const int n = differences_after(cases[k].from, cases[k].to, out, sizeof out);
        if (n < 1 || !strstr(out, cases[k].names))
            fail_msg("'%s' -> '%s': %d differences, expected one naming '%s':\n%s", cases[k].from,
                     cases[k].to, n, cases[k].names, out);
    }
    assert_int_equal(differences_after("seed = 1\n", "seed = 2\n", out, sizeof out), 0);
}

static void test_only_rig_plants_have_an_experiment(void **s) {
    (void)s;
    sim_record_rig_experiment x;
    char detail[160] = "";
    assert_int_equal(sim_record_rig_experiment_of("disk", &x, detail), GT_OK);
    assert_true(x.runs == 1 && x.ticks == 500 && x.amplitude == 4.0 && x.hold_ticks == 1);
    assert_int_equal(x.nx, 2);
    assert_true(x.x0[0] == 0 && x.x0[1] == 0 && isinf(x.x_limit[0]) && x.closed_loop == 1);
    assert_int_equal(sim_record_rig_experiment_of("cartpole", &x, detail), GT_E_INVALID_ARG);
    assert_non_null(strstr(detail, "cartpole has no rig experiment"));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_recording_config_states_the_sims_rig_experiment),
        cmocka_unit_test(test_a_changed_key_is_a_difference),
        cmocka_unit_test(test_the_sim_rig_configs_state_the_tasks_episode),
        cmocka_unit_test(test_only_rig_plants_have_an_experiment),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
