/* gaintune — discrete-time LQR: the stabilising solution of the DARE and its gain.
 *
 *   P = Aᵀ P A − Aᵀ P B (R + Bᵀ P B)⁻¹ Bᵀ P A + Q,      K = (R + Bᵀ P B)⁻¹ Bᵀ P A,
 *
 * so that u = −K x minimises Σ xᵀQx + uᵀRu for x⁺ = A x + B u.
 *
 * Method: structure-preserving doubling (Chu, Fan, Lin, Wang 2004):
 *   A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q;  W = I + G_k H_k;  V₁ = W⁻¹ A_k;  V₂ = G_k W⁻ᵀ;
 *   G_{k+1} = G_k + A_k V₂ A_kᵀ;  H_{k+1} = H_k + V₁ᵀ H_k A_k;  A_{k+1} = A_k V₁;
 * stop when ‖H_{k+1} − H_k‖_F ≤ tol ‖H_{k+1}‖_F; P = H. W is never inverted: LU solves; R enters
 * through its Cholesky factor; K through a Cholesky solve of R + BᵀPB. A may be singular.
 *
 * Checks, in order (the first that fails is the reason; K and P are then left untouched):
 *   1. sizes 1 ≤ nx ≤ GT_MAX_NX, 1 ≤ nu ≤ GT_MAX_NU; every entry finite;
 *   2. Q symmetric (‖Q − Qᵀ‖_max ≤ 1e-10·max(1, ‖Q‖_max)) and ⪰ 0 (λ_min ≥ −sym_tol·‖Q‖);
 *   3. R symmetric and ≻ 0 (Cholesky);
 *   4. (A, B) stabilisable: either the Kalman matrix [B AB … Aⁿ⁻¹B] (blocks scaled to unit norm)
 *      has clearly full rank (pivoted-QR ratio > 1e-8: controllable, the cheap common case), or
 *      the PBH test passes: for every distinct eigenvalue λ of A with |λ| ≥ 1 − pbh_margin, the
 *      rank margin of [λI − A, B] (|R_nn| of a pivoted QR of its conjugate transpose, which tracks
 *      σ_min) exceeds pbh_tol · max(1, ‖[A B]‖_F);
 *   5. doubling converges within max_iter;
 *   6. relative DARE residual ‖Aᵀ P A − P − AᵀPB K + Q‖_F / (‖P‖_F + ‖Q‖_F + ‖AᵀPA‖_F)
 *      ≤ residual_tol;
 *   7. ρ(A − B K) < 1 − rho_margin.
 *
 * Memory: everything lives on the stack in fixed-maximum-size Eigen matrices (a few tens of KB
 * of stack); no heap allocation on any path (tests/lqr_test.c counts). Reentrant; no globals.
 * Cost (measured, `make bench-control`, CPU time on the loaded 2-core dev machine): ≈ 7 µs at
 * 4 × 2 and ≈ 70–85 µs at 12 × 4, of which about a third is the closed-loop eigenvalues.
 * Storage: all matrices row-major double arrays: A nx×nx, B nx×nu, Q nx×nx, R nu×nu,
 * K nu×nx, P nx×nx.
 */
#ifndef GT_LQR_H
#define GT_LQR_H

#include "gaintune/gt_status.h"
#include "gaintune/gt_capacity.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GT_LQR_DEFAULT_MAX_ITER 100
#define GT_LQR_DEFAULT_TOL 1e-12          /* doubling stop: relative change of H */
#define GT_LQR_DEFAULT_RESIDUAL_TOL 1e-8  /* relative DARE residual accepted */
#define GT_LQR_DEFAULT_PBH_TOL 1e-9       /* relative σ_min below which the PBH rank drops */
#define GT_LQR_DEFAULT_PBH_MARGIN 1e-9    /* eigenvalues with |λ| ≥ 1 − margin are tested */
#define GT_LQR_DEFAULT_RHO_MARGIN 0.0     /* accept ρ(A − BK) < 1 − margin */
#define GT_LQR_MESSAGE_CAP 160

typedef struct gt_lqr_settings {
    int max_iter;        /* doubling iterations allowed, ≥ 1 */
    double tol;          /* > 0 */
    double residual_tol; /* > 0 */
    double pbh_tol;      /* > 0 */
    double pbh_margin;   /* ≥ 0 */
    double rho_margin;   /* in [0, 1) */
} gt_lqr_settings;

/* Why a gain was refused (or GT_LQR_OK). The order is the order of the checks above. */
typedef enum gt_lqr_reason {
    GT_LQR_OK = 0,
    GT_LQR_BAD_DIMENSION,
    GT_LQR_NOT_FINITE,
    GT_LQR_Q_NOT_PSD,       /* Q not symmetric or not positive semidefinite */
    GT_LQR_R_NOT_PD,        /* R not symmetric or not positive definite */
    GT_LQR_NOT_STABILIZABLE,/* PBH test failed */
    GT_LQR_NO_CONVERGENCE,  /* doubling hit max_iter (or produced non-finite numbers) */
    GT_LQR_RESIDUAL,        /* DARE residual too large */
    GT_LQR_UNSTABLE,        /* ρ(A − BK) ≥ 1 − rho_margin */
    GT_LQR_REASON_COUNT
} gt_lqr_reason;

typedef struct gt_lqr_info {
    gt_status status;         /* what the call returned */
    gt_lqr_reason reason;     /* GT_LQR_OK on success */
    int iterations;           /* doubling steps taken */
    double residual;          /* relative DARE residual (NaN if not reached) */
    double spectral_radius;   /* ρ(A − BK) (NaN if not reached) */
    double pbh_sigma_min;     /* smallest relative PBH rank margin (+inf if none tested) */
    char message[GT_LQR_MESSAGE_CAP]; /* one line naming the problem ("" on success) */
} gt_lqr_info;

void gt_lqr_settings_default(gt_lqr_settings *s);
/* GT_E_INVALID_ARG if a field is out of range. */
GT_NODISCARD gt_status gt_lqr_settings_validate(const gt_lqr_settings *s);

/* Status of each reason: OK, GT_E_DIMENSION, GT_E_NOT_FINITE, GT_E_NOT_PD (Q, R),
 * GT_E_NOT_STABILIZABLE, GT_E_NO_CONVERGENCE, GT_E_RESIDUAL, GT_E_UNSTABLE. */
gt_status gt_lqr_reason_status(gt_lqr_reason r);
/* Static short name ("ok", "not stabilisable", ...); never NULL. */
const char *gt_lqr_reason_name(gt_lqr_reason r);

/* dlqr with the default settings. K_out (nu×nx) required; P_out (nx×nx) may be NULL; info may be
 * NULL. On failure K_out and P_out are untouched and info says why. */
GT_NODISCARD gt_status gt_dlqr(int nx, int nu, const double *A, const double *B, const double *Q,
                               const double *R, double *K_out, double *P_out, gt_lqr_info *info);
/* Same with explicit settings (NULL = defaults); an invalid settings struct is GT_E_INVALID_ARG. */
GT_NODISCARD gt_status gt_dlqr_ex(int nx, int nu, const double *A, const double *B,
                                  const double *Q, const double *R, const gt_lqr_settings *s,
                                  double *K_out, double *P_out, gt_lqr_info *info);

/* Spectral radius max |λ_i(M)| of a row-major n×n matrix, 1 ≤ n ≤ GT_MAX_NX (real Schur, no
 * allocation). Returns NaN if n is out of range, M is NULL or has a non-finite entry. */
double gt_spectral_radius(int n, const double *M);

/* ρ(A − B K) for A nx×nx, B nx×nu, K nu×nx (the daemon's model-based pre-check); NaN on bad
 * input like gt_spectral_radius. */
double gt_closed_loop_radius(int nx, int nu, const double *A, const double *B, const double *K);

/* PBH stabilisability test alone: 1 if stabilisable, 0 if not, −1 on bad input. tol/margin as in
 * the settings (pass NULL for defaults). */
int gt_is_stabilizable(int nx, int nu, const double *A, const double *B, const gt_lqr_settings *s);

#ifdef __cplusplus
}
#endif
#endif
