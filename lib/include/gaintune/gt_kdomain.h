/* gaintune — automatic domain selection for K-learning (Froehlich et al. 2019).
 *
 * Draw n_s models (A, B) from a sampler (normally the sysid posterior), compute
 * K = dlqr(A, B, Q, R) for each, reject and count failures by gt_lqr_reason, and moment-match
 * the accepted gains: μ_K (mean of vec K, row-major K, D = nu·nx) and Σ_K (unbiased sample
 * covariance). From them two boxes, both given as one affine map that the BO core uses:
 *
 *     θ = center + T z,   z ∈ [−half, half]^d,   T a D × d matrix with orthonormal columns.
 *
 *  - independence: center μ_K, T = the columns of I for the entries that keep spread, half_i =
 *    β σ_i. Entries with σ_i² ≤ collapse_rel · max σ² are fixed at μ (collapsed).
 *  - PCA: Σ_K = V Λ Vᵀ (λ descending); T = eigenvectors with λ_i > collapse_rel · λ_max;
 *    half_i = β √λ_i (GT_KDOMAIN_SCALE_STD, the default: the standard deviation along axis i)
 *    or β λ_i (GT_KDOMAIN_SCALE_EIGENVALUE, the paper's literal wording). Directions with
 *    negligible spread collapse: this is the dimensionality reduction.
 *  log10 volume of a box = Σ_i log10(2 half_i) over its d kept axes (the volume itself
 *  overflows at 48 dimensions). With the STD scale and no collapse, the PCA volume
 *  (2β)^D √det Σ_K never exceeds the independence volume (2β)^D Π σ_i (Hadamard). When the
 *  boxes keep different numbers of axes their volumes are of different dimension: compare d
 *  first (the collapsed box has D-volume 0).
 *  Projection: z = Tᵀ(θ − center) (exact inverse of the map on the box's affine subspace).
 *
 * Storage: caller-owned structs with fixed capacities (gt_kdomain ≈ 58 KB, a box ≈ 19 KB: keep
 * them static or on the heap, not on a small thread stack). Building allocates nothing.
 */
#ifndef GT_KDOMAIN_H
#define GT_KDOMAIN_H

#include <stdint.h>
#include "gaintune/gt_status.h"
#include "gaintune/gt_capacity.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_sysid.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GT_KDOMAIN_MAX_D (GT_MAX_NX * GT_MAX_NU) /* entries of K */
#define GT_KDOMAIN_MESSAGE_CAP 240

#define GT_KDOMAIN_DEFAULT_SAMPLES 500
#define GT_KDOMAIN_DEFAULT_BETA 0.5      /* start small, let DDA grow */
#define GT_KDOMAIN_DEFAULT_COLLAPSE_REL 1e-10
#define GT_KDOMAIN_DEFAULT_SEED 1

typedef enum gt_kdomain_kind { GT_KDOMAIN_INDEP = 0, GT_KDOMAIN_PCA = 1 } gt_kdomain_kind;
typedef enum gt_kdomain_scale {
    GT_KDOMAIN_SCALE_STD = 0,       /* s_i = √λ_i */
    GT_KDOMAIN_SCALE_EIGENVALUE = 1 /* s_i = λ_i (literal reading of the paper) */
} gt_kdomain_scale;

typedef struct gt_kdomain_settings {
    int n_samples;          /* models drawn, 2..GT_MAX_K_SAMPLES */
    double beta;            /* > 0 */
    gt_kdomain_scale scale; /* PCA half-width rule */
    double collapse_rel;    /* in [0, 1): relative variance below which a direction collapses */
    uint64_t seed;          /* the sampler's rng seed */
    gt_lqr_settings lqr;    /* for every sample's dlqr */
} gt_kdomain_settings;

/* One affine box: θ = center + T z, |z_i| ≤ half_i. T is D × d ROW-MAJOR with row stride d
 * (element (r, c) at T[r·d + c]). */
typedef struct gt_kdomain_box {
    int D, d;
    double center[GT_KDOMAIN_MAX_D];
    double T[GT_KDOMAIN_MAX_D * GT_KDOMAIN_MAX_D];
    double half[GT_KDOMAIN_MAX_D];
    double log10_volume;  /* Σ log10(2 half_i); −inf if d = 0 */
} gt_kdomain_box;

typedef struct gt_kdomain {
    int nx, nu, D;
    int n_drawn, n_accepted;
    int rejected[GT_LQR_REASON_COUNT];   /* by reason; [GT_LQR_OK] counts sampler failures */
    double mean[GT_KDOMAIN_MAX_D];       /* μ_K, row-major K */
    double std[GT_KDOMAIN_MAX_D];        /* σ_i */
    double cov[GT_KDOMAIN_MAX_D * GT_KDOMAIN_MAX_D]; /* Σ_K, D × D */
    double eigval[GT_KDOMAIN_MAX_D];     /* all D eigenvalues of Σ_K, descending (≥ 0) */
    double beta;
    gt_kdomain_scale scale;
    gt_kdomain_box indep;
    gt_kdomain_box pca;
    char message[GT_KDOMAIN_MESSAGE_CAP];/* why the build failed */
} gt_kdomain;

/* A model sampler: write one draw into A (nx×nx) and B (nx×nu); return 0 on success (non-zero
 * counts as a rejected sample). */
typedef int (*gt_kdomain_sampler_fn)(void *user, gt_rng *rng, double *A, double *B);
/* Adapter: user = const gt_sysid_post *. */
int gt_kdomain_sysid_sampler(void *user, gt_rng *rng, double *A, double *B);

void gt_kdomain_settings_default(gt_kdomain_settings *s);
GT_NODISCARD gt_status gt_kdomain_settings_validate(const gt_kdomain_settings *s);

/* Draw settings->n_samples models, dlqr each with (Q, R) and build both boxes.
 * GT_E_DATA (message with the rejection counts) if fewer than 2 samples were accepted.
 * Q nx×nx, R nu×nu; they are checked once up front (GT_E_NOT_PD / GT_E_NOT_FINITE). */
GT_NODISCARD gt_status gt_kdomain_build(gt_kdomain *out, int nx, int nu, gt_kdomain_sampler_fn fn,
                                        void *user, const double *Q, const double *R,
                                        const gt_kdomain_settings *settings);
/* Same from a posterior (convenience). */
GT_NODISCARD gt_status gt_kdomain_build_from_posterior(gt_kdomain *out,
                                                       const gt_sysid_post *p,
                                                       const double *Q, const double *R,
                                                       const gt_kdomain_settings *settings);
/* Boxes from given gain samples (n × D row-major, each row a row-major K of nu × nx); no
 * rejections. n ≥ 2. */
GT_NODISCARD gt_status gt_kdomain_from_samples(gt_kdomain *out, int nx, int nu, int n,
                                               const double *samples,
                                               const gt_kdomain_settings *settings);

/* The box of one kind. */
const gt_kdomain_box *gt_kdomain_get(const gt_kdomain *k, gt_kdomain_kind kind);

/* θ (D) = center + T z (z has d entries; not clipped). */
void gt_kdomain_box_map(const gt_kdomain_box *b, const double *z, double *theta);
/* z (d) = Tᵀ(θ − center). */
void gt_kdomain_box_project(const gt_kdomain_box *b, const double *theta, double *z);

#ifdef __cplusplus
}
#endif
#endif
