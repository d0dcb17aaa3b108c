/* fwi_ctrl — the configuration and the content checks of requests (fwi_ctrl.h). */
#include "fwi_ctrl.h"

#include <math.h>
#include <string.h>

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++) if (!isfinite(v[i])) return 0;
    return 1;
}

void fwi_ctrl_config_default(fwi_ctrl_config *c)
{
    memset(c, 0, sizeof *c);
    c->rig_id = 1;
    c->dt = FWI_CTRL_DEFAULT_DT;
    c->n_x = 4;
    c->n_u = 1;
    for (int i = 0; i < c->n_x; i++) c->Q[i * c->n_x + i] = 1.0;
    for (int i = 0; i < FWI_MAX_NX; i++) {
        c->x_min[i] = -INFINITY;
        c->x_max[i] = INFINITY;
        c->homing_tol[i] = FWI_CTRL_DEFAULT_HOMING_TOL;
    }
    for (int i = 0; i < c->n_u; i++) c->R[i * c->n_u + i] = 1.0;
    for (int i = 0; i < FWI_MAX_NU; i++) {
        c->u_min[i] = -FWI_CTRL_DEFAULT_U_LIMIT;
        c->u_max[i] = FWI_CTRL_DEFAULT_U_LIMIT;
    }
    c->k_abs_max = FWI_CTRL_DEFAULT_K_ABS_MAX;
    c->horizon_max = FWI_CTRL_DEFAULT_HORIZON_MAX;
    c->heartbeat_timeout_us = FWI_CTRL_DEFAULT_HEARTBEAT_TIMEOUT_US;
    c->has_safe = 0;
    c->homing_settle_ticks = FWI_CTRL_DEFAULT_HOMING_SETTLE_TICKS;
    c->homing_timeout_us = FWI_CTRL_DEFAULT_HOMING_TIMEOUT_US;
    fwi_home_config_default(&c->home);
    c->auth_required = 0;
    c->key_len = 0;
    c->state_decimation = 1;
    c->status_period_us = FWI_CTRL_DEFAULT_STATUS_PERIOD_US;
    c->report_repeat_us = FWI_CTRL_DEFAULT_REPORT_REPEAT_US;
    c->seq_floor = 0;
}

#define BAD(name) do { if (what) *what = (name); return FWI_E_ARG; } while (0)

int fwi_ctrl_config_validate(const fwi_ctrl_config *c, const char **what)
{
    if (!c) BAD("config");
    if (c->rig_id < 0) BAD("rig_id");
    if (!(c->dt > 0.0) || !isfinite(c->dt)) BAD("dt");
    if (c->n_x < 1 || c->n_x > FWI_MAX_NX) BAD("n_x");
    if (c->n_u < 1 || c->n_u > FWI_MAX_NU) BAD("n_u");
    const int nx = c->n_x, nu = c->n_u;
    for (int i = 0; i < nx * nx; i++) if (!isfinite(c->Q[i])) BAD("Q");
    for (int i = 0; i < nx; i++) if (c->Q[i * nx + i] < 0.0) BAD("Q");
    for (int i = 0; i < nu * nu; i++) if (!isfinite(c->R[i])) BAD("R");
    for (int i = 0; i < nu; i++) if (c->R[i * nu + i] < 0.0) BAD("R");
    for (int i = 0; i < nu; i++) {
        if (!isfinite(c->u_min[i]) || !isfinite(c->u_max[i])) BAD("u_min/u_max");
        if (!(c->u_min[i] < c->u_max[i])) BAD("u_min/u_max");
    }
    for (int i = 0; i < nx; i++) {
        if (isnan(c->x_min[i]) || isnan(c->x_max[i]) || !(c->x_min[i] < c->x_max[i]))
            BAD("x_min/x_max");
        if (!isfinite(c->homing_tol[i]) || c->homing_tol[i] < 0.0) BAD("homing_tol");
    }
    if (!(c->k_abs_max > 0.0) || !isfinite(c->k_abs_max)) BAD("k_abs_max");
    if (c->horizon_max < 1) BAD("horizon_max");
    if (c->has_safe != 0 && c->has_safe != 1) BAD("has_safe");
    if (c->has_safe)
        for (int i = 0; i < nu * nx; i++) if (!isfinite(c->K_safe[i])) BAD("K_safe");
    if (c->homing_settle_ticks < 1) BAD("homing_settle_ticks");
    if (c->homing_timeout_us == 0) BAD("homing_timeout_us");
    if (fwi_home_config_validate(&c->home, nx, nu, c->has_safe, what) != FWI_OK) return FWI_E_ARG;
    if (c->auth_required != 0 && c->auth_required != 1) BAD("auth_required");
    if (c->key_len > FWI_HMAC_KEY_MAX || (c->auth_required && c->key_len == 0)) BAD("key_len");
    if (c->seq_floor < 0) BAD("seq_floor");
    return FWI_OK;
}

/* An unused entry must be +0.0 bit for bit: -0.0 and NaN are not zero (PROTOCOL.md §2). */
static int plus_zero(double v) { return v == 0.0 && !signbit(v); }

int fwi_gains_check(const fwi_ctrl_config *cfg, const gtmsg_gains_t *g)
{
    const int nx = cfg->n_x, nu = cfg->n_u;
    if (g->n_x != nx || g->n_u != nu) return FWI_REASON_DIMENSION;
    for (int i = 0; i < FWI_MAX_NU; i++)
        for (int j = 0; j < FWI_MAX_NX; j++)
            if ((i >= nu || j >= nx) && !plus_zero(g->K[i][j])) return FWI_REASON_DIMENSION;
    for (int j = nx; j < FWI_MAX_NX; j++) if (!plus_zero(g->x0[j])) return FWI_REASON_DIMENSION;
    for (int i = 0; i < nu; i++) if (!all_finite(g->K[i], nx)) return FWI_REASON_NOT_FINITE;
    if (!all_finite(g->x0, nx) || isnan(g->cost_budget)) return FWI_REASON_NOT_FINITE;
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nx; j++)
            if (fabs(g->K[i][j]) > cfg->k_abs_max) return FWI_REASON_GAIN_BOUND;
    for (int i = 0; i < nx; i++)
        if (!(g->x0[i] >= cfg->x_min[i] && g->x0[i] <= cfg->x_max[i])) return FWI_REASON_X0_LIMIT;
    if (g->horizon < 1 || g->horizon > cfg->horizon_max) return FWI_REASON_HORIZON;
    return FWI_REASON_NONE;
}


int fwi_cost_budget_passed(double budget, double J)
{
    return budget > 0.0 && budget < INFINITY && J > budget;
}

static int any_nonzero(const double *v, int from, int to)
{
    for (int i = from; i < to; i++) if (!plus_zero(v[i])) return 1;
    return 0;
}

static int excite_dimension(const fwi_ctrl_config *cfg, const gtmsg_excite_t *e)
{
    const int nx = cfg->n_x, nu = cfg->n_u;
    if (e->n_x != nx || e->n_u != nu) return 1;
    for (int i = 0; i < FWI_MAX_NU; i++) {
        const int row_used = e->has_gain && i < nu;
        if (any_nonzero(e->K[i], row_used ? nx : 0, FWI_MAX_NX)) return 1;
    }
    return any_nonzero(e->x0, nx, FWI_MAX_NX) || any_nonzero(e->x_limit, nx, FWI_MAX_NX) ||
           any_nonzero(e->amplitude, nu, FWI_MAX_NU);
}

static int excite_signal_ok(const fwi_ctrl_config *cfg, const gtmsg_excite_t *e)
{
    switch (e->signal) {
    case FWI_EXCITE_WHITE:
    case FWI_EXCITE_PRBS: return e->hold_ticks >= 1;
    case FWI_EXCITE_MULTISINE:
        return e->n_sines >= 1 && e->n_sines <= FWI_EXCITE_MAX_SINES && e->f_min_hz > 0.0 &&
               isfinite(e->f_max_hz) && e->f_max_hz >= e->f_min_hz &&
               e->f_max_hz < 0.5 / cfg->dt;
    default: return 0;
    }
}

int fwi_excite_check(const fwi_ctrl_config *cfg, const gtmsg_excite_t *e)
{
    const int nx = cfg->n_x, nu = cfg->n_u;
    if (excite_dimension(cfg, e)) return FWI_REASON_DIMENSION;
    if (e->has_gain)
        for (int i = 0; i < nu; i++) if (!all_finite(e->K[i], nx)) return FWI_REASON_NOT_FINITE;
    if (!all_finite(e->x0, nx) || !all_finite(e->amplitude, nu)) return FWI_REASON_NOT_FINITE;
    for (int i = 0; i < nx; i++) if (isnan(e->x_limit[i])) return FWI_REASON_NOT_FINITE;
    if (e->has_gain)
        for (int i = 0; i < nu; i++)
            for (int j = 0; j < nx; j++)
                if (fabs(e->K[i][j]) > cfg->k_abs_max) return FWI_REASON_GAIN_BOUND;
    for (int i = 0; i < nx; i++) if (!(e->x_limit[i] > 0.0)) return FWI_REASON_LIMITS;
    for (int i = 0; i < nx; i++)
        if (!(e->x0[i] >= cfg->x_min[i] && e->x0[i] <= cfg->x_max[i]) ||
            !(fabs(e->x0[i]) <= e->x_limit[i]))
            return FWI_REASON_X0_LIMIT;
    if (e->duration < 1 || e->duration > cfg->horizon_max) return FWI_REASON_HORIZON;
    if (!excite_signal_ok(cfg, e)) return FWI_REASON_SIGNAL;
    for (int i = 0; i < nu; i++) {
        const double top = fmax(fabs(cfg->u_min[i]), fabs(cfg->u_max[i]));
        if (!(e->amplitude[i] >= 0.0) || e->amplitude[i] > top) return FWI_REASON_AMPLITUDE;
    }
    return FWI_REASON_NONE;
}

void fwi_excite_fill(gtmsg_excite_t *e, const fwi_ctrl_config *cfg)
{
    memset(e, 0, sizeof *e);
    e->rig_id = cfg->rig_id;
    e->n_x = cfg->n_x;
    e->n_u = cfg->n_u;
    e->signal = FWI_EXCITE_WHITE;
    e->seed = 1;
    e->hold_ticks = 1;
    e->n_sines = FWI_EXCITE_DEFAULT_SINES;
    e->f_min_hz = FWI_EXCITE_DEFAULT_F_MIN_HZ;
    e->f_max_hz = fmin(FWI_EXCITE_DEFAULT_F_MAX_HZ, 0.25 / cfg->dt);
    e->duration = 1;
    for (int i = 0; i < cfg->n_x; i++) e->x_limit[i] = INFINITY;
}
