/* gaintune host — THE method pipeline: (posterior, task Q/R, method, settings) → BO settings and
 * the map z → K, the initial policy, the model-based pre-check, penalties and the best policy.
 * `gaintune bench disk|cartpole|furuta|quadcopter` runs every study through this module, and it
 * gaintuned (host/daemon.c) runs its journaled loop on it (ask → pre-check verdict → journal →
 * episode → journal → tell; resume below), so the studies measure what the daemon does.
 *
 * Pipeline (Froehlich et al. 2019; FACTS.md "The method"):
 *   1. domain selection: n_s = model_samples posterior draws (A, B), K = dlqr(A, B, Q, R) each
 *      (gt_kdomain.h): μ_K, Σ_K; independence box  θ = μ_K + z, |z_i| ≤ β σ_i, or PCA box
 *      θ = μ_K + V z, |z_i| ≤ β s_i with s_i = √λ_i (scale STD, default) or λ_i (EIGENVALUE);
 *   2. search space per method (D = nu·nx for K methods, θ = vec K row-major):
 *        k-indep, k-pca            fixed box of step 1                      (GT_BO_VANILLA)
 *        k-indep-dda, k-pca-dda    same box, grown by DDA (γ = dda_gamma, cap dda_cap)
 *        vanilla                   hand-set box K_MAP ± vanilla_half (absolute, per entry; if
 *                                  all 0: ± vanilla_rel·|K_MAP_ij|), fixed
 *        vd, ubq                   the base box (base_domain) with volume doubling / UBQ
 *        rembo                     y ∈ [−√d_e, √d_e]^d_e, A ~ N(0,1)^{d×d_e} (seeded), into the
 *                                  base box re-centred on the MAP LQR's coordinates, so y = 0
 *                                  is the initial policy
 *        ab                        θ = row-major [A B], box MAP ± ab_beta·posterior std,
 *                                  K = dlqr(A(θ), B(θ), Q, R)                  (gt_policy.h)
 *        qr                        θ = log10 diag(Q, R), box task ± qr_decades,
 *                                  K = dlqr(A_MAP, B_MAP, Q(θ), R(θ))          (gt_policy.h)
 *   3. the first evaluation is the LQR of the MAP model, K_MAP = dlqr(A_MAP, B_MAP, Q, R), told to
 *      the GP at its search coordinates (K methods: z = Tᵀ(K_MAP − c), and the K sent is
 *      c + T z, which is K_MAP exactly unless the PCA dropped a direction; AB/QR/vanilla/REMBO:
 *      the box centre, K_MAP exactly);
 *   4. every later evaluation: z = gt_bo_suggest, θ = gt_bo_to_param(z), K = map(θ), then the
 *      checks in this order, the first that fails is the verdict (no rollout, cost = penalty):
 *        infeasible  (AB/QR: dlqr of θ failed)                 TUNER_REJECT_INFEASIBLE
 *        invalid     (hard-box methods: z outside the current box beyond 1e-9 of its width;
                    non-finite K, or some |K_ij| > k_abs_max)  TUNER_REJECT_INVALID
 *        pre-check   (precheck on, index ≥ 1): fraction of the precheck_samples posterior models
 *                    (drawn once at create) with ρ(A − BK) ≥ 1 exceeds precheck_threshold (1 = computed, never rejects)
 *                                                               TUNER_REJECT_PRECHECK
 *      otherwise TUNER_RUN: the caller runs the episode and tells J (or that it aborted);
 *   5. penalty for rejected and aborted evaluations: settings.penalty when > 0, else the initial
 *      policy's cost J_0 (the paper's rule). When the initial episode itself aborted after s of
 *      H steps at state x_s, J_0 = J + (H − s)·x_sᵀ Q x_s: the episode as if it had stayed at its
 *      abort state for the rest of the horizon (without x_s: J·H/s), and at least penalty_floor;
      with settings.penalty > 0 the initial policy may abort or even be rejected (e.g. beyond
      k_abs_max: gaintuned never sends it then): it costs the penalty and J_0 stays NaN.
 *      A partial cost must never
 *      be the penalty: a fast fall costs little before the limit stops it, and the GP would
 *      then rate failing gains as cheaper than good ones. abort_cost = TUNER_ABORT_EXTRAPOLATE
 *      tells every aborted episode max(penalty, the same completion of its own cost) instead,
 *      so the GP can rank failures. The GP models log J.
 * BO settings not listed above are gt_bo's defaults except: UCB schedule/β and the refit schedule
 * come from these settings (studied in docs/RESULTS.md).
 *
 * Determinism: everything is a function of the settings (seed) and the sequence of told costs.
 * Resuming from a journal = create with the same settings, then ask/tell each journaled outcome
 * in order (ask returns the same z as before; tell the journaled J/abort).
 * Memory: tuner_create allocates once (≈ 2 MB incl. gt_bo, plus ≈ 1.5 KB per pre-check model slot: ≈ 3 MB for the 2000 slots);
 * ask/tell allocate nothing. Not thread-safe; one tuner per session.
 * Errors: functions return gt_status (0 = OK), the object is unchanged on failure, and
 * tuner_message() (or err of tuner_create) names what failed.
 */
#ifndef GT_HOST_TUNER_H
#define GT_HOST_TUNER_H

#include <stddef.h>
#include <stdint.h>

#include "gaintune/gt_bo.h"
#include "gaintune/gt_calib.h"
#include "gaintune/gt_capacity.h"
#include "gaintune/gt_kdomain.h"
#include "gaintune/gt_policy.h"
#include "gaintune/gt_status.h"
#include "gaintune/gt_sysid.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tuner_method {
    TUNER_K_PCA_DDA = 0, /* the paper's method, the default */
    TUNER_K_PCA,
    TUNER_K_INDEP_DDA,
    TUNER_K_INDEP,
    TUNER_VANILLA,
    TUNER_VD,
    TUNER_UBQ,
    TUNER_REMBO,
    TUNER_AB,
    TUNER_QR,
    TUNER_METHOD_COUNT
} tuner_method;

typedef enum tuner_verdict {
    TUNER_RUN = 0,            /* send K, run the episode, tell its cost */
    TUNER_REJECT_INFEASIBLE,  /* θ gives no K (dlqr failed): penalty */
    TUNER_REJECT_INVALID,     /* K non-finite or beyond k_abs_max: penalty */
    TUNER_REJECT_PRECHECK     /* predicted unstable on the posterior: penalty */
} tuner_verdict;

typedef enum tuner_abort_cost {
    TUNER_ABORT_PENALTY = 0,     /* the paper's rule: every aborted episode costs the penalty */
    TUNER_ABORT_EXTRAPOLATE = 1, /* max(penalty, J + (H − s)·x_sᵀQx_s) */
    TUNER_ABORT_EXTRAPOLATE_UNTIL_COMPLETED = 2 /* EXTRAPOLATE until one episode has completed,
                                                   then PENALTY (escape a flat start only) */
} tuner_abort_cost;

/* Defaults (named constants; RESULTS.md "choices study" says why these values). */
#define TUNER_DEFAULT_BETA 2.0             /* K-domain half-width, in calibrated posterior std */
#define TUNER_PAPER_BETA 0.75              /* the paper's rule: in posterior std, no calibration */
#define TUNER_DEFAULT_MODEL_SAMPLES 500
#define TUNER_DEFAULT_DDA_GAMMA 1.0
#define TUNER_DEFAULT_DDA_CAP 1.0
#define TUNER_DEFAULT_UCB_BETA 4.0         /* constant √β = 2 */
#define TUNER_DEFAULT_REFIT_FULL_EVERY 10
#define TUNER_DEFAULT_PRECHECK 1
#define TUNER_DEFAULT_PRECHECK_THRESHOLD 0.8
#define TUNER_DEFAULT_PRECHECK_SAMPLES 100
#define TUNER_MAX_PRECHECK_SAMPLES GT_MAX_K_SAMPLES /* gaintuned allows [precheck] samples up to it */
#define TUNER_DEFAULT_VANILLA_REL 1.0      /* vanilla box K_MAP ± 1.0·|K_MAP| when not hand-set */
#define TUNER_DEFAULT_REMBO_DIM 10
#define TUNER_DEFAULT_ABORT_COST TUNER_ABORT_PENALTY
#define TUNER_DEFAULT_POSTERIOR_SCALE 0.0 /* 0: calibrate from the system-ID data */
#define TUNER_DEFAULT_CALIB_INFLATE 0
#define TUNER_DEFAULT_PRECHECK_CALIBRATED 0
#define TUNER_DEFAULT_DDA_MIN 0.0
#define TUNER_DEFAULT_GROW_SUCCESSES 0
#define TUNER_DEFAULT_GROW_FRAC GT_BO_DEFAULT_GROW_FRAC
#define TUNER_DEFAULT_LS_SQRT_DIM 1
#define TUNER_MESSAGE_CAP 256

typedef struct tuner_settings {
    tuner_method method;
    double beta;                 /* K-domain half-width (std units), > 0 */
    gt_kdomain_scale scale;      /* PCA half-width rule: √λ (STD, default) or λ (literal) */
    int model_samples;           /* posterior draws for domain selection, 2..GT_MAX_K_SAMPLES */
    gt_kdomain_kind base_domain; /* box that vd, ubq and rembo start from (default PCA) */
    double dda_gamma, dda_cap;   /* DDA step constant and per-step cap (box widths) */
    int vd_every;                /* VD: double every k evaluations; 0 = 3·d */
    int rembo_dim;               /* REMBO d_e, 1..GT_MAX_DIM */
    double ab_beta;              /* AB box half-width in posterior std; ≤ 0 = gt_policy default */
    double qr_decades;           /* QR box half-width in decades; ≤ 0 = gt_policy default */
    double vanilla_half[GT_KDOMAIN_MAX_D]; /* vanilla: absolute half-widths (row-major K) */
    double vanilla_rel;          /* vanilla when vanilla_half is all 0: half = rel·|K_MAP_ij| */
    gt_bo_ucb_schedule ucb_schedule;
    double ucb_beta;             /* constant-schedule β (UCB = μ − √β σ) */
    int refit_every;             /* gt_bo: local hyperparameter refit every k-th observation */
    int refit_full_every;        /* gt_bo: full multi-start refit every k-th observation */
    double k_abs_max;            /* reject any |K_ij| above; +inf = no bound */
    int precheck;                /* 1: pre-check on */
    double precheck_threshold;   /* reject when P[ρ(A − BK) ≥ 1] > threshold, in [0, 1] */
    int precheck_samples;        /* 1..TUNER_MAX_PRECHECK_SAMPLES */
    double penalty;              /* > 0: fixed penalty; ≤ 0: the initial policy's cost */
    tuner_abort_cost abort_cost; /* what an aborted episode tells the GP */
    double penalty_floor;        /* ≥ 0: lower bound of the penalty derived from an aborted
                                    initial episode (e.g. a multiple of the nominal design's
                                    cost), so a failure never looks cheaper than a good gain */
    double posterior_scale;      /* c applied to the posterior's spread for the K domain:
                                    0 = calibrated from the system-ID data (gt_calib.h; 1 when
                                    tuner_create gets no data), > 0 = that c (1 = the paper) */
    int calib_inflate;           /* 1: K samples from the inflated posterior M + c·(draw − M);
                                    0: K samples from the posterior, box half-widths × c */
    int precheck_calibrated;     /* 1: pre-check models from the inflated posterior */
    gt_calib_settings calib;     /* held-out prediction (folds, horizon, coverage, ...) */
    double dda_min;              /* gt_bo dda_min: smallest DDA step in box widths */
    int grow_successes;          /* gt_bo grow_successes (0: off) */
    double grow_frac;            /* gt_bo grow_frac */
    int grow_agree;              /* gt_bo grow_agree */
    int ls_sqrt_dim;             /* gt_bo gp_ls_sqrt_dim: GP lengthscale prior × √d */
    uint64_t seed;               /* domain sampling, pre-check models, BO, REMBO matrix */
} tuner_settings;

/* One evaluation, filled by tuner_ask. */
typedef struct tuner_query {
    int index;                       /* 0-based evaluation number; 0 = the initial policy */
    int d;                           /* search dimension */
    double z[GT_MAX_DIM];            /* search coordinates (what the GP sees) */
    int param_dim;                   /* entries of theta */
    double theta[GT_POLICY_MAX_DIM]; /* method parameters (vec K, [A B], log10 diag Q,R) */
    int nx, nu;
    double K[GT_MAX_NU * GT_MAX_NX]; /* nu × nx row-major, u = −K x (valid unless infeasible) */
    tuner_verdict verdict;
    double unstable_fraction;        /* pre-check P[ρ ≥ 1] (NaN when not computed) */
    char reason[TUNER_MESSAGE_CAP];  /* why rejected ("" for TUNER_RUN) */
} tuner_query;

/* Counts for reports and the pre-check study. */
typedef struct tuner_info {
    tuner_method method;
    int d, param_dim;                /* search and parameter dimension */
    int evaluations;                 /* told so far */
    int rollouts;                    /* TUNER_RUN evaluations told (episodes actually run) */
    int aborted;                     /* of those, aborted episodes */
    int rejected_precheck, rejected_infeasible, rejected_invalid;
    int dda_events, vd_events;
    double penalty;                  /* current penalty (NaN before the initial cost is told) */
    double initial_cost;             /* J_0 (NaN before) */
    double best_cost;                /* lowest J of a completed episode (inf if none) */
    int best_index;                  /* its evaluation number (−1 if none) */
    int kd_accepted, kd_drawn;       /* domain selection: accepted / drawn model samples */
    double log10_volume;             /* current search box, own coordinates (REMBO: its base box) */
    int grow_events;                 /* growth-on-success events */
    double posterior_scale;          /* c the K domain used (1 = the posterior as identified) */
    int calibrated;                  /* 1: c came from gt_calib on the system-ID data */
    gt_calib_result calib;           /* the calibration's result (zero unless calibrated) */
} tuner_info;

void tuner_settings_default(tuner_settings *s);
/* The paper's domain rule on top of the current settings: posterior as identified (c = 1),
 * β = TUNER_PAPER_BETA, DDA step ∝ the gradient only, no growth on success, the GP's
 * lengthscale prior not scaled with √d (methods "k-…-paper"). */
void tuner_settings_paper(tuner_settings *s);
/* GT_E_INVALID_ARG / GT_E_NOT_FINITE naming the first bad field in *why (static string). */
GT_NODISCARD gt_status tuner_settings_validate(const tuner_settings *s, const char **why);

/* "k-pca-dda", "k-pca", "k-indep-dda", "k-indep", "vanilla", "vd", "ubq", "rembo", "ab", "qr". */
const char *tuner_method_name(tuner_method m);
/* Parses a method name; "remboN" (e.g. rembo10) also sets *rembo_dim = N (rembo_dim may be NULL
 * and is untouched for other names). Returns 0, or −1 for an unknown name. */
int tuner_method_parse(const char *name, tuner_method *m, int *rembo_dim);
const char *tuner_verdict_name(tuner_verdict v); /* "run", "rejected: infeasible", ... */

typedef struct tuner tuner;

/* Runs domain selection, builds the BO and the pre-check models. post: the sysid posterior
 * (copied); Q nx×nx, R nu×nu the task weights (copied). NULL on failure with *st (may be NULL)
 * and err (cap bytes, may be NULL) saying why (bad settings, MAP not stabilisable, too few
 * accepted samples, method dimension above GT_MAX_DIM, ...). */
tuner *tuner_create(const tuner_settings *s, const gt_sysid_post *post, const double *Q,
                    const double *R, gt_status *st, char *err, size_t cap);
/* The same with the system-ID transitions (data may be NULL: no calibration): when
 * settings.posterior_scale is 0 the posterior is calibrated on them with settings.calib
 * (gt_calib_set_settings + gt_calib_run; data's settings and scratch are used, its transitions
 * are not changed; data must have been created for at least those draws and starts). */
tuner *tuner_create_calibrated(const tuner_settings *s, const gt_sysid_post *post, gt_calib *data,
                               const double *Q, const double *R, gt_status *st, char *err,
                               size_t cap);
void tuner_destroy(tuner *t);

/* The next evaluation. Index 0 is the MAP LQR (GT_E_STATE if it is not runnable, unless
 * settings.penalty > 0). Calling ask again before tell returns the same
 * query. GT_E_CAPACITY when GT_MAX_OBS evaluations are told. */
GT_NODISCARD gt_status tuner_ask(tuner *t, tuner_query *q);
/* Outcome of the last ask (q must be that query). verdict TUNER_RUN: J is the episode cost
 * (finite; > 0 when completed) after `steps` of `horizon` ticks; steps < horizon means the
 * episode aborted and the GP is told the penalty; x_final (nx entries, may be NULL) is the
 * state at the abort (see 5. above). Rejected verdicts: J, steps, horizon and x_final are
 * ignored and the penalty is told. GT_E_STATE if q is not the pending query; GT_E_DATA when the
 * initial policy aborts with no cost to derive a penalty from. */
GT_NODISCARD gt_status tuner_tell(tuner *t, const tuner_query *q, double J, int steps,
                                  int horizon, const double *x_final);
/* Best completed episode so far: K (nu × nx) and J. GT_E_STATE if none. */
GT_NODISCARD gt_status tuner_best(const tuner *t, double *K, double *J, int *index);
void tuner_get_info(const tuner *t, tuner_info *info);
/* Current search box (d entries each). */
void tuner_box(const tuner *t, double *lo, double *hi);
/* The domain selection result (μ_K, Σ_K, both boxes, rejection counts). */
const gt_kdomain *tuner_kdomain(const tuner *t);
/* MAP LQR K_MAP (nu × nx). */
void tuner_k_map(const tuner *t, double *K);
/* Pops the oldest DDA/VD event (1) or returns 0. */
int tuner_next_event(tuner *t, gt_bo_event *ev);
/* P[ρ(A − BK) ≥ 1] over the pre-check models, for any K (nu × nx). */
double tuner_unstable_fraction(const tuner *t, const double *K);
const char *tuner_message(const tuner *t);

#ifdef __cplusplus
}
#endif
#endif
