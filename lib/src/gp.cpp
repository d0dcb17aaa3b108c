#include "gaintune/gt_gp.h"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "gaintune/gt_opt.h"
#include "gp_internal.hpp"
#include "kernel.hpp"

using namespace gt::gpi;

namespace {

void kernel_row(const gt_gp *gp, const Hyp &hy, const double *U, int i, double *row) {
    const double *ui = U + (size_t)i * DM;
    double g;
    for (int j = 0; j < i; ++j)
        row[j] = gt::kernel_profile(gp->s.kernel, hy.sf2, sqdist(ui, U + (size_t)j * DM, hy.ils2, gp->d), &g);
    row[i] = hy.sf2 + hy.sn2;
}

bool factor_into(const gt_gp *gp, const Hyp &hy, const double *U, double *A) {
    for (int i = 0; i < gp->n; ++i) {
        kernel_row(gp, hy, U, i, A + (size_t)i * NM);
        if (!chol_row(A, i)) return false;
    }
    return true;
}

// Standardisation, residual targets and α for the current factor.
void update_targets(gt_gp *gp) {
    int n = gp->n;
    double mean = 0;
    for (int i = 0; i < n; ++i) mean += gp->y[i];
    mean = n ? mean / n : 0;
    double ss = 0;
    for (int i = 0; i < n; ++i) ss += (gp->y[i] - mean) * (gp->y[i] - mean);
    double sd = n >= 2 ? std::sqrt(ss / n) : 1.0;
    if (!(sd > 1e-12)) sd = 1.0;
    gp->ymean = mean;
    gp->yscale = sd;
    for (int i = 0; i < n; ++i)
        gp->r[i] = (gp->y[i] - mean) / sd - prior_mean(gp, gp->X + (size_t)i * DM, nullptr);
    fwd(gp->L, n, gp->r, gp->alpha);
    bwd_inplace(gp->L, n, gp->alpha);
}

void copy_lower(double *dst, const double *src, int n) {
    for (int i = 0; i < n; ++i) std::memcpy(dst + (size_t)i * NM, src + (size_t)i * NM, sizeof(double) * (i + 1));
}

void set_hyp_bounds(gt_gp *gp) {
    const gt_gp_settings &s = gp->s;
    for (int k = 0; k < gp->d; ++k) {
        gp->hlo[k] = std::log(s.ls_min);
        gp->hhi[k] = std::log(s.ls_max);
    }
    gp->hlo[gp->d] = std::log(SF_MIN);
    gp->hhi[gp->d] = std::log(SF_MAX);
    gp->hlo[gp->d + 1] = std::log(s.noise_sd_min);
    gp->hhi[gp->d + 1] = std::log(s.noise_sd_max);
}

// The enum may hold any int a C caller stored; loading an out-of-range value as the enum type
// is undefined behaviour, so read it as an int.
int kernel_int(const gt_gp_settings *s) {
    int v;
    static_assert(sizeof v == sizeof s->kernel, "enum is int-sized");
    std::memcpy(&v, &s->kernel, sizeof v);
    return v;
}

}  // namespace

extern "C" {

void gt_gp_settings_default(gt_gp_settings *s, int dim) {
    std::memset(s, 0, sizeof *s);
    s->dim = dim;
    s->kernel = GT_GP_MATERN52_ARD;
    s->lengthscale = GT_GP_DEFAULT_LENGTHSCALE;
    s->signal_sd = GT_GP_DEFAULT_SIGNAL_SD;
    s->noise_sd = GT_GP_DEFAULT_NOISE_SD;
    s->noise_sd_min = GT_GP_DEFAULT_NOISE_SD_MIN;
    s->noise_sd_max = GT_GP_DEFAULT_NOISE_SD_MAX;
    s->ls_min = GT_GP_DEFAULT_LS_MIN;
    s->ls_max = GT_GP_DEFAULT_LS_MAX;
    s->prior_log_sd = GT_GP_DEFAULT_PRIOR_LOG_SD;
    for (int k = 0; k < GT_MAX_DIM; ++k) {
        s->mean_w[k] = 1.0;
        s->hi[k] = 1.0;
    }
}

gt_status gt_gp_settings_validate(const gt_gp_settings *s, const char **why) {
    const char *w = nullptr;
    gt_status st = GT_E_INVALID_ARG;
    if (!s) w = "settings pointer is NULL";
    else if (s->dim < 1 || s->dim > GT_MAX_DIM) { w = "dim must be in 1..GT_MAX_DIM"; st = GT_E_DIMENSION; }
    else if (kernel_int(s) != GT_GP_SE_ARD && kernel_int(s) != GT_GP_MATERN52_ARD) w = "kernel is not a gt_gp_kernel";
    else if (!(s->ls_min > 0) || !(s->ls_max >= s->ls_min) || !std::isfinite(s->ls_max)) w = "need 0 < ls_min <= ls_max finite";
    else if (!(s->lengthscale >= s->ls_min && s->lengthscale <= s->ls_max)) w = "lengthscale must lie in [ls_min, ls_max]";
    else if (!(s->signal_sd >= SF_MIN && s->signal_sd <= SF_MAX)) w = "signal_sd must lie in [0.05, 20]";
    else if (!(s->noise_sd_min > 0) || !(s->noise_sd_max >= s->noise_sd_min) || !std::isfinite(s->noise_sd_max)) w = "need 0 < noise_sd_min <= noise_sd_max finite";
    else if (!(s->noise_sd >= s->noise_sd_min && s->noise_sd <= s->noise_sd_max)) w = "noise_sd must lie in [noise_sd_min, noise_sd_max]";
    else if (!(s->prior_log_sd > 0) || !std::isfinite(s->prior_log_sd)) w = "prior_log_sd must be positive and finite";
    else {
        for (int k = 0; k < s->dim && !w; ++k) {
            if (!std::isfinite(s->lo[k]) || !std::isfinite(s->hi[k]) || !(s->lo[k] < s->hi[k])) w = "box needs finite lo[i] < hi[i]";
            else if (s->quadratic_mean && (!std::isfinite(s->mean_c[k]) || !(s->mean_w[k] > 0) || !std::isfinite(s->mean_w[k]))) w = "quadratic mean needs finite mean_c and mean_w > 0";
        }
    }
    if (why) *why = w ? w : "";
    return w ? st : GT_OK;
}

gt_gp *gt_gp_create(const gt_gp_settings *s, gt_status *st) {
    gt_status v = gt_gp_settings_validate(s, nullptr);
    if (v != GT_OK) {
        if (st) *st = v;
        return nullptr;
    }
    gt_gp *gp = static_cast<gt_gp *>(std::calloc(1, sizeof(gt_gp)));
    size_t nd = (size_t)NM * DM, nn = (size_t)NM * NM;
    double *buf = gp ? static_cast<double *>(std::calloc(3 * nd + 3 * nn + 7 * (size_t)NM, sizeof(double))) : nullptr;
    if (!buf) {
        std::free(gp);
        if (st) *st = GT_E_CAPACITY;
        return nullptr;
    }
    gp->buf = buf;
    gp->X = buf; buf += nd;
    gp->U = buf; buf += nd;
    gp->Ut = buf; buf += nd;
    gp->L = buf; buf += nn;
    gp->W = buf; buf += nn;
    gp->W2 = buf; buf += nn;
    gp->y = buf; buf += NM;
    gp->r = buf; buf += NM;
    gp->alpha = buf; buf += NM;
    gp->v1 = buf; buf += NM;
    gp->v2 = buf; buf += NM;
    gp->ks = buf; buf += NM;
    gp->gs = buf;
    gp->s = *s;
    gp->d = s->dim;
    gp->n = 0;
    for (int k = 0; k < gp->d; ++k) {
        gp->lo[k] = s->lo[k];
        gp->w[k] = s->hi[k] - s->lo[k];
    }
    prior_medians(gp, gp->h);
    set_hyp_bounds(gp);
    make_hyp(gp, gp->h, &gp->hy);
    gp->ymean = 0;
    gp->yscale = 1;
    if (st) *st = GT_OK;
    return gp;
}

void gt_gp_destroy(gt_gp *gp) {
    if (!gp) return;
    std::free(gp->buf);
    std::free(gp);
}

int gt_gp_count(const gt_gp *gp) { return gp->n; }
int gt_gp_dim(const gt_gp *gp) { return gp->d; }
int gt_gp_hyper_count(const gt_gp *gp) { return gp->d + 2; }

gt_status gt_gp_add(gt_gp *gp, const double *x, double y) {
    if (!gp || !x) return GT_E_INVALID_ARG;
    gp->nf = 0;  // row n is the first fantasy's
    if (gp->n >= GT_MAX_OBS) return GT_E_CAPACITY;
    if (!std::isfinite(y)) return GT_E_NOT_FINITE;
    for (int k = 0; k < gp->d; ++k)
        if (!std::isfinite(x[k])) return GT_E_NOT_FINITE;
    int i = gp->n;
    double *xi = gp->X + (size_t)i * DM, *ui = gp->U + (size_t)i * DM;
    for (int k = 0; k < gp->d; ++k) {
        xi[k] = x[k];
        ui[k] = (x[k] - gp->lo[k]) / gp->w[k];
    }
    kernel_row(gp, gp->hy, gp->U, i, gp->L + (size_t)i * NM);
    if (!chol_row(gp->L, i)) return GT_E_NOT_PD;  // row i is outside the factor: nothing changed
    gp->y[i] = y;
    gp->n = i + 1;
    update_targets(gp);
    return GT_OK;
}

void gt_gp_clear(gt_gp *gp) {
    gp->n = 0;
    gp->nf = 0;
    gp->ymean = 0;
    gp->yscale = 1;
}

gt_status gt_gp_refactor(gt_gp *gp) {
    gp->nf = 0;
    if (!factor_into(gp, gp->hy, gp->U, gp->W)) return GT_E_NOT_PD;
    copy_lower(gp->L, gp->W, gp->n);
    update_targets(gp);
    return GT_OK;
}

gt_status gt_gp_set_box(gt_gp *gp, const double *lo, const double *hi) {
    if (!gp || !lo || !hi) return GT_E_INVALID_ARG;
    gp->nf = 0;
    for (int k = 0; k < gp->d; ++k) {
        if (!std::isfinite(lo[k]) || !std::isfinite(hi[k])) return GT_E_NOT_FINITE;
        if (!(lo[k] < hi[k])) return GT_E_INVALID_ARG;
    }
    double h[GT_OPT_MAX_N];
    std::memcpy(h, gp->h, sizeof h);
    for (int k = 0; k < gp->d; ++k)
        h[k] = clampd(h[k] + std::log(gp->w[k] / (hi[k] - lo[k])), gp->hlo[k], gp->hhi[k]);
    Hyp hy;
    make_hyp(gp, h, &hy);
    for (int i = 0; i < gp->n; ++i)
        for (int k = 0; k < gp->d; ++k)
            gp->Ut[(size_t)i * DM + k] = (gp->X[(size_t)i * DM + k] - lo[k]) / (hi[k] - lo[k]);
    if (!factor_into(gp, hy, gp->Ut, gp->W)) return GT_E_NOT_PD;
    copy_lower(gp->L, gp->W, gp->n);
    for (int i = 0; i < gp->n; ++i) std::memcpy(gp->U + (size_t)i * DM, gp->Ut + (size_t)i * DM, sizeof(double) * gp->d);
    for (int k = 0; k < gp->d; ++k) {
        gp->lo[k] = lo[k];
        gp->w[k] = hi[k] - lo[k];
    }
    std::memcpy(gp->h, h, sizeof h);
    gp->hy = hy;
    update_targets(gp);
    return GT_OK;
}

void gt_gp_box(const gt_gp *gp, double *lo, double *hi) {
    for (int k = 0; k < gp->d; ++k) {
        lo[k] = gp->lo[k];
        hi[k] = gp->lo[k] + gp->w[k];
    }
}

gt_status gt_gp_set_hyper(gt_gp *gp, const double *h) {
    if (!gp || !h) return GT_E_INVALID_ARG;
    gp->nf = 0;
    for (int j = 0; j < gp->d + 2; ++j)
        if (!std::isfinite(h[j])) return GT_E_NOT_FINITE;
    Hyp hy;
    make_hyp(gp, h, &hy);
    if (!factor_into(gp, hy, gp->U, gp->W)) return GT_E_NOT_PD;
    copy_lower(gp->L, gp->W, gp->n);
    std::memcpy(gp->h, h, sizeof(double) * (gp->d + 2));
    gp->hy = hy;
    update_targets(gp);
    return GT_OK;
}

void gt_gp_hyper(const gt_gp *gp, double *h) { std::memcpy(h, gp->h, sizeof(double) * (gp->d + 2)); }

void gt_gp_lengthscales(const gt_gp *gp, double *ls) {
    for (int k = 0; k < gp->d; ++k) ls[k] = std::exp(gp->h[k]);
}

gt_status gt_gp_predict(gt_gp *gp, const double *x, double *mu, double *var, double *dmu, double *dvar) {
    if (!gp || !x) return GT_E_INVALID_ARG;
    // Fantasies (rows n..m−1) take the posterior mean as target, so their weights in α are 0:
    // the mean sums over the data only, the variance over data and fantasies.
    const int n = gp->n, m = n + gp->nf, d = gp->d;
    double u[DM];
    for (int k = 0; k < d; ++k) {
        if (!std::isfinite(x[k])) return GT_E_NOT_FINITE;
        u[k] = (x[k] - gp->lo[k]) / gp->w[k];
    }
    const Hyp &hy = gp->hy;
    double mean = prior_mean(gp, x, dmu);
    double *ks = gp->ks, *gs = gp->gs;
    for (int j = 0; j < n; ++j) {
        ks[j] = gt::kernel_profile(gp->s.kernel, hy.sf2, sqdist(u, gp->U + (size_t)j * DM, hy.ils2, d), &gs[j]);
        mean += ks[j] * gp->alpha[j];
    }
    if (var || dvar)
        for (int j = n; j < m; ++j)
            ks[j] = gt::kernel_profile(gp->s.kernel, hy.sf2, sqdist(u, gp->U + (size_t)j * DM, hy.ils2, d), &gs[j]);
    if (mu) *mu = mean;
    double cu[DM];  // ∂(u-space r² term)/∂x prefactor: 2 / (λ² w)
    for (int k = 0; k < d; ++k) cu[k] = 2.0 * hy.ils2[k] / gp->w[k];
    if (dmu) {
        double sc = 0, acc[DM] = {0};
        for (int j = 0; j < n; ++j) {
            double c = gp->alpha[j] * gs[j];
            sc += c;
            const double *uj = gp->U + (size_t)j * DM;
            for (int k = 0; k < d; ++k) acc[k] += c * uj[k];
        }
        for (int k = 0; k < d; ++k) dmu[k] += cu[k] * (u[k] * sc - acc[k]);
    }
    if (var || dvar) {
        double *v = gp->v1;
        fwd(gp->L, m, ks, v);
        double vv = hy.sf2 - dot(v, v, m);
        if (var) *var = vv > 0 ? vv : 0;
        if (dvar) {
            bwd_inplace(gp->L, m, v);  // v = (K + σ²I)⁻¹ k*
            double sc = 0, acc[DM] = {0};
            for (int j = 0; j < m; ++j) {
                double c = v[j] * gs[j];
                sc += c;
                const double *uj = gp->U + (size_t)j * DM;
                for (int k = 0; k < d; ++k) acc[k] += c * uj[k];
            }
            for (int k = 0; k < d; ++k) dvar[k] = -2.0 * cu[k] * (u[k] * sc - acc[k]);
        }
    }
    return GT_OK;
}

void gt_gp_standardisation(const gt_gp *gp, double *mean, double *scale) {
    if (mean) *mean = gp->ymean;
    if (scale) *scale = gp->yscale;
}

gt_status gt_gp_fantasy_add(gt_gp *gp, const double *x) {
    if (!gp || !x) return GT_E_INVALID_ARG;
    if (gp->nf >= GT_MAX_PENDING) return GT_E_CAPACITY;
    for (int k = 0; k < gp->d; ++k)
        if (!std::isfinite(x[k])) return GT_E_NOT_FINITE;
    const int i = gp->n + gp->nf;
    double *xi = gp->X + (size_t)i * DM, *ui = gp->U + (size_t)i * DM;
    for (int k = 0; k < gp->d; ++k) {
        xi[k] = x[k];
        ui[k] = (x[k] - gp->lo[k]) / gp->w[k];
    }
    kernel_row(gp, gp->hy, gp->U, i, gp->L + (size_t)i * NM);
    if (!chol_row(gp->L, i)) return GT_E_NOT_PD;  // row i is outside the factor: nothing changed
    gp->nf += 1;
    return GT_OK;
}

void gt_gp_fantasy_clear(gt_gp *gp) {
    if (gp) gp->nf = 0;
}

int gt_gp_fantasy_count(const gt_gp *gp) { return gp ? gp->nf : 0; }

} /* extern "C" */

// The arithmetic of gt_gp_predict's value path (mean, forward solve, variance) in the same
// order, so a cached screen and a direct prediction agree bit for bit.
gt_status gt::gp_screen(gt_gp *gp, const double *x, double *v, int *filled, double *mu, double *var) {
    const int n = gp->n, m = n + gp->nf, d = gp->d;
    if (*filled > m || (*filled > 0 && *filled < n)) return GT_E_STATE;  // not this GP's cache
    double u[DM];
    for (int k = 0; k < d; ++k) {
        if (!std::isfinite(x[k])) return GT_E_NOT_FINITE;
        u[k] = (x[k] - gp->lo[k]) / gp->w[k];
    }
    const Hyp &hy = gp->hy;
    double g;
    if (*filled == 0) {
        double mean = prior_mean(gp, x, nullptr);
        for (int j = 0; j < n; ++j) {
            v[j] = gt::kernel_profile(gp->s.kernel, hy.sf2, sqdist(u, gp->U + (size_t)j * DM, hy.ils2, d), &g);
            mean += v[j] * gp->alpha[j];
        }
        for (int i = 0; i < n; ++i) {  // forward solve in place, as fwd()
            const double *ri = gp->L + (size_t)i * NM;
            v[i] = (v[i] - dot(ri, v, i)) / ri[i];
        }
        *mu = mean;
        *filled = n;
    }
    for (int j = *filled; j < m; ++j) {  // the fantasy rows appended since the last call
        const double *rj = gp->L + (size_t)j * NM;
        double kj = gt::kernel_profile(gp->s.kernel, hy.sf2, sqdist(u, gp->U + (size_t)j * DM, hy.ils2, d), &g);
        v[j] = (kj - dot(rj, v, j)) / rj[j];
    }
    *filled = m;
    double vv = hy.sf2 - dot(v, v, m);
    *var = vv > 0 ? vv : 0;
    return GT_OK;
}

extern "C" {

} /* extern "C" */
