// Calibration on raw samples (encoder logs identified with rebuilt velocities): the samples,
// the held-out transitions of the prefiltered states, the fold fits' feed and the
// autocovariance the prefilter gives the residuals. Contract in gaintune/gt_calib.h.
#include <cmath>
#include <cstring>

#include "calib_internal.hpp"
#include "control_eigen.hpp"
#include "sysid_internal.hpp"

using namespace gtc;
using namespace gtc_calib;

namespace {

int smooth(const gt_calib *c) { return c->recon_on ? c->recon.smooth_len : 0; }

// The L + 1 (recon) or 1 raw sample(s) from i on as filtered samples: T raw → T − L filtered
// (x T' × nx, u T' × nu). Returns the count.
long filtered(const gt_calib *c, long i, long T, double *x, double *u) {
    if (c->recon_on) return gt_sysid_prefilter(&c->recon, c->nx, c->nu, c->sx + i * c->nx, c->su + i * c->nu, T, x, u);
    std::memcpy(x, c->sx + i * c->nx, sizeof(double) * T * c->nx);
    std::memcpy(u, c->su + i * c->nu, sizeof(double) * T * c->nu);
    return T;
}

// End of the run of samples from i on with the same episode and fold.
long run_end(const gt_calib *c, long i) {
    long j = i + 1;
    while (j < c->ns && c->sep[j] == c->sep[i] && c->sfold[j] == c->sfold[i]) ++j;
    return j;
}

}  // namespace

int gtc_calib_build_heldout(gt_calib *c) {
    const int nx = c->nx, nu = c->nu;
    const int F = gtc_calib_assign_folds(c, c->sep, c->sfold, c->ns);
    long n = 0, seg = 0;
    for (long i = 0, j; i < c->ns; i = j) {
        j = run_end(c, i);
        const long m = filtered(c, i, j - i, c->x + n * nx, c->u + n * nu);
        if (m < 2) continue;
        for (long t = 0; t + 1 < m; ++t) {
            std::memcpy(c->xn + (n + t) * nx, c->x + (n + t + 1) * nx, sizeof(double) * nx);
            c->ep[n + t] = seg;
            c->fold[n + t] = c->sfold[i];
        }
        n += m - 1;
        ++seg;
    }
    c->n = n;
    return F;
}

gt_status gtc_calib_feed_samples(gt_calib *c, int f, gt_sysid *sid) {
    if (c->recon_on && gt_sysid_set_recon(sid, &c->recon) != GT_OK) return GT_E_INVALID_ARG;
    long prev = -2;
    for (long i = 0; i < c->ns; ++i) {
        if (c->sfold[i] == f) continue;
        if (prev >= 0 && (i != prev + 1 || c->sep[i] != c->sep[prev])) gt_sysid_end_episode(sid);
        if (gt_sysid_add_sample(sid, c->sx + i * c->nx, c->su + i * c->nu) != GT_OK) return GT_E_DATA;
        prev = i;
    }
    gt_sysid_end_episode(sid);
    return GT_OK;
}

int gtc_calib_noise_lags(gt_calib *c, const gt_sysid *sid, const double *M, const double *Sigma) {
    const gt_sysid_recon &r = c->recon;
    const int nx = c->nx, d = c->d, L = r.smooth_len, K = L + 1, W = L + 2;
    double zq[GT_SYSID_RING_CAP], zv[GT_SYSID_RING_CAP], yq[GT_SYSID_RING_CAP], yv[GT_SYSID_RING_CAP];
    gtc_sysid_recon_weights(&r, zq, zv, yq, yv);  // zq[0..L] are F's weights p
    // Each state: the position whose quantisation error it carries (−1 none), its weights in
    // ξ_t (wz) and ξ_{t+1} (wy); var[j] = Δ_j²/12.
    int pos[GT_MAX_NX];
    const double *wz[GT_MAX_NX], *wy[GT_MAX_NX];
    double var[GT_MAX_NX];
    for (int i = 0; i < nx; ++i) pos[i] = -1, var[i] = 0;
    for (int i = 0; i < nx; ++i) {
        const int j = r.velocity_of[i];
        if (j < 0) continue;
        pos[i] = j, wz[i] = zv, wy[i] = yv;
        pos[j] = j, wz[j] = zq, wy[j] = yq;
    }
    for (int j = 0; j < nx; ++j) {
        const double step = r.quant_step[j] > 0 ? r.quant_step[j] : sid->qstep[j];
        if (pos[j] == j && std::isfinite(step)) var[j] = step * step / 12.0;
    }
    // ε_t's quantisation part Σ_m D_m δ_{t+m}: D_m[a][j] = [pos a = j] wy_a[m] − Σ_{b: pos b = j} A_ab wz_b[m].
    double D[GT_SYSID_RING_CAP][GT_MAX_NX * GT_MAX_NX];
    for (int m = 0; m < W; ++m)
        for (int a = 0; a < nx; ++a)
            for (int j = 0; j < nx; ++j) {
                double v = pos[a] == j ? wy[a][m] : 0.0;
                for (int b = 0; b < nx; ++b)
                    if (pos[b] == j) v -= M[a * d + b] * wz[b][m];
                D[m][a * nx + j] = v;
            }
    // R(k) = g_k Σ_e + Σ_m D_{m+k} Λ D_mᵀ, g_k = Σ_m p_{m+k} p_m; Σ_e from R(0) = E[Σ].
    std::memset(c->lag, 0, sizeof(double) * (K + 1) * nx * nx);
    for (int k = 0; k <= K; ++k)
        for (int m = 0; m + k < W; ++m)
            for (int a = 0; a < nx; ++a)
                for (int b = 0; b < nx; ++b) {
                    double v = 0;
                    for (int j = 0; j < nx; ++j) v += D[m + k][a * nx + j] * var[j] * D[m][b * nx + j];
                    c->lag[((long)k * nx + a) * nx + b] += v;
                }
    double g[GT_SYSID_RING_CAP];
    for (int k = 0; k <= K; ++k) {
        g[k] = 0;
        for (int m = 0; m + k <= L; ++m) g[k] += zq[m + k] * zq[m];
    }
    MatXX E;
    load(E, Sigma, nx, nx);
    for (int a = 0; a < nx; ++a)
        for (int b = 0; b < nx; ++b) E(a, b) -= c->lag[a * nx + b];
    Eigen::SelfAdjointEigenSolver<MatXX> es(0.5 * (E + E.transpose()));
    if (es.info() != Eigen::Success) return -1;
    VecX ev = es.eigenvalues().cwiseMax(0.0);  // the innovations' covariance is PSD
    E = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose() / g[0];
    for (int k = 0; k <= K; ++k)
        for (int a = 0; a < nx; ++a)
            for (int b = 0; b < nx; ++b) c->lag[((long)k * nx + a) * nx + b] += g[k] * E(a, b);
    return K;
}

extern "C" {

gt_status gt_calib_set_recon(gt_calib *c, const gt_sysid_recon *r) {
    if (!c) return GT_E_INVALID_ARG;
    if (!r) {
        c->recon_on = 0;
        return GT_OK;
    }
    gt_sysid sid;  // the identifier's own checks of the reconstruction
    if (gt_sysid_init(&sid, c->nx, c->nu, &c->s.sysid) != GT_OK) return GT_E_INVALID_ARG;
    const gt_status st = gt_sysid_set_recon(&sid, r);
    if (st != GT_OK) {
        msg(c->msg, GT_CALIB_MESSAGE_CAP, "calib: %s", sid.message);
        return st;
    }
    c->recon = *r;
    c->recon_on = 1;
    return GT_OK;
}

gt_status gt_calib_add_sample(gt_calib *c, const double *x, const double *u) {
    if (!c || !x || !u) return GT_E_INVALID_ARG;
    if (c->mode == TRANSITIONS) {
        msg(c->msg, GT_CALIB_MESSAGE_CAP, "calib: the store holds transitions; a raw sample cannot join them (reset first)");
        return GT_E_STATE;
    }
    if (c->ns >= c->cap) {
        msg(c->msg, GT_CALIB_MESSAGE_CAP, "calib: all %ld samples of the store are used", c->cap);
        return GT_E_CAPACITY;
    }
    if (!all_finite(x, c->nx) || !all_finite(u, c->nu)) {
        msg(c->msg, GT_CALIB_MESSAGE_CAP, "calib: sample %ld has a non-finite entry", c->ns);
        return GT_E_NOT_FINITE;
    }
    std::memcpy(c->sx + c->ns * c->nx, x, sizeof(double) * c->nx);
    std::memcpy(c->su + c->ns * c->nu, u, sizeof(double) * c->nu);
    c->sep[c->ns++] = c->episode;
    c->ep_open = 1;
    c->mode = SAMPLES;
    return GT_OK;
}

long gt_calib_samples(const gt_calib *c) { return c && c->mode == SAMPLES ? c->ns : 0; }

long gt_calib_transitions(const gt_calib *c) {
    if (!c) return 0;
    if (c->mode != SAMPLES) return c->n;
    const long need = smooth(c) + 1;  // samples of an episode that give no transition
    long total = 0;
    for (long i = 0, j; i < c->ns; i = j) {
        j = i + 1;
        while (j < c->ns && c->sep[j] == c->sep[i]) ++j;
        if (j - i > need) total += j - i - need;
    }
    return total;
}

}  // extern "C"
