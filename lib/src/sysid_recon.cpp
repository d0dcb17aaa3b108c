// Velocity reconstruction for encoder logs (gt_sysid_set_recon, gt_sysid_add_sample), the
// quantisation-error moments the posterior compensates, and the closed loop through the rig's
// velocity filter (gt_sysid_filtered_radius). Contract in gaintune/gt_sysid.h.
#include <cmath>
#include <cstring>

#include "control_eigen.hpp"
#include "gaintune/gt_sysid.h"
#include "sysid_internal.hpp"

using namespace gtc;

namespace {

// The prefilter of the contract over the L + 1 samples t..t+L (oldest first): p for
// positions, other states and inputs (T∘G: the two-sample mean after an L-sample moving
// average), c for a rebuilt velocity out of its position (G∘D: the moving average of forward
// differences, in 1/s).
void prefilter(int L, double dt, double kappa, double *p, double *c) {
    for (int k = 0; k <= L; ++k) {
        const double g = k < L ? 1.0 / L : 0.0, gp = k > 0 ? 1.0 / L : 0.0;
        p[k] = (1.0 - kappa) * g + kappa * gp;
        c[k] = (gp - g) / dt;
    }
}

bool is_position(const gt_sysid_recon *r, int nx, int j) {
    for (int i = 0; i < nx; ++i)
        if (r->velocity_of[i] == j) return true;
    return false;
}

// The filtered state out of the L + 1 raw samples x (rows, nx each), into out (nx); the
// filtered input out of u into fu (may be NULL). p, c: the prefilter's weights.
void filter_window(const gt_sysid_recon &r, int nx, int nu, const double *p, const double *c,
                   const double *x, const double *u, double *out, double *fu) {
    const int L = r.smooth_len;
    for (int i = 0; i < nx; ++i) {
        const int j = r.velocity_of[i];
        double v = 0;
        for (int k = 0; k <= L; ++k) v += j >= 0 ? c[k] * x[k * nx + j] : p[k] * x[k * nx + i];
        out[i] = v;
    }
    if (fu)
        for (int q = 0; q < nu; ++q) {
            double v = 0;
            for (int k = 0; k <= L; ++k) v += p[k] * u[k * nu + q];
            fu[q] = v;
        }
}

// The filtered state from ring samples first..first+L, into out (nx); filtered input into fu.
void rebuild(const gt_sysid *s, int first, double *out, double *fu) {
    const gt_sysid_recon &r = s->recon;
    double p[GT_SYSID_RING_CAP], c[GT_SYSID_RING_CAP];
    prefilter(r.smooth_len, r.dt, r.kappa, p, c);
    filter_window(r, s->nx, s->nu, p, c, s->ring_x + first * s->nx, s->ring_u + first * s->nu, out, fu);
}

}  // namespace

void gtc_sysid_recon_weights(const gt_sysid_recon *r, double *zq, double *zv, double *yq,
                             double *yv) {
    const int L = r->smooth_len, W = L + 2;
    double p[GT_SYSID_RING_CAP], c[GT_SYSID_RING_CAP];
    prefilter(L, r->dt, r->kappa, p, c);
    for (int k = 0; k < W; ++k) zq[k] = zv[k] = yq[k] = yv[k] = 0;
    for (int k = 0; k <= L; ++k) {
        zq[k] = yq[k + 1] = p[k];
        zv[k] = yv[k + 1] = c[k];
    }
}

void gtc_sysid_eiv_moments(const gt_sysid *s, double *Czz, double *Czy, double *Cyy) {
    const int nx = s->nx, d = s->d;
    std::memset(Czz, 0, sizeof(double) * d * d);
    std::memset(Czy, 0, sizeof(double) * d * nx);
    std::memset(Cyy, 0, sizeof(double) * nx * nx);
    if (!s->recon_on || !s->recon.eiv) return;
    const gt_sysid_recon &r = s->recon;
    const int W = r.smooth_len + 2;
    double zq[GT_SYSID_RING_CAP], zv[GT_SYSID_RING_CAP], yq[GT_SYSID_RING_CAP],
        yv[GT_SYSID_RING_CAP];
    gtc_sysid_recon_weights(&r, zq, zv, yq, yv);
    // Each state slot: the position whose error it carries (−1 none) and its weights.
    int pos[GT_MAX_NX];
    const double *wz[GT_MAX_NX], *wy[GT_MAX_NX];
    for (int i = 0; i < nx; ++i) {
        pos[i] = -1;
        wz[i] = wy[i] = nullptr;
        if (r.velocity_of[i] >= 0) {
            pos[i] = r.velocity_of[i], wz[i] = zv, wy[i] = yv;
        } else if (is_position(&r, nx, i)) {
            pos[i] = i, wz[i] = zq, wy[i] = yq;
        }
    }
    auto dot = [W](const double *a, const double *b) {
        double v = 0;
        for (int k = 0; k < W; ++k) v += a[k] * b[k];
        return v;
    };
    for (int a = 0; a < nx; ++a) {
        if (pos[a] < 0) continue;
        for (int b = 0; b < nx; ++b) {
            if (pos[b] != pos[a]) continue;
            const double step = r.quant_step[pos[a]] > 0 ? r.quant_step[pos[a]] : s->qstep[pos[a]];
            const double var = std::isfinite(step) ? step * step / 12.0 : 0.0;
            Czz[a * d + b] = var * dot(wz[a], wz[b]);
            Czy[a * nx + b] = var * dot(wz[a], wy[b]);
            Cyy[a * nx + b] = var * dot(wy[a], wy[b]);
        }
    }
}

extern "C" {

void gt_sysid_recon_default(gt_sysid_recon *r, int nx, double dt) {
    std::memset(r, 0, sizeof *r);
    r->dt = dt;
    for (int i = 0; i < GT_MAX_NX; ++i) r->velocity_of[i] = -1;
    if (nx > 0 && nx <= GT_MAX_NX && nx % 2 == 0)
        for (int i = 0; i < nx / 2; ++i) r->velocity_of[nx / 2 + i] = i;
    r->smooth_len = GT_SYSID_DEFAULT_SMOOTH_LEN;
    r->kappa = 0.5;
    r->eiv = 1;
}

gt_status gt_sysid_set_recon(gt_sysid *s, const gt_sysid_recon *r) {
    if (!s) return GT_E_INVALID_ARG;
    if (s->transitions > 0 || s->ring_n > 0) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: reconstruction must be set before any data");
        return GT_E_STATE;
    }
    if (!r) {
        s->recon_on = 0;
        return GT_OK;
    }
    const int nx = s->nx;
    if (!(r->dt > 0) || !std::isfinite(r->dt)) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: reconstruction dt = %g must be > 0", r->dt);
        return GT_E_INVALID_ARG;
    }
    if (!(r->kappa >= 0 && r->kappa <= 1)) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: kappa = %g outside [0, 1]", r->kappa);
        return GT_E_INVALID_ARG;
    }
    if (r->smooth_len < 1 || r->smooth_len > GT_SYSID_MAX_SMOOTH_LEN) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: smooth_len %d outside 1..%d", r->smooth_len,
            GT_SYSID_MAX_SMOOTH_LEN);
        return GT_E_INVALID_ARG;
    }
    for (int i = 0; i < nx; ++i) {
        const int j = r->velocity_of[i];
        if (j < -1 || j >= nx || j == i || (j >= 0 && r->velocity_of[j] >= 0)) {
            msg(s->message, GT_SYSID_MESSAGE_CAP,
                "sysid: velocity_of[%d] = %d is not -1 or the index of a position state", i, j);
            return GT_E_INVALID_ARG;
        }
        if (!(r->quant_step[i] >= 0) || !std::isfinite(r->quant_step[i])) {
            msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: quant_step[%d] = %g must be >= 0", i,
                r->quant_step[i]);
            return GT_E_INVALID_ARG;
        }
    }
    s->recon = *r;
    s->recon_on = 1;
    return GT_OK;
}

gt_status gt_sysid_add_sample(gt_sysid *s, const double *x, const double *u) {
    if (!s || !x || !u) return GT_E_INVALID_ARG;
    const int nx = s->nx, nu = s->nu;
    long k = first_non_finite(x, nx);
    if (k >= 0) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: sample x_%ld is not finite (%g)", k + 1, x[k]);
        return GT_E_NOT_FINITE;
    }
    k = first_non_finite(u, nu);
    if (k >= 0) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: sample u_%ld is not finite (%g)", k + 1, u[k]);
        return GT_E_NOT_FINITE;
    }
    const int W = s->recon_on ? s->recon.smooth_len + 2 : 2;
    if (s->ring_n == W) {  // drop the oldest
        std::memmove(s->ring_x, s->ring_x + nx, sizeof(double) * nx * (W - 1));
        std::memmove(s->ring_u, s->ring_u + nu, sizeof(double) * nu * (W - 1));
        s->ring_n--;
    }
    if (s->recon_on && s->ring_n > 0)
        for (int j = 0; j < nx; ++j) {
            const double dq = std::fabs(x[j] - s->ring_x[(s->ring_n - 1) * nx + j]);
            if (dq > 0 && dq < s->qstep[j]) s->qstep[j] = dq;
        }
    std::memcpy(s->ring_x + s->ring_n * nx, x, sizeof(double) * nx);
    std::memcpy(s->ring_u + s->ring_n * nu, u, sizeof(double) * nu);
    s->ring_n++;
    s->message[0] = '\0';
    if (s->ring_n < W) return GT_OK;
    if (!s->recon_on) {
        gtc_sysid_accumulate(s, s->ring_x, s->ring_u, s->ring_x + nx);
        return GT_OK;
    }
    double z[GT_MAX_NX], y[GT_MAX_NX], fu[GT_MAX_NU];
    rebuild(s, 0, z, fu);
    rebuild(s, 1, y, nullptr);
    if (gtc_sysid_accumulate(s, z, fu, y)) {
        gtc_sysid_track_input(s, s->ring_u);  // the raw input of the oldest sample
        s->recon_transitions++;
        const int mid = s->recon.smooth_len / 2;
        for (int i = 0; i < nx; ++i) {
            if (s->recon.velocity_of[i] < 0) continue;
            const double vl = s->ring_x[mid * nx + i];
            s->vlog_vrec[i] += vl * z[i];
            s->vlog2[i] += vl * vl;
            s->vrec2[i] += z[i] * z[i];
        }
    }
    return GT_OK;
}

long gt_sysid_prefilter(const gt_sysid_recon *r, int nx, int nu, const double *x,
                       const double *u, long T, double *fx, double *fu) {
    if (!r || !x || !u || !fx || nx < 1 || nx > GT_MAX_NX || nu < 1 || nu > GT_MAX_NU || T < 0 ||
        r->smooth_len < 1 || r->smooth_len > GT_SYSID_MAX_SMOOTH_LEN || !(r->dt > 0))
        return -1;
    const int L = r->smooth_len;
    double p[GT_SYSID_RING_CAP], c[GT_SYSID_RING_CAP];
    prefilter(L, r->dt, r->kappa, p, c);
    for (long t = 0; t + L < T; ++t)
        filter_window(*r, nx, nu, p, c, x + t * nx, u + t * nu, fx + t * nx, fu ? fu + t * nu : nullptr);
    return T > L ? T - L : 0;
}

double gt_sysid_filtered_radius(int nx, int nu, const double *A, const double *B, const double *K,
                                const int *velocity_of, double pole, double dt) {
    if (!A || !B || !K || nx < 1 || nx > GT_MAX_NX || nu < 1 || nu > GT_MAX_NU) return NAN;
    if (!(pole >= 0 && pole < 1) || !(dt > 0)) return NAN;
    int vel[GT_MAX_NX], nv = 0;
    for (int i = 0; i < nx; ++i) {
        const int j = velocity_of ? velocity_of[i] : -1;
        if (j >= nx || j < -1) return NAN;
        if (j >= 0) vel[nv++] = i;
    }
    // ξ_k = [x_k; p_k = x_{j,k−1}; w_k = v_{k−1}] per filtered velocity. The measured velocity
    // v_k = pole·w_k + (1 − pole)(x_j,k − p_k)/dt; u_k = −K x̂_k with x̂ = x but v_k in slot i.
    const int n = nx + 2 * nv;
    using MatN = Mat<3 * GT_MAX_NX, 3 * GT_MAX_NX>;
    MatN H = MatN::Zero(nx + nv, n);  // x̂_k (nx) and v_k (rows nx..) as functions of ξ_k
    for (int i = 0; i < nx; ++i) H(i, i) = 1.0;
    const double g = (1.0 - pole) / dt;
    for (int a = 0; a < nv; ++a) {
        const int i = vel[a], j = velocity_of[i];
        H.row(i).setZero();
        H(i, j) = g;
        H(i, nx + a) = -g;
        H(i, nx + nv + a) = pole;
        H.row(nx + a) = H.row(i);
    }
    MatN KH = MatN::Zero(nu, n);
    for (int r = 0; r < nu; ++r)
        for (int c = 0; c < nx; ++c) KH.row(r) += K[r * nx + c] * H.row(c);
    MatN F = MatN::Zero(n, n);
    for (int r = 0; r < nx; ++r) {
        for (int c = 0; c < nx; ++c) F(r, c) = A[r * nx + c];
        for (int q = 0; q < nu; ++q) F.row(r) -= B[r * nu + q] * KH.row(q);
    }
    for (int a = 0; a < nv; ++a) {
        F(nx + a, velocity_of[vel[a]]) = 1.0;   // p_{k+1} = x_{j,k}
        F.row(nx + nv + a) = H.row(nx + a);     // w_{k+1} = v_k
    }
    Eigen::EigenSolver<MatN> es(F, false);
    if (es.info() != Eigen::Success) return NAN;
    return es.eigenvalues().cwiseAbs().maxCoeff();
}

}  // extern "C"

extern "C" {

gt_status gt_sysid_kappa_init(gt_sysid_kappa_est *k, int nx, int nu, const int *velocity_of) {
    if (!k || !velocity_of || nx < 1 || nx > GT_MAX_NX || nu < 1 || nu > GT_MAX_NU)
        return GT_E_INVALID_ARG;
    std::memset(k, 0, sizeof *k);
    k->nx = nx;
    k->nu = nu;
    std::memcpy(k->velocity_of, velocity_of, sizeof(int) * nx);
    return GT_OK;
}

void gt_sysid_kappa_add(gt_sysid_kappa_est *k, int new_segment, const double *x, const double *u) {
    const int nx = k->nx, nu = k->nu, r = nx + 2 * nu;
    if (new_segment) k->n_in = 0;
    if (k->n_in == 3) {
        std::memmove(k->x, k->x + nx, sizeof(double) * nx * 2);
        std::memmove(k->u, k->u + nu, sizeof(double) * nu * 2);
        k->n_in = 2;
    }
    std::memcpy(k->x + k->n_in * nx, x, sizeof(double) * nx);
    std::memcpy(k->u + k->n_in * nu, u, sizeof(double) * nu);
    if (++k->n_in < 3) return;
    // Regressors [u_{t−1}, u_t, x_{t−1}]: the logged state soaks up the state's share of the
    // second difference (and a feedback loop's correlation between u and the state).
    double z[GT_MAX_NX + 2 * GT_MAX_NU];
    for (int q = 0; q < nu; ++q) z[q] = k->u[q], z[nu + q] = k->u[nu + q];
    for (int i = 0; i < nx; ++i) z[2 * nu + i] = k->x[i];
    for (int a = 0; a < r; ++a) {
        for (int b = 0; b < r; ++b) k->G[a * r + b] += z[a] * z[b];
        for (int j = 0; j < nx; ++j) {
            const double d2 = k->x[2 * nx + j] - 2 * k->x[nx + j] + k->x[j];
            k->c[a * nx + j] += z[a] * d2;
        }
    }
    k->count++;
}

gt_status gt_sysid_kappa_result(gt_sysid_kappa_est *k, double *kappa) {
    const int nx = k->nx, nu = k->nu, r = nx + 2 * nu;
    if (k->count < 20) {
        msg(k->message, GT_SYSID_MESSAGE_CAP, "sysid: %ld second differences are too few to "
            "find the kinematics over a tick (need 20)", k->count);
        return GT_E_DATA;
    }
    using MatR = Mat<GT_MAX_NX + 2 * GT_MAX_NU, GT_MAX_NX + 2 * GT_MAX_NU>;
    using MatC = Mat<GT_MAX_NX + 2 * GT_MAX_NU, GT_MAX_NX>;
    MatR G;
    MatC C;
    load(G, k->G, r, r);
    load(C, k->c, r, nx);
    Eigen::LDLT<MatR> f(G);
    if (f.info() != Eigen::Success || !(f.vectorD().minCoeff() > 0)) {
        msg(k->message, GT_SYSID_MESSAGE_CAP, "sysid: the inputs or states are not excited "
            "(singular Gram over %ld second differences): the kinematics over a tick cannot be "
            "found", k->count);
        return GT_E_DATA;
    }
    MatC Bt = f.solve(C);
    double now = 0, before = 0;
    for (int i = 0; i < nx; ++i) {
        const int j = k->velocity_of[i];
        if (j < 0) continue;
        for (int q = 0; q < nu; ++q) before += std::abs(Bt(q, j)), now += std::abs(Bt(nu + q, j));
    }
    if (!(now + before > 0)) {
        msg(k->message, GT_SYSID_MESSAGE_CAP, "sysid: the positions do not respond to the inputs");
        return GT_E_DATA;
    }
    *kappa = now / (now + before);
    return GT_OK;
}

}  // extern "C"
