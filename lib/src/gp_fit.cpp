// gt_gp: the log evidence and its gradient, and the hyperparameter fit (contract in gt_gp.h).
#include "gaintune/gt_gp.h"

#include <cmath>
#include <cstring>

#include "gaintune/gt_opt.h"
#include "gp_internal.hpp"
#include "kernel.hpp"

using namespace gt::gpi;

namespace {

struct FitCtx {
    gt_gp *gp;
    int failed;
};

double fit_objective(void *user, const double *h, double *grad) {
    FitCtx *c = static_cast<FitCtx *>(user);
    double v;
    if (gt_gp_log_evidence(c->gp, h, 1, &v, grad) != GT_OK) {
        ++c->failed;
        return NAN;
    }
    int nh = c->gp->d + 2;
    for (int j = 0; j < nh; ++j) grad[j] = -grad[j];
    return -v;
}

}  // namespace

extern "C" {

gt_status gt_gp_log_evidence(gt_gp *gp, const double *h, int with_prior, double *value, double *grad) {
    if (!gp || !h || !value) return GT_E_INVALID_ARG;
    const int n = gp->n, d = gp->d;
    if (n < 1) return GT_E_DATA;
    for (int j = 0; j < d + 2; ++j)
        if (!std::isfinite(h[j])) return GT_E_NOT_FINITE;
    Hyp hy;
    make_hyp(gp, h, &hy);
    double *W = gp->W, *P = gp->W2, *a = gp->v1;
    const gt_gp_kernel kind = gp->s.kernel;
    // Lower triangle of W: K + σ_n² I, then its factor; upper triangle: k_ij (for the gradient).
    for (int i = 0; i < n; ++i) {
        const double *ui = gp->U + (size_t)i * DM;
        double *wi = W + (size_t)i * NM, g;
        for (int j = 0; j < i; ++j) {
            double r2 = sqdist(ui, gp->U + (size_t)j * DM, hy.ils2, d);
            wi[j] = gt::kernel_profile(kind, hy.sf2, r2, &g);
            W[(size_t)j * NM + i] = wi[j];
            P[(size_t)j * NM + i] = g;  // upper triangle of P is free: keep dk/dr² for the gradient
        }
        wi[i] = hy.sf2 + hy.sn2;
        if (!chol_row(W, i)) return GT_E_NOT_PD;
    }
    fwd(W, n, gp->r, a);
    double quad = dot(a, a, n), logdet = 0;
    for (int i = 0; i < n; ++i) logdet += std::log(W[(size_t)i * NM + i]);
    bwd_inplace(W, n, a);
    double v = -0.5 * quad - logdet - 0.5 * n * LOG_2PI;
    if (grad) {
        // P = L⁻¹ (lower, row by row), then K⁻¹ = Pᵀ P into W's lower triangle (L is done).
        for (int i = 0; i < n; ++i) {
            double *pi = P + (size_t)i * NM;
            const double *li = W + (size_t)i * NM;
            for (int j = 0; j <= i; ++j) pi[j] = 0;
            for (int k = 0; k < i; ++k) {
                const double *pk = P + (size_t)k * NM;
                double c = li[k];
                for (int j = 0; j <= k; ++j) pi[j] -= c * pk[j];
            }
            pi[i] += 1.0;
            double inv = 1.0 / li[i];
            for (int j = 0; j <= i; ++j) pi[j] *= inv;
        }
        for (int i = 0; i < n; ++i) {
            double *wi = W + (size_t)i * NM;
            for (int j = 0; j <= i; ++j) wi[j] = 0;
        }
        for (int k = 0; k < n; ++k) {
            const double *pk = P + (size_t)k * NM;
            for (int i = 0; i <= k; ++i) {
                double *wi = W + (size_t)i * NM, c = pk[i];
                for (int j = 0; j <= i; ++j) wi[j] += c * pk[j];
            }
        }
        double *acc = gp->htry;  // d accumulators
        for (int k = 0; k < d; ++k) acc[k] = 0;
        double gsf = 0, gsn = 0;
        for (int i = 0; i < n; ++i) {
            const double *ui = gp->U + (size_t)i * DM;
            const double *wi = W + (size_t)i * NM;
            double cii = a[i] * a[i] - wi[i];
            gsf += cii * hy.sf2;
            gsn += cii;
            for (int j = 0; j < i; ++j) {
                double c = a[i] * a[j] - wi[j];
                double k = W[(size_t)j * NM + i], g = P[(size_t)j * NM + i];
                gsf += 2.0 * c * k;
                double cg = c * g;
                const double *uj = gp->U + (size_t)j * DM;
                for (int q = 0; q < d; ++q) {
                    double t = ui[q] - uj[q];
                    acc[q] += cg * t * t;
                }
            }
        }
        for (int q = 0; q < d; ++q) grad[q] = -2.0 * hy.ils2[q] * acc[q];
        grad[d] = gsf;
        grad[d + 1] = hy.sn2 * gsn;
    }
    if (with_prior) {
        double m[GT_OPT_MAX_N], sd = gp->s.prior_log_sd;
        prior_medians(gp, m);
        for (int j = 0; j < d + 2; ++j) {
            double t = (h[j] - m[j]) / sd;
            v += -0.5 * t * t - std::log(sd) - 0.5 * LOG_2PI;
            if (grad) grad[j] += -t / sd;
        }
    }
    *value = v;
    return GT_OK;
}

void gt_gp_fit_settings_default(gt_gp_fit_settings *f) {
    f->random_starts = 0;
    f->max_evals = 30;
    f->warm_start = 1;
}

gt_status gt_gp_fit(gt_gp *gp, const gt_gp_fit_settings *f, gt_rng *rng) {
    if (!gp || !f || f->random_starts < 0 || f->max_evals < 1) return GT_E_INVALID_ARG;
    if (f->random_starts > 0 && !rng) return GT_E_INVALID_ARG;
    if (gp->n < 1) return GT_E_DATA;
    const int nh = gp->d + 2;
    gt_opt_settings os;
    gt_opt_settings_default(&os);
    os.max_evals = f->max_evals;
    os.max_iter = f->max_evals;
    os.pgtol = 1e-5;
    os.ftol = 1e-9;
    FitCtx ctx{gp, 0};
    double best = INFINITY, x[GT_OPT_MAX_N], med[GT_OPT_MAX_N];
    prior_medians(gp, med);
    for (int s = 0; s <= f->random_starts; ++s) {
        for (int j = 0; j < nh; ++j) {
            double v = s == 0 ? (f->warm_start ? gp->h[j] : med[j])
                              : med[j] + gp->s.prior_log_sd * gt_rng_normal(rng);
            x[j] = clampd(v, gp->hlo[j], gp->hhi[j]);
        }
        gt_opt_result res;
        if (gt_opt_minimize(&os, nh, gp->hlo, gp->hhi, fit_objective, &ctx, x, &gp->ow, &res) != GT_OK) continue;
        if (res.f < best) {
            best = res.f;
            std::memcpy(gp->hbest, x, sizeof(double) * nh);
        }
    }
    if (!(best < INFINITY)) return GT_E_NOT_PD;
    double hb[GT_OPT_MAX_N];
    std::memcpy(hb, gp->hbest, sizeof(double) * nh);
    return gt_gp_set_hyper(gp, hb);
}

} /* extern "C" */
