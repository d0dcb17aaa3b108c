/* The gt_bo tests' starting point: gt_bo_settings_default with DDA alone — γ = 4, a full refit
 * every 5th observation, no growth when flat, no shrink on failures, no √d lengthscale prior —
 * so that each test switches on the one rule it checks. */
#ifndef GT_TESTS_BO_PLAIN_H
#define GT_TESTS_BO_PLAIN_H

#include "gaintune/gt_bo.h"

static inline void bo_plain_settings(gt_bo_settings *s, int dim) {
    gt_bo_settings_default(s, dim);
    gt_bo_adapt *a = &s->adapt;
    a->refit_full_every = 5;
    a->dda_gamma = 4.0;
    a->flat_rel = 0;
    a->flat_window = 4;
    a->flat_frac = 0.5;
    a->flat_dim_norm = 0;
    a->flat_gp = 0;
    a->flat_gp_kappa = 1.0;
    a->flat_gp_frac = 0.5;
    a->shrink_fails = 0;
    a->gp_ls_sqrt_dim = 0;
}

#endif
