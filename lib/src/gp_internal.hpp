// gaintune — gt_gp internals: the object, its linear-algebra kernels (shared by gp.cpp and
// gp_fit.cpp), and the screening entry point of the BO's batch suggestions. Not part of the C API.
#ifndef GT_GP_INTERNAL_HPP
#define GT_GP_INTERNAL_HPP

#include <cmath>
#include <cstddef>

#include "gaintune/gt_gp.h"
#include "gaintune/gt_opt.h"

namespace gt {
namespace gpi {

constexpr int NM = GT_MAX_OBS + GT_MAX_PENDING;  // rows: data, then fantasies
constexpr int DM = GT_MAX_DIM;  // row stride of the n×d matrices
constexpr double LOG_2PI = 1.8378770664093453;
constexpr double SF_MIN = 0.05, SF_MAX = 20.0;  // σ_f bounds (standardised units)

struct Hyp {  // kernel constants derived from h
    double ils2[GT_MAX_DIM];
    double sf2, sn2;
};

}  // namespace gpi
}  // namespace gt

struct gt_gp {
    gt_gp_settings s;
    int d, n;
    int nf;                  // fantasies in rows n..n+nf−1 of X, U, L (targets: the posterior mean)
    double lo[gt::gpi::DM], w[gt::gpi::DM];
    double h[GT_OPT_MAX_N];
    gt::gpi::Hyp hy;
    double ymean, yscale;
    double *X, *U;           // NM×DM: raw and unit-cube inputs (data rows, then fantasy rows)
    double *y, *r, *alpha;   // NM: raw targets, residual standardised targets, (K+σ²I)⁻¹ r
    double *L;               // NM×NM: lower Cholesky factor of the stored data
    double *W, *W2;          // NM×NM scratch (log evidence, refactorisation)
    double *v1, *v2, *ks, *gs;  // NM scratch (predict)
    double *Ut;              // NM×DM scratch (set_box)
    gt_opt_work ow;
    double hlo[GT_OPT_MAX_N], hhi[GT_OPT_MAX_N], hbest[GT_OPT_MAX_N], htry[GT_OPT_MAX_N];
    double *buf;
};

namespace gt {
namespace gpi {
inline void make_hyp(const gt_gp *gp, const double *h, Hyp *hy) {
    for (int k = 0; k < gp->d; ++k) hy->ils2[k] = std::exp(-2.0 * h[k]);
    hy->sf2 = std::exp(2.0 * h[gp->d]);
    hy->sn2 = std::exp(2.0 * h[gp->d + 1]);
}

// Four independent accumulators: without -ffast-math the compiler keeps a single-chain
// reduction latency-bound; this fixed order is still deterministic across runs.
inline double dot(const double *a, const double *b, int n) {
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        s0 += a[i] * b[i];
        s1 += a[i + 1] * b[i + 1];
        s2 += a[i + 2] * b[i + 2];
        s3 += a[i + 3] * b[i + 3];
    }
    for (; i < n; ++i) s0 += a[i] * b[i];
    return (s0 + s1) + (s2 + s3);
}

// Σ_k (a_k − b_k)² / λ_k², with the same four-accumulator order as dot().
inline double sqdist(const double *a, const double *b, const double *ils2, int d) {
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int k = 0;
    for (; k + 4 <= d; k += 4) {
        double t0 = a[k] - b[k], t1 = a[k + 1] - b[k + 1], t2 = a[k + 2] - b[k + 2], t3 = a[k + 3] - b[k + 3];
        s0 += t0 * t0 * ils2[k];
        s1 += t1 * t1 * ils2[k + 1];
        s2 += t2 * t2 * ils2[k + 2];
        s3 += t3 * t3 * ils2[k + 3];
    }
    for (; k < d; ++k) {
        double t = a[k] - b[k];
        s0 += t * t * ils2[k];
    }
    return (s0 + s1) + (s2 + s3);
}

// Row i of the Cholesky factor from row i of K (already in A[i][0..i]), in place
// (Cholesky–Banachiewicz). The same code extends a factor by one row and builds it from scratch,
// so an incremental update and a full factorisation give bit-identical factors.
inline bool chol_row(double *A, int i) {
    double *ri = A + (size_t)i * NM;
    for (int j = 0; j < i; ++j) {
        const double *rj = A + (size_t)j * NM;
        ri[j] = (ri[j] - dot(ri, rj, j)) / rj[j];
    }
    double p = ri[i] - dot(ri, ri, i);
    if (!(p > 0) || !std::isfinite(p)) return false;
    ri[i] = std::sqrt(p);
    return true;
}

inline void fwd(const double *L, int n, const double *b, double *x) {
    for (int i = 0; i < n; ++i) {
        const double *ri = L + (size_t)i * NM;
        x[i] = (b[i] - dot(ri, x, i)) / ri[i];
    }
}

// Solves Lᵀ x = b in place (x = b on entry), row-wise axpy.
inline void bwd_inplace(const double *L, int n, double *x) {
    for (int i = n - 1; i >= 0; --i) {
        const double *ri = L + (size_t)i * NM;
        x[i] /= ri[i];
        double xi = x[i];
        for (int k = 0; k < i; ++k) x[k] -= ri[k] * xi;
    }
}

inline double prior_mean(const gt_gp *gp, const double *x, double *dm) {
    if (!gp->s.quadratic_mean) {
        if (dm)
            for (int k = 0; k < gp->d; ++k) dm[k] = 0;
        return 0;
    }
    double m = 0;
    for (int k = 0; k < gp->d; ++k) {
        double t = (x[k] - gp->s.mean_c[k]) / gp->s.mean_w[k];
        m += 0.5 * t * t;
        if (dm) dm[k] = t / gp->s.mean_w[k];
    }
    return m;
}

inline void prior_medians(const gt_gp *gp, double *h) {
    for (int k = 0; k < gp->d; ++k) h[k] = std::log(gp->s.lengthscale);
    h[gp->d] = std::log(gp->s.signal_sd);
    h[gp->d + 1] = std::log(gp->s.noise_sd);
}

inline double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

}  // namespace gpi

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
