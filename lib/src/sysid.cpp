#include "gaintune/gt_sysid.h"

#include <cfloat>
#include <cstring>

#include "control_eigen.hpp"
#include "sysid_internal.hpp"

using namespace gtc;

namespace {

const char *regressor_name(int k, int nx, char *buf, int cap) {
    if (k < nx)
        std::snprintf(buf, (size_t)cap, "x_%d", k + 1);
    else
        std::snprintf(buf, (size_t)cap, "u_%d", k - nx + 1);
    return buf;
}


// The data tests of the contract; GT_E_DATA with the message naming what is missing.
gt_status check_inputs(const gt_sysid *s, char *m, int cap) {
    const int nx = s->nx, nu = s->nu, d = s->d;
    const long T = s->transitions;
    for (int j = 0; j < nu; ++j) {
        const int k = nx + j;
        if (s->ZtZ[k * d + k] == 0) {
            msg(m, cap, "sysid: input u_%d is zero in all %ld transitions: B column %d is not "
                        "identifiable", j + 1, T, j + 1);
            return GT_E_DATA;
        }
        double range = s->umax[j] - s->umin[j];
        double scale = std::max(1.0, std::max(std::abs(s->umax[j]), std::abs(s->umin[j])));
        if (range <= s->settings.const_tol * scale) {
            msg(m, cap, "sysid: input u_%d is constant (%.9g) in all %ld transitions: not excited, "
                        "B column %d is not identifiable", j + 1, s->umin[j], T, j + 1);
            return GT_E_DATA;
        }
        const long ends = s->umin_n[j] + s->umax_n[j];
        if (ends < T && (double)ends > s->settings.saturation_fraction * (double)T) {
            msg(m, cap, "sysid: input u_%d is saturated: %ld of %ld transitions at its limits "
                        "[%.6g, %.6g] (more than %.0f %%): lower the excitation amplitude",
                j + 1, ends, T, s->umin[j], s->umax[j], 100 * s->settings.saturation_fraction);
            return GT_E_DATA;
        }
    }
    return GT_OK;
}

gt_status check_states(const gt_sysid *s, char *m, int cap) {
    const int nx = s->nx, d = s->d;
    const long T = s->transitions;
    for (int i = 0; i < nx; ++i) {
        if (s->ZtZ[i * d + i] == 0) {
            msg(m, cap, "sysid: state x_%d is zero in all %ld transitions: A column %d is not "
                        "identifiable", i + 1, T, i + 1);
            return GT_E_DATA;
        }
        const double range = s->xmax[i] - s->xmin[i];
        const double scale = std::max(1.0, std::max(std::abs(s->xmax[i]), std::abs(s->xmin[i])));
        if (range <= s->settings.const_tol * scale) {
            msg(m, cap, "sysid: state x_%d is constant (%.9g) in all %ld transitions: not "
                        "excited, A column %d is not identifiable", i + 1, s->xmin[i], T, i + 1);
            return GT_E_DATA;
        }
        if (!s->recon_on) continue;
        bool position = false;
        for (int k = 0; k < nx; ++k) position |= s->recon.velocity_of[k] == i;
        const double q = s->recon.quant_step[i] > 0 ? s->recon.quant_step[i] : s->qstep[i];
        if (position && std::isfinite(q) && range < 3 * q) {
            msg(m, cap, "sysid: state x_%d moves by %.0f quantisation steps (%.3g) in %ld "
                        "transitions: not excited, its velocity cannot be rebuilt",
                i + 1, range / q, q, T);
            return GT_E_DATA;
        }
        const int j = s->recon.velocity_of[i];
        if (j >= 0 && s->vlog2[i] > 0 && s->vrec2[i] > 0) {
            const double corr = s->vlog_vrec[i] / std::sqrt(s->vlog2[i] * s->vrec2[i]);
            if (!(corr >= 0.5)) {
                msg(m, cap, "sysid: logged x_%d does not follow the rate of x_%d rebuilt from "
                            "it (correlation %.2f over %ld transitions): x_%d is not x_%d's "
                            "velocity, set the velocity layout", i + 1, j + 1, corr, T, i + 1, j + 1);
                return GT_E_DATA;
            }
        }
    }
    return GT_OK;
}

gt_status check_rank(const gt_sysid *s, char *m, int cap) {
    const int nx = s->nx, d = s->d;
    char nb[16], nb2[16];
    MatDD G;
    load(G, s->ZtZ, d, d);
    VecD dg = G.diagonal().cwiseSqrt().cwiseInverse();
    MatDD C = dg.asDiagonal() * G * dg.asDiagonal();
    Eigen::SelfAdjointEigenSolver<MatDD> es(C);
    if (es.info() == Eigen::Success && es.eigenvalues()(0) > s->settings.rank_tol) return GT_OK;
    int worst = 0, second = -1;
    auto v = es.eigenvectors().col(0);
    for (int k = 1; k < d; ++k)
        if (std::abs(v(k)) > std::abs(v(worst))) worst = k;
    for (int k = 0; k < d; ++k)
        if (k != worst && (second < 0 || std::abs(v(k)) > std::abs(v(second)))) second = k;
    msg(m, cap,
        "sysid: data are rank-deficient (smallest normalised Gram eigenvalue %.3g ≤ %.3g over %ld "
        "transitions): %s is nearly a combination of the other regressors (mostly %s)",
        es.eigenvalues()(0), s->settings.rank_tol, s->transitions,
        regressor_name(worst, nx, nb, 16), regressor_name(second, nx, nb2, 16));
    return GT_E_DATA;
}

gt_status check_data(const gt_sysid *s, char *m, int cap) {
    const int d = s->d;
    const long T = s->transitions;
    const long need = (long)std::ceil(s->settings.min_per_regressor * d);
    if (T < need) {
        msg(m, cap,
            "sysid: too little data: %ld transitions for %d regressors (nx + nu) in %ld "
            "episodes%s; need at least %ld", T, d, s->episodes,
            s->outside_window ? " (the state window skipped some)" : "", need);
        return GT_E_DATA;
    }
    gt_status st = check_inputs(s, m, cap);
    if (st == GT_OK) st = check_states(s, m, cap);
    if (st == GT_OK) st = check_rank(s, m, cap);
    return st;
}

}  // namespace

void gtc_sysid_track_input(gt_sysid *s, const double *u) {
    for (int j = 0; j < s->nu; ++j) {
        // Exact counts at the final extremes: a new extreme restarts its count.
        if (u[j] < s->umin[j]) s->umin[j] = u[j], s->umin_n[j] = 0;
        if (u[j] > s->umax[j]) s->umax[j] = u[j], s->umax_n[j] = 0;
        if (u[j] == s->umin[j]) s->umin_n[j]++;
        if (u[j] == s->umax[j]) s->umax_n[j]++;
    }
}

bool gtc_sysid_accumulate(gt_sysid *s, const double *x, const double *u, const double *xn) {
    const int nx = s->nx, nu = s->nu, d = s->d;
    for (int i = 0; i < nx; ++i)
        if (std::abs(x[i]) > s->window[i] || std::abs(xn[i]) > s->window[i]) {
            s->outside_window++;
            return false;
        }
    double z[GT_SYSID_MAX_D];
    for (int i = 0; i < nx; ++i) z[i] = x[i];
    for (int j = 0; j < nu; ++j) z[nx + j] = u[j];
    for (int a = 0; a < d; ++a) {
        const double za = z[a];
        double *row = s->ZtZ + a * d;
        for (int b = 0; b < d; ++b) row[b] += za * z[b];
        double *ry = s->ZtY + a * nx;
        for (int b = 0; b < nx; ++b) ry[b] += za * xn[b];
        s->zsum[a] += za;
    }
    for (int a = 0; a < nx; ++a)
        for (int b = 0; b < nx; ++b) s->YtY[a * nx + b] += xn[a] * xn[b];
    for (int i = 0; i < nx; ++i) {
        if (x[i] < s->xmin[i]) s->xmin[i] = x[i];
        if (x[i] > s->xmax[i]) s->xmax[i] = x[i];
    }
    if (!s->recon_on) gtc_sysid_track_input(s, u);
    s->transitions++;
    return true;
}

extern "C" {

void gt_sysid_settings_default(gt_sysid_settings *s) {
    s->prior_v = GT_SYSID_DEFAULT_PRIOR_V;
    s->prior_psi = GT_SYSID_DEFAULT_PRIOR_PSI;
    s->prior_nu = GT_SYSID_DEFAULT_PRIOR_NU;
    s->rank_tol = GT_SYSID_DEFAULT_RANK_TOL;
    s->const_tol = GT_SYSID_DEFAULT_CONST_TOL;
    s->min_per_regressor = GT_SYSID_DEFAULT_MIN_PER_REGRESSOR;
    s->saturation_fraction = GT_SYSID_DEFAULT_SATURATION_FRACTION;
}

gt_status gt_sysid_settings_validate(const gt_sysid_settings *s, int nx) {
    if (!s) return GT_E_INVALID_ARG;
    if (!(s->prior_v > 0) || !std::isfinite(s->prior_v)) return GT_E_INVALID_ARG;
    if (!(s->prior_psi > 0) || !std::isfinite(s->prior_psi)) return GT_E_INVALID_ARG;
    if (!std::isfinite(s->prior_nu) || !(s->prior_nu == 0 || s->prior_nu > nx - 1))
        return GT_E_INVALID_ARG;
    if (!(s->rank_tol > 0 && s->rank_tol < 1)) return GT_E_INVALID_ARG;
    if (!(s->const_tol > 0) || !std::isfinite(s->const_tol)) return GT_E_INVALID_ARG;
    if (!(s->min_per_regressor >= 1) || !std::isfinite(s->min_per_regressor)) return GT_E_INVALID_ARG;
    if (!(s->saturation_fraction > 0 && s->saturation_fraction <= 1)) return GT_E_INVALID_ARG;
    return GT_OK;
}

gt_status gt_sysid_init(gt_sysid *s, int nx, int nu, const gt_sysid_settings *set) {
    if (!s) return GT_E_INVALID_ARG;
    if (nx < 1 || nx > GT_MAX_NX || nu < 1 || nu > GT_MAX_NU) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: nx = %d, nu = %d outside 1..%d, 1..%d", nx,
            nu, GT_MAX_NX, GT_MAX_NU);
        return GT_E_DIMENSION;
    }
    gt_sysid_settings st;
    if (set)
        st = *set;
    else
        gt_sysid_settings_default(&st);
    if (gt_sysid_settings_validate(&st, nx) != GT_OK) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: invalid settings");
        return GT_E_INVALID_ARG;
    }
    s->settings = st;
    s->nx = nx;
    s->nu = nu;
    s->d = nx + nu;
    s->recon_on = 0;
    std::memset(&s->recon, 0, sizeof s->recon);
    for (int i = 0; i < GT_MAX_NX; ++i) s->window[i] = INFINITY;
    gt_sysid_reset(s);
    return GT_OK;
}

void gt_sysid_reset(gt_sysid *s) {
    s->transitions = 0;
    s->episodes = 0;
    std::memset(s->ZtZ, 0, sizeof s->ZtZ);
    std::memset(s->ZtY, 0, sizeof s->ZtY);
    std::memset(s->YtY, 0, sizeof s->YtY);
    std::memset(s->zsum, 0, sizeof s->zsum);
    for (int j = 0; j < GT_MAX_NU; ++j) {
        s->umin[j] = INFINITY;
        s->umax[j] = -INFINITY;
        s->umin_n[j] = s->umax_n[j] = 0;
    }
    for (int i = 0; i < GT_MAX_NX; ++i) {
        s->xmin[i] = INFINITY;
        s->xmax[i] = -INFINITY;
        s->qstep[i] = INFINITY;
        s->vlog_vrec[i] = s->vlog2[i] = s->vrec2[i] = 0;
    }
    s->outside_window = 0;
    s->ring_n = 0;
    s->recon_transitions = 0;
    s->message[0] = '\0';
}

gt_status gt_sysid_set_window(gt_sysid *s, const double *window) {
    if (!s) return GT_E_INVALID_ARG;
    for (int i = 0; i < s->nx; ++i) {
        const double w = window ? window[i] : INFINITY;
        if (!(w > 0)) {
            msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: window[%d] = %g must be > 0", i, w);
            return GT_E_INVALID_ARG;
        }
    }
    for (int i = 0; i < s->nx; ++i) s->window[i] = window ? window[i] : INFINITY;
    return GT_OK;
}

gt_status gt_sysid_add_episode(gt_sysid *s, const double *x, const double *u, long T) {
    if (!s || !x || !u) return GT_E_INVALID_ARG;
    if (T < 1) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: episode length %ld < 1", T);
        return GT_E_INVALID_ARG;
    }
    const int nx = s->nx, nu = s->nu;
    long k = first_non_finite(x, T * nx);
    if (k >= 0) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: x[%ld][%ld] is not finite (%g)", k / nx,
            k % nx, x[k]);
        return GT_E_NOT_FINITE;
    }
    k = first_non_finite(u, (T - 1) * nu);
    if (k >= 0) {
        msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: u[%ld][%ld] is not finite (%g)", k / nu,
            k % nu, u[k]);
        return GT_E_NOT_FINITE;
    }
    if (s->recon_on) {
        for (long t = 0; t < T; ++t) {
            gt_status st = gt_sysid_add_sample(s, x + t * nx, u + t * nu);
            if (st != GT_OK) return st;
        }
        gt_sysid_end_episode(s);
        return GT_OK;
    }
    for (long t = 0; t + 1 < T; ++t) gtc_sysid_accumulate(s, x + t * nx, u + t * nu, x + (t + 1) * nx);
    if (T > 1) s->episodes++;
    s->message[0] = '\0';
    return GT_OK;
}

gt_status gt_sysid_add_transition(gt_sysid *s, const double *x, const double *u,
                                  const double *x_next) {
    if (!s || !x || !u || !x_next) return GT_E_INVALID_ARG;
    const struct { const double *p; int n; const char *name; } a[3] = {
        {x, s->nx, "x"}, {u, s->nu, "u"}, {x_next, s->nx, "x_next"}};
    for (const auto &v : a) {
        long k = first_non_finite(v.p, v.n);
        if (k >= 0) {
            msg(s->message, GT_SYSID_MESSAGE_CAP, "sysid: %s[%ld] is not finite (%g)", v.name, k,
                v.p[k]);
            return GT_E_NOT_FINITE;
        }
    }
    gtc_sysid_accumulate(s, x, u, x_next);
    s->message[0] = '\0';
    return GT_OK;
}

void gt_sysid_end_episode(gt_sysid *s) {
    if (!s) return;
    s->episodes++;
    s->ring_n = 0;
}

gt_status gt_sysid_posterior(const gt_sysid *s, gt_sysid_post *out) {
    if (!s || !out) return GT_E_INVALID_ARG;
    char *m = out->message;
    const int cap = GT_SYSID_MESSAGE_CAP;
    const int nx = s->nx, nu = s->nu, d = s->d;
    const long T = s->transitions;
    gt_status st = check_data(s, m, cap);
    if (st != GT_OK) return st;
    // Quantisation-error moments of the rebuilt transitions (zero without reconstruction).
    double Czz[GT_SYSID_MAX_D * GT_SYSID_MAX_D], Czy[GT_SYSID_MAX_D * GT_MAX_NX],
        Cyy[GT_MAX_NX * GT_MAX_NX];
    gtc_sysid_eiv_moments(s, Czz, Czy, Cyy);
    const double n_eiv = (double)s->recon_transitions;
    MatDD G, Gc, C;
    load(G, s->ZtZ, d, d);
    load(C, Czz, d, d);
    Gc = G - n_eiv * C;
    G.diagonal().array() += 1.0 / s->settings.prior_v;
    Gc.diagonal().array() += 1.0 / s->settings.prior_v;
    // M_Nᵀ = G_c⁻¹ (ZᵀY − n C_zy) with G_c = V₀⁻¹ + ZᵀZ − n C_zz = L Lᵀ.
    Eigen::LLT<MatDD> L(Gc);
    if (L.info() != Eigen::Success) {
        if (n_eiv > 0) {
            msg(m, cap, "sysid: the quantisation error of the rebuilt velocities exceeds their "
                        "motion in %ld transitions (compensated Gram not positive definite): "
                        "record larger motions or more data", T);
            return GT_E_DATA;
        }
        msg(m, cap, "sysid: the regression Gram matrix is not positive definite");
        return GT_E_NOT_PD;
    }
    MatDX ZtY, Cd;
    load(ZtY, s->ZtY, d, nx);
    load(Cd, Czy, d, nx);
    MatDX Mt = L.solve(ZtY - n_eiv * Cd);
    // Ψ_N = Ψ₀ + Σ r rᵀ (the actual residuals, measurement error included) + M_N V₀⁻¹ M_Nᵀ;
    // without compensation this is the conjugate Ψ₀ + YᵀY − M_N V_N⁻¹ M_Nᵀ.
    MatXX Psi;
    load(Psi, s->YtY, nx, nx);
    Psi.noalias() -= Mt.transpose() * ZtY;
    Psi.noalias() -= ZtY.transpose() * Mt;
    Psi.noalias() += Mt.transpose() * G * Mt;
    Psi.diagonal().array() += s->settings.prior_psi;
    Psi = 0.5 * (Psi + Psi.transpose()).eval();
    // V_N = G_c⁻¹ G G_c⁻¹ (the sandwich; = G⁻¹ without compensation).
    MatDD Linv = L.matrixL().solve(MatDD::Identity(d, d));
    MatDD Gi = Linv.transpose() * Linv;
    MatDD V = n_eiv > 0 ? (Gi * G * Gi).eval() : Gi;
    V = 0.5 * (V + V.transpose()).eval();
    const double nu0 = s->settings.prior_nu > 0 ? s->settings.prior_nu : nx + 2.0;
    double Mbuf[GT_SYSID_MAX_THETA], Vbuf[GT_SYSID_MAX_D * GT_SYSID_MAX_D],
        Pbuf[GT_MAX_NX * GT_MAX_NX];
    MatXD M = Mt.transpose();
    store(M, Mbuf);
    store(V, Vbuf);
    store(Psi, Pbuf);
    st = gt_sysid_posterior_set(out, nx, nu, T, Mbuf, Vbuf, Pbuf, nu0 + (double)T);
    if (st == GT_E_NOT_PD)
        msg(m, cap, "sysid: noise scatter Psi_N is not positive definite (noise-free or "
                    "degenerate data; raise prior_psi)");
    return st;
}

gt_status gt_sysid_posterior_set(gt_sysid_post *out, int nx, int nu, long transitions,
                                 const double *Mp, const double *Vp, const double *Pp,
                                 double nu_n) {
    if (!out || !Mp || !Vp || !Pp) return GT_E_INVALID_ARG;
    char *m = out->message;
    const int cap = GT_SYSID_MESSAGE_CAP;
    if (nx < 1 || nx > GT_MAX_NX || nu < 1 || nu > GT_MAX_NU) {
        msg(m, cap, "sysid: nx = %d, nu = %d outside 1..%d, 1..%d", nx, nu, GT_MAX_NX, GT_MAX_NU);
        return GT_E_DIMENSION;
    }
    const int d = nx + nu;
    if (!all_finite(Mp, (long)nx * d) || !all_finite(Vp, (long)d * d) ||
        !all_finite(Pp, (long)nx * nx) || !std::isfinite(nu_n)) {
        msg(m, cap, "sysid: posterior has a non-finite entry");
        return GT_E_NOT_FINITE;
    }
    if (!(nu_n > nx + 1)) {
        msg(m, cap, "sysid: nu_N = %g must exceed nx + 1 = %d", nu_n, nx + 1);
        return GT_E_INVALID_ARG;
    }
    MatDD V;
    MatXX Psi;
    load(V, Vp, d, d);
    load(Psi, Pp, nx, nx);
    Eigen::LLT<MatDD> lv(V);
    if (lv.info() != Eigen::Success) {
        msg(m, cap, "sysid: V_N is not positive definite");
        return GT_E_NOT_PD;
    }
    Eigen::LLT<MatXX> lp(Psi);
    if (lp.info() != Eigen::Success) {
        msg(m, cap, "sysid: Psi_N is not positive definite");
        return GT_E_NOT_PD;
    }
    out->nx = nx;
    out->nu = nu;
    out->d = d;
    out->transitions = transitions;
    out->nu_n = nu_n;
    std::memcpy(out->M, Mp, sizeof(double) * nx * d);
    std::memcpy(out->V, Vp, sizeof(double) * d * d);
    std::memcpy(out->Psi, Pp, sizeof(double) * nx * nx);
    MatDD LV = lv.matrixL();
    MatXX LP = lp.matrixL();
    store(LV, out->LV);
    store(LP, out->LPsi);
    const double den = nu_n - nx - 1;
    for (int i = 0; i < nx * nx; ++i) out->Sigma_mean[i] = Pp[i] / den;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < d; ++j)
            out->std[i * d + j] = std::sqrt(out->Sigma_mean[i * nx + i] * Vp[j * d + j]);
    out->message[0] = '\0';
    return GT_OK;
}

void gt_sysid_map(const gt_sysid_post *p, double *A, double *B) {
    const int nx = p->nx, d = p->d;
    for (int i = 0; i < nx; ++i) {
        if (A) std::memcpy(A + i * nx, p->M + i * d, sizeof(double) * nx);
        if (B) std::memcpy(B + i * p->nu, p->M + i * d + nx, sizeof(double) * p->nu);
    }
}

gt_status gt_sysid_covariance(const gt_sysid_post *p, double *cov, long cap) {
    if (!p || !cov) return GT_E_INVALID_ARG;
    const int nx = p->nx, d = p->d;
    const long n = (long)nx * d;
    if (cap < n * n) return GT_E_CAPACITY;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < d; ++j)
            for (int k = 0; k < nx; ++k)
                for (int l = 0; l < d; ++l)
                    cov[(i * d + j) * n + (k * d + l)] = p->Sigma_mean[i * nx + k] * p->V[j * d + l];
    return GT_OK;
}

void gt_sysid_sample(const gt_sysid_post *p, gt_rng *rng, double *A, double *B, double *Sigma) {
    const int nx = p->nx, nu = p->nu, d = p->d;
    // Bartlett: W ~ Wishart(I, ν) = Ab Abᵀ; Σ = F Fᵀ with F = L_Ψ Ab⁻ᵀ ~ IW(Ψ, ν).
    MatXX Ab = MatXX::Zero(nx, nx);
    for (int i = 0; i < nx; ++i) {
        Ab(i, i) = std::sqrt(gtc_chi2(rng, p->nu_n - i));
        for (int j = 0; j < i; ++j) Ab(i, j) = gt_rng_normal(rng);
    }
    MatXX LP;
    load(LP, p->LPsi, nx, nx);
    MatXX Ft = Ab.triangularView<Eigen::Lower>().solve(LP.transpose());  // Ab⁻¹ L_Ψᵀ = Fᵀ
    MatXD X(nx, d);
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < d; ++j) X(i, j) = gt_rng_normal(rng);
    MatDD LV;
    load(LV, p->LV, d, d);
    MatXD XL = X * LV.transpose();
    MatXD Th;
    load(Th, p->M, nx, d);
    Th.noalias() += Ft.transpose() * XL;
    for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < nx; ++j) A[i * nx + j] = Th(i, j);
        for (int j = 0; j < nu; ++j) B[i * nu + j] = Th(i, nx + j);
    }
    if (Sigma) {
        MatXX S = Ft.transpose() * Ft;
        store(S, Sigma);
    }
}

}  // extern "C"

double gtc_gamma(gt_rng *rng, double a) {
    // Marsaglia & Tsang (2000); a < 1 by the boost Gamma(a) = Gamma(a + 1) U^(1/a).
    if (a < 1) {
        double u = 1.0 - gt_rng_uniform(rng);
        return gtc_gamma(rng, a + 1) * std::pow(u, 1.0 / a);
    }
    const double dd = a - 1.0 / 3.0, c = 1.0 / std::sqrt(9.0 * dd);
    for (;;) {
        double x = gt_rng_normal(rng), v = 1.0 + c * x;
        if (v <= 0) continue;
        v = v * v * v;
        double u = 1.0 - gt_rng_uniform(rng);
        if (std::log(u) < 0.5 * x * x + dd - dd * v + dd * std::log(v)) return dd * v;
    }
}

double gtc_chi2(gt_rng *rng, double k) { return 2.0 * gtc_gamma(rng, 0.5 * k); }
