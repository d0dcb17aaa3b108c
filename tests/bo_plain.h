/* The gt_bo tests' starting point: gt_bo_settings_default with DDA alone — γ = 4, a full refit
 * every 5th observation, no growth when flat, no shrink on failures, no √d lengthscale prior —
 * so that each test switches on the one rule it checks. */
#ifndef GT_TESTS_BO_PLAIN_H
#define GT_TESTS_BO_PLAIN_H

#include "gaintune/gt_bo.h"

static inline void bo_plain_settings(gt_bo_settings *s, int dim) {
    gt_bo_settings_default(s, dim);
    gt_bo_adapt_dda_alone(&s->adapt);
}

#endif
