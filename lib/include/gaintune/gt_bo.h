/* gaintune — Bayesian optimisation ask/tell with automatic domain selection.
 *
 * Minimises a cost J(θ) > 0. The GP (gt_gp.h) models log J (log_cost, default) over search
 * coordinates z ∈ R^d; the caller turns z into parameters θ ∈ R^D with gt_bo_to_param:
 *   identity (box methods, D = d):  θ = z
 *   affine   (e.g. the PCA domain):  θ = c + T z,   T is D×d row-major
 *   REMBO:   d = d_e, z = y ∈ [−√d_e, √d_e]^d_e,  θ = c + h ⊙ clip(A y, −1, 1)  (gt_domain.h)
 * Domain methods (the box is where the acquisition and θ* are optimised):
 *   VANILLA fixed box [lo, hi];  DDA grows the faces where θ* = argmin μ sits (gt_domain.h);
 *   growth when flat (flat_rel > 0, DDA boxes): when the last
 *   flat_window observations, all made since the previous such growth, have distinct costs
 *   (equal ones are a repeated penalty) within a factor 1 + flat_rel (max J ≤ min J +
 *   flat_rel·|min J|), every face moves out by flat_frac
 *   widths — the case DDA cannot handle, a cost that varies less inside the box than it is
 *   worth resolving, whatever the GP makes of it; the k-th growth when flat in a row (no
 *   observation lowering the best J by more than flat_rel·|best J| since the previous one)
 *   moves by f = flat_frac·flat_accel^(k−1) widths (flat_accel 1: always flat_frac); with
 *   flat_dim_norm 1 and d > 2 by ((1 + 2f)^(2/d) − 1)/2 widths instead, so that a growth
 *   multiplies the volume by (1 + 2f)² whatever d (as f does in 2-D); flat_gp 1 also grows
 *   after any observation made since the previous such growth (n > d: fewer points do not fix
 *   a slope in every direction) when the GP's band
 *   μ ± flat_gp_kappa·σ over the box (R_d points, corners for d <= 10, θ*) spans less than
 *   flat_rel (log(1 + flat_rel) on log J, flat_rel·|best J| on J), by flat_gp_frac instead of
 *   flat_frac (same acceleration and normalisation). The GP standardises its outputs, so on
 *   nearly equal costs its σ is small too: the test says the data so far are flat, not that
 *   unexplored parts of the box are;
 *   shrink on failures (shrink_fails > 0, DDA and VANILLA boxes; TuRBO's contraction): after
 *   shrink_fails consecutive failures — observations costing more than best J +
 *   shrink_rel·|best J| (the best before them), or told with gt_bo_observe_failed — every
 *   side contracts by shrink_frac about the incumbent (gt_domain_contract), never below
 *   shrink_min times its initial width; that observation's DDA and growth steps are skipped
 *   and the flatness window restarts. The GP keeps the observations outside the shrunk box;
 *   only the acquisition and θ* are restricted to it;
 *   VD doubles the volume every vd_period observations;  UBQ: quadratic prior mean centred on
 *   [lo, hi] (c = centre, w = half-width) and a fixed safety box c ± ubq_box_factor·w;
 *   REMBO: fixed box [−√d_e, √d_e]^d_e (lo/hi ignored), A drawn from the seed at create.
 * Clamp bounds (search coordinates, ±inf = none) cap every box; DDA/VD never grow past them.
 *
 * One iteration: z = suggest(); J = cost(to_param(z)); observe(z, J). observe() adds the point
 * (incremental Cholesky), refits hyperparameters on the schedule, then applies VD/DDA; suggest()
 * minimises the acquisition on the box from multi-starts (best observations + a randomly
 * shifted R_d quasi-random set, ranked by acquisition value, the best acq_starts refined by
 * gt_opt). Determinism: the state after k observations and every suggestion depend only on the
 * settings and the observation sequence (randomness: gt_rng_seed_stream(seed, 3k + i), i = 0..2);
 * suggest() changes no state, so a fresh object that re-observes a journal resumes exactly.
 *
 * Speed (bench speed; CPU ms per iteration): the GP factor grows by one O(n²) row per
 * observation; hyperparameters get a warm-started local refit (refit_evals L-BFGS evaluations
 * of the analytic log-evidence gradient) each observation and a multi-start refit every
 * refit_full_every; the acquisition is ranked on acq_candidates quasi-random points (value
 * only, O(n d + n²) each) and only the best acq_starts, the incumbent and θ* are refined.
 * Memory: gt_bo_create allocates once (the GP of gt_gp.h plus O(GT_MAX_STARTS·GT_MAX_DIM)
 * scratch, the observation store and the batch screening cache of acq_candidates ·
 * (GT_MAX_OBS + GT_MAX_PENDING) doubles: ≈ 3.0 MB at the defaults); nothing allocates after that.
 * Errors: every function returning gt_status leaves the object unchanged on failure and puts a
 * sentence naming the argument into gt_bo_message(). Not thread-safe.
 */
#ifndef GT_BO_H
#define GT_BO_H

#include <stdint.h>

#include "gaintune/gt_acq.h"
#include "gaintune/gt_capacity.h"
#include "gaintune/gt_gp.h"
#include "gaintune/gt_status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gt_bo_domain {
    GT_BO_VANILLA = 0, GT_BO_DDA = 1, GT_BO_VD = 2, GT_BO_UBQ = 3, GT_BO_REMBO = 4
} gt_bo_domain;
typedef enum gt_bo_map { GT_BO_MAP_IDENTITY = 0, GT_BO_MAP_AFFINE = 1 } gt_bo_map;
typedef enum gt_bo_ucb_schedule { GT_BO_UCB_CONSTANT = 0, GT_BO_UCB_SRINIVAS = 1 } gt_bo_ucb_schedule;

/* Defaults of the adaptation settings (gt_bo_adapt): the values gt_tuner runs, measured in
 * docs/RESULTS.md ("choices study", "Domain selection that follows the model's error"). */
#define GT_BO_DEFAULT_UCB_BETA 4.0       /* constant √β = 2 */
#define GT_BO_DEFAULT_REFIT_FULL_EVERY 10 /* full multi-start refit every 10th observation */
#define GT_BO_DEFAULT_DDA_GAMMA 1.0
#define GT_BO_DEFAULT_DDA_CAP 1.0        /* a face moves at most one box width per step */
#define GT_BO_DEFAULT_FLAT_REL 0.005     /* growth when flat: costs within 0.5 % */
#define GT_BO_DEFAULT_FLAT_WINDOW 3
#define GT_BO_DEFAULT_FLAT_FRAC 1.0      /* each face out by one width: width × 3 */
#define GT_BO_DEFAULT_FLAT_ACCEL 1.0     /* every growth when flat the same step */
#define GT_BO_DEFAULT_FLAT_DIM_NORM 1    /* a growth when flat: volume × 9 whatever d */
#define GT_BO_DEFAULT_FLAT_GP 1          /* growth when flat also when the GP is flat */
#define GT_BO_DEFAULT_FLAT_GP_KAPPA 0.5  /* over μ ± 0.5σ */
#define GT_BO_DEFAULT_FLAT_GP_FRAC 1.0   /* the same step as flat_frac */
#define GT_BO_DEFAULT_SHRINK_FAILS 2     /* shrink on 2 failures in a row */
#define GT_BO_DEFAULT_SHRINK_REL 0.1
#define GT_BO_DEFAULT_SHRINK_FRAC 0.5    /* TuRBO's halving */
#define GT_BO_DEFAULT_SHRINK_MIN 0.375   /* 0.75 / 2: β = 2 shrinks at most to β = 0.75 */
#define GT_BO_DEFAULT_GP_LS_SQRT_DIM 1   /* GP lengthscale prior × √d */
/* Defaults of the other settings. */
#define GT_BO_DEFAULT_UCB_DELTA 0.1
#define GT_BO_DEFAULT_DDA_TOL 0.01
#define GT_BO_DEFAULT_UBQ_BOX_FACTOR 10.0
#define GT_BO_DEFAULT_REFIT_EVALS 20   /* warm-started local refit after every observation */
#define GT_BO_DEFAULT_REFIT_FULL_EVALS 40
#define GT_BO_DEFAULT_REFIT_STARTS 1   /* random starts of a full refit (plus the warm one) */
#define GT_BO_DEFAULT_ACQ_STARTS 6
#define GT_BO_DEFAULT_ACQ_CANDIDATES 256
#define GT_BO_DEFAULT_ACQ_EVALS 40
#define GT_BO_EVENT_QUEUE 8
#define GT_BO_MAX_CANDIDATES 4096

/* How the search adapts: the acquisition's β, the hyperparameter refits, the box's DDA, VD,
 * growth when flat and shrink on failures, the GP's lengthscale prior (the header's rules).
 * gt_tuner takes it over whole (gt_tuner_settings.adapt). */
typedef struct gt_bo_adapt {
    gt_bo_ucb_schedule ucb_schedule;
    double ucb_beta;                /* constant β > 0 */
    int refit_every;                /* local refit every k-th observation (default 1; 0 never) */
    int refit_full_every;           /* full multi-start refit every k-th obs (0 never) */
    double dda_gamma, dda_cap;      /* DDA step constant (> 0) and per-step cap in widths (> 0) */
    int vd_period;                  /* VD: double every k observations; 0 = 3d */
    double flat_rel;                /* >= 0: growth when flat (0: off), relative cost spread */
    int flat_window;                /* 2..GT_MAX_OBS: observations the flatness test looks at */
    double flat_frac;               /* > 0: face step of a growth when flat, in box widths */
    double flat_accel;              /* >= 1: step factor of each further growth when flat in a row */
    int flat_dim_norm;              /* 1: a growth when flat multiplies the volume by (1 + 2f)² */
    int flat_gp;                    /* 1: growth when flat also when the GP is flat over the box */
    double flat_gp_kappa;           /* >= 0: the GP test's band μ ± κσ (0: the mean only) */
    double flat_gp_frac;            /* > 0: face step of a growth the GP test fires, in widths */
    int shrink_fails;               /* >= 0: consecutive failures that shrink the box (0: off) */
    double shrink_rel;              /* >= 0: a failure costs more than best J + rel·|best J| */
    double shrink_frac;             /* in (0, 1): width factor of a shrink */
    double shrink_min;              /* in (0, 1]: smallest width, a fraction of the initial one */
    int gp_ls_sqrt_dim;             /* 1: the GP's λ times √d (distances in a d-cube grow like √d) */
} gt_bo_adapt;

typedef struct gt_bo_settings {
    int dim;                        /* d: search coordinates, 1..GT_MAX_DIM (REMBO: d_e) */
    double lo[GT_MAX_DIM], hi[GT_MAX_DIM]; /* initial box, lo < hi finite */
    gt_bo_domain domain;
    gt_bo_adapt adapt;              /* gt_bo_adapt_default's values by default */
    gt_gp_kernel kernel;            /* default GT_GP_MATERN52_ARD */
    gt_acq_kind acq;                /* default GT_ACQ_UCB */
    double ucb_delta;               /* Srinivas δ in (0, 1) */
    double acq_xi;                  /* EI/PI margin >= 0 (standardised units) */
    double noise_sd;                /* initial σ_n (standardised log-cost units) */
    double noise_sd_min, noise_sd_max; /* equal: noise fixed */
    int log_cost;                   /* 1 (default): the GP models log J */
    int refit_evals;                /* evaluations of a local (warm) refit */
    int refit_full_evals;           /* evaluations per start of a full refit */
    int refit_starts;               /* random starts of a full refit, >= 0 */
    int refit_warm;                 /* 1: refits start from the last fit; 0: from the prior */
    int incremental;                /* 1: O(n²) Cholesky update on observe; 0: refactorise */
    int acq_starts;                 /* 1..GT_MAX_STARTS local searches per suggestion */
    int acq_candidates;             /* quasi-random points ranked to pick the starts, >= 1 */
    int acq_evals;                  /* evaluations per local search */
    double dda_tol;                 /* in [0, 0.5): DDA's "on the face" tolerance (widths) */
    double gp_lengthscale;          /* > 0: the GP's initial λ and prior median (unit-cube units) */
    double ubq_box_factor;          /* UBQ safety box half-width / initial half-width, >= 1 */
    double clamp_lo[GT_MAX_DIM], clamp_hi[GT_MAX_DIM]; /* default ∓inf; clamp_lo<=lo<hi<=clamp_hi */
    int param_dim;                  /* D; 0 = d (identity). Required for affine and REMBO. */
    gt_bo_map map;                  /* identity or affine (ignored by REMBO) */
    double map_c[GT_MAX_DIM];       /* affine and REMBO: c (D) */
    double map_T[GT_MAX_DIM * GT_MAX_DIM]; /* affine: T (D×d, row-major) */
    double rembo_half[GT_MAX_DIM];  /* REMBO: half-widths h > 0 of the parameter box (D) */
    uint64_t seed;
} gt_bo_settings;

typedef enum gt_bo_event_kind {
    GT_BO_EVENT_DDA = 1, GT_BO_EVENT_VD = 2,
    GT_BO_EVENT_GROW = 3,   /* growth when flat */
    GT_BO_EVENT_SHRINK = 4  /* shrink on failures */
} gt_bo_event_kind;

typedef struct gt_bo_event {
    gt_bo_event_kind kind;
    int iteration;                  /* observation count when it happened */
    int dim;
    uint64_t moved_lo, moved_hi;    /* bit i: face i moved */
    unsigned dropped;               /* events discarded (queue full: oldest dropped) since the last pop */
    double lo_old[GT_MAX_DIM], hi_old[GT_MAX_DIM], lo_new[GT_MAX_DIM], hi_new[GT_MAX_DIM];
} gt_bo_event;

typedef struct gt_bo gt_bo;

void gt_bo_adapt_default(gt_bo_adapt *a); /* the GT_BO_DEFAULT_* values above */
/* DDA alone, the BO as the paper runs it: gt_bo_adapt_default but γ = 4, a full refit every 5th
 * observation, no growth when flat, no shrink on failures, no √d lengthscale prior (what the
 * camel and speed benches measure, and the start the gt_bo tests switch one rule on from). */
void gt_bo_adapt_dda_alone(gt_bo_adapt *a);
/* Every field within its range (the comments above); *why (may be NULL) gets a static sentence
 * naming the first that is not. gt_bo_settings_validate applies it to settings.adapt. */
GT_NODISCARD gt_status gt_bo_adapt_validate(const gt_bo_adapt *a, const char **why);
void gt_bo_settings_default(gt_bo_settings *s, int dim); /* box [0,1]^d, DDA, UCB, Matérn */
/* *why (may be NULL) gets a static sentence naming the first offending field. */
GT_NODISCARD gt_status gt_bo_settings_validate(const gt_bo_settings *s, const char **why);

/* Validates and allocates once; NULL on failure with *st set (st may be NULL). */
gt_bo *gt_bo_create(const gt_bo_settings *s, gt_status *st);
void gt_bo_destroy(gt_bo *bo);

/* Next point to evaluate (d entries, inside the box). With no observation: the centre of the
 * initial box lo/hi (REMBO: y = 0). Changes no optimiser state. */
GT_NODISCARD gt_status gt_bo_suggest(gt_bo *bo, double *z_out);
/* Record J(z) (z any finite point, J > 0 finite when log_cost, finite otherwise).
 * GT_E_NOT_FINITE / GT_E_NOT_POSITIVE / GT_E_CAPACITY (n = GT_MAX_OBS) / GT_E_NOT_PD. */
GT_NODISCARD gt_status gt_bo_observe(gt_bo *bo, const double *z, double J);
/* gt_bo_observe for an evaluation that failed (rejected or aborted; J is its penalty): it
 * counts as a failure for the shrink rule whatever J is. */
GT_NODISCARD gt_status gt_bo_observe_failed(gt_bo *bo, const double *z, double J);
/* The same with the length of z checked: GT_E_DIMENSION unless n = d (e.g. a journal replay). */
GT_NODISCARD gt_status gt_bo_observe_n(gt_bo *bo, const double *z, int n, double J);
/* Lowest observed J and its z. GT_E_STATE with no observation. */
GT_NODISCARD gt_status gt_bo_best(const gt_bo *bo, double *z_out, double *J);
/* θ* = argmin of the posterior mean on the box (the estimate DDA uses). GT_E_STATE if n = 0. */
GT_NODISCARD gt_status gt_bo_optimum(gt_bo *bo, double *z_out);
/* Current box (d entries each). */
void gt_bo_box(const gt_bo *bo, double *lo, double *hi);
int gt_bo_count(const gt_bo *bo);
int gt_bo_dim(const gt_bo *bo);       /* d */
int gt_bo_param_dim(const gt_bo *bo); /* D */
/* θ (D entries) from z (d entries). */
GT_NODISCARD gt_status gt_bo_to_param(const gt_bo *bo, const double *z, double *theta);
/* Pops the oldest growth event into *ev; returns 1, or 0 when the queue is empty. */
int gt_bo_next_event(gt_bo *bo, gt_bo_event *ev);
/* The GP, for inspection (hyperparameters, predictions). Owned by bo. */
gt_gp *gt_bo_gp(gt_bo *bo);

/* Batch suggestions, for evaluations run in parallel (kriging believer, Ginsbourger et al.
 * 2010): each point still being evaluated becomes a GP fantasy whose value is the posterior
 * mean; the mean (hence θ*, the incumbent, DDA/VD) is unchanged and the variance shrinks
 * around it, so the acquisition moves elsewhere. pending_z: n_pending × d row-major, in the
 * order they were suggested; z_out: q × d, point i chosen with the pending points and points
 * 0..i−1 fantasised. n_pending + q <= GT_MAX_PENDING (else GT_E_CAPACITY). Before any
 * observation the first point of an empty batch is the box centre (as gt_bo_suggest), later
 * ones come from the prior and the fantasies. The fantasies are dropped before the call
 * returns: like gt_bo_suggest it changes no state, hyperparameters and the box act on
 * completed observations only, and the result depends only on the observations and pending_z.
 * Points 1..q−1 share point 0's work: the acquisition screening adds only the new fantasy rows
 * (O(f (n + d)) per candidate instead of O(n d + n²)), and each local search restarts from
 * where the same start's search ended, with acq_evals / 4 evaluations (bench speed: a batch
 * of 4 at d = 48, n = 100 costs 0.38 × four gt_bo_suggest calls). Point 0 is chosen exactly as
 * gt_bo_suggest chooses (with the pending points fantasised): with n_pending = 0 and q = 1 the
 * result equals gt_bo_suggest bit for bit. */
GT_NODISCARD gt_status gt_bo_suggest_batch(gt_bo *bo, const double *pending_z, int n_pending, int q,
                                           double *z_out);
/* gt_bo_suggest_batch with q = 1: the next point while n_pending others are being evaluated. */
GT_NODISCARD gt_status gt_bo_suggest_pending(gt_bo *bo, const double *pending_z, int n_pending,
                                             double *z_out);
/* Detail of the last error, "" after success. Never NULL. */
const char *gt_bo_message(const gt_bo *bo);

#ifdef __cplusplus
}
#endif
#endif
