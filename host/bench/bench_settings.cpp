// `gaintune bench --set key=value`: the tuner settings a study may vary (contract in
// bench_settings.h).
#include "bench_settings.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace {

bool parse_double(const char *s, double *out) {
    char *end;
    errno = 0;
    double v = std::strtod(s, &end);
    if (errno || end == s || *end || !std::isfinite(v)) return false;
    *out = v;
    return true;
}

}  // namespace

// `--set key=value[,key=value]`: the settings the choices study varies. Applies to every method.
bool bench_apply_set(gt_tuner_settings *s, const std::string &kv, std::string *err) {
    size_t eq = kv.find('=');
    if (eq == std::string::npos) { *err = "expected key=value in '" + kv + "'"; return false; }
    std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
    double x;
    if (k == "scale") {
        if (v == "std") s->scale = GT_KDOMAIN_SCALE_STD;
        else if (v == "eigenvalue") s->scale = GT_KDOMAIN_SCALE_EIGENVALUE;
        else { *err = "scale must be std or eigenvalue"; return false; }
        return true;
    }
    if (k == "ucb") {
        if (v == "constant") s->ucb_schedule = GT_BO_UCB_CONSTANT;
        else if (v == "srinivas") s->ucb_schedule = GT_BO_UCB_SRINIVAS;
        else { *err = "ucb must be constant or srinivas"; return false; }
        return true;
    }
    if (k == "base") {
        if (v == "pca") s->base_domain = GT_KDOMAIN_PCA;
        else if (v == "indep") s->base_domain = GT_KDOMAIN_INDEP;
        else { *err = "base must be pca or indep"; return false; }
        return true;
    }
    if (k == "abort") {
        if (v == "penalty") s->abort_cost = GT_TUNER_ABORT_PENALTY;
        else if (v == "extrapolate") s->abort_cost = GT_TUNER_ABORT_EXTRAPOLATE;
        else if (v == "until-completed") s->abort_cost = GT_TUNER_ABORT_EXTRAPOLATE_UNTIL_COMPLETED;
        else { *err = "abort must be penalty, extrapolate or until-completed"; return false; }
        return true;
    }
    if (!parse_double(v.c_str(), &x)) { *err = "bad number in '" + kv + "'"; return false; }
    if (k == "beta") s->beta = x;
    else if (k == "gamma") s->dda_gamma = x;
    else if (k == "cap") s->dda_cap = x;
    else if (k == "ucb_beta") s->ucb_beta = x;
    else if (k == "refit_every") s->refit_every = (int)x;
    else if (k == "refit_full_every") s->refit_full_every = (int)x;
    else if (k == "precheck") s->precheck = (int)x;
    else if (k == "threshold") s->precheck_threshold = x;
    else if (k == "filter_hz") s->precheck_filter_hz = x;
    else if (k == "samples") s->model_samples = (int)x;
    else if (k == "ab_beta") s->ab_beta = x;
    else if (k == "qr_decades") s->qr_decades = x;
    else if (k == "vanilla_rel") s->vanilla_rel = x;
    else if (k == "vd_every") s->vd_every = (int)x;
    else if (k == "posterior_scale") s->posterior_scale = x;
    else if (k == "calib_inflate") s->calib_inflate = (int)x;
    else if (k == "precheck_calibrated") s->precheck_calibrated = (int)x;
    else if (k == "calib_horizon") s->calib.horizon = (int)x;
    else if (k == "calib_coverage") s->calib.coverage = x;
    else if (k == "calib_folds") s->calib.folds = (int)x;
    else if (k == "calib_marginal") s->calib.marginal = (int)x;
    else if (k == "dda_min") s->dda_min = x;
    else if (k == "grow") s->grow_successes = (int)x;
    else if (k == "grow_frac") s->grow_frac = x;
    else if (k == "grow_agree") s->grow_agree = (int)x;
    else if (k == "ls_sqrt_dim") s->ls_sqrt_dim = (int)x;
    else if (k == "flat") s->flat_rel = x;
    else if (k == "flat_window") s->flat_window = (int)x;
    else if (k == "flat_frac") s->flat_frac = x;
    else if (k == "learn") s->learn = (int)x;
    else if (k == "flat_accel") s->flat_accel = x;
    else if (k == "flat_norm") s->flat_dim_norm = (int)x;
    else if (k == "flat_gp") s->flat_gp = (int)x;
    else if (k == "flat_gp_kappa") s->flat_gp_kappa = x;
    else if (k == "flat_gp_frac") s->flat_gp_frac = x;
    else if (k == "shrink") s->shrink_fails = (int)x;
    else if (k == "shrink_rel") s->shrink_rel = x;
    else if (k == "shrink_frac") s->shrink_frac = x;
    else if (k == "shrink_min") s->shrink_min = x;
    else if (k == "shrink_penalty") s->shrink_penalty = (int)x;
    else if (k == "risk") s->risk_max = x;
    else { *err = "unknown setting '" + k + "'"; return false; }
    return true;
}

