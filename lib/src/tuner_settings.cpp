// gt_tuner's settings (defaults, validation) and names (contract in gt_tuner.h).
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "tuner_internal.hpp"

namespace {

const char *const NAMES[GT_TUNER_METHOD_COUNT] = {"k-pca-dda", "k-pca", "k-indep-dda", "k-indep",
                                                  "vanilla", "vd", "ubq", "rembo", "ab", "qr"};
// Further accepted spellings (the daemon config's historical names).
struct Alias {
    const char *name;
    gt_tuner_method method;
};
const Alias ALIASES[] = {{"k-ind-dda", GT_TUNER_K_INDEP_DDA}, {"k-ind", GT_TUNER_K_INDEP}};
const char *const METHOD_LIST =
    "k-pca-dda, k-pca, k-indep-dda (k-ind-dda), k-indep (k-ind), vanilla, vd, ubq, rembo, remboN, ab, qr";

const char *const REASON_NAMES[GT_TUNER_REASON_COUNT] = {
    "none", "dlqr-failed", "z-outside-domain", "K-not-finite", "K-above-k_abs_max",
    "predicted-unstable"};

bool same_name(const char *a, const char *b) {
    for (; *a && *b; ++a, ++b)
        if (std::tolower((unsigned char)*a) != std::tolower((unsigned char)*b)) return false;
    return *a == *b;
}

}  // namespace

extern "C" {

void gt_tuner_settings_default(gt_tuner_settings *s) {
    std::memset(s, 0, sizeof *s);
    s->method = GT_TUNER_K_PCA_DDA;
    s->beta = GT_TUNER_DEFAULT_BETA;
    s->scale = GT_KDOMAIN_SCALE_STD;
    s->model_samples = GT_TUNER_DEFAULT_MODEL_SAMPLES;
    s->base_domain = GT_KDOMAIN_PCA;
    s->dda_gamma = GT_TUNER_DEFAULT_DDA_GAMMA;
    s->dda_cap = GT_TUNER_DEFAULT_DDA_CAP;
    s->vd_every = 0;
    s->rembo_dim = GT_TUNER_DEFAULT_REMBO_DIM;
    s->ab_beta = 0;
    s->qr_decades = 0;
    s->vanilla_rel = GT_TUNER_DEFAULT_VANILLA_REL;
    s->ucb_schedule = GT_BO_UCB_CONSTANT;
    s->ucb_beta = GT_TUNER_DEFAULT_UCB_BETA;
    s->refit_every = 1;
    s->refit_full_every = GT_TUNER_DEFAULT_REFIT_FULL_EVERY;
    s->k_abs_max = GT_TUNER_DEFAULT_K_ABS_MAX;
    s->precheck = GT_TUNER_DEFAULT_PRECHECK;
    s->precheck_threshold = GT_TUNER_DEFAULT_PRECHECK_THRESHOLD;
    s->precheck_samples = GT_TUNER_DEFAULT_PRECHECK_SAMPLES;
    s->precheck_filter_hz = GT_TUNER_DEFAULT_PRECHECK_FILTER_HZ;
    s->precheck_dt = 0;
    s->penalty = 0;
    s->abort_cost = GT_TUNER_DEFAULT_ABORT_COST;
    s->penalty_floor = GT_TUNER_DEFAULT_PENALTY_FLOOR;
    s->posterior_scale = GT_TUNER_DEFAULT_POSTERIOR_SCALE;
    s->calib_inflate = GT_TUNER_DEFAULT_CALIB_INFLATE;
    s->precheck_calibrated = GT_TUNER_DEFAULT_PRECHECK_CALIBRATED;
    gt_calib_settings_default(&s->calib);
    s->dda_min = GT_TUNER_DEFAULT_DDA_MIN;
    s->grow_successes = GT_TUNER_DEFAULT_GROW_SUCCESSES;
    s->grow_frac = GT_TUNER_DEFAULT_GROW_FRAC;
    s->grow_agree = 1;
    s->ls_sqrt_dim = GT_TUNER_DEFAULT_LS_SQRT_DIM;
    s->flat_rel = GT_TUNER_DEFAULT_FLAT_REL;
    s->flat_window = GT_TUNER_DEFAULT_FLAT_WINDOW;
    s->flat_frac = GT_TUNER_DEFAULT_FLAT_FRAC;
    s->learn = GT_TUNER_DEFAULT_LEARN;
    s->flat_accel = GT_TUNER_DEFAULT_FLAT_ACCEL;
    s->flat_dim_norm = GT_TUNER_DEFAULT_FLAT_DIM_NORM;
    s->flat_gp = GT_TUNER_DEFAULT_FLAT_GP;
    s->flat_gp_kappa = GT_TUNER_DEFAULT_FLAT_GP_KAPPA;
    s->flat_gp_frac = GT_TUNER_DEFAULT_FLAT_GP_FRAC;
    s->shrink_fails = GT_TUNER_DEFAULT_SHRINK_FAILS;
    s->shrink_rel = GT_TUNER_DEFAULT_SHRINK_REL;
    s->shrink_frac = GT_TUNER_DEFAULT_SHRINK_FRAC;
    s->shrink_min = GT_TUNER_DEFAULT_SHRINK_MIN;
    s->shrink_penalty = GT_TUNER_DEFAULT_SHRINK_PENALTY;
    s->risk_max = GT_TUNER_DEFAULT_RISK_MAX;
    s->seed = 1;
}

void gt_tuner_settings_paper(gt_tuner_settings *s) {
    s->posterior_scale = 1;
    s->beta = GT_TUNER_PAPER_BETA;
    s->dda_min = 0;
    s->grow_successes = 0;
    s->flat_rel = 0;
    s->flat_accel = 1;
    s->flat_gp = 0;
    s->shrink_fails = 0;
    s->risk_max = 0;
    s->ls_sqrt_dim = 0;
    s->learn = 0;
}

gt_status gt_tuner_settings_validate(const gt_tuner_settings *s, const char **why) {
    const char *w = nullptr;
    gt_status st = GT_E_INVALID_ARG;
#define BAD(cond, text) do { if (!w && (cond)) w = text; } while (0)
    BAD(!s, "settings is NULL");
    if (!w) {
        if (!std::isfinite(s->beta) || !std::isfinite(s->dda_gamma) || !std::isfinite(s->dda_cap) ||
            !std::isfinite(s->ucb_beta) || !std::isfinite(s->precheck_threshold) ||
            !std::isfinite(s->vanilla_rel) || std::isnan(s->k_abs_max) || !std::isfinite(s->penalty) ||
            !std::isfinite(s->ab_beta) || !std::isfinite(s->qr_decades) || !std::isfinite(s->penalty_floor) ||
            !std::isfinite(s->precheck_filter_hz) || !std::isfinite(s->precheck_dt)) {
            w = "a real-valued setting is NaN or infinite";
            st = GT_E_NOT_FINITE;
        }
        BAD(s->method < 0 || s->method >= GT_TUNER_METHOD_COUNT, "method is not a gt_tuner_method");
        BAD(!(s->beta > 0), "beta must be > 0");
        BAD(s->scale != GT_KDOMAIN_SCALE_STD && s->scale != GT_KDOMAIN_SCALE_EIGENVALUE, "scale is not a gt_kdomain_scale");
        BAD(s->model_samples < 2 || s->model_samples > GT_MAX_K_SAMPLES, "model_samples must be in 2..GT_MAX_K_SAMPLES");
        BAD(s->base_domain != GT_KDOMAIN_INDEP && s->base_domain != GT_KDOMAIN_PCA, "base_domain is not a gt_kdomain_kind");
        BAD(!(s->dda_gamma > 0), "dda_gamma must be > 0");
        BAD(!(s->dda_cap > 0), "dda_cap must be > 0");
        BAD(s->vd_every < 0, "vd_every must be >= 0");
        BAD(s->rembo_dim < 1 || s->rembo_dim > GT_MAX_DIM, "rembo_dim must be in 1..GT_MAX_DIM");
        BAD(!(s->vanilla_rel > 0), "vanilla_rel must be > 0");
        for (int i = 0; i < GT_KDOMAIN_MAX_D && !w; ++i)
            BAD(!(s->vanilla_half[i] >= 0) || !std::isfinite(s->vanilla_half[i]), "vanilla_half entries must be finite and >= 0");
        BAD(s->ucb_schedule != GT_BO_UCB_CONSTANT && s->ucb_schedule != GT_BO_UCB_SRINIVAS, "ucb_schedule is not a gt_bo_ucb_schedule");
        BAD(!(s->ucb_beta > 0), "ucb_beta must be > 0");
        BAD(s->refit_every < 0 || s->refit_full_every < 0, "refit_every and refit_full_every must be >= 0");
        BAD(!(s->k_abs_max > 0), "k_abs_max must be > 0 (inf = no bound)");
        BAD(s->penalty_floor < 0, "penalty_floor must be >= 0");
        BAD(s->abort_cost < GT_TUNER_ABORT_PENALTY || s->abort_cost > GT_TUNER_ABORT_EXTRAPOLATE_UNTIL_COMPLETED, "abort_cost is not a gt_tuner_abort_cost");
        BAD(s->precheck != 0 && s->precheck != 1, "precheck must be 0 or 1");
        BAD(!(s->precheck_threshold >= 0 && s->precheck_threshold <= 1), "precheck_threshold must be in [0, 1]");
        BAD(s->precheck_samples < 1 || s->precheck_samples > GT_TUNER_MAX_PRECHECK_SAMPLES, "precheck_samples must be in 1..GT_TUNER_MAX_PRECHECK_SAMPLES");
        BAD(s->precheck_filter_hz < 0, "precheck_filter_hz must be >= 0");
        BAD(s->precheck_filter_hz > 0 && !(s->precheck_dt > 0), "precheck_dt must be > 0 when precheck_filter_hz > 0");
        BAD(!(s->posterior_scale >= 0) || !std::isfinite(s->posterior_scale), "posterior_scale must be 0 (calibrate) or > 0");
        BAD(s->calib_inflate != 0 && s->calib_inflate != 1, "calib_inflate must be 0 or 1");
        BAD(s->precheck_calibrated != 0 && s->precheck_calibrated != 1, "precheck_calibrated must be 0 or 1");
        BAD(!(s->dda_min >= 0) || !std::isfinite(s->dda_min), "dda_min must be >= 0 and finite");
        BAD(s->grow_successes < 0, "grow_successes must be >= 0");
        BAD(!(s->grow_frac > 0) || !std::isfinite(s->grow_frac), "grow_frac must be > 0 and finite");
        BAD(s->grow_agree != 0 && s->grow_agree != 1, "grow_agree must be 0 or 1");
        BAD(s->ls_sqrt_dim != 0 && s->ls_sqrt_dim != 1, "ls_sqrt_dim must be 0 or 1");
        BAD(!(s->flat_rel >= 0) || !std::isfinite(s->flat_rel), "flat_rel must be >= 0 and finite");
        BAD(s->flat_window < 2 || s->flat_window > GT_MAX_OBS, "flat_window must be in 2..GT_MAX_OBS");
        BAD(!(s->flat_frac > 0) || !std::isfinite(s->flat_frac), "flat_frac must be > 0 and finite");
        BAD(s->learn != 0 && s->learn != 1, "learn must be 0 or 1");
        BAD(!(s->flat_accel >= 1) || !std::isfinite(s->flat_accel), "flat_accel must be >= 1 and finite");
        BAD(s->flat_dim_norm != 0 && s->flat_dim_norm != 1, "flat_dim_norm must be 0 or 1");
        BAD(s->flat_gp != 0 && s->flat_gp != 1, "flat_gp must be 0 or 1");
        BAD(!(s->flat_gp_kappa >= 0) || !std::isfinite(s->flat_gp_kappa), "flat_gp_kappa must be >= 0 and finite");
        BAD(!(s->flat_gp_frac > 0) || !std::isfinite(s->flat_gp_frac), "flat_gp_frac must be > 0 and finite");
        BAD(s->shrink_fails < 0, "shrink_fails must be >= 0");
        BAD(!(s->shrink_rel >= 0) || !std::isfinite(s->shrink_rel), "shrink_rel must be >= 0 and finite");
        BAD(!(s->shrink_frac > 0 && s->shrink_frac < 1), "shrink_frac must lie in (0, 1)");
        BAD(!(s->shrink_min > 0 && s->shrink_min <= 1), "shrink_min must lie in (0, 1]");
        BAD(s->shrink_penalty != 0 && s->shrink_penalty != 1, "shrink_penalty must be 0 or 1");
        BAD(!(s->risk_max >= 0 && s->risk_max < 1), "risk_max must lie in [0, 1)");
        const char *cw = nullptr;
        BAD(gt_calib_settings_validate(&s->calib, &cw) != GT_OK, "calib settings are invalid (gt_calib_settings_validate)");
    }
#undef BAD
    if (why) *why = w;
    return w ? st : GT_OK;
}

const char *gt_tuner_method_name(gt_tuner_method m) {
    return (m >= 0 && m < GT_TUNER_METHOD_COUNT) ? NAMES[m] : "unknown";
}

int gt_tuner_method_parse(const char *name, gt_tuner_method *m, int *rembo_dim) {
    if (!name || !m) return -1;
    for (int i = 0; i < GT_TUNER_METHOD_COUNT; ++i)
        if (same_name(name, NAMES[i])) { *m = (gt_tuner_method)i; return 0; }
    for (const Alias &a : ALIASES)
        if (same_name(name, a.name)) { *m = a.method; return 0; }
    if (!std::strncmp(name, "rembo", 5) && name[5]) {
        char *end;
        long v = std::strtol(name + 5, &end, 10);
        if (*end || v < 1 || v > GT_MAX_DIM) return -1;
        *m = GT_TUNER_REMBO;
        if (rembo_dim) *rembo_dim = (int)v;
        return 0;
    }
    return -1;
}

const char *gt_tuner_method_list(void) { return METHOD_LIST; }

const char *gt_tuner_reason_name(gt_tuner_reason r) {
    return (r >= 0 && r < GT_TUNER_REASON_COUNT) ? REASON_NAMES[r] : "unknown";
}

const char *gt_tuner_verdict_name(gt_tuner_verdict v) {
    switch (v) {
    case GT_TUNER_RUN: return "run";
    case GT_TUNER_REJECT_INFEASIBLE: return "rejected: infeasible";
    case GT_TUNER_REJECT_INVALID: return "rejected: invalid gains";
    case GT_TUNER_REJECT_PRECHECK: return "rejected: predicted unstable";
    }
    return "unknown";
}

}  // extern "C"
