/* gaintune — search domains for the BO: box growth rules and maps back to parameters.
 * Pure functions on caller arrays (boxes as lo[d], hi[d]); nothing allocates.
 *
 * DDA (Froehlich et al., IROS 2019): with θ* = argmin of the GP posterior mean on the box, for
 * each dimension i where θ* is within tol·|Θ_i| of a face, move that face outward by
 *     Δ_i = min(γ · |∂μ/∂u_i(θ*)| · λ_i · |Θ_i|,  cap · |Θ_i|)
 * with u the unit-cube coordinates of the box, μ in standardised output units (so γ is
 * unit-free), λ_i the ARD lengthscale in unit-cube units and |Θ_i| = hi_i − lo_i. Faces never
 * move past the clamp bounds. Other faces do not move.
 * Shrink (ours, after TuRBO's contraction on consecutive failures, Eriksson et al. 2019): every
 * side contracts about the incumbent z, lo' = z − f·(z − lo), hi' = z + f·(hi − z), so the box
 * stays inside the old one and keeps z; f is raised per side so that no width falls below
 * min_w_i (a side already at or below it does not move).
 * VD (Shahriari et al. 2016): each side × 2^(1/d) about the centre, so the volume doubles;
 * clamp bounds cut it (then the volume grows less, and the box is no longer centred).
 * REMBO (Wang et al. 2016): A ∈ R^{D×d_e}, entries N(0,1); y ∈ [−√d_e, √d_e]^{d_e};
 *     θ = c + h ⊙ clip(A y, −1, 1)   (h = half-widths w/2 of the parameter box).
 * Affine (the PCA domain): θ = c + T z, T is D×d row-major.
 */
#ifndef GT_DOMAIN_H
#define GT_DOMAIN_H

#include <stdint.h>

#include "gaintune/gt_rng.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gt_dda_params {
    double gamma; /* γ > 0 */
    double cap;   /* > 0: largest step as a fraction of the width */
    double tol;   /* in [0, 0.5): "on the face" tolerance as a fraction of the width */
} gt_dda_params;

/* Applies DDA in place. dmu_du, ls: d entries. clamp_lo/hi may be NULL (no clamp).
 * moved_lo/moved_hi (may be NULL) get bit i set when that face moved. Returns faces moved. */
int gt_domain_dda(int d, double *lo, double *hi, const double *theta_star, const double *dmu_du,
                  const double *ls, const gt_dda_params *p, const double *clamp_lo,
                  const double *clamp_hi, uint64_t *moved_lo, uint64_t *moved_hi);

/* Growth when flat, the test: 1 when the n costs J are pairwise distinct (equal costs are a
 * repeated penalty) and max J ≤ min J + rel·|min J|; else 0. */
int gt_domain_costs_flat(const double *J, int n, double rel);
/* Every face out by frac·width (clamped). Returns faces moved. */
int gt_domain_expand(int d, double *lo, double *hi, double frac, const double *clamp_lo,
                     const double *clamp_hi, uint64_t *moved_lo, uint64_t *moved_hi);

/* Shrink in place about z (clamped into the box first): frac in (0, 1), min_w d entries > 0.
 * moved_lo/moved_hi as for DDA (bit i: that face moved inward). Returns faces moved. */
int gt_domain_contract(int d, double *lo, double *hi, const double *z, double frac,
                       const double *min_w, uint64_t *moved_lo, uint64_t *moved_hi);

/* Volume doubling in place; returns the number of faces that moved. */
int gt_domain_vd(int d, double *lo, double *hi, const double *clamp_lo, const double *clamp_hi);

/* Fills A (D×d_e row-major) with N(0,1) from rng. */
void gt_domain_rembo_matrix(int D, int de, gt_rng *rng, double *A);
void gt_domain_rembo_map(int D, int de, const double *A, const double *c, const double *half,
                         const double *y, double *theta);
void gt_domain_affine_map(int D, int d, const double *c, const double *T, const double *z,
                          double *theta);

#ifdef __cplusplus
}
#endif
#endif
