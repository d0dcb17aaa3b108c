/* gaintune-rig's arguments and rig-side configuration (host/rig/rig_args.h) and its loop timing
 * statistics (rig_rt.h): what a user types turns into the controller's settings, and every bad
 * input is refused with the file, line or argument named. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cmocka.h>

#include "rig/rig_args.h"
#include "rig/rig_rt.h"

static char g_dir[64];

static const char *write_file(const char *name, const char *text)
{
    static char path[4][160];
    static int k = 0;
    char *p = path[k++ % 4];
    snprintf(p, 160, "%s/%s", g_dir, name);
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return p;
}

static int parse(rig_args *a, char *err, ...)
{
    char *argv[32] = {"gaintune-rig"};
    int argc = 1;
    va_list ap;
    va_start(ap, err);
    for (char *s; (s = va_arg(ap, char *)) != NULL && argc < 32;) argv[argc++] = s;
    va_end(ap);
    return rig_args_parse(argc, argv, a, err);
}

static void test_sim_furuta_homes_physically_from_hanging_by_default(void **state)
{
    (void)state;
    rig_args a;
    char err[RIG_ARGS_ERR_CAP] = "";
    assert_int_equal(parse(&a, err, "--device", "sim:furuta", "--link", "loop://x", NULL), 0);
    assert_int_equal(a.loop.teleport, 0);
    assert_string_equal(a.dev.sim_start, "hanging");
    assert_int_equal(a.loop.ctrl.home.kind, FWI_HOME_SWINGUP);
    assert_int_equal(a.loop.ctrl.home.hold, 1);
    assert_int_equal(a.loop.ctrl.n_x, 4);
    assert_true(fabs(a.loop.ctrl.dt - 0.004) < 1e-12);
    /* the device may output the swing-up's 15 V, episodes stay within the task's 10 V */
    assert_true(a.dev.u_max == 15.0 && a.loop.ctrl.u_max[0] == 10.0);
    assert_int_equal(parse(&a, err, "--device", "sim:furuta", "--link", "loop://x", "--homing",
                           "teleport", NULL), 0);
    assert_int_equal(a.loop.teleport, 1);
    assert_string_equal(a.dev.sim_start, "upright");
    assert_true(a.dev.u_max == 10.0);
}

static void test_real_devices_refuse_teleport_and_sim_options(void **state)
{
    (void)state;
    rig_args a;
    char err[RIG_ARGS_ERR_CAP] = "";
    assert_int_equal(parse(&a, err, "--device", "spidev:/dev/spidev0.0", "--link", "loop://x",
                           "--homing", "teleport", NULL), -1);
    assert_non_null(strstr(err, "only sim: devices can teleport"));
    assert_int_equal(parse(&a, err, "--device", "hil:qube_servo2_usb:0", "--link", "loop://x",
                           "--realtime", NULL), -1);
    assert_non_null(strstr(err, "--realtime is for sim:"));
    assert_int_equal(parse(&a, err, "--device", "usb:qube", "--link", "loop://x", NULL), -1);
    assert_non_null(strstr(err, "device 'usb:qube': unknown"));
    assert_int_equal(parse(&a, err, "--device", "sim:cartpole", "--link", "loop://x", NULL), -1);
    assert_non_null(strstr(err, "no physical homing for the cartpole"));
}

static void test_config_file_sets_limits_gain_signs_and_homing(void **state)
{
    (void)state;
    const char *k = write_file("K.csv", "1.5,30,-2,2.5\n");
    char text[1024];
    snprintf(text, sizeof text,
             "[rig]\nplant = furuta\nid = 3\nrate_hz = 500\n[limits]\nu_max = 6\n"
             "x_max = [2, 0.4, 30, 50]\n[controller]\nbalance_gain = %s\n[homing]\n"
             "swing_u_max = 12\nhold = false\n[estimator]\narm_sign = 1\ntach_sign = -1\n", k);
    const char *cfg = write_file("rig.ini", text);
    rig_args a;
    char err[RIG_ARGS_ERR_CAP] = "";
    assert_int_equal(parse(&a, err, "--device", "hil:qube_servo2_usb:0", "--link", "loop://x",
                           "--config", cfg, NULL), 0);
    const fwi_ctrl_config *c = &a.loop.ctrl;
    assert_int_equal(c->rig_id, 3);
    assert_true(fabs(c->dt - 0.002) < 1e-12 && fabs(a.dev.dt - 0.002) < 1e-12);
    assert_true(c->u_min[0] == -6 && c->u_max[0] == 6);
    assert_true(a.dev.u_max == 12 && a.dev.u_min == -12);
    assert_true(c->x_max[1] == 0.4 && c->x_min[1] == -0.4);
    assert_true(c->K_safe[0] == 1.5 && c->K_safe[3] == 2.5 && a.has_balance_file);
    assert_int_equal(c->home.hold, 0);
    assert_int_equal(a.loop.est.ch[0].sign, 1);
    assert_int_equal(a.loop.est.tach_sign, -1);
    assert_int_equal(a.loop.teleport, 0);
}

static void test_bad_config_names_file_and_line(void **state)
{
    (void)state;
    rig_args a;
    char err[RIG_ARGS_ERR_CAP] = "";
    const char *cfg = write_file("bad.ini", "[rig]\nplant = furuta\n[limits]\nu_max = 40\n");
    assert_int_equal(parse(&a, err, "--device", "sim:furuta", "--link", "loop://x", "--config",
                           cfg, NULL), -1);
    assert_non_null(strstr(err, "bad.ini:4: [limits] u_max needs (0, 15] V, got '40'"));
    cfg = write_file("bad2.ini", "[rig]\nplant = furuta\n[homing]\nkind = magic\n");
    assert_int_equal(parse(&a, err, "--device", "sim:furuta", "--link", "loop://x", "--config",
                           cfg, NULL), -1);
    assert_non_null(strstr(err, "bad2.ini:4: [homing] kind needs none, position or swingup"));
    const char *k = write_file("K2.csv", "1,2\n");
    char text[512];
    snprintf(text, sizeof text, "[rig]\nplant = furuta\n[controller]\nbalance_gain = %s\n", k);
    cfg = write_file("bad3.ini", text);
    assert_int_equal(parse(&a, err, "--device", "sim:furuta", "--link", "loop://x", "--config",
                           cfg, NULL), -1);
    assert_non_null(strstr(err, "is 1x2, the furuta needs nu x nx = 1x4"));
    cfg = write_file("bad4.ini", "[rig]\nplant = disk\n");
    assert_int_equal(parse(&a, err, "--device", "sim:furuta", "--link", "loop://x", "--config",
                           cfg, NULL), -1);
    assert_non_null(strstr(err, "plant = disk but the device is sim:furuta"));
    assert_int_equal(parse(&a, err, "--device", "sim:furuta", "--link", "loop://x", "--rate",
                           "0", NULL), -1);
    assert_non_null(strstr(err, "--rate needs 1..20000 Hz, got '0'"));
}

static void test_latency_quantiles_from_the_histogram(void **state)
{
    (void)state;
    rig_rt_stats *s = calloc(1, sizeof *s);
    assert_non_null(s);
    rig_rt_stats_reset(s);
    for (int i = 1; i <= 100; i++) rig_rt_record(s, (uint64_t)i * 1000u + 300u, i > 98);
    rig_rt_record(s, 45000000u, 1); /* 45 ms: beyond the histogram, kept exactly as the max */
    assert_int_equal(s->ticks, 101);
    assert_int_equal(s->overruns, 3);
    assert_true(rig_rt_quantile_us(s, 0.5) == 51.0);
    assert_true(rig_rt_quantile_us(s, 0.99) == 100.0);
    assert_true(rig_rt_quantile_us(s, 1.0) == 45000.0);
    assert_true(s->max_ns == 45000000u);
    free(s);
}

int main(void)
{
    snprintf(g_dir, sizeof g_dir, "/tmp/rig_args_test.%d", (int)getpid());
    if (mkdir(g_dir, 0700) != 0) return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sim_furuta_homes_physically_from_hanging_by_default),
        cmocka_unit_test(test_real_devices_refuse_teleport_and_sim_options),
        cmocka_unit_test(test_config_file_sets_limits_gain_signs_and_homing),
        cmocka_unit_test(test_bad_config_names_file_and_line),
        cmocka_unit_test(test_latency_quantiles_from_the_histogram),
    };
    const int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", g_dir);
    if (system(cmd) != 0) return rc ? rc : 1;
    return rc;
}
