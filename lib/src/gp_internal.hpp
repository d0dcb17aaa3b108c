// gaintune — gt_gp internals shared with the BO's batch suggestions (not part of the C API).
#ifndef GT_GP_INTERNAL_HPP
#define GT_GP_INTERNAL_HPP

#include "gaintune/gt_gp.h"

namespace gt {

// Entries of a screening cache row: data plus fantasies.
constexpr int GP_SCREEN_ROW = GT_MAX_OBS + GT_MAX_PENDING;

// Posterior mean and variance at x, equal bit for bit to gt_gp_predict(gp, x, mu, var, 0, 0),
// reusing what an earlier call for the same x left in the caller's cache: v (GP_SCREEN_ROW
// entries) holds L⁻¹k*, *filled its valid entries (0 = empty), *mu the mean once filled. A
// call costs O(n d + n²) when empty and O(f (n + d)) for f fantasies appended since. The cache
// is valid while the data, box and hyperparameters stay unchanged (fantasies may be appended;
// after gt_gp_fantasy_clear reset it). GT_E_STATE for a cache that cannot be this GP's,
// GT_E_NOT_FINITE for a non-finite x.
gt_status gp_screen(gt_gp *gp, const double *x, double *v, int *filled, double *mu, double *var);

}  // namespace gt

#endif
