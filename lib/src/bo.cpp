#include "gaintune/gt_bo.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "gaintune/gt_domain.h"
#include "gaintune/gt_opt.h"
#include "gaintune/gt_rng.h"
#include "bo_batch.hpp"

#include "bo_internal.hpp"

using gt_bo_detail::DM;
using gt_bo_detail::NM;
using gt_bo_detail::NSTART;
using gt_bo_detail::REMBO_STREAM;

namespace {

void say(const gt_bo *bo, const char *m) {
    gt_bo *b = const_cast<gt_bo *>(bo);
    std::snprintf(b->msg, sizeof b->msg, "%s", m);
}

void say_idx(const gt_bo *bo, const char *what, int i) {
    gt_bo *b = const_cast<gt_bo *>(bo);
    std::snprintf(b->msg, sizeof b->msg, "%s[%d] is not finite", what, i);
}

inline double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

enum class Obj { Mean, Acq };

struct Ctx {
    gt_bo *bo;
    Obj kind;
};

double objective(void *user, const double *z, double *grad) {
    Ctx *c = static_cast<Ctx *>(user);
    gt_bo *bo = c->bo;
    const int d = bo->d;
    double mu, var, dmu[DM], dvar[DM];
    if (c->kind == Obj::Mean) {
        if (gt_gp_predict(bo->gp, z, &mu, nullptr, grad ? dmu : nullptr, nullptr) != GT_OK) return NAN;
        if (grad)
            for (int k = 0; k < d; ++k) grad[k] = dmu[k];
        return mu;
    }
    if (gt_gp_predict(bo->gp, z, &mu, &var, grad ? dmu : nullptr, grad ? dvar : nullptr) != GT_OK) return NAN;
    double am, av;
    double a = gt_acq_eval(&bo->acq, mu, var, &am, &av);
    if (grad)
        for (int k = 0; k < d; ++k) grad[k] = am * dmu[k] + av * dvar[k];
    return a;
}

// Minimises the objective on the current box: the forced starts, plus the best `starts` of
// `ncand` R_d quasi-random points (Cranley–Patterson shift from rng), each refined by gt_opt.
void multistart(gt_bo *bo, Obj kind, gt_rng *rng, int ncand, int starts, int evals,
                const double *const *forced, int nforced, double *xbest, double *fbest) {
    const int d = bo->d;
    Ctx ctx{bo, kind};
    int cnt = 0;
    double shift[DM];
    for (int k = 0; k < d; ++k) shift[k] = gt_rng_uniform(rng);
    for (int c = 0; c < ncand; ++c) {
        for (int k = 0; k < d; ++k) {
            double u = shift[k] + (c + 1) * bo->rd[k];
            u -= std::floor(u);
            bo->xs[k] = bo->lo[k] + u * (bo->hi[k] - bo->lo[k]);
        }
        double v = objective(&ctx, bo->xs, nullptr);
        if (!std::isfinite(v)) continue;
        if (cnt < starts) {
            ++cnt;
        } else if (!(v < bo->topv[cnt - 1])) {
            continue;
        }
        int i = cnt - 1;  // insertion into the sorted top list
        while (i > 0 && bo->topv[i - 1] > v) {
            bo->topv[i] = bo->topv[i - 1];
            std::memcpy(bo->top[i], bo->top[i - 1], sizeof(double) * d);
            --i;
        }
        bo->topv[i] = v;
        std::memcpy(bo->top[i], bo->xs, sizeof(double) * d);
    }
    gt_opt_settings os;
    gt_opt_settings_default(&os);
    os.max_evals = evals;
    os.max_iter = evals;
    os.pgtol = 1e-7;
    os.ftol = 1e-12;
    *fbest = INFINITY;
    for (int s = 0; s < nforced + cnt; ++s) {
        const double *x0 = s < nforced ? forced[s] : bo->top[s - nforced];
        for (int k = 0; k < d; ++k) bo->xs[k] = clampd(x0[k], bo->lo[k], bo->hi[k]);
        gt_opt_result res;
        if (gt_opt_minimize(&os, d, bo->lo, bo->hi, objective, &ctx, bo->xs, &bo->ow, &res) != GT_OK) continue;
        if (res.f < *fbest) {
            *fbest = res.f;
            std::memcpy(xbest, bo->xs, sizeof(double) * d);
        }
    }
    if (!(*fbest < INFINITY))  // nothing finite: fall back to the centre
        for (int k = 0; k < d; ++k) xbest[k] = 0.5 * (bo->lo[k] + bo->hi[k]);
}

constexpr int BEST_STARTS = 3;  // lowest observations used as forced starts

// Forced starts: θ* (when known) and the BEST_STARTS lowest observations (ties: earliest).
int forced_starts(const gt_bo *bo, const double **forced) {
    int m = 0, idx[BEST_STARTS];
    if (bo->have_tstar) forced[m++] = bo->tstar;
    int k = 0;
    for (int j = 0; j < bo->n; ++j) {
        int pos = k < BEST_STARTS ? k++ : BEST_STARTS;
        if (pos == BEST_STARTS && !(bo->J[j] < bo->J[idx[BEST_STARTS - 1]])) continue;
        if (pos == BEST_STARTS) pos = BEST_STARTS - 1;
        while (pos > 0 && bo->J[idx[pos - 1]] > bo->J[j]) {
            idx[pos] = idx[pos - 1];
            --pos;
        }
        idx[pos] = j;
    }
    for (int i = 0; i < k; ++i) forced[m++] = bo->Z[idx[i]];
    return m;
}

void find_optimum(gt_bo *bo, double *out) {
    gt_rng rng;
    gt_rng_seed_stream(&rng, bo->s.seed, 3 * (uint64_t)bo->n + 1);
    const double *forced[BEST_STARTS + 1];
    int nf = forced_starts(bo, forced);
    double f;
    int ncand = bo->s.acq_candidates / 4 > 8 ? bo->s.acq_candidates / 4 : 8;
    multistart(bo, Obj::Mean, &rng, ncand, 2, bo->s.acq_evals, forced, nf, out, &f);
}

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

// Acquisition parameters for the current data. n = 0 happens only for batch suggestions (the
// GP holds fantasies): β at t = 1, incumbent 0 (the prior mean's minimum).
void prepare_acq(gt_bo *bo) {
    const int n = bo->n, d = bo->d;
    gt_acq_params &p = bo->acq;
    p.kind = bo->s.acq;
    p.beta = bo->s.adapt.ucb_schedule == GT_BO_UCB_SRINIVAS ? gt_acq_srinivas_beta(n > 0 ? n : 1, d, bo->s.ucb_delta) : bo->s.adapt.ucb_beta;
    p.xi = bo->s.acq_xi;
    p.y_best = INFINITY;
    if (p.kind != GT_ACQ_UCB) {  // incumbent: lowest posterior mean at the observations
        for (int j = 0; j < n; ++j) {
            double mu;
            if (gt_gp_predict(bo->gp, bo->Z[j], &mu, nullptr, nullptr, nullptr) == GT_OK && mu < p.y_best) p.y_best = mu;
        }
        if (n == 0) p.y_best = 0;
    }
}

}  // namespace

extern "C" {

void gt_bo_adapt_default(gt_bo_adapt *a) {
    a->ucb_schedule = GT_BO_UCB_CONSTANT;
    a->ucb_beta = GT_BO_DEFAULT_UCB_BETA;
    a->refit_every = 1;
    a->refit_full_every = GT_BO_DEFAULT_REFIT_FULL_EVERY;
    a->dda_gamma = GT_BO_DEFAULT_DDA_GAMMA;
    a->dda_cap = GT_BO_DEFAULT_DDA_CAP;
    a->vd_period = 0;
    a->flat_rel = GT_BO_DEFAULT_FLAT_REL;
    a->flat_window = GT_BO_DEFAULT_FLAT_WINDOW;
    a->flat_frac = GT_BO_DEFAULT_FLAT_FRAC;
    a->flat_accel = GT_BO_DEFAULT_FLAT_ACCEL;
    a->flat_dim_norm = GT_BO_DEFAULT_FLAT_DIM_NORM;
    a->flat_gp = GT_BO_DEFAULT_FLAT_GP;
    a->flat_gp_kappa = GT_BO_DEFAULT_FLAT_GP_KAPPA;
    a->flat_gp_frac = GT_BO_DEFAULT_FLAT_GP_FRAC;
    a->shrink_fails = GT_BO_DEFAULT_SHRINK_FAILS;
    a->shrink_rel = GT_BO_DEFAULT_SHRINK_REL;
    a->shrink_frac = GT_BO_DEFAULT_SHRINK_FRAC;
    a->shrink_min = GT_BO_DEFAULT_SHRINK_MIN;
    a->gp_ls_sqrt_dim = GT_BO_DEFAULT_GP_LS_SQRT_DIM;
}

void gt_bo_adapt_dda_alone(gt_bo_adapt *a) {
    gt_bo_adapt_default(a);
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
    s->ucb_delta = GT_BO_DEFAULT_UCB_DELTA;
    s->acq_xi = 0.01;
    s->noise_sd = GT_GP_DEFAULT_NOISE_SD;
    s->noise_sd_min = GT_GP_DEFAULT_NOISE_SD_MIN;
    s->noise_sd_max = GT_GP_DEFAULT_NOISE_SD_MAX;
    s->log_cost = 1;
    s->refit_evals = GT_BO_DEFAULT_REFIT_EVALS;
    s->refit_full_evals = GT_BO_DEFAULT_REFIT_FULL_EVALS;
    s->refit_starts = GT_BO_DEFAULT_REFIT_STARTS;
    s->refit_warm = 1;
    s->incremental = 1;
    s->acq_starts = GT_BO_DEFAULT_ACQ_STARTS;
    s->acq_candidates = GT_BO_DEFAULT_ACQ_CANDIDATES;
    s->acq_evals = GT_BO_DEFAULT_ACQ_EVALS;
    s->dda_tol = GT_BO_DEFAULT_DDA_TOL;
    s->gp_lengthscale = GT_GP_DEFAULT_LENGTHSCALE;
    gt_bo_adapt_default(&s->adapt);
    s->ubq_box_factor = GT_BO_DEFAULT_UBQ_BOX_FACTOR;
    s->param_dim = 0;
    s->map = GT_BO_MAP_IDENTITY;
    s->seed = 1;
}

gt_status gt_bo_adapt_validate(const gt_bo_adapt *a, const char **why) {
    const char *w = nullptr;
#define BAD(cond, text) else if (cond) w = text
    if (!a) w = "adaptation settings pointer is NULL";
    BAD(enum_int(a->ucb_schedule) != GT_BO_UCB_CONSTANT && enum_int(a->ucb_schedule) != GT_BO_UCB_SRINIVAS, "ucb_schedule is not a gt_bo_ucb_schedule");
    BAD(!(a->ucb_beta > 0) || !std::isfinite(a->ucb_beta), "ucb_beta must be positive and finite");
    BAD(a->refit_every < 0 || a->refit_full_every < 0, "refit_every and refit_full_every must be >= 0");
    BAD(!(a->dda_gamma > 0) || !std::isfinite(a->dda_gamma), "dda_gamma must be positive and finite");
    BAD(!(a->dda_cap > 0) || !std::isfinite(a->dda_cap), "dda_cap must be positive and finite");
    BAD(a->gp_ls_sqrt_dim != 0 && a->gp_ls_sqrt_dim != 1, "gp_ls_sqrt_dim must be 0 or 1");
    BAD(!(a->flat_rel >= 0) || !std::isfinite(a->flat_rel), "flat_rel must be >= 0 and finite");
    BAD(a->flat_window < 2 || a->flat_window > GT_MAX_OBS, "flat_window must be in 2..GT_MAX_OBS");
    BAD(!(a->flat_frac > 0) || !std::isfinite(a->flat_frac), "flat_frac must be positive and finite");
    BAD(!(a->flat_accel >= 1) || !std::isfinite(a->flat_accel), "flat_accel must be >= 1 and finite");
    BAD(a->flat_gp != 0 && a->flat_gp != 1, "flat_gp must be 0 or 1");
    BAD(!(a->flat_gp_kappa >= 0) || !std::isfinite(a->flat_gp_kappa), "flat_gp_kappa must be >= 0 and finite");
    BAD(!(a->flat_gp_frac > 0) || !std::isfinite(a->flat_gp_frac), "flat_gp_frac must be > 0 and finite");
    BAD(a->flat_dim_norm != 0 && a->flat_dim_norm != 1, "flat_dim_norm must be 0 or 1");
    BAD(a->shrink_fails < 0, "shrink_fails must be >= 0");
    BAD(!(a->shrink_rel >= 0) || !std::isfinite(a->shrink_rel), "shrink_rel must be >= 0 and finite");
    BAD(!(a->shrink_frac > 0 && a->shrink_frac < 1), "shrink_frac must lie in (0, 1)");
    BAD(!(a->shrink_min > 0 && a->shrink_min <= 1), "shrink_min must lie in (0, 1]");
    BAD(a->vd_period < 0, "vd_period must be >= 0");
#undef BAD
    if (why) *why = w;
    return w ? GT_E_INVALID_ARG : GT_OK;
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
    BAD(!(s->ucb_delta > 0 && s->ucb_delta < 1), "ucb_delta must lie in (0, 1)");
    BAD(!(s->acq_xi >= 0) || !std::isfinite(s->acq_xi), "acq_xi must be >= 0 and finite");
    BAD(!(s->noise_sd_min > 0) || !(s->noise_sd_max >= s->noise_sd_min) || !std::isfinite(s->noise_sd_max), "need 0 < noise_sd_min <= noise_sd_max finite");
    BAD(!(s->noise_sd >= s->noise_sd_min && s->noise_sd <= s->noise_sd_max), "noise_sd must lie in [noise_sd_min, noise_sd_max]");
    BAD(s->log_cost != 0 && s->log_cost != 1, "log_cost must be 0 or 1");
    BAD(s->refit_evals < 1 || s->refit_full_evals < 1, "refit_evals and refit_full_evals must be >= 1");
    BAD(s->refit_starts < 0 || s->refit_starts > GT_MAX_STARTS, "refit_starts must be in 0..GT_MAX_STARTS");
    BAD((s->refit_warm != 0 && s->refit_warm != 1) || (s->incremental != 0 && s->incremental != 1), "refit_warm and incremental must be 0 or 1");
    BAD(s->acq_starts < 1 || s->acq_starts > GT_MAX_STARTS, "acq_starts must be in 1..GT_MAX_STARTS");
    BAD(s->acq_candidates < 1 || s->acq_candidates > GT_BO_MAX_CANDIDATES, "acq_candidates must be in 1..GT_BO_MAX_CANDIDATES");
    BAD(s->acq_evals < 1, "acq_evals must be >= 1");
    BAD(!(s->dda_tol >= 0 && s->dda_tol < 0.5), "dda_tol must lie in [0, 0.5)");
    BAD(!(s->gp_lengthscale > 0) || !std::isfinite(s->gp_lengthscale), "gp_lengthscale must be positive and finite");
    BAD(!(s->ubq_box_factor >= 1) || !std::isfinite(s->ubq_box_factor), "ubq_box_factor must be >= 1 and finite");
    BAD(enum_int(s->map) != GT_BO_MAP_IDENTITY && enum_int(s->map) != GT_BO_MAP_AFFINE, "map is not a gt_bo_map");
#undef BAD
    if (!w && gt_bo_adapt_validate(&s->adapt, &w) != GT_OK) st = GT_E_INVALID_ARG;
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

gt_bo *gt_bo_create(const gt_bo_settings *s, gt_status *st) {
    gt_status v = gt_bo_settings_validate(s, nullptr);
    if (v != GT_OK) {
        if (st) *st = v;
        return nullptr;
    }
    gt_bo *bo = static_cast<gt_bo *>(std::calloc(1, sizeof(gt_bo)));
    if (!bo) {
        if (st) *st = GT_E_CAPACITY;
        return nullptr;
    }
    bo->s = *s;
    const int d = s->dim;
    bo->d = d;
    bo->D = s->param_dim ? s->param_dim : d;
    gt_gp_settings gs;
    gt_gp_settings_default(&gs, d);
    gs.kernel = s->kernel;
    gs.noise_sd = s->noise_sd;
    gs.noise_sd_min = s->noise_sd_min;
    gs.noise_sd_max = s->noise_sd_max;
    gs.lengthscale = s->gp_lengthscale * (s->adapt.gp_ls_sqrt_dim ? std::sqrt((double)d) : 1.0);
    if (gs.lengthscale > gs.ls_max) gs.lengthscale = gs.ls_max;
    for (int k = 0; k < d; ++k) {
        double lo = s->lo[k], hi = s->hi[k];
        if (s->domain == GT_BO_REMBO) {
            lo = -std::sqrt((double)d);
            hi = -lo;
        } else if (s->domain == GT_BO_UBQ) {
            double c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
            gs.quadratic_mean = 1;
            gs.mean_c[k] = c;
            gs.mean_w[k] = h;
            lo = std::fmax(c - s->ubq_box_factor * h, s->clamp_lo[k]);
            hi = std::fmin(c + s->ubq_box_factor * h, s->clamp_hi[k]);
        }
        bo->lo[k] = gs.lo[k] = lo;
        bo->hi[k] = gs.hi[k] = hi;
    }
    bo->gp = gt_gp_create(&gs, &v);
    bo->batch = bo->gp ? gt::bo_batch_create(s->acq_candidates) : nullptr;
    if (!bo->batch) {
        gt_gp_destroy(bo->gp);
        if (bo->gp) v = GT_E_CAPACITY;
        std::free(bo);
        if (st) *st = v;
        return nullptr;
    }
    if (s->domain == GT_BO_REMBO) {
        gt_rng r;
        gt_rng_seed_stream(&r, s->seed, REMBO_STREAM);
        gt_domain_rembo_matrix(bo->D, d, &r, bo->A);
    }
    // R_d (Roberts 2018): φ_d is the positive root of x^(d+1) = x + 1; α_k = φ_d^-(k+1) mod 1.
    double phi = 2.0;
    for (int it = 0; it < 60; ++it) phi = std::pow(1.0 + phi, 1.0 / (d + 1));
    for (int k = 0; k < d; ++k) {
        double a = std::pow(1.0 / phi, k + 1);
        bo->rd[k] = a - std::floor(a);
    }
    bo->msg[0] = 0;
    if (st) *st = GT_OK;
    return bo;
}

void gt_bo_destroy(gt_bo *bo) {
    if (!bo) return;
    gt_gp_destroy(bo->gp);
    gt::bo_batch_destroy(bo->batch);
    std::free(bo);
}

gt_status gt_bo_suggest(gt_bo *bo, double *z_out) {
    if (!bo || !z_out) return GT_E_INVALID_ARG;
    const int d = bo->d, n = bo->n;
    if (n == 0) {  // the initial box centre (REMBO: y = 0, θ = c), before any safety box
        for (int k = 0; k < d; ++k)
            z_out[k] = bo->s.domain == GT_BO_REMBO ? 0.0 : 0.5 * (bo->s.lo[k] + bo->s.hi[k]);
        bo->msg[0] = 0;
        return GT_OK;
    }
    prepare_acq(bo);
    gt_rng rng;
    gt_rng_seed_stream(&rng, bo->s.seed, 3 * (uint64_t)n + 2);
    const double *forced[BEST_STARTS + 1];
    int nf = forced_starts(bo, forced);
    double f;
    multistart(bo, Obj::Acq, &rng, bo->s.acq_candidates, bo->s.acq_starts, bo->s.acq_evals, forced, nf,
               bo->xb, &f);
    std::memcpy(z_out, bo->xb, sizeof(double) * d);
    bo->msg[0] = 0;
    return GT_OK;
}

namespace {

gt_status observe(gt_bo *bo, const double *z, double J, bool failed) {
    if (!z) { say(bo, "observe: z is NULL"); return GT_E_INVALID_ARG; }
    const int d = bo->d;
    for (int k = 0; k < d; ++k)
        if (!std::isfinite(z[k])) { say_idx(bo, "observe: z", k); return GT_E_NOT_FINITE; }
    if (!std::isfinite(J)) { say(bo, "observe: cost J is not finite"); return GT_E_NOT_FINITE; }
    if (bo->s.log_cost && !(J > 0)) { say(bo, "observe: cost J must be > 0 (the GP models log J)"); return GT_E_NOT_POSITIVE; }
    if (bo->n >= GT_MAX_OBS) { say(bo, "observe: GT_MAX_OBS observations already stored"); return GT_E_CAPACITY; }
    double y = bo->s.log_cost ? std::log(J) : J;
    gt_status st = gt_gp_add(bo->gp, z, y);
    if (st == GT_OK && !bo->s.incremental) st = gt_gp_refactor(bo->gp);  // same factor, O(n³)
    if (st != GT_OK) { say(bo, "observe: kernel matrix lost positive definiteness (pivot <= 0)"); return st; }
    const int i = bo->n;
    std::memcpy(bo->Z[i], z, sizeof(double) * d);
    bo->J[i] = J;
    if (i > 0) {
        const double jb = bo->J[bo->best], ab = std::fabs(jb);
        bo->fails = failed || J > jb + bo->s.adapt.shrink_rel * ab ? bo->fails + 1 : 0;
        if (J < jb - bo->s.adapt.flat_rel * ab) bo->flat_streak = 0;
    }
    if (i == 0 || J < bo->J[bo->best]) bo->best = i;
    bo->n = i + 1;
    const int n = bo->n;
    const gt_bo_settings &s = bo->s;
    // Hyperparameters: a warm local refit on most observations, a multi-start one on schedule.
    if (n >= 2) {
        gt_gp_fit_settings fs;
        gt_rng rng;
        gt_rng_seed_stream(&rng, s.seed, 3 * (uint64_t)n);
        fs.warm_start = s.refit_warm;
        bool go = false;
        if (s.adapt.refit_full_every > 0 && n % s.adapt.refit_full_every == 0) {
            fs.random_starts = s.refit_starts;
            fs.max_evals = s.refit_full_evals;
            go = true;
        } else if (s.adapt.refit_every > 0 && n % s.adapt.refit_every == 0) {
            fs.random_starts = 0;
            fs.max_evals = s.refit_evals;
            go = true;
        }
        if (go) {
            gt_status fst = gt_gp_fit(bo->gp, &fs, &rng);
            (void)fst;  // on failure the previous fit stays, which is still a valid model
        }
    }
    find_optimum(bo, bo->tmp);
    std::memcpy(bo->tstar, bo->tmp, sizeof(double) * d);
    bo->have_tstar = 1;
    gt_bo_detail::grow_box(bo);
    bo->msg[0] = 0;
    return GT_OK;
}

}  // namespace

gt_status gt_bo_observe(gt_bo *bo, const double *z, double J) {
    if (!bo) return GT_E_INVALID_ARG;
    return observe(bo, z, J, false);
}

gt_status gt_bo_observe_failed(gt_bo *bo, const double *z, double J) {
    if (!bo) return GT_E_INVALID_ARG;
    return observe(bo, z, J, true);
}

gt_status gt_bo_observe_n(gt_bo *bo, const double *z, int n, double J) {
    if (!bo) return GT_E_INVALID_ARG;
    if (n != bo->d) {
        std::snprintf(bo->msg, sizeof bo->msg, "observe: z has %d entries, the search space %d", n, bo->d);
        return GT_E_DIMENSION;
    }
    return gt_bo_observe(bo, z, J);
}

gt_status gt_bo_best(const gt_bo *bo, double *z_out, double *J) {
    if (!bo) return GT_E_INVALID_ARG;
    if (bo->n == 0) { say(bo, "best: no observation yet"); return GT_E_STATE; }
    if (z_out) std::memcpy(z_out, bo->Z[bo->best], sizeof(double) * bo->d);
    if (J) *J = bo->J[bo->best];
    return GT_OK;
}

gt_status gt_bo_optimum(gt_bo *bo, double *z_out) {
    if (!bo || !z_out) return GT_E_INVALID_ARG;
    if (bo->n == 0) { say(bo, "optimum: no observation yet"); return GT_E_STATE; }
    find_optimum(bo, bo->xb);
    std::memcpy(z_out, bo->xb, sizeof(double) * bo->d);
    return GT_OK;
}

void gt_bo_box(const gt_bo *bo, double *lo, double *hi) {
    if (lo) std::memcpy(lo, bo->lo, sizeof(double) * bo->d);
    if (hi) std::memcpy(hi, bo->hi, sizeof(double) * bo->d);
}

int gt_bo_count(const gt_bo *bo) { return bo->n; }
int gt_bo_dim(const gt_bo *bo) { return bo->d; }
int gt_bo_param_dim(const gt_bo *bo) { return bo->D; }

gt_status gt_bo_to_param(const gt_bo *bo, const double *z, double *theta) {
    if (!bo || !z || !theta) return GT_E_INVALID_ARG;
    for (int k = 0; k < bo->d; ++k)
        if (!std::isfinite(z[k])) { say_idx(bo, "to_param: z", k); return GT_E_NOT_FINITE; }
    if (bo->s.domain == GT_BO_REMBO)
        gt_domain_rembo_map(bo->D, bo->d, bo->A, bo->s.map_c, bo->s.rembo_half, z, theta);
    else if (bo->s.map == GT_BO_MAP_AFFINE)
        gt_domain_affine_map(bo->D, bo->d, bo->s.map_c, bo->s.map_T, z, theta);
    else
        std::memcpy(theta, z, sizeof(double) * bo->d);
    return GT_OK;
}

int gt_bo_next_event(gt_bo *bo, gt_bo_event *ev) {
    if (!bo || !ev || bo->ev_count == 0) return 0;
    *ev = bo->ev[bo->ev_head];
    ev->dropped = bo->ev_dropped;
    bo->ev_dropped = 0;
    bo->ev_head = (bo->ev_head + 1) % GT_BO_EVENT_QUEUE;
    --bo->ev_count;
    return 1;
}

gt_gp *gt_bo_gp(gt_bo *bo) { return bo->gp; }

} /* extern "C" */

// Batch suggestions (bo_batch.cpp) reach the object through these.
gt::BoBatch *gt::bo_batch_of(gt_bo *bo) { return bo->batch; }
void gt::bo_set_message(gt_bo *bo, const char *m) { say(bo, m); }
const double *gt::bo_rd(const gt_bo *bo) { return bo->rd; }
const gt_bo_settings *gt::bo_settings(const gt_bo *bo) { return &bo->s; }
const gt_acq_params *gt::bo_prepare_acq(gt_bo *bo) {
    prepare_acq(bo);
    return &bo->acq;
}
int gt::bo_forced_starts(const gt_bo *bo, const double **forced) { return forced_starts(bo, forced); }
double gt::bo_acq_value(gt_bo *bo, const double *z) {
    Ctx ctx{bo, Obj::Acq};
    return objective(&ctx, z, nullptr);
}
// One local search of the acquisition from z (clipped into the box), as multistart runs it.
gt_status gt::bo_acq_search(gt_bo *bo, double *z, int evals, double *f, int *used) {
    const int d = bo->d;
    Ctx ctx{bo, Obj::Acq};
    gt_opt_settings os;
    gt_opt_settings_default(&os);
    os.max_evals = evals;
    os.max_iter = evals;
    os.pgtol = 1e-7;
    os.ftol = 1e-12;
    for (int k = 0; k < d; ++k) z[k] = clampd(z[k], bo->lo[k], bo->hi[k]);
    gt_opt_result res;
    gt_status st = gt_opt_minimize(&os, d, bo->lo, bo->hi, objective, &ctx, z, &bo->ow, &res);
    if (st == GT_OK) {
        *f = res.f;
        if (used) *used = res.evals;
    }
    return st;
}

extern "C" {

const char *gt_bo_message(const gt_bo *bo) { return bo ? bo->msg : "bo is NULL"; }

} /* extern "C" */
