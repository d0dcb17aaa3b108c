/* gaintune — calibration of the system-ID posterior by held-out multi-step prediction.
 *
 * What: the MNIW posterior of [A B] (gt_sysid.h) measures the estimator's variance; when the
 * model class is wrong (filtered velocities, nonlinear data) its MAP is biased by far more
 * than that spread. This module measures by how much: it holds out one part of the system-ID
 * data at a time, fits the rest, and predicts the held-out part open loop, 1..horizon steps
 * ahead from each start state with the recorded inputs. The posterior is inflated,
 *     [A B]_c = M_N + c·([A B]_draw − M_N)      (draws of the fold's posterior, c ≥ 1),
 * until the predictive region of probability p = `coverage` covers the held-out states at
 * every horizon h ∈ {1, 2, 4, …, horizon} at a rate not significantly below p: rate_h ≥
 * p − 2·√(p(1 − p)/n_h), n_h = min(start states, transitions / h) (Gaussian moment match of
 * the draws' predictions plus the MAP-propagated process noise Σ_{i<h} A^i E[Σ] A^iᵀ; region =
 * {x : (x − μ)ᵀ P⁻¹ (x − μ) ≤ χ²_nx(p)}). The slack matters: when the parameters are a
 * small part of the predictive spread, a coverage short by sampling noise alone would need a
 * large c; c is the smallest inflation with no horizon significantly short. One-step residuals cannot expose a bias (the
 * noise estimate absorbs it); multi-step errors grow coherently with a bias and only like a
 * random walk with noise. The factor reported for the full-data posterior is the fold factor
 * times √(T_total / T_train) (mean over folds): a posterior's spread shrinks like 1/√T while
 * the bias does not.
 * Held-out segments shorter than `horizon` (short episodes): the longest segment's length is
 * predicted instead (result.horizon), down to 2 steps.
 * Folds: with ≥ `folds` episodes, episode e is in fold e mod folds (leave one experiment out);
 * with fewer, each episode is cut into ⌈folds / episodes⌉ contiguous blocks.
 * Units: c is dimensionless (1 = the posterior as identified). Factor = 1 when the posterior
 * already covers; max_factor when even that does not (result.capped = 1). As a diagnostic,
 * factor_unclamped runs the same search below 1 (down to GT_CALIB_MIN_FACTOR): < 1 says the
 * posterior over-covers, i.e. it is wider than the held-out errors need.
 *
 * Encoder logs (velocities rebuilt, gt_sysid_set_recon): give the raw samples
 * (gt_calib_add_sample, episode by episode) and the same reconstruction (gt_calib_set_recon).
 * Folds are cut on the samples; each fold is fitted by gt_sysid with that reconstruction on
 * the raw samples outside it (each contiguous piece an episode), the estimator of the full
 * fit. The held-out states are the prefiltered ones the model is about, ξ_t = F x_t with
 * rebuilt velocities (gt_sysid_prefilter of each held-out piece; F commutes with the LTI
 * model, so [A B] maps (ξ_t, F u_t) to ξ_{t+1}), predicted open loop with F u. The prefiltered
 * residuals are a moving average over L + 2 samples, not white: the noise term is
 * Σ_{a,b<h} A^a R(a − b) A^bᵀ with R(k) = E[ε_t ε_{t+k}ᵀ], k ≤ L + 1, as the model class gives
 * it — white innovations through F plus each position's quantisation (variance Δ²/12, white)
 * through the rebuild and the fold's MAP — with the innovation covariance that makes
 * R(0) = E[Σ]. (Measured on the residuals instead, R(k) absorbs a slow bias; taken white, the
 * quantisation's negative and the innovations' positive correlation pass for bias or hide it.)
 * Face-value data (transitions, or samples without reconstruction) keep white noise,
 * R(0) = E[Σ].
 *
 * Storage: gt_calib_create allocates once (the transitions or samples, up to max_transitions,
 * and the fold draws: ≈ (3nx + 2nu + 3)·8 bytes per transition + 1.6 MB); nothing allocates
 * after that.
 * Errors: gt_status; the detail is in gt_calib_message(). Not thread-safe.
 */
#ifndef GT_CALIB_H
#define GT_CALIB_H

#include <stdint.h>

#include "gaintune/gt_capacity.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_status.h"
#include "gaintune/gt_sysid.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GT_CALIB_MAX_FOLDS 16
#define GT_CALIB_MAX_DRAWS 128
#define GT_CALIB_MAX_HORIZON 64
#define GT_CALIB_MESSAGE_CAP 200

#define GT_CALIB_DEFAULT_FOLDS 5
#define GT_CALIB_DEFAULT_HORIZON 16
#define GT_CALIB_DEFAULT_MAX_STARTS 300
#define GT_CALIB_DEFAULT_DRAWS 48
#define GT_CALIB_DEFAULT_COVERAGE 0.9
#define GT_CALIB_DEFAULT_MAX_FACTOR 1000.0
#define GT_CALIB_MIN_FACTOR 0.1 /* floor of factor_unclamped's search */

typedef struct gt_calib_settings {
    int folds;          /* 2..GT_CALIB_MAX_FOLDS */
    int horizon;        /* longest prediction in steps, 1..GT_CALIB_MAX_HORIZON */
    int max_starts;     /* prediction start states over all folds (evenly strided), >= 1 */
    int draws;          /* posterior draws per fold, 8..GT_CALIB_MAX_DRAWS */
    double coverage;    /* target probability of the predictive region, in (0, 1) */
    double max_factor;  /* largest c tried, > 1 */
    int marginal;       /* 1: each state's own interval (χ²_1), the worst state counts;
                           0: the joint region (χ²_nx) */
    uint64_t seed;
    gt_sysid_settings sysid; /* for the fold fits (use the same as the full fit) */
} gt_calib_settings;

typedef struct gt_calib_result {
    double factor;         /* c for the full-data posterior (fold factor · √(T/T_train)) */
    double fold_factor;    /* c that calibrates the fold posteriors */
    double coverage_raw;   /* coverage at c = 1 of the horizon with the smallest margin */
    double coverage;       /* the same at fold_factor */
    int worst_horizon;     /* the horizon that set the factor */
    int horizon;           /* longest horizon predicted: settings.horizon, or the longest
                              held-out segment when that is shorter (>= 2 steps) */
    int folds, predictions;/* folds used; start states predicted */
    int capped;            /* 1: max_factor did not reach the coverage */
    double factor_unclamped; /* diagnostic: = factor when that is > 1; else the smallest fold
                                factor in [GT_CALIB_MIN_FACTOR, 1] that still covers (a width
                                ratio; GT_CALIB_MIN_FACTOR = at least that much too wide) */
} gt_calib_result;

typedef struct gt_calib gt_calib;

void gt_calib_settings_default(gt_calib_settings *s);
/* *why (may be NULL) names the first bad field. */
GT_NODISCARD gt_status gt_calib_settings_validate(const gt_calib_settings *s, const char **why);

/* Storage for max_transitions transitions of an nx-state, nu-input plant. NULL on failure
 * (*st: GT_E_DIMENSION, GT_E_INVALID_ARG, GT_E_CAPACITY). settings NULL = defaults. */
gt_calib *gt_calib_create(int nx, int nu, long max_transitions, const gt_calib_settings *settings,
                          gt_status *st);
void gt_calib_destroy(gt_calib *c);
/* Replace the settings (e.g. a tuner's): GT_E_INVALID_ARG if invalid or if draws or
 * max_starts exceed what create allocated for. */
GT_NODISCARD gt_status gt_calib_set_settings(gt_calib *c, const gt_calib_settings *settings);
/* Forget the data (keeps the settings and the reconstruction). */
void gt_calib_reset(gt_calib *c);

/* One transition (x nx, u nu) → x_next nx of the current episode. GT_E_NOT_FINITE,
 * GT_E_CAPACITY (full), GT_E_STATE (the store holds samples). */
GT_NODISCARD gt_status gt_calib_add_transition(gt_calib *c, const double *x, const double *u,
                                               const double *x_next);
/* One raw logged sample (x nx, u nu: the input applied from it to the next) of the current
 * episode, as given to gt_sysid_add_sample. GT_E_NOT_FINITE, GT_E_CAPACITY (max_transitions
 * samples), GT_E_STATE (the store holds transitions). */
GT_NODISCARD gt_status gt_calib_add_sample(gt_calib *c, const double *x, const double *u);
/* The reconstruction of the samples (r as for gt_sysid_set_recon, whose checks and message it
 * uses), or NULL: samples at face value. Any time before gt_calib_run; kept by reset. */
GT_NODISCARD gt_status gt_calib_set_recon(gt_calib *c, const gt_sysid_recon *r);
/* The next transition or sample starts a new episode (no-op when the current one is empty). */
void gt_calib_end_episode(gt_calib *c);
/* Transitions the data give the regression (samples: T − L − 1 per episode). */
long gt_calib_transitions(const gt_calib *c);
long gt_calib_samples(const gt_calib *c);
int gt_calib_nx(const gt_calib *c);
int gt_calib_nu(const gt_calib *c);

/* Runs the calibration on the stored data. GT_E_DATA (with a message) when no fold can be
 * fitted or no held-out segment is `horizon` steps long. Deterministic given the seed. */
GT_NODISCARD gt_status gt_calib_run(gt_calib *c, gt_calib_result *out);

/* One draw of the inflated posterior: M_N + factor·(draw − M_N) for [A B] (Σ as drawn). */
void gt_calib_sample(const gt_sysid_post *p, double factor, gt_rng *rng, double *A, double *B);

/* A gt_kdomain sampler over the inflated posterior (user = const gt_calib_sampler *). */
typedef struct gt_calib_sampler {
    const gt_sysid_post *post;
    double factor;
} gt_calib_sampler;
int gt_calib_sampler_fn(void *user, gt_rng *rng, double *A, double *B);

/* Probability-p quantile of χ² with k degrees of freedom (k ≥ 1, p in (0, 1)). */
double gt_calib_chi2_quantile(int k, double p);

const char *gt_calib_message(const gt_calib *c);

#ifdef __cplusplus
}
#endif
#endif
