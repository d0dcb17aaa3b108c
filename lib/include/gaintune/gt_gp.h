/* gaintune — fixed-memory Gaussian-process regression with ARD kernels.
 *
 * Model (Rasmussen & Williams 2006, ch. 2 and 5): y_s = (y − ȳ)/s_y (outputs standardised by
 * the sample mean and standard deviation of the stored targets; s_y = 1 for n < 2 or constant
 * targets); y_s(x) = m(x) + f(x) + ε, f ~ GP(0, k), ε ~ N(0, σ_n²).
 * Inputs are normalised to the unit cube of the GP's box: u_i = (x_i − lo_i)/(hi_i − lo_i).
 * Kernels on u, with r² = Σ_i (u_i − u'_i)²/λ_i²:
 *   GT_GP_SE_ARD        k = σ_f² exp(−r²/2)
 *   GT_GP_MATERN52_ARD  k = σ_f² (1 + √5 r + 5r²/3) exp(−√5 r)
 * Prior mean m = 0, or the UBQ quadratic m(x) = ½ Σ_i ((x_i − c_i)/w_i)² (Shahriari et al.
 * 2016), in standardised output units and raw input coordinates.
 * Hyperparameters h (log space, n_h = d + 2): h = [log λ_1..λ_d, log σ_f, log σ_n]; λ in
 * unit-cube units, σ_f and σ_n in standardised output units. Fitting maximises
 *   log p(y_s | X, h) + Σ log N(h_j; prior mean, prior sd)      (weak log-normal priors)
 * with analytic gradients, bounded L-BFGS (gt_opt.h), one warm start from the current h plus
 * optional random starts drawn around the prior.
 *
 * Cholesky: K + σ_n² I = L Lᵀ kept for the stored data. gt_gp_add extends L in O(n²) (one
 * triangular solve, one new row); a change of h or of the box refactorises in O(n³). A pivot
 * <= 0 (or non-finite) gives GT_E_NOT_PD and leaves the GP as it was.
 *
 * Fantasies (kriging believer, Ginsbourger et al. 2010), for points still being evaluated: up to
 * GT_MAX_PENDING inputs appended after the data with the posterior mean as their target. That
 * target leaves α, the mean and its gradient exactly as they were (the fantasy weights in α are
 * 0), so only the variance (and its gradient) sees them; each is one O((n+f)²) row of L, and
 * gt_gp_fantasy_clear drops them, restoring the GP bit for bit (rows of L above are untouched).
 * Hyperparameters, standardisation and the log evidence never see fantasies; every call that
 * changes the data, box or hyperparameters (add, refactor, clear, set_box, set_hyper, fit)
 * drops them first.
 *
 * Memory: gt_gp_create allocates once: 3 n_max² + 3 n_max d_max + 7 n_max doubles with
 * n_max = GT_MAX_OBS + GT_MAX_PENDING, d_max = GT_MAX_DIM (≈ 2.1 MB at 264 × 64). After create
 * no function allocates. Not thread-safe: predictions use the object's scratch space.
 */
#ifndef GT_GP_H
#define GT_GP_H

#include <stdint.h>

#include "gaintune/gt_capacity.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gt_gp_kernel { GT_GP_SE_ARD = 0, GT_GP_MATERN52_ARD = 1 } gt_gp_kernel;

#define GT_GP_DEFAULT_LENGTHSCALE 0.3     /* unit-cube units */
#define GT_GP_DEFAULT_SIGNAL_SD 1.0       /* standardised output units */
#define GT_GP_DEFAULT_NOISE_SD 0.05
#define GT_GP_DEFAULT_NOISE_SD_MIN 1e-3   /* floor: keeps K + σ_n² I well conditioned */
#define GT_GP_DEFAULT_NOISE_SD_MAX 1.0
#define GT_GP_DEFAULT_LS_MIN 0.01
#define GT_GP_DEFAULT_LS_MAX 20.0
#define GT_GP_DEFAULT_PRIOR_LOG_SD 1.5    /* sd of every log-normal prior */

typedef struct gt_gp_settings {
    int dim;                   /* 1..GT_MAX_DIM */
    gt_gp_kernel kernel;
    double lengthscale;        /* initial λ (all dims) and prior median; > 0 */
    double signal_sd;          /* initial σ_f and prior median; > 0 */
    double noise_sd;           /* initial σ_n and prior median; in [noise_sd_min, noise_sd_max] */
    double noise_sd_min, noise_sd_max; /* bounds of σ_n during fitting (equal: noise fixed) */
    double ls_min, ls_max;     /* bounds of λ during fitting */
    double prior_log_sd;       /* > 0; sd of the log-normal priors on λ, σ_f, σ_n */
    int quadratic_mean;        /* 1: the UBQ prior mean with mean_c, mean_w below */
    double mean_c[GT_MAX_DIM]; /* centre c (raw input coordinates) */
    double mean_w[GT_MAX_DIM]; /* scale w > 0 (raw input units) */
    double lo[GT_MAX_DIM], hi[GT_MAX_DIM]; /* initial normalisation box, lo < hi */
} gt_gp_settings;

typedef struct gt_gp gt_gp;

void gt_gp_settings_default(gt_gp_settings *s, int dim); /* box [0,1]^d */
/* Names the first offending field in *why (a static string) when non-NULL. */
GT_NODISCARD gt_status gt_gp_settings_validate(const gt_gp_settings *s, const char **why);

gt_gp *gt_gp_create(const gt_gp_settings *s, gt_status *st);
void gt_gp_destroy(gt_gp *gp);

int gt_gp_count(const gt_gp *gp);
int gt_gp_dim(const gt_gp *gp);
int gt_gp_hyper_count(const gt_gp *gp); /* d + 2 */

/* Add (x, y): x has d finite entries, y finite. O(n²). GT_E_CAPACITY when n = GT_MAX_OBS. */
GT_NODISCARD gt_status gt_gp_add(gt_gp *gp, const double *x, double y);
/* Full O(n³) refactorisation of the stored data (what gt_gp_add avoids). */
GT_NODISCARD gt_status gt_gp_refactor(gt_gp *gp);
/* Remove every point (hyperparameters and box kept). */
void gt_gp_clear(gt_gp *gp);

/* Set the normalisation box; λ is rescaled so the kernel is unchanged in raw coordinates
 * (λ_new = λ_old · w_old / w_new, clipped to [ls_min, ls_max]); refactorises. */
GT_NODISCARD gt_status gt_gp_set_box(gt_gp *gp, const double *lo, const double *hi);
void gt_gp_box(const gt_gp *gp, double *lo, double *hi);

/* h has n_h entries (layout above); refactorises; on failure nothing changes. */
GT_NODISCARD gt_status gt_gp_set_hyper(gt_gp *gp, const double *h);
void gt_gp_hyper(const gt_gp *gp, double *h);
/* λ_i in unit-cube units (d entries). */
void gt_gp_lengthscales(const gt_gp *gp, double *ls);

/* Objective of the fit at h without changing the model: value = log p(y_s|X,h) (+ log prior
 * when with_prior), grad (n_h, may be NULL) its gradient in h. Needs n >= 1.
 * GT_E_NOT_PD when K + σ_n² I is not positive definite at h. */
GT_NODISCARD gt_status gt_gp_log_evidence(gt_gp *gp, const double *h, int with_prior,
                                          double *value, double *grad);

typedef struct gt_gp_fit_settings {
    int random_starts; /* >= 0 extra starts, h_j ~ prior, from rng */
    int max_evals;     /* per start, >= 1 */
    int warm_start;    /* 1: first start from the current h; 0: from the prior medians */
} gt_gp_fit_settings;
void gt_gp_fit_settings_default(gt_gp_fit_settings *f);
/* Maximise the objective from the starts, keep the best h, refactorise. rng may be NULL when
 * random_starts = 0. Needs n >= 1. On failure (no finite start) the model is unchanged. */
GT_NODISCARD gt_status gt_gp_fit(gt_gp *gp, const gt_gp_fit_settings *f, gt_rng *rng);

/* Posterior of the latent f at x (raw coordinates), standardised output units:
 * mu = m(x) + k*ᵀ α, var = k(x,x) − k*ᵀ (K+σ_n²I)⁻¹ k* (>= 0), and their gradients in x
 * (d entries each, either pointer may be NULL). With n = 0 the prior. */
GT_NODISCARD gt_status gt_gp_predict(gt_gp *gp, const double *x, double *mu, double *var,
                                     double *dmu, double *dvar);
/* y = ȳ + s_y · y_s. */
void gt_gp_standardisation(const gt_gp *gp, double *mean, double *scale);

/* Append a fantasy at x (d finite entries; any point, inside the box or not). GT_E_CAPACITY
 * with GT_MAX_PENDING fantasies, GT_E_NOT_PD when x adds no information the factor can hold
 * (pivot <= 0, e.g. a duplicate at tiny noise); on failure nothing changes. */
GT_NODISCARD gt_status gt_gp_fantasy_add(gt_gp *gp, const double *x);
/* Drop every fantasy: the GP is again exactly the model of its data. */
void gt_gp_fantasy_clear(gt_gp *gp);
int gt_gp_fantasy_count(const gt_gp *gp);

#ifdef __cplusplus
}
#endif
#endif
