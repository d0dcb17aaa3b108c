// gt_bo settings: the defaults and their validation (contract in gt_bo.h).
#include "gaintune/gt_bo.h"

#include <cmath>
#include <cstring>

namespace {

// Enum fields may hold any int a C caller stored; read them as int (loading an out-of-range
// value as the enum type is undefined behaviour).
template <class E> int enum_int(const E &e) {
    static_assert(sizeof(E) == sizeof(int), "enum is int-sized");
    int v;
    std::memcpy(&v, &e, sizeof v);
    return v;
}

bool finite_arr(const double *a, int n) {
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(a[i])) return false;
    return true;
}

}  // namespace

extern "C" {

void gt_bo_settings_default(gt_bo_settings *s, int dim) {
    std::memset(s, 0, sizeof *s);
    s->dim = dim;
    for (int k = 0; k < GT_MAX_DIM; ++k) {
        s->lo[k] = 0.0;
        s->hi[k] = 1.0;
        s->clamp_lo[k] = -INFINITY;
        s->clamp_hi[k] = INFINITY;
        s->rembo_half[k] = 1.0;
    }
    s->domain = GT_BO_DDA;
    s->kernel = GT_GP_MATERN52_ARD;
    s->acq = GT_ACQ_UCB;
    s->ucb_schedule = GT_BO_UCB_CONSTANT;
    s->ucb_beta = GT_BO_DEFAULT_UCB_BETA;
    s->ucb_delta = GT_BO_DEFAULT_UCB_DELTA;
    s->acq_xi = 0.01;
    s->noise_sd = GT_GP_DEFAULT_NOISE_SD;
    s->noise_sd_min = GT_GP_DEFAULT_NOISE_SD_MIN;
    s->noise_sd_max = GT_GP_DEFAULT_NOISE_SD_MAX;
    s->log_cost = 1;
    s->refit_every = 1;
    s->refit_evals = GT_BO_DEFAULT_REFIT_EVALS;
    s->refit_full_every = GT_BO_DEFAULT_REFIT_FULL_EVERY;
    s->refit_full_evals = GT_BO_DEFAULT_REFIT_FULL_EVALS;
    s->refit_starts = GT_BO_DEFAULT_REFIT_STARTS;
    s->refit_warm = 1;
    s->incremental = 1;
    s->acq_starts = GT_BO_DEFAULT_ACQ_STARTS;
    s->acq_candidates = GT_BO_DEFAULT_ACQ_CANDIDATES;
    s->acq_evals = GT_BO_DEFAULT_ACQ_EVALS;
    s->dda_gamma = GT_BO_DEFAULT_DDA_GAMMA;
    s->dda_cap = GT_BO_DEFAULT_DDA_CAP;
    s->dda_tol = GT_BO_DEFAULT_DDA_TOL;
    s->dda_min = GT_BO_DEFAULT_DDA_MIN;
    s->gp_lengthscale = GT_GP_DEFAULT_LENGTHSCALE;
    s->gp_ls_sqrt_dim = 0;
    s->grow_successes = GT_BO_DEFAULT_GROW_SUCCESSES;
    s->grow_frac = GT_BO_DEFAULT_GROW_FRAC;
    s->grow_tol = GT_BO_DEFAULT_GROW_TOL;
    s->grow_rel = GT_BO_DEFAULT_GROW_REL;
    s->grow_agree = 1;
    s->flat_rel = GT_BO_DEFAULT_FLAT_REL;
    s->flat_window = GT_BO_DEFAULT_FLAT_WINDOW;
    s->flat_frac = GT_BO_DEFAULT_FLAT_FRAC;
    s->vd_period = 0;
    s->ubq_box_factor = GT_BO_DEFAULT_UBQ_BOX_FACTOR;
    s->param_dim = 0;
    s->map = GT_BO_MAP_IDENTITY;
    s->seed = 1;
}

gt_status gt_bo_settings_validate(const gt_bo_settings *s, const char **why) {
    const char *w = nullptr;
    gt_status st = GT_E_INVALID_ARG;
#define BAD(cond, text) else if (cond) w = text
    if (!s) w = "settings pointer is NULL";
    else if (s->dim < 1 || s->dim > GT_MAX_DIM) { w = "dim must be in 1..GT_MAX_DIM"; st = GT_E_DIMENSION; }
    else if (s->param_dim < 0 || s->param_dim > GT_MAX_DIM) { w = "param_dim must be in 0..GT_MAX_DIM"; st = GT_E_DIMENSION; }
    BAD(enum_int(s->domain) < GT_BO_VANILLA || enum_int(s->domain) > GT_BO_REMBO, "domain is not a gt_bo_domain");
    BAD(enum_int(s->kernel) != GT_GP_SE_ARD && enum_int(s->kernel) != GT_GP_MATERN52_ARD, "kernel is not a gt_gp_kernel");
    BAD(enum_int(s->acq) < GT_ACQ_UCB || enum_int(s->acq) > GT_ACQ_PI, "acq is not a gt_acq_kind");
    BAD(enum_int(s->ucb_schedule) != GT_BO_UCB_CONSTANT && enum_int(s->ucb_schedule) != GT_BO_UCB_SRINIVAS, "ucb_schedule is not a gt_bo_ucb_schedule");
    BAD(!(s->ucb_beta > 0) || !std::isfinite(s->ucb_beta), "ucb_beta must be positive and finite");
    BAD(!(s->ucb_delta > 0 && s->ucb_delta < 1), "ucb_delta must lie in (0, 1)");
    BAD(!(s->acq_xi >= 0) || !std::isfinite(s->acq_xi), "acq_xi must be >= 0 and finite");
    BAD(!(s->noise_sd_min > 0) || !(s->noise_sd_max >= s->noise_sd_min) || !std::isfinite(s->noise_sd_max), "need 0 < noise_sd_min <= noise_sd_max finite");
    BAD(!(s->noise_sd >= s->noise_sd_min && s->noise_sd <= s->noise_sd_max), "noise_sd must lie in [noise_sd_min, noise_sd_max]");
    BAD(s->log_cost != 0 && s->log_cost != 1, "log_cost must be 0 or 1");
    BAD(s->refit_every < 0 || s->refit_full_every < 0, "refit_every and refit_full_every must be >= 0");
    BAD(s->refit_evals < 1 || s->refit_full_evals < 1, "refit_evals and refit_full_evals must be >= 1");
    BAD(s->refit_starts < 0 || s->refit_starts > GT_MAX_STARTS, "refit_starts must be in 0..GT_MAX_STARTS");
    BAD((s->refit_warm != 0 && s->refit_warm != 1) || (s->incremental != 0 && s->incremental != 1), "refit_warm and incremental must be 0 or 1");
    BAD(s->acq_starts < 1 || s->acq_starts > GT_MAX_STARTS, "acq_starts must be in 1..GT_MAX_STARTS");
    BAD(s->acq_candidates < 1 || s->acq_candidates > GT_BO_MAX_CANDIDATES, "acq_candidates must be in 1..GT_BO_MAX_CANDIDATES");
    BAD(s->acq_evals < 1, "acq_evals must be >= 1");
    BAD(!(s->dda_gamma > 0) || !std::isfinite(s->dda_gamma), "dda_gamma must be positive and finite");
    BAD(!(s->dda_cap > 0) || !std::isfinite(s->dda_cap), "dda_cap must be positive and finite");
    BAD(!(s->dda_tol >= 0 && s->dda_tol < 0.5), "dda_tol must lie in [0, 0.5)");
    BAD(!(s->dda_min >= 0) || !std::isfinite(s->dda_min), "dda_min must be >= 0 and finite");
    BAD(s->grow_successes < 0, "grow_successes must be >= 0");
    BAD(!(s->gp_lengthscale > 0) || !std::isfinite(s->gp_lengthscale), "gp_lengthscale must be positive and finite");
    BAD(s->gp_ls_sqrt_dim != 0 && s->gp_ls_sqrt_dim != 1, "gp_ls_sqrt_dim must be 0 or 1");
    BAD(!(s->grow_frac > 0) || !std::isfinite(s->grow_frac), "grow_frac must be positive and finite");
    BAD(!(s->grow_tol >= 0 && s->grow_tol < 0.5), "grow_tol must lie in [0, 0.5)");
    BAD(!(s->grow_rel >= 0) || !std::isfinite(s->grow_rel), "grow_rel must be >= 0 and finite");
    BAD(s->grow_agree != 0 && s->grow_agree != 1, "grow_agree must be 0 or 1");
    BAD(!(s->flat_rel >= 0) || !std::isfinite(s->flat_rel), "flat_rel must be >= 0 and finite");
    BAD(s->flat_window < 2 || s->flat_window > GT_MAX_OBS, "flat_window must be in 2..GT_MAX_OBS");
    BAD(!(s->flat_frac > 0) || !std::isfinite(s->flat_frac), "flat_frac must be positive and finite");
    BAD(s->vd_period < 0, "vd_period must be >= 0");
    BAD(!(s->ubq_box_factor >= 1) || !std::isfinite(s->ubq_box_factor), "ubq_box_factor must be >= 1 and finite");
    BAD(enum_int(s->map) != GT_BO_MAP_IDENTITY && enum_int(s->map) != GT_BO_MAP_AFFINE, "map is not a gt_bo_map");
#undef BAD
    if (!w && s->domain != GT_BO_REMBO) {  // enums are valid from here on
        for (int k = 0; k < s->dim && !w; ++k) {
            if (!std::isfinite(s->lo[k]) || !std::isfinite(s->hi[k]) || !(s->lo[k] < s->hi[k])) w = "box needs finite lo[i] < hi[i]";
            else if (std::isnan(s->clamp_lo[k]) || std::isnan(s->clamp_hi[k]) || !(s->clamp_lo[k] <= s->lo[k]) || !(s->clamp_hi[k] >= s->hi[k])) w = "clamp bounds need clamp_lo[i] <= lo[i] < hi[i] <= clamp_hi[i]";
        }
    }
    if (!w) {
        int D = s->param_dim;
        if (s->domain == GT_BO_REMBO) {
            if (D < 1) { w = "REMBO needs param_dim >= 1"; st = GT_E_DIMENSION; }
            else if (!finite_arr(s->map_c, D)) w = "REMBO needs finite map_c";
            else
                for (int i = 0; i < D && !w; ++i)
                    if (!(s->rembo_half[i] > 0) || !std::isfinite(s->rembo_half[i])) w = "REMBO needs rembo_half[i] > 0 finite";
        } else if (s->map == GT_BO_MAP_AFFINE) {
            if (D < 1) { w = "affine map needs param_dim >= 1"; st = GT_E_DIMENSION; }
            else if (!finite_arr(s->map_c, D) || !finite_arr(s->map_T, D * s->dim)) w = "affine map needs finite map_c and map_T";
        } else if (D != 0 && D != s->dim) {
            w = "identity map needs param_dim 0 or dim";
            st = GT_E_DIMENSION;
        }
    }
    if (why) *why = w ? w : "";
    return w ? st : GT_OK;
}

} /* extern "C" */
