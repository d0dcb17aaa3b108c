#include "gaintune/gt_domain.h"

#include <cmath>

extern "C" {

int gt_domain_dda(int d, double *lo, double *hi, const double *theta_star, const double *dmu_du,
                  const double *ls, const gt_dda_params *p, const double *clamp_lo,
                  const double *clamp_hi, uint64_t *moved_lo, uint64_t *moved_hi) {
    uint64_t ml = 0, mh = 0;
    int moved = 0;
    for (int i = 0; i < d; ++i) {
        double w = hi[i] - lo[i];
        double step = p->gamma * std::fabs(dmu_du[i]) * ls[i] * w;
        if (step > p->cap * w) step = p->cap * w;
        if (!(step > 0)) continue;
        if (theta_star[i] <= lo[i] + p->tol * w) {
            double nl = lo[i] - step;
            if (clamp_lo && nl < clamp_lo[i]) nl = clamp_lo[i];
            if (nl < lo[i]) { lo[i] = nl; ml |= (uint64_t)1 << i; ++moved; }
        } else if (theta_star[i] >= hi[i] - p->tol * w) {
            double nh = hi[i] + step;
            if (clamp_hi && nh > clamp_hi[i]) nh = clamp_hi[i];
            if (nh > hi[i]) { hi[i] = nh; mh |= (uint64_t)1 << i; ++moved; }
        }
    }
    if (moved_lo) *moved_lo = ml;
    if (moved_hi) *moved_hi = mh;
    return moved;
}

int gt_domain_costs_flat(const double *J, int n, double rel) {
    double jmin = INFINITY, jmax = -INFINITY;
    for (int j = 0; j < n; ++j) {
        for (int k = 0; k < j; ++k)
            if (J[k] == J[j]) return 0;
        jmin = std::fmin(jmin, J[j]);
        jmax = std::fmax(jmax, J[j]);
    }
    return n > 0 && jmax <= jmin + rel * std::fabs(jmin);
}

int gt_domain_contract(int d, double *lo, double *hi, const double *z, double frac,
                       const double *min_w, uint64_t *moved_lo, uint64_t *moved_hi) {
    uint64_t ml = 0, mh = 0;
    int moved = 0;
    for (int k = 0; k < d; ++k) {
        const double w = hi[k] - lo[k];
        if (!(w > min_w[k])) continue;
        const double f = std::fmax(frac, min_w[k] / w);
        const double c = std::fmin(std::fmax(z[k], lo[k]), hi[k]);
        const double nl = c - f * (c - lo[k]), nh = c + f * (hi[k] - c);
        if (nl > lo[k]) { lo[k] = nl; ml |= (uint64_t)1 << k; ++moved; }
        if (nh < hi[k]) { hi[k] = nh; mh |= (uint64_t)1 << k; ++moved; }
    }
    if (moved_lo) *moved_lo = ml;
    if (moved_hi) *moved_hi = mh;
    return moved;
}

int gt_domain_expand(int d, double *lo, double *hi, double frac, const double *clamp_lo,
                     const double *clamp_hi, uint64_t *moved_lo, uint64_t *moved_hi) {
    uint64_t ml = 0, mh = 0;
    int moved = 0;
    for (int k = 0; k < d; ++k) {
        const double w = hi[k] - lo[k];
        double nl = lo[k] - frac * w, nh = hi[k] + frac * w;
        if (clamp_lo && nl < clamp_lo[k]) nl = clamp_lo[k];
        if (clamp_hi && nh > clamp_hi[k]) nh = clamp_hi[k];
        if (nl < lo[k]) { lo[k] = nl; ml |= (uint64_t)1 << k; ++moved; }
        if (nh > hi[k]) { hi[k] = nh; mh |= (uint64_t)1 << k; ++moved; }
    }
    if (moved_lo) *moved_lo = ml;
    if (moved_hi) *moved_hi = mh;
    return moved;
}

int gt_domain_vd(int d, double *lo, double *hi, const double *clamp_lo, const double *clamp_hi) {
    double f = std::pow(2.0, 1.0 / d);
    int moved = 0;
    for (int i = 0; i < d; ++i) {
        double c = 0.5 * (lo[i] + hi[i]), h = 0.5 * (hi[i] - lo[i]) * f;
        double nl = c - h, nh = c + h;
        if (clamp_lo && nl < clamp_lo[i]) nl = clamp_lo[i];
        if (clamp_hi && nh > clamp_hi[i]) nh = clamp_hi[i];
        if (nl < lo[i]) { lo[i] = nl; ++moved; }
        if (nh > hi[i]) { hi[i] = nh; ++moved; }
    }
    return moved;
}

void gt_domain_rembo_matrix(int D, int de, gt_rng *rng, double *A) {
    for (int i = 0; i < D * de; ++i) A[i] = gt_rng_normal(rng);
}

void gt_domain_rembo_map(int D, int de, const double *A, const double *c, const double *half,
                         const double *y, double *theta) {
    for (int i = 0; i < D; ++i) {
        double s = 0;
        for (int j = 0; j < de; ++j) s += A[i * de + j] * y[j];
        s = s < -1 ? -1 : (s > 1 ? 1 : s);
        theta[i] = c[i] + half[i] * s;
    }
}

void gt_domain_affine_map(int D, int d, const double *c, const double *T, const double *z,
                          double *theta) {
    for (int i = 0; i < D; ++i) {
        double s = c[i];
        for (int j = 0; j < d; ++j) s += T[i * d + j] * z[j];
        theta[i] = s;
    }
}

} /* extern "C" */
