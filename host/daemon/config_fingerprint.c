/* The config's fingerprint (contract in config.h): what a journal is bound to. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "config.h"
#include "gaintune/gt_hash.h"

/* ---- fingerprint -------------------------------------------------------------------------- */

typedef struct canon_buf { char *s; size_t cap, len; } canon_buf;

static void cat(canon_buf *b, uint64_t *h, const char *fmt, ...) {
    char tmp[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0) return;
    if ((size_t)n >= sizeof tmp) n = (int)sizeof tmp - 1;
    *h = gt_fnv1a64(*h, tmp, (size_t)n);
    if (b->s && b->len + (size_t)n + 1 < b->cap) {
        memcpy(b->s + b->len, tmp, (size_t)n);
        b->len += (size_t)n;
        b->s[b->len] = 0;
    }
}

static void cat_vec(canon_buf *b, uint64_t *h, const char *name, const double *v, int n) {
    cat(b, h, "%s=", name);
    for (int i = 0; i < n; ++i) cat(b, h, "%s%.17g", i ? "," : "", v[i]);
    cat(b, h, ";");
}

uint64_t config_fingerprint(const config *c, char *canon, size_t canoncap) {
    uint64_t h = GT_FNV1A64_BASIS;
    canon_buf b = {canon, canoncap, 0};
    if (canon && canoncap) canon[0] = 0;
    cat(&b, &h, "rig_id=%u;nx=%d;nu=%d;horizon=%d;", c->rig_id, c->nx, c->nu, c->horizon);
    cat_vec(&b, &h, "x0", c->x0, c->nx);
    cat_vec(&b, &h, "Q", c->Q, c->nx * c->nx);
    cat_vec(&b, &h, "R", c->R, c->nu * c->nu);
    cat_vec(&b, &h, "window", c->state_window, c->nx);
    const gt_tuner_settings *ts = &c->tuner;
    cat(&b, &h, "log=%s;model_samples=%d;method=%s;beta=%.17g;gamma=%.17g;seed=%llu;",
        c->sysid_log, ts->model_samples, gt_tuner_method_name(ts->method), ts->beta,
        ts->adapt.dda_gamma, (unsigned long long)ts->seed);
    if (!(ts->penalty > 0)) cat(&b, &h, "penalty=initial;");
    else cat(&b, &h, "penalty=%.17g;", ts->penalty);
    /* only when set, so the fingerprints of configs without it stay what they were */
    if (ts->penalty_floor > 0) cat(&b, &h, "penalty_floor=%.17g;", ts->penalty_floor);
    if (c->sysid_dt > 0) cat(&b, &h, "sysid_dt=%.17g;", c->sysid_dt);
    int lim = 0;
    for (int i = 0; i < c->nx; ++i) lim |= isfinite(c->task_x_limit[i]);
    for (int i = 0; i < c->nu; ++i) lim |= isfinite(c->task_u_limit[i]);
    if (lim) {
        cat_vec(&b, &h, "x_limit", c->task_x_limit, c->nx);
        cat_vec(&b, &h, "u_limit", c->task_u_limit, c->nu);
    }
    cat(&b, &h, "k_abs_max=%.17g;scale=%d;vd_every=%d;rembo_dim=%d;", ts->k_abs_max,
        ts->scale == GT_KDOMAIN_SCALE_EIGENVALUE, ts->adapt.vd_period, ts->rembo_dim);
    cat(&b, &h, "precheck=%d;threshold=%.17g;psamples=%d;", ts->precheck, ts->precheck_threshold,
        ts->precheck_samples);
    /* Every other named setting, when it differs from its default (so the text of a config that
     * sets none of them stays what it was). posterior_scale: bound by the journal's C record. */
    static const char *const above[] = {"model_samples", "method", "beta", "dda_gamma", "seed",
                                        "penalty", "penalty_floor", "k_abs_max", "scale",
                                        "vd_period", "rembo_dim", "precheck",
                                        "precheck_threshold", "precheck_samples",
                                        "posterior_scale"};
    gt_tuner_settings def;
    gt_tuner_settings_default(&def);
    for (int i = 0; gt_tuner_settings_name(i); ++i) {
        const char *name = gt_tuner_settings_name(i);
        int listed = 0;
        for (size_t k = 0; k < sizeof above / sizeof above[0]; ++k) listed |= !strcmp(above[k], name);
        char v[64], d[64];
        if (listed || gt_tuner_settings_get(ts, name, v, sizeof v) < 0 ||
            gt_tuner_settings_get(&def, name, d, sizeof d) < 0 || !strcmp(v, d))
            continue;
        cat(&b, &h, "%s=%s;", name, v);
    }
    return h;
}
