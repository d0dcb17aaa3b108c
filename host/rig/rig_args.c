/* rig_args: see rig_args.h. */
#include "rig/rig_args.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>

#include "daemon/config_key.h"
#include "io/csv.h"
#include "sim_task.h"

const char rig_args_usage[] =
    "usage: gaintune-rig --device URL --link URL [--config RIG.ini] [options]\n"
    "  runs firmware_iface's controller against a device and serves gaintuned on a link\n"
    "  --device sim:PLANT          the ODE plant (disk, furuta, cartpole, quadcopter)\n"
    "           hil:qube_servo2_usb:0 | hil:qube_servo3_usb:0[?lib=PATH]\n"
    "                              a USB Qube through Quanser's HIL C API (loaded at run time;\n"
    "                              PATH or $GT_HIL_LIBRARY names the library)\n"
    "           spidev:/dev/spidevB.C  the Qube's SPI panel (Raspberry Pi)\n"
    "  --link URL                  lcm://, serial://, pty://, can://, ... (host/README.md)\n"
    "  --config RIG.ini            the rig-side configuration (docs/RIG.md, configs/rig_*.ini)\n"
    "  --rig-id N  --heartbeat-timeout-ms MS  --state-decimation N  --report-repeat-ms MS\n"
    "  --key-file KEY              signed sessions (hex, mode 600)\n"
    "  --duration SECONDS          wall-clock time; the episode in progress is finished first\n"
    "  --rate HZ                   control rate (default: the task's)\n"
    "  --homing physical|teleport  sim: the controller homes the plant as on hardware (default:\n"
    "                              swing-up for the Furuta, a position loop for the disk, held\n"
    "                              between episodes), or teleport it to x0 (bit-exact rollouts);\n"
    "                              real devices home physically\n"
    "  --start upright|hanging     sim: where the plant starts (default: hanging for a physical\n"
    "                              Furuta, else upright)\n"
    "  --realtime                  sim: every tick at wall-clock rate (default: episodes as\n"
    "                              fast as possible, idle ticks at wall-clock rate)\n"
    "  --seed S --noise SCALE --no-quantize --velocity-filter-hz F --arm-tach   (sim, estimator)\n"
    "  --no-rt                     no mlockall / SCHED_FIFO;  --priority N (default 80)\n"
    "  --no-guard                  no guard process (hil:, spidev: reset the device when the\n"
    "                              control process dies, even by kill -9)\n";

static int parse_double(const char *s, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = s ? strtod(s, &end) : 0;
    if (!s || end == s || *end || errno || !isfinite(v)) return 0;
    *out = v;
    return 1;
}

static int parse_u64(const char *s, uint64_t *out)
{
    char *end = NULL;
    errno = 0;
    unsigned long long v = s ? strtoull(s, &end, 10) : 0;
    if (!s || end == s || *end || errno || s[0] == '-') return 0;
    *out = v;
    return 1;
}

/* "[a, b, c]" or "a, b, c": up to cap numbers; the count, or -1. */
static int parse_list(const char *s, double *v, int cap)
{
    int n = 0;
    while (*s == ' ' || *s == '[') s++;
    while (*s && *s != ']') {
        char *end = NULL;
        errno = 0;
        double x = strtod(s, &end);
        if (end == s || errno || !isfinite(x) || n >= cap) return -1;
        v[n++] = x;
        s = end;
        while (*s == ' ' || *s == ',' || *s == '\t') s++;
    }
    return n;
}

typedef struct file_cfg {
    rig_args *a;
    fwi_ctrl_config *c;
    const char *path;
    char *err;
    int nx;
    double u_max;
    int has_u_max;
    char gain[512];
    char plant[16];
    char library[256];
    int has_kind, has_swing_u;
} file_cfg;

/* inih handler: 1 = taken, 0 = error (err says which key and why; inih adds the line). */
static int on_key(void *user, const char *sec, const char *key, const char *val)
{
    file_cfg *f = user;
    fwi_ctrl_config *c = f->c;
    double d;
    uint64_t u;
    double list[FWI_MAX_NX];
#define IS(s, k) (!strcmp(sec, s) && !strcmp(key, k))
#define BAD(...) do { snprintf(f->err, RIG_ARGS_ERR_CAP, __VA_ARGS__); return 0; } while (0)
    if (IS("rig", "plant")) {
        if (strlen(val) >= sizeof f->plant) BAD("[rig] plant '%s' is not a plant", val);
        strcpy(f->plant, val);
    } else if (IS("rig", "id")) {
        if (!parse_u64(val, &u) || u > 0x7fffffff) BAD("[rig] id needs 0..2147483647, got '%s'", val);
        c->rig_id = (int32_t)u;
    } else if (IS("rig", "rate_hz")) {
        if (!parse_double(val, &d) || d < 1 || d > 20000) BAD("[rig] rate_hz needs 1..20000, got '%s'", val);
        c->dt = 1.0 / d;
    } else if (IS("rig", "heartbeat_timeout_ms")) {
        if (!parse_u64(val, &u) || u > 3600000) BAD("[rig] heartbeat_timeout_ms needs 0..3600000, got '%s'", val);
        c->heartbeat_timeout_us = (uint32_t)(u * 1000);
    } else if (IS("limits", "u_max")) {
        if (!parse_double(val, &d) || d <= 0 || d > 15) BAD("[limits] u_max needs (0, 15] V, got '%s'", val);
        f->u_max = d;
        f->has_u_max = 1;
    } else if (IS("limits", "x_max")) {
        const int n = parse_list(val, list, FWI_MAX_NX);
        if (n != f->nx) BAD("[limits] x_max needs %d positive numbers, got '%s'", f->nx, val);
        for (int i = 0; i < n; i++) {
            if (!(list[i] > 0)) BAD("[limits] x_max entry %d must be > 0, got %g", i + 1, list[i]);
            c->x_max[i] = list[i];
            c->x_min[i] = -list[i];
        }
    } else if (IS("limits", "k_abs_max")) {
        if (!parse_double(val, &d) || d <= 0) BAD("[limits] k_abs_max needs > 0, got '%s'", val);
        c->k_abs_max = d;
    } else if (IS("controller", "balance_gain")) {
        if (strlen(val) >= sizeof f->gain) BAD("[controller] balance_gain: path too long");
        strcpy(f->gain, val);
    } else if (IS("homing", "tolerance")) {
        const int n = parse_list(val, list, FWI_MAX_NX);
        if (n != f->nx) BAD("[homing] tolerance needs %d numbers > 0, got '%s'", f->nx, val);
        for (int i = 0; i < n; i++) {
            if (!(list[i] > 0)) BAD("[homing] tolerance entry %d must be > 0", i + 1);
            c->homing_tol[i] = list[i];
        }
    } else if (IS("homing", "kind")) {
        if (!strcmp(val, "none")) c->home.kind = FWI_HOME_NONE;
        else if (!strcmp(val, "position")) c->home.kind = FWI_HOME_POSITION;
        else if (!strcmp(val, "swingup")) c->home.kind = FWI_HOME_SWINGUP;
        else BAD("[homing] kind needs none, position or swingup, got '%s'", val);
        f->has_kind = 1;
    } else if (IS("homing", "hold")) {
        if (strcmp(val, "true") && strcmp(val, "false")) BAD("[homing] hold needs true or false, got '%s'", val);
        c->home.hold = !strcmp(val, "true");
    } else if (IS("homing", "swing_u_max")) {
        if (!parse_double(val, &d) || d <= 0 || d > 15) BAD("[homing] swing_u_max needs (0, 15] V, got '%s'", val);
        c->home.swing_u_max = d;
        f->has_swing_u = 1;
    } else if (IS("homing", "swing_gain")) {
        if (!parse_double(val, &d) || d <= 0) BAD("[homing] swing_gain needs > 0, got '%s'", val);
        c->home.swing_gain = d;
    } else if (IS("homing", "catch_deg")) {
        if (!parse_double(val, &d) || d <= 0 || d >= 90) BAD("[homing] catch_deg needs (0, 90), got '%s'", val);
        c->home.catch_angle = d * M_PI / 180;
    } else if (IS("homing", "arm_ramp")) {
        if (!parse_double(val, &d) || d < 0) BAD("[homing] arm_ramp needs >= 0 rad/s, got '%s'", val);
        c->home.ramp_rate[0] = d;
    } else if (IS("homing", "settle_ticks")) {
        if (!parse_u64(val, &u) || u < 1 || u > 100000) BAD("[homing] settle_ticks needs 1..100000, got '%s'", val);
        c->homing_settle_ticks = (uint32_t)u;
    } else if (IS("homing", "timeout_s")) {
        if (!parse_double(val, &d) || d <= 0 || d > 3600) BAD("[homing] timeout_s needs (0, 3600], got '%s'", val);
        c->homing_timeout_us = (uint32_t)llround(d * 1e6);
    } else if (IS("estimator", "arm_sign") || IS("estimator", "pendulum_sign") ||
               IS("estimator", "tach_sign")) {
        if (strcmp(val, "1") && strcmp(val, "-1") && strcmp(val, "+1"))
            BAD("[estimator] %s needs 1 or -1, got '%s'", key, val);
        const int s = atoi(val);
        if (!strcmp(key, "arm_sign")) f->a->loop.est.ch[0].sign = s;
        else if (!strcmp(key, "pendulum_sign")) f->a->loop.est.ch[1].sign = s;
        else f->a->loop.est.tach_sign = s;
    } else if (IS("estimator", "velocity_filter_hz")) {
        if (!parse_double(val, &d) || d < 0) BAD("[estimator] velocity_filter_hz needs >= 0, got '%s'", val);
        f->a->loop.est.velocity_filter_hz = d;
    } else if (IS("estimator", "arm_tach")) {
        if (strcmp(val, "true") && strcmp(val, "false")) BAD("[estimator] arm_tach needs true or false");
        f->a->loop.est.ch[0].vel = !strcmp(val, "true") ? FWI_EST_VEL_TACH : FWI_EST_VEL_DIFF;
    } else if (IS("hil", "watchdog_s")) {
        if (!parse_double(val, &d) || d < 0 || d > 10) BAD("[hil] watchdog_s needs 0..10 (0 = off), got '%s'", val);
        f->a->dev.watchdog_s = d;
    } else if (IS("hil", "library")) {
        if (strlen(val) >= sizeof f->library) BAD("[hil] library: path too long");
        strcpy(f->library, val);
        setenv("GT_HIL_LIBRARY", f->library, 1);
    } else {
        BAD("unknown key [%s] %s (docs/RIG.md lists the keys)", sec, key);
    }
    return 1;
#undef IS
#undef BAD
}

/* The task's controller configuration: dimensions, cost, limits, the model's LQR as the
 * balance gain (sim_rig_create's configuration, so sim: behaves as the in-process rig). */
static int task_config(const sim_task *t, rig_args *a, char *err)
{
    fwi_ctrl_config *c = &a->loop.ctrl;
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    ps.noise_scale = 0;
    sim_plant *p = NULL;
    double K[SIM_MAX_NU * SIM_MAX_NX];
    char detail[160] = "";
    if (sim_task_make_plant(t, &ps, &p) != GT_OK) {
        snprintf(err, RIG_ARGS_ERR_CAP, "cannot build the %s model", t->name);
        return -1;
    }
    gt_status st = sim_task_nominal_lqr(t, p, K, detail);
    sim_plant_destroy(p);
    if (st != GT_OK) {
        snprintf(err, RIG_ARGS_ERR_CAP, "the %s model's LQR: %s", t->name, detail);
        return -1;
    }
    c->dt = t->dt;
    c->n_x = t->nx;
    c->n_u = t->nu;
    memcpy(c->Q, t->Q, sizeof(double) * (size_t)(t->nx * t->nx));
    memcpy(c->R, t->R, sizeof(double) * (size_t)(t->nu * t->nu));
    double kmax = 0;
    for (int i = 0; i < t->nu; i++) {
        c->u_min[i] = t->u_min[i];
        c->u_max[i] = t->u_max[i];
        for (int j = 0; j < t->nx; j++) {
            c->K_safe[i * t->nx + j] = K[i * t->nx + j];
            kmax = fmax(kmax, fabs(K[i * t->nx + j]));
        }
    }
    for (int i = 0; i < t->nx; i++) {
        c->x_min[i] = t->x_min[i];
        c->x_max[i] = t->x_max[i];
    }
    c->has_safe = 1;
    c->k_abs_max = fmax(FWI_CTRL_DEFAULT_K_ABS_MAX, 100 * kmax);
    /* physical homing (unused when sim: teleports): the Furuta swings up from hanging, catches
       with the balance gain, ramps the arm to x0 and settles; the disk is a position loop; both
       hold between episodes. The values of sim_rig's physical homing (sim/sim_rig.h). */
    fwi_home_config_default(&c->home);
    c->home.hold = 1;
    c->homing_timeout_us = RIG_ARGS_DEFAULT_HOMING_TIMEOUT_US;
    if (!strcmp(t->name, "furuta")) {
        c->home.kind = FWI_HOME_SWINGUP;
        c->home.angle = 1;
        c->home.rate = 3;
        c->home.omega0 = FWI_HOME_DEFAULT_OMEGA0;
        c->home.swing_u_max = FWI_HOME_DEFAULT_SWING_U_MAX;
        c->home.ramp_rate[0] = RIG_ARGS_DEFAULT_ARM_RAMP;
        c->homing_tol[0] = c->homing_tol[1] = 2.0 * M_PI / 180;
        c->homing_tol[2] = c->homing_tol[3] = 0.5;
        c->homing_settle_ticks = 25;
    } else if (!strcmp(t->name, "disk")) {
        c->home.kind = FWI_HOME_POSITION;
        c->homing_tol[0] = 0.05;
        c->homing_tol[1] = 0.5;  /* the encoder's rate at 100 Hz moves in 0.3 rad/s steps */
    } else {
        c->home.kind = FWI_HOME_NONE;  /* cartpole, quadcopter: teleport only */
        c->home.hold = 0;
    }
    return 0;
}

int rig_args_parse(int argc, char **argv, rig_args *a, char *err)
{
    memset(a, 0, sizeof *a);
    a->rt = 1;
    a->priority = 80;
    a->guard = 1;
    rig_dev_options_default(&a->dev);
    const char *homing = NULL, *start = NULL;
    double rate = 0, vfilt = NAN, duration = 0;
    uint64_t rig_id = 0, hb_ms = 0, decimation = 1, repeat_ms = 0, seed = 0, prio = 80;
    int has_rig_id = 0, has_hb = 0, has_repeat = 0, realtime = 0, arm_tach = 0;
#define FAIL(...) do { snprintf(err, RIG_ARGS_ERR_CAP, __VA_ARGS__); return -1; } while (0)
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define VAL(what) do { if (!v) FAIL("%s needs %s", o, what); i++; } while (0)
        if (!strcmp(o, "--help") || !strcmp(o, "-h")) {
            fputs(rig_args_usage, stdout);
            return 1;
        } else if (!strcmp(o, "--device")) { VAL("a URL"); a->device = v;
        } else if (!strcmp(o, "--link")) { VAL("a URL"); a->link = v;
        } else if (!strcmp(o, "--config")) { VAL("a file"); a->config = v;
        } else if (!strcmp(o, "--key-file")) { VAL("a path"); a->key_file = v;
        } else if (!strcmp(o, "--homing")) { VAL("teleport or physical"); homing = v;
        } else if (!strcmp(o, "--start")) { VAL("upright or hanging"); start = v;
        } else if (!strcmp(o, "--realtime")) { realtime = 1;
        } else if (!strcmp(o, "--no-quantize")) { a->dev.quantize = 0;
        } else if (!strcmp(o, "--arm-tach")) { arm_tach = 1;
        } else if (!strcmp(o, "--no-rt")) { a->rt = 0;
        } else if (!strcmp(o, "--no-guard")) { a->guard = 0;
        } else if (!strcmp(o, "--rate")) {
            VAL("a rate in Hz");
            if (!parse_double(v, &rate) || rate < 1 || rate > 20000) FAIL("--rate needs 1..20000 Hz, got '%s'", v);
        } else if (!strcmp(o, "--duration")) {
            VAL("seconds");
            if (!parse_double(v, &duration) || duration <= 0) FAIL("--duration needs seconds > 0, got '%s'", v);
        } else if (!strcmp(o, "--seed")) {
            VAL("an unsigned integer");
            if (!parse_u64(v, &seed)) FAIL("--seed needs an unsigned integer, got '%s'", v);
        } else if (!strcmp(o, "--noise")) {
            VAL("a scale");
            if (!parse_double(v, &a->dev.noise_scale) || a->dev.noise_scale < 0) FAIL("--noise needs a scale >= 0, got '%s'", v);
        } else if (!strcmp(o, "--velocity-filter-hz")) {
            VAL("a cutoff");
            if (!parse_double(v, &vfilt) || vfilt < 0) FAIL("--velocity-filter-hz needs a cutoff >= 0 (0 = raw difference), got '%s'", v);
        } else if (!strcmp(o, "--rig-id")) {
            VAL("an id");
            if (!parse_u64(v, &rig_id) || rig_id > 0x7fffffff) FAIL("--rig-id needs a non-negative integer, got '%s'", v);
            has_rig_id = 1;
        } else if (!strcmp(o, "--heartbeat-timeout-ms")) {
            VAL("milliseconds");
            if (!parse_u64(v, &hb_ms) || hb_ms > 3600000) FAIL("--heartbeat-timeout-ms needs 0..3600000, got '%s'", v);
            has_hb = 1;
        } else if (!strcmp(o, "--state-decimation")) {
            VAL("N");
            if (!parse_u64(v, &decimation) || decimation > 1000000) FAIL("--state-decimation needs 0..1000000, got '%s'", v);
        } else if (!strcmp(o, "--report-repeat-ms")) {
            VAL("milliseconds");
            if (!parse_u64(v, &repeat_ms) || repeat_ms > 3600000) FAIL("--report-repeat-ms needs 0..3600000 (0 = never), got '%s'", v);
            has_repeat = 1;
        } else if (!strcmp(o, "--priority")) {
            VAL("1..99");
            if (!parse_u64(v, &prio) || prio < 1 || prio > 99) FAIL("--priority needs 1..99, got '%s'", v);
        } else {
            FAIL("unknown argument '%s' (try --help)", o);
        }
#undef VAL
    }
    if (!a->device) FAIL("--device URL is required (sim:furuta, hil:qube_servo2_usb:0, spidev:/dev/spidev0.0)");
    if (!a->link) FAIL("--link URL is required (e.g. lcm://, pty://PATH, serial:///dev/ttyACM0)");
    const char *rest = NULL;
    char derr[RIG_DEV_ERR_CAP];
    const rig_dev_ops *ops = rig_dev_find(a->device, &rest, derr);
    if (!ops) FAIL("%s", derr);
    const int sim = ops == &rig_dev_sim_ops;

    /* the task: sim:PLANT names it; a real device's [rig] plant does (default furuta) */
    file_cfg f;
    memset(&f, 0, sizeof f);
    strcpy(f.plant, sim ? "" : "furuta");
    if (sim) snprintf(f.plant, sizeof f.plant, "%.15s", rest);
    fwi_ctrl_config *c = &a->loop.ctrl;
    fwi_ctrl_config_default(c);
    sim_task t;
    if (a->config) {
        /* a first pass for the plant only, so the task's defaults come before the file's keys */
        FILE *fp = fopen(a->config, "r");
        if (!fp) FAIL("--config %s: %s", a->config, strerror(errno));
        char line[512];
        while (fgets(line, sizeof line, fp))
            if (sscanf(line, " plant = %15s", f.plant) == 1 && sim && strcmp(f.plant, rest)) {
                fclose(fp);
                FAIL("%s: [rig] plant = %s but the device is sim:%s", a->config, f.plant, rest);
            }
        fclose(fp);
    }
    if (sim_task_get(f.plant, &t) != GT_OK)
        FAIL("unknown plant '%s' (disk, furuta, cartpole, quadcopter)", f.plant);
    if (rate > 0) t.dt = 1.0 / rate;
    if (task_config(&t, a, err) != 0) return -1;
    fwi_est_settings_qube(&a->loop.est, t.nx / 2 > 0 ? t.nx / 2 : 1, t.dt);
    if (!sim && strcmp(t.name, "furuta") && strcmp(t.name, "disk"))
        FAIL("plant '%s' is not a Qube: real devices drive disk or furuta", t.name);
    if (a->config) {
        f.a = a;
        f.c = c;
        f.path = a->config;
        f.err = err;
        f.nx = t.nx;
        err[0] = 0;
        const int line = ini_parse(a->config, on_key, &f);
        if (line < 0) FAIL("--config %s: cannot read it", a->config);
        if (line > 0) {
            char why[RIG_ARGS_ERR_CAP];
            snprintf(why, sizeof why, "%s", err[0] ? err : "syntax error");
            FAIL("%.200s:%d: %.280s", a->config, line, why);
        }
        if (rate > 0) c->dt = 1.0 / rate;
        if (f.has_u_max) {
            c->u_min[0] = -f.u_max;
            c->u_max[0] = f.u_max;
        }
        if (f.gain[0]) {
            double K[FWI_MAX_NU * FWI_MAX_NX];
            int rows = 0, cols = 0;
            char cerr[GT_CSV_ERR_CAP];
            if (gt_csv_read_matrix(f.gain, K, FWI_MAX_NU, FWI_MAX_NX, &rows, &cols, cerr, sizeof cerr) != 0)
                FAIL("%.200s: [controller] balance_gain: %.250s", a->config, cerr);
            if (rows != t.nu || cols != t.nx)
                FAIL("%.200s: [controller] balance_gain %.200s is %dx%d, the %s needs nu x nx = %dx%d",
                     a->config, f.gain, rows, cols, t.name, t.nu, t.nx);
            memcpy(c->K_safe, K, sizeof(double) * (size_t)(rows * cols));
            a->has_balance_file = 1;
        }
    }
    snprintf(a->plant, sizeof a->plant, "%s", t.name);
    a->loop.est.dt = c->dt;
    if (!isnan(vfilt)) a->loop.est.velocity_filter_hz = vfilt;
    if (arm_tach) a->loop.est.ch[0].vel = FWI_EST_VEL_TACH;
    if (has_rig_id) c->rig_id = (int32_t)rig_id;
    c->heartbeat_timeout_us = has_hb ? (uint32_t)(hb_ms * 1000) : (a->config && c->heartbeat_timeout_us
                                       ? c->heartbeat_timeout_us : FWI_CTRL_DEFAULT_HEARTBEAT_TIMEOUT_US);
    c->state_decimation = (uint32_t)decimation;
    c->report_repeat_us = has_repeat ? (uint32_t)(repeat_ms * 1000) : FWI_CTRL_DEFAULT_REPORT_REPEAT_US;
    a->priority = (int)prio;

    if (homing && strcmp(homing, "teleport") && strcmp(homing, "physical"))
        FAIL("--homing needs teleport or physical, got '%s'", homing);
    a->loop.teleport = sim && homing && !strcmp(homing, "teleport");
    if (sim && !a->loop.teleport && c->home.kind == FWI_HOME_NONE)
        FAIL("--homing physical: no physical homing for the %s (Qube plants only): use --homing teleport", t.name);
    if (!sim && homing && !strcmp(homing, "teleport"))
        FAIL("--homing teleport: only sim: devices can teleport; %s homes physically", a->device);
    if (start && strcmp(start, "upright") && strcmp(start, "hanging"))
        FAIL("--start needs upright or hanging, got '%s'", start);
    if (start && !sim) FAIL("--start is for sim: devices (a real plant starts where it is)");
    /* a simulated plant homed physically starts where a real one does: the Furuta hanging */
    a->dev.sim_start = start ? start : (sim && !a->loop.teleport && !strcmp(t.name, "furuta")) ? "hanging" : "upright";
    if (realtime && !sim) FAIL("--realtime is for sim: devices (real devices always run in real time)");
    a->loop.realtime = realtime;
    a->loop.duration_s = duration;
    a->dev.dt = c->dt;
    /* the device clamps every command to what the controller may output: the episode's limits,
       or the swing-up's own (larger) one */
    const double swing = !a->loop.teleport && c->home.kind == FWI_HOME_SWINGUP ? c->home.swing_u_max : 0;
    a->dev.u_min = fmin(c->u_min[0], -swing);
    a->dev.u_max = fmax(c->u_max[0], swing);
    a->dev.n_enc = t.nx / 2;
    a->dev.seed = seed;
    if (a->key_file) {
        char why[RIG_ARGS_ERR_CAP - 16];
        if (config_key_read(a->key_file, c->key, &c->key_len, why, sizeof why) != 0)
            FAIL("--key-file %s", why);
        c->auth_required = 1;
        if (getrandom(c->nonce_seed, sizeof c->nonce_seed, 0) != (ssize_t)sizeof c->nonce_seed)
            FAIL("getrandom: no nonce seed for the signed session");
    }
    return 0;
#undef FAIL
}
