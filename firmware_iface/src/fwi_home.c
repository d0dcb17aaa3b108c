/* fwi_home — see fwi_home.h for the laws, phases and counters. */
#include "fwi_home.h"

#include <math.h>
#include <string.h>

#include "fwi_ctrl.h"

#define PI 3.14159265358979323846

void fwi_home_config_default(fwi_home_config *h)
{
    memset(h, 0, sizeof *h);
    h->kind = FWI_HOME_POSITION;
    h->hold = 0;
    h->angle = 1;
    h->rate = 3;
    h->arm = 0;
    h->arm_rate = 2;
    h->arm_kp = FWI_HOME_DEFAULT_ARM_KP;
    h->arm_kd = FWI_HOME_DEFAULT_ARM_KD;
    h->omega0 = FWI_HOME_DEFAULT_OMEGA0;
    h->swing_gain = FWI_HOME_DEFAULT_SWING_GAIN;
    h->swing_u_max = FWI_HOME_DEFAULT_SWING_U_MAX;
    h->swing_energy = FWI_HOME_DEFAULT_SWING_ENERGY;
    h->catch_angle = FWI_HOME_DEFAULT_CATCH_ANGLE;
}

static int positive(double v) { return v > 0.0 && isfinite(v); }

#define BAD(name) do { if (what) *what = (name); return FWI_E_ARG; } while (0)

int fwi_home_config_validate(const fwi_home_config *h, int n_x, int n_u, int has_safe,
                             const char **what)
{
    if (!h) BAD("home");
    if (h->kind != FWI_HOME_NONE && h->kind != FWI_HOME_POSITION && h->kind != FWI_HOME_SWINGUP)
        BAD("home.kind");
    if (h->hold != 0 && h->hold != 1) BAD("home.hold");
    if (h->hold && (!has_safe || h->kind == FWI_HOME_NONE)) BAD("home.hold");
    if (h->kind == FWI_HOME_SWINGUP) {
        if (!has_safe) BAD("home.kind");
        if (n_u != 1) BAD("home.kind");
        if (h->angle < 0 || h->angle >= n_x) BAD("home.angle");
        if (h->rate < 0 || h->rate >= n_x || h->rate == h->angle) BAD("home.rate");
        if (h->arm < 0 || h->arm >= n_x || h->arm == h->angle || h->arm == h->rate) BAD("home.arm");
        if (h->arm_rate < 0 || h->arm_rate >= n_x || h->arm_rate == h->angle ||
            h->arm_rate == h->rate || h->arm_rate == h->arm)
            BAD("home.arm_rate");
        if (!isfinite(h->arm_kp) || h->arm_kp < 0.0) BAD("home.arm_kp");
        if (!isfinite(h->arm_kd) || h->arm_kd < 0.0) BAD("home.arm_kd");
        if (!positive(h->omega0)) BAD("home.omega0");
        if (!positive(h->swing_gain)) BAD("home.swing_gain");
        if (!positive(h->swing_u_max)) BAD("home.swing_u_max");
        if (!isfinite(h->swing_energy) || h->swing_energy < 0.0 || h->swing_energy > 1.0)
            BAD("home.swing_energy");
        if (!positive(h->catch_angle) || !(h->catch_angle < 0.5 * PI)) BAD("home.catch_angle");
    }
    for (int i = 0; i < n_x && i < FWI_MAX_NX; i++)
        if (!isfinite(h->ramp_rate[i]) || h->ramp_rate[i] < 0.0) BAD("home.ramp_rate");
    return FWI_OK;
}

/* a in [−π, π) */
static double wrap(double a)
{
    return a - 2.0 * PI * floor((a + PI) / (2.0 * PI));
}

static int swingup(const fwi_ctrl_config *c) { return c->home.kind == FWI_HOME_SWINGUP; }

/* |α| of a swing-up plant, wrapped. */
static double tilt(const fwi_ctrl_config *c, const double *x)
{
    return fabs(wrap(x[c->home.angle]));
}

/* x_i − r_i, the pendulum angle of a swing-up plant wrapped. */
static double err(const fwi_ctrl_config *c, const double *x, const double *r, int i)
{
    const double d = x[i] - r[i];
    return (swingup(c) && i == c->home.angle) ? wrap(d) : d;
}

double fwi_home_energy(const fwi_home_config *h, const double *x)
{
    const double w = x[h->rate] / h->omega0;
    return 0.5 * w * w + cos(x[h->angle]) - 1.0;
}

static double clamp(double u, double lo, double hi)
{
    if (u != u) return 0.0;
    return u < lo ? lo : (u > hi ? hi : u);
}

/* u = sat(−K_safe (x − r)) with the episode's limits; 0 without a safe gain. */
static void balance(const fwi_ctrl_config *c, const double *x, const double *r, double *u)
{
    for (int i = 0; i < c->n_u; i++) {
        double s = 0.0;
        if (c->has_safe)
            for (int j = 0; j < c->n_x; j++) s += c->K_safe[i * c->n_x + j] * err(c, x, r, j);
        u[i] = c->has_safe ? clamp(-s, c->u_min[i], c->u_max[i]) : 0.0;
    }
}

/* The energy law, and a centring loop on the arm towards x0 (an arm that runs into its
 * limits ends the homing). */
static void swing(const fwi_ctrl_config *c, const double *x, const double *x0, double *u)
{
    const fwi_home_config *h = &c->home;
    const double e = fwi_home_energy(h, x);
    const double p = x[h->rate] * cos(x[h->angle]);
    const double s = p < 0.0 ? -1.0 : 1.0;
    const double centre = -h->arm_kp * (x[h->arm] - x0[h->arm]) - h->arm_kd * x[h->arm_rate];
    const double pump = h->swing_gain * (h->swing_energy - e) * s;
    u[0] = clamp(pump + centre, -h->swing_u_max, h->swing_u_max);
}

/* r = x0, the ramped entries from x. */
static void ref_from(fwi_home *h, const fwi_ctrl_config *c, const double *x)
{
    for (int i = 0; i < c->n_x; i++) h->ref[i] = c->home.ramp_rate[i] > 0.0 ? x[i] : h->target[i];
}

static void ramp(fwi_home *h, const fwi_ctrl_config *c, uint64_t now_us)
{
    const double dt = now_us > h->last_us ? 1e-6 * (double)(now_us - h->last_us) : 0.0;
    h->last_us = now_us;
    for (int i = 0; i < c->n_x; i++) {
        const double step = c->home.ramp_rate[i] * dt, d = h->target[i] - h->ref[i];
        h->ref[i] = fabs(d) <= step ? h->target[i] : h->ref[i] + (d > 0.0 ? step : -step);
    }
}

static int ramp_done(const fwi_home *h, const fwi_ctrl_config *c)
{
    for (int i = 0; i < c->n_x; i++) if (h->ref[i] != h->target[i]) return 0;
    return 1;
}

static void peak(fwi_home *h, const fwi_ctrl_config *c, const double *u)
{
    for (int i = 0; i < c->n_u; i++)
        if (fabs(u[i]) > h->stats.last_peak_u) h->stats.last_peak_u = fabs(u[i]);
}

static void enter_balance(fwi_home *h, const fwi_ctrl_config *c, const double *x, uint64_t now)
{
    h->phase = FWI_HOME_PHASE_BALANCE;
    h->settle = 0;
    h->last_us = now;
    ref_from(h, c, x);
}

static void enter_swing(fwi_home *h)
{
    h->phase = FWI_HOME_PHASE_SWING;
    h->settle = 0;
    h->stats.n_swingups++;
}

void fwi_home_begin(fwi_home *h, const fwi_ctrl_config *c, const double *x0, const double *x,
                    uint64_t now_us)
{
    for (int i = 0; i < c->n_x; i++) h->target[i] = x0[i];
    h->start_us = now_us;
    h->holding = 0;
    h->have_home = 0;
    h->stats.last_peak_u = 0.0;
    h->inside = 0;
    enter_balance(h, c, x, now_us);
    if (swingup(c) && !(tilt(c, x) <= c->home.catch_angle)) enter_swing(h);
}

/* 0 when an entry that has been inside its limits since the homing began is outside now;
 * entries coming back inside are marked. */
static int in_homing_limits(fwi_home *h, const fwi_ctrl_config *c, const double *x)
{
    for (int i = 0; i < c->n_x; i++) {
        if (swingup(c) && i == c->home.angle) continue;
        const int in = x[i] >= c->x_min[i] && x[i] <= c->x_max[i];
        if (in) h->inside |= 1u << i;
        else if (h->inside & (1u << i)) return 0;
    }
    return 1;
}

int fwi_home_step(fwi_home *h, const fwi_ctrl_config *c, const double *x, uint64_t now_us,
                  double *u)
{
    const uint64_t elapsed = now_us >= h->start_us ? now_us - h->start_us : 0;
    if (!in_homing_limits(h, c, x)) return FWI_REASON_HOMING_FAILED;
    if (swingup(c)) {
        const double a = tilt(c, x);
        if (h->phase == FWI_HOME_PHASE_SWING && a <= c->home.catch_angle) {
            enter_balance(h, c, x, now_us);
        } else if (h->phase == FWI_HOME_PHASE_BALANCE &&
                   !(a <= c->home.catch_angle + FWI_HOME_FALL_MARGIN)) {
            h->stats.n_falls++;
            enter_swing(h);
        }
        if (h->phase == FWI_HOME_PHASE_SWING) {
            if (elapsed > c->homing_timeout_us) return FWI_REASON_HOMING_TIMEOUT;
            swing(c, x, h->target, u);
            peak(h, c, u);
            return FWI_HOME_BUSY;
        }
    }
    ramp(h, c, now_us);
    int at = ramp_done(h, c);
    for (int i = 0; i < c->n_x && at; i++)
        if (!(fabs(err(c, x, h->target, i)) <= c->homing_tol[i])) at = 0;
    h->settle = at ? h->settle + 1 : 0;
    if (h->settle >= c->homing_settle_ticks) {
        h->have_home = 1;
        h->stats.n_homed++;
        h->stats.last_homing_us = elapsed;
        return FWI_HOME_DONE;
    }
    if (elapsed > c->homing_timeout_us) return FWI_REASON_HOMING_TIMEOUT;
    if (c->home.kind == FWI_HOME_NONE) {
        for (int i = 0; i < c->n_u; i++) u[i] = 0.0;
    } else {
        balance(c, x, h->ref, u);
    }
    peak(h, c, u);
    return FWI_HOME_BUSY;
}

void fwi_home_episode_end(fwi_home *h, const fwi_ctrl_config *c, const double *x,
                          uint64_t now_us)
{
    h->holding = c->home.hold && h->have_home;
    if (!h->holding) return;
    int finite = 1;
    for (int i = 0; i < c->n_x; i++) if (!isfinite(x[i])) finite = 0;
    if (!finite) {
        h->holding = 0;
        return;
    }
    h->last_us = now_us;
    ref_from(h, c, x);
}

void fwi_home_idle(fwi_home *h, const fwi_ctrl_config *c, const double *x, uint64_t now_us,
                   double *u)
{
    for (int i = 0; i < c->n_u; i++) u[i] = 0.0;
    if (!h->holding) return;
    for (int i = 0; i < c->n_x; i++)
        if (!isfinite(x[i])) return;
    if (swingup(c) && !(tilt(c, x) <= c->home.catch_angle + FWI_HOME_FALL_MARGIN)) {
        h->holding = 0;
        h->have_home = 0;
        h->stats.n_falls++;
        return;
    }
    ramp(h, c, now_us);
    balance(c, x, h->ref, u);
}

void fwi_home_release(fwi_home *h) { h->holding = 0; }

int fwi_home_safe_may_act(const fwi_ctrl_config *c, const double *x)
{
    return !swingup(c) || tilt(c, x) <= c->home.catch_angle;
}
