/* fwi_est — the rig's state estimator: encoder counts (and the Qube's tachometer) → the measured
 * state the controller and the plant model use. The same code runs on the MCU and in the
 * simulated rig.
 *
 * State layout for n_ch encoder channels: x = [angle_0 .. angle_{n_ch-1}, rate_0 .. rate_{n_ch-1}]
 * (rad, rad/s). For the Qube plants: disk n_ch = 1, x = [θ, θ̇]; Furuta n_ch = 2,
 * x = [θ, α, θ̇, α̇].
 *
 * Angles (per channel c, r = 2π / counts_per_rev):
 *   d = counts − zero_counts (24-bit two's complement difference, so encoder roll-over is harmless);
 *   wrap = 0: angle = sign · d · r (multi-turn);
 *   wrap = 1: d is first reduced to [−cpr/2, cpr/2) in integers, so angle ∈ [−π, π).
 * Qube conventions (fwi_est_settings_qube): the state is the model's — θ > 0 the way positive
 * motor voltage turns the arm, α = 0 upright. As Quanser's own example, the arm angle is the
 * negated encoder-0 count (sign −1, zero 0: θ = 0 where the counts were reset) and the pendulum
 * counts are reset hanging down (encoder 1, sign +1, zero_counts = cpr/2 = 1024, wrapped):
 * α = ((c − 1024) mod 2048 in [−1024, 1024)) · r. Whether the signs hold on a given unit must be
 * checked on hardware (positive volts must give a positive θ̇ estimate); they are settings.
 *
 * Rates:
 *   FWI_EST_VEL_DIFF: backward difference of the counts over dt, low-passed:
 *     v_k = v_{k−1} + a (sign · Δcounts · r / dt − v_{k−1}),  a = 1 − exp(−2π f_c dt)
 *     (f_c = velocity_filter_hz; 0 → a = 1, the raw difference);
 *   FWI_EST_VEL_TACH (channel 0 only, the Qube's tachometer is on encoder 0):
 *     w = sign · tach_sign · tach_counts_per_s · r, low-passed the same way with tach_filter_hz
 *     (0 = used as read). tach_sign = +1: positive tachometer speed (fwi_qube's direction bit
 *     clear) is encoder-0 counts increasing.
 * fwi_est_reset anchors the counts and sets the rate estimates (e.g. the known initial state);
 * each fwi_est_update then consumes one tick's readings.
 *
 * Ownership: the caller owns fwi_est (sizeof ≈ 0.3 kB); no allocation, no hidden state,
 * reentrant per object. Portable C99.
 */
#ifndef FWI_EST_H
#define FWI_EST_H

#include <stdint.h>

#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FWI_EST_MAX_CH 4                 /* encoder channels; the state has 2 · n_ch entries */
#define FWI_EST_DEFAULT_VELOCITY_FILTER_HZ 20.0
#define FWI_EST_QUBE_COUNTS_PER_REV 2048

typedef enum fwi_est_vel {
    FWI_EST_VEL_DIFF = 0,  /* filtered difference of the counts */
    FWI_EST_VEL_TACH = 1   /* tachometer (channel 0 only) */
} fwi_est_vel;

typedef struct fwi_est_channel {
    int sign;              /* +1 or −1 */
    int32_t zero_counts;   /* count value at angle 0 */
    int wrap;              /* 1: angle in [−π, π); 0: multi-turn */
    int vel;               /* fwi_est_vel */
} fwi_est_channel;

typedef struct fwi_est_settings {
    int n_ch;                  /* 1..FWI_EST_MAX_CH */
    int32_t counts_per_rev;    /* > 0, even when a channel wraps */
    double dt;                 /* s, the tick period (> 0) */
    double velocity_filter_hz; /* >= 0; 0 = raw difference */
    double tach_filter_hz;     /* >= 0; 0 = the tachometer as read */
    int tach_sign;             /* +1 or −1 */
    fwi_est_channel ch[FWI_EST_MAX_CH];
} fwi_est_settings;

typedef struct fwi_est {
    fwi_est_settings s;
    double rad_per_count;
    double a_vel, a_tach;      /* filter gains */
    int32_t last[FWI_EST_MAX_CH];
    double v[FWI_EST_MAX_CH];
    int anchored;
} fwi_est;

/* Qube settings: n_ch 1 (disk: arm/disk on encoder 0) or 2 (Furuta: + pendulum on encoder 1),
 * the conventions of the header comment, 2048 counts/rev, velocity filter 20 Hz on the
 * difference for every channel, tachometer unused (tach_filter_hz 0, tach_sign +1). */
void fwi_est_settings_qube(fwi_est_settings *s, int n_ch, double dt);
/* FWI_OK, or FWI_E_ARG with *what (if non-NULL) naming the offending field. */
FWI_NODISCARD int fwi_est_settings_validate(const fwi_est_settings *s, const char **what);

/* Validates and copies s; the estimator starts unanchored (the first update anchors it with
 * zero rates). FWI_E_ARG on invalid settings (e untouched). */
FWI_NODISCARD int fwi_est_init(fwi_est *e, const fwi_est_settings *s);
/* Anchors at counts (n_ch entries) with rate estimates v0 (n_ch entries, rad/s; NULL = 0). */
void fwi_est_reset(fwi_est *e, const int32_t *counts, const double *v0);
/* One tick: counts (n_ch entries), the tachometer speed of encoder 0 in counts/s (e.g.
 * fwi_qube_tach_counts_per_s; ignored unless a channel uses it) → x (2 · n_ch entries).
 * An unanchored estimator anchors here with zero rates. Non-finite rates cannot arise
 * (integer counts, finite settings); a non-finite tach input is read as 0. */
void fwi_est_update(fwi_est *e, const int32_t *counts, double tach_counts_per_s, double *x);
/* The angle of channel c for counts (the update's angle formula, no state). */
double fwi_est_angle(const fwi_est_settings *s, int c, int32_t counts);
/* The counts a device following the settings reads at angle (rad) on channel c: zero_counts +
 * sign · round(angle / r) (ties to even), in 24-bit two's complement (for a simulated
 * encoder; the inverse of fwi_est_angle within half a count, and exact on wrapped channels
 * only up to whole turns). */
int32_t fwi_est_counts(const fwi_est_settings *s, int c, double angle);

#ifdef __cplusplus
}
#endif
#endif
