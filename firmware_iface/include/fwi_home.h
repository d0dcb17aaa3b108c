/* fwi_home — physical homing: brings a real plant to an episode's initial state x0 and holds it
 * there between episodes. It runs inside fwi_ctrl (mode HOMING, and IDLE with a hold), on the
 * same code on every device: portable C99, no allocation, no OS calls.
 *
 * Kinds (fwi_home_config.kind):
 *   FWI_HOME_NONE     — no actuation: u = 0 until the plant is at x0 (put there by hand, or a
 *                       plant that rests there), then the episode starts.
 *   FWI_HOME_POSITION — the safe gain towards x0: u = sat(−K_safe (x − r)), r the reference
 *                       below (u = 0 without a safe gain). For plants without a swing-up (disk).
 *   FWI_HOME_SWINGUP  — a pendulum hanging down (Furuta): energy swing-up, catch, balance with
 *                       the safe gain, drive to x0, settle.
 *
 * Swing-up (Åström & Furuta 2000). With α = x[angle] (0 upright, wrapped or not) and
 * α̇ = x[rate], the pendulum's energy normalised by m g l (0 upright at rest, −2 hanging at rest):
 *     E = α̇² / (2 ω0²) + cos α − 1,        ω0 = sqrt(m g l / J) (J about the pivot)
 * and the law, with its own input limit swing_u_max (not the episode's u_min/u_max):
 *     u = clamp(swing_gain · (swing_energy − E) · s − arm_kp (θ − x0_θ) − arm_kd θ̇,  ±swing_u_max)
 *     s = sign(α̇ cos α), s = +1 at 0 (it kicks a pendulum at rest),  θ = x[arm], θ̇ = x[arm_rate]
 * (positive u must make α̈ cos α > 0: the convention of the balance gain's linearisation, where
 * positive input tips the upright pendulum towards positive α). swing_energy > 0 aims above
 * upright to make up for what the arm dissipates on the way; the arm term keeps the arm's
 * swing about x0 inside its limits. When |α| (wrapped to [−π, π)) ≤ catch_angle the homing
 * switches to balance:
 *     u = sat(−K_safe (x − r))  with the episode's input limits,
 * and returns to the swing-up (a fall, counted) when |α| > catch_angle + FWI_HOME_FALL_MARGIN.
 *
 * Reference r: r_i = x0_i, except entries with ramp_rate_i > 0, which start at the measured
 * x_i when balance (or position homing) begins and move to x0_i at ramp_rate_i per second of the
 * controller clock (the arm of a Furuta pendulum, caught wherever the swing-up left it). The
 * homing is done when r = x0 and |x_i − x0_i| ≤ homing_tol_i for homing_settle_ticks
 * consecutive ticks; not done within homing_timeout_us (from the ack) → HOMING_TIMEOUT. A
 * state entry leaving [x_min, x_max] while homing ends it with HOMING_FAILED (the candidate
 * gain has not run); an entry already outside when the homing begins (an arm a previous
 * episode left beyond its limit) is brought back, and checked from the tick it is inside again;
 * during a swing-up the pendulum angle's own limits do not apply (it is hanging).
 *
 * Hold (hold = 1): in IDLE after an episode whose homing completed, the plant is balanced (or
 * held in position) about that episode's x0 with the safe gain, r ramping from where the
 * episode left it; with a swing-up, a pendulum beyond catch_angle + FWI_HOME_FALL_MARGIN has
 * fallen: u = 0 until the next homing, which swings it up again. Without hold IDLE is u = 0.
 * With FWI_HOME_SWINGUP the SAFE mode's safe gain acts only while |α| ≤ catch_angle (else 0):
 * the balance gain on a hanging pendulum would only spin it.
 *
 * Counters (fwi_home_stats): swing-ups started, falls, homings completed, the duration of the
 * last completed homing and the peak |u| of the last homing.
 */
#ifndef FWI_HOME_H
#define FWI_HOME_H

#include <stdint.h>

#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum fwi_home_kind {
    FWI_HOME_NONE = 0,
    FWI_HOME_POSITION = 1,
    FWI_HOME_SWINGUP = 2
} fwi_home_kind;

/* Defaults of fwi_home_config_default(): a Qube Servo 2 pendulum (Lp = 0.129 m, J = mp Lp²/3
 * about the pivot: ω0 = sqrt(3 g / (2 Lp)) = 10.68 rad/s), state [θ, α, θ̇, α̇], input in V;
 * the swing-up values are the ones that swing the ODE Qube (sim/) up from hanging. */
#define FWI_HOME_DEFAULT_OMEGA0 10.68           /* rad/s */
#define FWI_HOME_DEFAULT_SWING_GAIN 50.0        /* V per unit of normalised energy */
#define FWI_HOME_DEFAULT_SWING_U_MAX 15.0       /* V: the Qube amplifier's range (at ±10 or ±12 V
                                                   the ODE Qube's swing stalls short of upright) */
#define FWI_HOME_DEFAULT_SWING_ENERGY 0.5       /* aim above upright: the arm's losses */
#define FWI_HOME_DEFAULT_ARM_KP 2.0             /* V/rad: arm centring during the swing-up */
#define FWI_HOME_DEFAULT_ARM_KD 0.0             /* V·s/rad */
#define FWI_HOME_DEFAULT_CATCH_ANGLE 0.3054326  /* 17.5° */
#define FWI_HOME_FALL_MARGIN 0.0872665          /* 5°: hysteresis between catch and fall */

typedef struct fwi_home_config {
    int kind;                        /* fwi_home_kind */
    int hold;                        /* 1: hold about the last x0 between episodes */
    int angle, rate;                 /* swing-up: state indices of the pendulum angle and rate */
    int arm, arm_rate;               /* swing-up: state indices of the arm angle and rate */
    double arm_kp, arm_kd;           /* swing-up: arm centring, input per rad and per rad/s, >= 0 */
    double omega0;                   /* swing-up: rad/s, > 0 (the energy scale above) */
    double swing_gain;               /* swing-up: input per unit of normalised energy, > 0 */
    double swing_u_max;              /* swing-up: |u| bound, > 0 (may exceed the episode's) */
    double swing_energy;             /* swing-up: the energy aimed at, E_up, in [0, 1] (0 =
                                        upright at rest; above 0 makes up for losses) */
    double catch_angle;              /* swing-up: rad, in (0, π/2) */
    double ramp_rate[FWI_MAX_NX];    /* per state: >= 0, 0 = r_i = x0_i at once */
} fwi_home_config;

/* Kind POSITION, no hold, angle 1, rate 3, arm 0, arm_rate 2, the FWI_HOME_DEFAULT_* swing-up,
 * no ramps. */
void fwi_home_config_default(fwi_home_config *h);
/* FWI_OK, or FWI_E_ARG with *what (if non-NULL) naming the field ("home.kind", ...), for a
 * plant of n_x states and n_u inputs: kind one of the three; hold 0 or 1; a swing-up needs
 * n_u == 1, a safe gain (has_safe), angle, rate, arm, arm_rate distinct in 0..n_x-1, finite
 * arm_kp, arm_kd >= 0, omega0, swing_gain, swing_u_max > 0, swing_energy in [0, 1] and
 * catch_angle in (0, π/2); a hold needs a safe gain and a kind other than NONE; ramp_rate_i
 * finite and >= 0. */
FWI_NODISCARD int fwi_home_config_validate(const fwi_home_config *h, int n_x, int n_u,
                                           int has_safe, const char **what);

typedef struct fwi_home_stats {
    uint32_t n_swingups;        /* swing-ups started (a homing from hanging, or after a fall) */
    uint32_t n_falls;           /* balance lost (homing or hold) */
    uint32_t n_homed;           /* homings completed */
    uint64_t last_homing_us;    /* controller time from the ack to the last completed homing */
    double last_peak_u;         /* max |u_i| applied during the last homing */
} fwi_home_stats;

/* Homing phases (fwi_home.phase). */
enum { FWI_HOME_PHASE_SWING = 0, FWI_HOME_PHASE_BALANCE = 1 };

/* The homing state, inside fwi_ctrl. Private: read it through fwi_ctrl_home_stats. */
typedef struct fwi_home {
    int phase;
    double ref[FWI_MAX_NX];     /* reference r */
    double target[FWI_MAX_NX];  /* where r goes: x0 */
    uint32_t settle;
    uint64_t start_us, last_us;
    int holding;                /* IDLE: 1 while the hold acts */
    int have_home;              /* the last homing completed: target is the hold state */
    uint32_t inside;            /* bit i: x_i has been inside its limits since the homing began */
    fwi_home_stats stats;
} fwi_home;

struct fwi_ctrl_config;

/* Outcome of one homing tick. */
#define FWI_HOME_BUSY (-1)      /* still homing */
#define FWI_HOME_DONE 0         /* at x0: this tick is the episode's tick 0 */
/* (otherwise a positive fwi_reason: HOMING_TIMEOUT, HOMING_FAILED) */

/* Starts homing to x0 (n_x entries of cfg) at now_us; x is the current measurement. */
void fwi_home_begin(fwi_home *h, const struct fwi_ctrl_config *cfg, const double *x0,
                    const double *x, uint64_t now_us);
/* One homing tick with the finite measurement x: writes u (n_u entries) and returns
 * FWI_HOME_BUSY, FWI_HOME_DONE (u untouched: the episode computes it) or a reason. */
int fwi_home_step(fwi_home *h, const struct fwi_ctrl_config *cfg, const double *x,
                  uint64_t now_us, double *u);
/* The episode that followed the homing ended at now_us with measurement x: the hold (if
 * configured and the homing had completed) starts from x. */
void fwi_home_episode_end(fwi_home *h, const struct fwi_ctrl_config *cfg, const double *x,
                          uint64_t now_us);
/* IDLE tick: u = the hold's output, or 0 (u has n_u entries, always written). */
void fwi_home_idle(fwi_home *h, const struct fwi_ctrl_config *cfg, const double *x,
                   uint64_t now_us, double *u);
/* Ends a hold (the controller went to SAFE). */
void fwi_home_release(fwi_home *h);
/* SAFE: 1 when the safe gain may act on x (always, except a swing-up plant not upright). */
int fwi_home_safe_may_act(const struct fwi_ctrl_config *cfg, const double *x);
/* The pendulum's normalised energy E of the header comment. */
double fwi_home_energy(const fwi_home_config *h, const double *x);

#ifdef __cplusplus
}
#endif
#endif
