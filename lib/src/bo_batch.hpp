// gaintune — internals between gt_bo (bo.cpp) and its batch suggestions (bo_batch.cpp).
#ifndef GT_BO_BATCH_HPP
#define GT_BO_BATCH_HPP

#include "gaintune/gt_acq.h"
#include "gaintune/gt_bo.h"
#include "gaintune/gt_gp.h"

namespace gt {

// Workspace of batch suggestions, allocated at gt_bo_create: per acquisition candidate the
// fantasy-independent part of its prediction (gp_internal.hpp) and the end point of the last
// local search started from it, so the points of one batch after the first rank candidates in
// O(f (n + d)) each and warm-start their local searches. ≈ acq_candidates · (GT_MAX_OBS +
// GT_MAX_PENDING + GT_MAX_DIM) doubles.
struct BoBatch;

BoBatch *bo_batch_create(int candidates);  // NULL when out of memory
void bo_batch_destroy(BoBatch *b);

// bo.cpp, for bo_batch.cpp: the object's workspace and message, the R_d increments, the
// settings, the acquisition parameters (set for the current data), the forced starts of a
// suggestion (θ*, best observations), the acquisition at z, and one local search from z as
// gt_bo_suggest runs it (z in: start, out: end; *used evaluations).
BoBatch *bo_batch_of(gt_bo *bo);
void bo_set_message(gt_bo *bo, const char *m);
const double *bo_rd(const gt_bo *bo);
const gt_bo_settings *bo_settings(const gt_bo *bo);
const gt_acq_params *bo_prepare_acq(gt_bo *bo);
int bo_forced_starts(const gt_bo *bo, const double **forced);
double bo_acq_value(gt_bo *bo, const double *z);
gt_status bo_acq_search(gt_bo *bo, double *z, int evals, double *f, int *used);

}  // namespace gt

#endif
