/* gaintune — Bayesian system identification of x_{t+1} = A x_t + B u_t + e_t, e_t ~ N(0, Σ).
 *
 * Model. Θ = [A B] (nx × d, d = nx + nu), z_t = [x_t; u_t], Σ unknown. Conjugate
 * matrix-normal–inverse-Wishart (MNIW) prior
 *     Σ ~ IW(Ψ₀, ν₀),    Θ | Σ ~ MN(M₀, Σ, V₀)   i.e. Cov(Θ_ij, Θ_kl | Σ) = Σ_ik (V₀)_jl,
 * with M₀ = 0, V₀ = prior_v·I, Ψ₀ = prior_psi·I, ν₀ = prior_nu (settings). With Z (T × d, rows
 * z_tᵀ) and Y (T × nx, rows x_{t+1}ᵀ) the posterior is MNIW(M_N, V_N, Ψ_N, ν_N):
 *     V_N⁻¹ = V₀⁻¹ + ZᵀZ,   M_N = (M₀V₀⁻¹ + YᵀZ) V_N,
 *     Ψ_N = Ψ₀ + YᵀY + M₀V₀⁻¹M₀ᵀ − M_N V_N⁻¹ M_Nᵀ,   ν_N = ν₀ + T.
 * Everything is computed from Cholesky factors (V_N⁻¹ = L Lᵀ, triangular solves); no explicit
 * inverse is formed. MAP [A B] = M_N (the mode of Θ for any Σ).
 * Marginal covariance (matrix-t): Cov(Θ_ij, Θ_kl) = E[Σ]_ik (V_N)_jl, E[Σ] = Ψ_N/(ν_N − nx − 1).
 * vec ordering used everywhere here: ROW-MAJOR vec of [A B], index i·d + j for Θ_ij (row i of
 * [A B] is the i-th state's equation); the covariance of that vector is E[Σ] ⊗ V_N.
 *
 * Streaming. The identifier keeps only the sufficient statistics ZᵀZ, ZᵀY, YᵀY, Σz, the range
 * of each input and the transition count: O(1) memory for a log of any length, no allocation. Episodes are added
 * one at a time; a transition never spans two episodes.
 *
 * Degenerate data is refused by gt_sysid_posterior with GT_E_DATA and a message naming the
 * problem and the counts: fewer than min_per_regressor·d transitions; an input that is zero or
 * constant, or saturated (more than saturation_fraction of the samples at its extremes while
 * it also takes values between them: a clipped signal); a state that is zero or constant, or
 * (a rebuilt position) moves by fewer than 3 quantisation steps; a rebuilt velocity that
 * does not follow the logged one (correlation < 0.5: the layout is wrong); any other rank
 * deficiency of the normalised data Gram matrix (its smallest eigenvalue ≤ rank_tol); a
 * compensated Gram that is not positive definite (quantisation swamps the motion). NaN/inf
 * samples are refused at gt_sysid_add_* (nothing is added).
 *
 * Encoder logs (gt_sysid_set_recon, gt_sysid_add_sample; docs/MODEL_FORMAT.md "Velocities
 * from encoder logs"). A velocity x_i that is the derivative of a position x_j
 * (velocity_of[i] = j) is not taken as logged (the rig's real-time filter lags it): it is
 * rebuilt offline from x_j. Every regressor goes through one prefilter F = G∘T over L + 1
 * samples (G an L-sample moving average, T the two-sample mean): states and inputs as F x,
 * F u, a rebuilt velocity as G of the forward differences of x_j — which equals F v exactly
 * when the acceleration is constant over a tick (zero-order-held input). An LTI filter
 * commutes with x_{t+1} = A x_t + B u_t, so [A B] is unchanged: no lag, and no leak of u_t
 * into the velocity regressor (a zero-phase difference has both). The last L + 1 samples of an
 * episode give no transition. The positions' quantisation error (uniform, step Δ_j, variance
 * Δ_j²/12, Δ_j the smallest non-zero step of x_j unless set) reaches z_t and x_{t+1} through
 * the filter weights; its known moments are subtracted from ZᵀZ, ZᵀY, YᵀY (bias-compensated
 * least squares), V_N is the sandwich G_c⁻¹ (ZᵀZ + V₀⁻¹) G_c⁻¹ of the compensated Gram G_c and
 * Ψ_N the scatter of the actual residuals, so the posterior keeps the measurement error in its
 * spread. Memory: a ring of L + 2 samples inside gt_sysid.
 *
 * Sampling. Σ ~ IW(Ψ_N, ν_N) by Bartlett's decomposition (chi-square draws via Marsaglia–Tsang
 * gamma on gt_rng), then Θ = M_N + F X L_Vᵀ, FFᵀ = Σ, L_V L_Vᵀ = V_N, X iid N(0,1).
 * Sizes: row-major double arrays; A nx×nx, B nx×nu, [A B] nx×d.
 */
#ifndef GT_SYSID_H
#define GT_SYSID_H

#include <stdint.h>
#include "gaintune/gt_status.h"
#include "gaintune/gt_capacity.h"
#include "gaintune/gt_rng.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GT_SYSID_MAX_D (GT_MAX_NX + GT_MAX_NU)          /* regressors per transition */
#define GT_SYSID_MAX_THETA (GT_MAX_NX * GT_SYSID_MAX_D) /* entries of [A B] */
#define GT_SYSID_MESSAGE_CAP 200

#define GT_SYSID_DEFAULT_PRIOR_V 1e4     /* V₀ = prior_v I: weak prior on [A B] (std 100·σ) */
#define GT_SYSID_DEFAULT_PRIOR_PSI 1e-6  /* Ψ₀ = prior_psi I */
#define GT_SYSID_DEFAULT_PRIOR_NU 0.0    /* ν₀; 0 means nx + 2 (smallest with finite E[Σ]) */
#define GT_SYSID_DEFAULT_RANK_TOL 1e-10  /* on the normalised data Gram's smallest eigenvalue */
#define GT_SYSID_DEFAULT_CONST_TOL 1e-12 /* input range ≤ tol·max(1, |u|max) counts as constant */
#define GT_SYSID_DEFAULT_MIN_PER_REGRESSOR 10 /* at least 10·d transitions */
#define GT_SYSID_DEFAULT_SATURATION_FRACTION 0.5 /* clipped input: > half the samples at the ends */
#define GT_SYSID_MAX_SMOOTH_LEN 16                /* prefilter moving-average length cap */
#define GT_SYSID_RING_CAP (GT_SYSID_MAX_SMOOTH_LEN + 2)
#define GT_SYSID_DEFAULT_SMOOTH_LEN 4             /* chosen by measurement, docs/MODEL_FORMAT.md */

typedef struct gt_sysid_settings {
    double prior_v;   /* > 0 */
    double prior_psi; /* > 0 */
    double prior_nu;  /* 0 (= nx + 2) or > nx − 1 */
    double rank_tol;  /* in (0, 1) */
    double const_tol; /* > 0 */
    double min_per_regressor;   /* ≥ 1: transitions needed per regressor */
    double saturation_fraction; /* in (0, 1]: 1 disables the saturation test */
} gt_sysid_settings;

/* Velocity reconstruction for encoder logs (see the contract above). */
typedef struct gt_sysid_recon {
    double dt;                     /* control period [s], > 0 */
    int velocity_of[GT_MAX_NX];    /* −1: x_i as logged; j: x_i = dx_j/dt, rebuilt from x_j */
    int smooth_len;                /* L in 1..GT_SYSID_MAX_SMOOTH_LEN (1 = forward difference) */
    double kappa;                  /* kinematics over a tick: x_j,t+1 − x_j,t = dt((1 − κ) v_t +
                                      κ v_t+1); ½ continuous time, 1 semi-implicit Euler; [0, 1] */
    int eiv;                       /* 1: compensate the quantisation error's moments */
    double quant_step[GT_MAX_NX];  /* Δ of each position; 0 = estimate from the data */
} gt_sysid_recon;

/* The identifier: settings + sufficient statistics. Plain caller-owned storage (≈ 5 KB). */
typedef struct gt_sysid {
    gt_sysid_settings settings;
    int nx, nu, d;
    long transitions;                                 /* T */
    long episodes;                                    /* episodes that added ≥ 1 transition */
    double ZtZ[GT_SYSID_MAX_D * GT_SYSID_MAX_D];      /* d × d */
    double ZtY[GT_SYSID_MAX_D * GT_MAX_NX];           /* d × nx */
    double YtY[GT_MAX_NX * GT_MAX_NX];                /* nx × nx */
    double zsum[GT_SYSID_MAX_D];                      /* Σ z_t, d */
    double umin[GT_MAX_NU], umax[GT_MAX_NU];          /* range of each input (constant test) */
    long umin_n[GT_MAX_NU], umax_n[GT_MAX_NU];        /* samples at umin / umax (saturation) */
    double xmin[GT_MAX_NX], xmax[GT_MAX_NX];          /* range of each state over the z_t */
    double window[GT_MAX_NX];                         /* |x_i| ≤ window_i at both ends, else skip */
    long outside_window;                              /* transitions skipped by the window */
    /* reconstruction (gt_sysid_set_recon) */
    int recon_on;
    gt_sysid_recon recon;
    double ring_x[GT_SYSID_RING_CAP * GT_MAX_NX], ring_u[GT_SYSID_RING_CAP * GT_MAX_NU];
    int ring_n;                                       /* samples in the ring (episode so far) */
    long recon_transitions;                           /* transitions built from the ring */
    double qstep[GT_MAX_NX];                          /* smallest non-zero |Δx_j| seen */
    double vlog_vrec[GT_MAX_NX], vlog2[GT_MAX_NX], vrec2[GT_MAX_NX]; /* layout check moments */
    char message[GT_SYSID_MESSAGE_CAP];               /* why the last call failed ("" if not) */
} gt_sysid;

/* The posterior, with the Cholesky factors sampling needs (≈ 11 KB). */
typedef struct gt_sysid_post {
    int nx, nu, d;
    long transitions;
    double M[GT_SYSID_MAX_THETA];                  /* M_N = MAP [A B], nx × d */
    double V[GT_SYSID_MAX_D * GT_SYSID_MAX_D];     /* V_N, d × d */
    double Psi[GT_MAX_NX * GT_MAX_NX];             /* Ψ_N, nx × nx */
    double nu_n;                                   /* ν_N */
    double Sigma_mean[GT_MAX_NX * GT_MAX_NX];      /* E[Σ] = Ψ_N / (ν_N − nx − 1) */
    double std[GT_SYSID_MAX_THETA];                /* √(E[Σ]_ii (V_N)_jj), nx × d */
    double LV[GT_SYSID_MAX_D * GT_SYSID_MAX_D];    /* lower Cholesky of V_N */
    double LPsi[GT_MAX_NX * GT_MAX_NX];            /* lower Cholesky of Ψ_N */
    char message[GT_SYSID_MESSAGE_CAP];            /* why the last call failed */
} gt_sysid_post;

void gt_sysid_settings_default(gt_sysid_settings *s);
GT_NODISCARD gt_status gt_sysid_settings_validate(const gt_sysid_settings *s, int nx);

/* Start an empty identifier. settings NULL = defaults. GT_E_DIMENSION for sizes out of
 * 1..GT_MAX_NX / 1..GT_MAX_NU, GT_E_INVALID_ARG for bad settings. */
GT_NODISCARD gt_status gt_sysid_init(gt_sysid *s, int nx, int nu, const gt_sysid_settings *set);
/* Forget all data (keeps sizes, settings, window and reconstruction). */
void gt_sysid_reset(gt_sysid *s);

/* Keep only transitions with |x_i| ≤ window[i] at both ends (NULL = no window, the default);
 * window entries > 0 (+inf allowed). GT_E_INVALID_ARG otherwise. */
GT_NODISCARD gt_status gt_sysid_set_window(gt_sysid *s, const double *window);

/* Reconstruction defaults for the [positions; their velocities] layout: nx even → x_{i+nx/2} =
 * dx_i/dt for i < nx/2; nx odd → nothing rebuilt. smooth_len GT_SYSID_DEFAULT_SMOOTH_LEN,
 * eiv on, Δ estimated. */
void gt_sysid_recon_default(gt_sysid_recon *r, int nx, double dt);
/* Turn reconstruction on (r) or off (NULL) before any data: GT_E_STATE after data, GT_E_INVALID_ARG
 * for dt ≤ 0, smooth_len out of range, velocity_of not −1 or a non-velocity state index. */
GT_NODISCARD gt_status gt_sysid_set_recon(gt_sysid *s, const gt_sysid_recon *r);
/* Streaming: one logged sample (x nx, u nu: the input applied from this sample to the next).
 * With reconstruction on, a transition is formed once L + 2 samples of the episode are in;
 * without it, each sample after the first forms (x_prev, u_prev) → x. gt_sysid_end_episode
 * closes the episode. GT_E_NOT_FINITE names the entry and adds nothing. */
GT_NODISCARD gt_status gt_sysid_add_sample(gt_sysid *s, const double *x, const double *u);

/* The reconstruction's prefilter on T consecutive raw samples of one episode (x T × nx, u
 * T × nu, as given to gt_sysid_add_sample): the T − L filtered samples ξ_t = F x_t (rebuilt
 * velocities as in the regression) into fx ((T − L) × nx) and F u_t into fu ((T − L) × nu; may
 * be NULL). The regression's transitions are exactly (ξ_t, F u_t) → ξ_{t+1}, t < T − L − 1.
 * r as accepted by gt_sysid_set_recon. Returns T − L (0 when T ≤ L), −1 for bad arguments.
 * No allocation. */
long gt_sysid_prefilter(const gt_sysid_recon *r, int nx, int nu, const double *x,
                        const double *u, long T, double *fx, double *fu);

/* Add one episode: x (T × nx) and u (T × nu), row t the sample at step t; adds the T − 1
 * transitions (x_t, u_t) → x_{t+1}; u's last row is not used. T ≥ 1 (T = 1 adds nothing).
 * GT_E_NOT_FINITE names the first NaN/inf (array, row, column) and adds nothing. */
GT_NODISCARD gt_status gt_sysid_add_episode(gt_sysid *s, const double *x, const double *u, long T);
/* Add one transition (x nx, u nu) → x_next nx; for streaming readers. */
GT_NODISCARD gt_status gt_sysid_add_transition(gt_sysid *s, const double *x, const double *u,
                                               const double *x_next);
/* Close the episode: counts it for the report and empties the sample ring. */
void gt_sysid_end_episode(gt_sysid *s);

/* κ from the data: per position x_j of the layout, the least-squares fit of the second
 * difference x_j,t+1 − 2x_j,t + x_j,t−1 on [u_{t−1}, u_t, x_{t−1}] (episode by episode) gives
 * input weights β_{t−1}, β_t ∝ (1 − κ), κ; κ = Σ|β_t| / Σ(|β_{t−1}| + |β_t|) over positions
 * and inputs.
 * Plain storage; gt_sysid_kappa_result: GT_E_DATA (message) with fewer than 20 second
 * differences or no input response. */
typedef struct gt_sysid_kappa_est {
    int nx, nu, n_in;
    int velocity_of[GT_MAX_NX];
    double x[3 * GT_MAX_NX], u[3 * GT_MAX_NU];
    long count;
    double G[(GT_MAX_NX + 2 * GT_MAX_NU) * (GT_MAX_NX + 2 * GT_MAX_NU)];
    double c[(GT_MAX_NX + 2 * GT_MAX_NU) * GT_MAX_NX];
    char message[GT_SYSID_MESSAGE_CAP];
} gt_sysid_kappa_est;
GT_NODISCARD gt_status gt_sysid_kappa_init(gt_sysid_kappa_est *k, int nx, int nu,
                                           const int *velocity_of);
/* new_segment 1 starts an episode; x nx, u nu (the input applied after this sample). */
void gt_sysid_kappa_add(gt_sysid_kappa_est *k, int new_segment, const double *x, const double *u);
GT_NODISCARD gt_status gt_sysid_kappa_result(gt_sysid_kappa_est *k, double *kappa);

/* Closed-loop spectral radius of u = −K x̂ where x̂ is the rig's measured state: positions as
 * they are, each velocity x_i with velocity_of[i] = j replaced by the first-order low-pass of
 * the backward difference of x_j, v_k = p v_{k−1} + (1 − p)(x_j,k − x_j,k−1)/dt (pole p in
 * [0, 1); p = 0 is the raw difference); velocity_of NULL or all −1 = ρ(A − BK). The augmented
 * state is [x_k; x_j,k−1; v_{k−1}] (nx + 2·nvel ≤ 3·GT_MAX_NX). Returns ρ, or NAN for bad
 * arguments. No allocation. */
double gt_sysid_filtered_radius(int nx, int nu, const double *A, const double *B, const double *K,
                                const int *velocity_of, double pole, double dt);

/* Posterior from the statistics so far (the identifier is not changed). On failure out->message
 * and s is untouched; GT_E_DATA names the degeneracy, GT_E_NOT_PD a numerically broken Gram. */
GT_NODISCARD gt_status gt_sysid_posterior(const gt_sysid *s, gt_sysid_post *out);

/* Rebuild a posterior from (M_N, V_N, Ψ_N, ν_N) (e.g. read from a model file): checks sizes,
 * finiteness, V_N and Ψ_N ≻ 0, ν_N > nx + 1; fills Sigma_mean, std and the factors. */
GT_NODISCARD gt_status gt_sysid_posterior_set(gt_sysid_post *out, int nx, int nu,
                                              long transitions, const double *M, const double *V,
                                              const double *Psi, double nu_n);

/* Split the MAP into A (nx × nx) and B (nx × nu). Either may be NULL. */
void gt_sysid_map(const gt_sysid_post *p, double *A, double *B);

/* Marginal covariance of the row-major vec([A B]) (E[Σ] ⊗ V_N, (nx·d) × (nx·d), row-major) into
 * cov, which holds cap doubles; GT_E_CAPACITY if cap < (nx·d)². */
GT_NODISCARD gt_status gt_sysid_covariance(const gt_sysid_post *p, double *cov, long cap);

/* One joint draw (Σ, A, B) from the posterior; A nx×nx, B nx×nu, Sigma nx×nx (Sigma may be
 * NULL). Deterministic given the rng state; no allocation. */
void gt_sysid_sample(const gt_sysid_post *p, gt_rng *rng, double *A, double *B, double *Sigma);

/* Model file (docs/MODEL_FORMAT.md): text, "gaintune-mniw 1" header, keyed blocks, %.17g.
 * save: GT_E_IO on open/write failure. load: GT_E_IO (open/read), GT_E_PARSE (line named in
 * out->message), and the checks of gt_sysid_posterior_set. */
GT_NODISCARD gt_status gt_sysid_posterior_save(const gt_sysid_post *p, const char *path,
                                               char *message, int message_cap);
GT_NODISCARD gt_status gt_sysid_posterior_load(gt_sysid_post *out, const char *path);

#ifdef __cplusplus
}
#endif
#endif
