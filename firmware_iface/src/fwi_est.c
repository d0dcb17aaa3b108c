/* fwi_est — see fwi_est.h for the conventions and formulas. */
#include "fwi_est.h"

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

void fwi_est_settings_qube(fwi_est_settings *s, int n_ch, double dt)
{
    memset(s, 0, sizeof *s);
    s->n_ch = n_ch;
    s->counts_per_rev = FWI_EST_QUBE_COUNTS_PER_REV;
    s->dt = dt;
    s->velocity_filter_hz = FWI_EST_DEFAULT_VELOCITY_FILTER_HZ;
    s->tach_filter_hz = 0.0;
    s->tach_sign = 1;
    for (int c = 0; c < FWI_EST_MAX_CH; c++) {
        s->ch[c].sign = 1;
        s->ch[c].vel = FWI_EST_VEL_DIFF;
    }
    s->ch[0].sign = -1; /* arm: θ = −counts · r */
    s->ch[1].zero_counts = FWI_EST_QUBE_COUNTS_PER_REV / 2; /* pendulum reset hanging down */
    s->ch[1].wrap = 1;
}

#define BAD(name) do { if (what) *what = (name); return FWI_E_ARG; } while (0)

int fwi_est_settings_validate(const fwi_est_settings *s, const char **what)
{
    if (!s) BAD("settings");
    if (s->n_ch < 1 || s->n_ch > FWI_EST_MAX_CH) BAD("n_ch");
    if (s->counts_per_rev < 2 || (s->counts_per_rev & 1)) BAD("counts_per_rev");
    if (!(s->dt > 0.0) || !isfinite(s->dt)) BAD("dt");
    if (!(s->velocity_filter_hz >= 0.0) || !isfinite(s->velocity_filter_hz))
        BAD("velocity_filter_hz");
    if (!(s->tach_filter_hz >= 0.0) || !isfinite(s->tach_filter_hz)) BAD("tach_filter_hz");
    if (s->tach_sign != 1 && s->tach_sign != -1) BAD("tach_sign");
    for (int c = 0; c < s->n_ch; c++) {
        const fwi_est_channel *h = &s->ch[c];
        if (h->sign != 1 && h->sign != -1) BAD("ch.sign");
        if (h->wrap != 0 && h->wrap != 1) BAD("ch.wrap");
        if (h->vel != FWI_EST_VEL_DIFF && !(h->vel == FWI_EST_VEL_TACH && c == 0)) BAD("ch.vel");
    }
    return FWI_OK;
}

/* exp(−y) for y >= 0 without libm's exp, whose errno wrapper pulls newlib's reentrancy data
 * into the MCU image: exp(−y/2^m) by its Taylor series (|y/2^m| <= 1/8, 14 terms), squared m
 * times. Relative error < 1e-13 for y <= 40; below e^−40 the gain is 1 to double precision. */
static double exp_neg(double y)
{
    if (y > 40.0) return 0.0;
    int m = 0;
    while (y > 0.125) { y *= 0.5; m++; }
    double term = 1.0, sum = 1.0;
    for (int k = 1; k <= 14; k++) { term *= -y / k; sum += term; }
    while (m--) sum *= sum;
    return sum;
}

static double lowpass_gain(double hz, double dt)
{
    return hz > 0.0 ? 1.0 - exp_neg(TWO_PI * hz * dt) : 1.0;
}

int fwi_est_init(fwi_est *e, const fwi_est_settings *s)
{
    if (!e || fwi_est_settings_validate(s, NULL) != FWI_OK) return FWI_E_ARG;
    memset(e, 0, sizeof *e);
    e->s = *s;
    e->rad_per_count = TWO_PI / (double)s->counts_per_rev;
    e->a_vel = lowpass_gain(s->velocity_filter_hz, s->dt);
    e->a_tach = lowpass_gain(s->tach_filter_hz, s->dt);
    return FWI_OK;
}

/* a − b in 24-bit two's complement (the Qube's counters roll over at ±2^23). */
static int32_t diff24(int32_t a, int32_t b)
{
    const uint32_t u = ((uint32_t)a - (uint32_t)b) & 0xFFFFFFu;
    return u >= 0x800000u ? (int32_t)u - 0x1000000 : (int32_t)u;
}

double fwi_est_angle(const fwi_est_settings *s, int c, int32_t counts)
{
    const fwi_est_channel *h = &s->ch[c];
    int32_t d = diff24(counts, h->zero_counts);
    if (h->wrap) {
        const int32_t n = s->counts_per_rev, half = n / 2;
        d %= n;                       /* C99: the sign of the dividend */
        if (d < -half) d += n;
        if (d >= half) d -= n;
    }
    return (double)(h->sign * d) * (TWO_PI / (double)s->counts_per_rev);
}

int32_t fwi_est_counts(const fwi_est_settings *s, int c, double angle)
{
    const fwi_est_channel *h = &s->ch[c];
    const double n = nearbyint(angle / (TWO_PI / (double)s->counts_per_rev));
    /* keep the count in 24 bits before the conversion (a simulated encoder rolls over too) */
    const double m = fmod(n, 16777216.0);
    const int32_t k = (int32_t)m;
    const uint32_t u = ((uint32_t)h->zero_counts + (uint32_t)(h->sign * k)) & 0xFFFFFFu;
    return u >= 0x800000u ? (int32_t)u - 0x1000000 : (int32_t)u;
}

void fwi_est_reset(fwi_est *e, const int32_t *counts, const double *v0)
{
    for (int c = 0; c < e->s.n_ch; c++) {
        e->last[c] = counts[c];
        e->v[c] = v0 ? v0[c] : 0.0;
    }
    e->anchored = 1;
}

void fwi_est_update(fwi_est *e, const int32_t *counts, double tach_counts_per_s, double *x)
{
    const int n = e->s.n_ch;
    if (!e->anchored) fwi_est_reset(e, counts, NULL);
    if (!isfinite(tach_counts_per_s)) tach_counts_per_s = 0.0;
    for (int c = 0; c < n; c++) {
        const fwi_est_channel *h = &e->s.ch[c];
        double raw, a;
        if (h->vel == FWI_EST_VEL_TACH) {
            raw = (double)(h->sign * e->s.tach_sign) * tach_counts_per_s * e->rad_per_count;
            a = e->a_tach;
        } else {
            raw = (double)(h->sign * diff24(counts[c], e->last[c])) * e->rad_per_count / e->s.dt;
            a = e->a_vel;
        }
        e->v[c] += a * (raw - e->v[c]);
        e->last[c] = counts[c];
        x[c] = fwi_est_angle(&e->s, c, counts[c]);
        x[n + c] = e->v[c];
    }
}
