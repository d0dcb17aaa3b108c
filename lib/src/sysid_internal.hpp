// Private to lib/src: what sysid.cpp and sysid_recon.cpp share, and the random variates the
// sysid sampler needs (on gt_rng, reproducible).
#ifndef GT_SYSID_INTERNAL_HPP
#define GT_SYSID_INTERNAL_HPP
#include "gaintune/gt_rng.h"
#include "gaintune/gt_sysid.h"
double gtc_gamma(gt_rng *rng, double shape);  // Gamma(shape, 1), shape > 0
double gtc_chi2(gt_rng *rng, double k);       // chi-square with k > 0 degrees of freedom
// Adds (x, u) → xn to the statistics (window, ranges, counts); false if the window skipped it.
bool gtc_sysid_accumulate(gt_sysid *s, const double *x, const double *u, const double *xn);
// Range and extreme counts of the raw inputs (the saturation and constant tests).
void gtc_sysid_track_input(gt_sysid *s, const double *u);
// Weights over the L + 2 ring samples (oldest first) that make z_t's position and velocity
// (zq, zv, from samples 0..L) and x_{t+1}'s (yq, yv, samples 1..L+1) out of the logged
// position; zv, yv in 1/s.
void gtc_sysid_recon_weights(const gt_sysid_recon *r, double *zq, double *zv, double *yq,
                             double *yv);
// The quantisation-error moments E[δz δzᵀ], E[δz δyᵀ], E[δy δyᵀ] of one rebuilt transition
// (d × d, d × nx, nx × nx, row-major), from the step of each position.
void gtc_sysid_eiv_moments(const gt_sysid *s, double *Czz, double *Czy, double *Cyy);
#endif
