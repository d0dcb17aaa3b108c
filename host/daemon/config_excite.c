/* config_excite_check (config.h): the [sysid] keys of the excitation experiment gaintuned runs
 * on the rig. The rig checks the message again against its own limits (input range, dt for the
 * multisine band, state limits) and refuses it with a reason; these are the checks a config can
 * fail without knowing the rig. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "config.h"
#include "fwi_excite.h"
#include "io/csv.h"

int config_excite_read_gain(const config *c, double *K, char *err, size_t cap) {
    const char *f = c->excite_gain_file;
    memset(K, 0, sizeof(double) * GT_MAX_NX * GT_MAX_NU);
    if (!c->excite_has_gain) return 0;
    char at[CONFIG_STR_MAX + 16];
    snprintf(at, sizeof at, "%s:%d", c->path, c->excite_gain_line);
    int rows = 0, cols = 0;
    char e[GT_CSV_ERR_CAP];
    if (gt_csv_read_matrix(f, K, GT_MAX_NU, GT_MAX_NX, &rows, &cols, e, sizeof e)) {
        snprintf(err, cap, "%s: [sysid] gain: %s", at, e);
        return -1;
    }
    if (rows != c->nu || cols != c->nx) {
        snprintf(err, cap, "%s: [sysid] gain: %s is %d x %d, expected nu x nx = %d x %d (u = -K x)",
                 at, f, rows, cols, c->nu, c->nx);
        return -1;
    }
    for (int i = 0; i < rows * cols; ++i)
        if (fabs(K[i]) > c->tuner.k_abs_max) {
            snprintf(err, cap, "%s: [sysid] gain: %s: |K| = %g at row %d, column %d exceeds "
                     "[tuner] k_abs_max = %g", at, f, fabs(K[i]), i / cols + 1, i % cols + 1,
                     c->tuner.k_abs_max);
            return -1;
        }
    return 0;
}

#define DEF_EXPERIMENTS 5
#define DEF_EXCITE_TICKS 400
#define DEF_AMPLITUDE 1.0
#define DEF_EXCITE_SINES 8
#define DEF_F_MIN_HZ 0.2
#define DEF_F_MAX_HZ 10.0

void config_excite_default(config *c) {
    snprintf(c->excite_signal_name, sizeof c->excite_signal_name, "white");
    c->excite_signal = FWI_EXCITE_WHITE;
    for (int i = 0; i < GT_MAX_NU; ++i) c->excite_amplitude[i] = DEF_AMPLITUDE;
    c->excite_seed = 1;
    c->experiments = DEF_EXPERIMENTS;
    c->excite_ticks = DEF_EXCITE_TICKS;
    c->excite_hold = 1;
    c->excite_sines = DEF_EXCITE_SINES;
    c->excite_f_min_hz = DEF_F_MIN_HZ;
    c->excite_f_max_hz = DEF_F_MAX_HZ;
    for (int i = 0; i < GT_MAX_NX; ++i) c->excite_limit[i] = INFINITY; /* x0: zero, then [rig] x0 */
}

const char *config_excite_check(config *c, char *why, size_t cap) {
    const char *sig = c->excite_signal_name;
    if (!strcmp(sig, "white")) c->excite_signal = FWI_EXCITE_WHITE;
    else if (!strcmp(sig, "prbs")) c->excite_signal = FWI_EXCITE_PRBS;
    else if (!strcmp(sig, "multisine")) c->excite_signal = FWI_EXCITE_MULTISINE;
    else {
        snprintf(why, cap, "[sysid] signal = '%s' is not white, prbs or multisine", sig);
        return "signal";
    }
    int any = 0;
    for (int i = 0; i < c->nu; ++i) {
        if (!(c->excite_amplitude[i] >= 0)) {
            snprintf(why, cap, "[sysid] amplitude of input %d is %g: must be >= 0", i + 1,
                     c->excite_amplitude[i]);
            return "amplitude";
        }
        any |= c->excite_amplitude[i] > 0;
    }
    if (!any) {
        snprintf(why, cap, "[sysid] amplitude is 0 for every input: nothing would excite the plant");
        return "amplitude";
    }
#define NEED(cond, key, ...) do { if (!(cond)) { snprintf(why, cap, __VA_ARGS__); return key; } } while (0)
    NEED(c->experiments >= 1 && c->experiments <= 1000, "experiments",
         "[sysid] experiments must be in 1..1000");
    NEED(c->excite_ticks >= 2, "ticks", "[sysid] ticks must be >= 2 (excitation ticks per experiment)");
    NEED(c->excite_hold >= 1, "hold_ticks", "[sysid] hold_ticks must be >= 1");
    NEED(c->excite_sines >= 1 && c->excite_sines <= FWI_EXCITE_MAX_SINES, "sines",
         "[sysid] sines must be in 1..%d", FWI_EXCITE_MAX_SINES);
    NEED(c->excite_f_min_hz > 0, "f_min_hz", "[sysid] f_min_hz must be > 0");
    NEED(c->excite_f_max_hz >= c->excite_f_min_hz, "f_max_hz",
         "[sysid] f_max_hz = %g is below f_min_hz = %g", c->excite_f_max_hz, c->excite_f_min_hz);
    for (int i = 0; i < c->nx; ++i) {
        NEED(c->excite_limit[i] > 0, "x_limit", "[sysid] x_limit entries must be > 0 (state %d is "
             "%g)", i + 1, c->excite_limit[i]);
        NEED(fabs(c->excite_x0[i]) <= c->excite_limit[i], "x_limit", "[sysid] x0 (default: [rig] "
             "x0): state %d = %g is outside x_limit %g", i + 1, c->excite_x0[i],
             c->excite_limit[i]);
    }
#undef NEED
    /* the gain file is read when the session records (config_excite_read_gain): a config that
     * identifies from a given log does not need it to exist */
    c->excite_has_gain = c->excite_gain_file[0] && strcmp(c->excite_gain_file, "none");
    return NULL;
}
