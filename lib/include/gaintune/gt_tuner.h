/* gaintune — gt_tuner: the method pipeline, (sysid posterior, task Q/R, method, settings) →
 * search box, the map z → K, the initial policy (the MAP LQR), the verdict of each proposal
 * (run / infeasible / invalid / predicted unstable, with a reason code), the cost told to the
 * GP (J or a penalty) and the best policy. gaintuned and the studies both run it; the stages,
 * the methods and the penalty rule are described in lib/README.md ("gt_tuner").
 *
 * Sizes: nx ≤ GT_MAX_NX, nu ≤ GT_MAX_NU, search dimension ≤ GT_MAX_DIM, ≤ GT_MAX_OBS evaluations;
 * K is nu × nx row-major (u = −K x), costs are the episode's quadratic cost (unitless, > 0).
 * Determinism: everything is a function of the settings (seed) and the sequence of asks and
 * told costs; replaying the same sequence through a fresh tuner asks the same points.
 * Parallel evaluations (several rigs): gt_tuner_ask_more asks while others are pending (up to
 * GT_MAX_PENDING; the BO fantasises the pending points, gt_bo_suggest_pending); tell them in
 * the order they complete. DDA and the penalty act on told evaluations only.
 * Memory: gt_tuner_create allocates once (≈ 3 MB incl. gt_bo and the pre-check models); ask
 * and tell allocate nothing. Not thread-safe; one tuner per session; the caller owns it.
 * Errors: gt_status (0 = OK); on failure the object is unchanged and gt_tuner_message() (or err
 * of gt_tuner_create) names what failed.
 * K domain scale: the box is β standard deviations of the posterior's gain spread times c, the
 * posterior scale: calibrated on the system-ID data when they are given (posterior_scale 0,
 * gt_tuner_create_calibrated; gt_calib.h), set (posterior_scale > 0; 1 = the paper's rule),
 * and 1 when no data were given. info.posterior_scale reports the c used.
 */
#ifndef GT_TUNER_H
#define GT_TUNER_H

#include <stddef.h>
#include <stdint.h>

#include "gaintune/gt_bo.h"
#include "gaintune/gt_calib.h"
#include "gaintune/gt_capacity.h"
#include "gaintune/gt_kdomain.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_policy.h"
#include "gaintune/gt_status.h"
#include "gaintune/gt_sysid.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gt_tuner_method {
    GT_TUNER_K_PCA_DDA = 0, /* the paper's method, the default */
    GT_TUNER_K_PCA,
    GT_TUNER_K_INDEP_DDA,
    GT_TUNER_K_INDEP,
    GT_TUNER_VANILLA,
    GT_TUNER_VD,
    GT_TUNER_UBQ,
    GT_TUNER_REMBO,
    GT_TUNER_AB,
    GT_TUNER_QR,
    GT_TUNER_METHOD_COUNT
} gt_tuner_method;

typedef enum gt_tuner_verdict {
    GT_TUNER_RUN = 0,            /* send K, run the episode, tell its cost */
    GT_TUNER_REJECT_INFEASIBLE,  /* θ gives no K (dlqr failed): penalty */
    GT_TUNER_REJECT_INVALID,     /* K non-finite or beyond k_abs_max: penalty */
    GT_TUNER_REJECT_PRECHECK     /* predicted unstable on the posterior: penalty */
} gt_tuner_verdict;

/* Why a proposal was rejected (GT_TUNER_REASON_NONE for GT_TUNER_RUN). */
typedef enum gt_tuner_reason {
    GT_TUNER_REASON_NONE = 0,
    GT_TUNER_REASON_DLQR_FAILED,        /* infeasible: dlqr of θ failed (query.lqr_reason) */
    GT_TUNER_REASON_Z_OUTSIDE_BOX,      /* invalid: z outside the current hard box */
    GT_TUNER_REASON_K_NOT_FINITE,       /* invalid: some K_ij is NaN or infinite */
    GT_TUNER_REASON_K_ABOVE_MAX,        /* invalid: some |K_ij| > k_abs_max */
    GT_TUNER_REASON_PREDICTED_UNSTABLE, /* pre-check: P[ρ ≥ 1] above the threshold */
    GT_TUNER_REASON_PREDICTED_HARD,     /* pre-check with an episode: P[hard] above the threshold */
    GT_TUNER_REASON_COUNT
} gt_tuner_reason;

typedef enum gt_tuner_abort_cost {
    GT_TUNER_ABORT_PENALTY = 0,     /* the paper's rule: every aborted episode costs the penalty */
    GT_TUNER_ABORT_EXTRAPOLATE = 1  /* max(penalty, J + (H − s)·x_sᵀQx_s) */
} gt_tuner_abort_cost;

/* Defaults (docs/RESULTS.md, "choices study" and "Domain selection that follows the model's
 * error", measure these values; the adaptation's are gt_bo's, GT_BO_DEFAULT_*). */
#define GT_TUNER_DEFAULT_BETA 2.0             /* K-domain half-width, in calibrated posterior std */
#define GT_TUNER_PAPER_BETA 0.75              /* the paper's rule: in posterior std, c = 1 */
#define GT_TUNER_DEFAULT_MODEL_SAMPLES 500
#define GT_TUNER_DEFAULT_REMBO_DIM 10
#define GT_TUNER_DEFAULT_VANILLA_REL 1.0      /* vanilla box K_MAP ± 1.0·|K_MAP| when not hand-set */
#define GT_TUNER_DEFAULT_K_ABS_MAX 1000.0     /* bound on every |K_ij| before a gain is run */
#define GT_TUNER_DEFAULT_PRECHECK_THRESHOLD 0.5
#define GT_TUNER_DEFAULT_PRECHECK_SAMPLES 100
#define GT_TUNER_DEFAULT_PRECHECK_HARD 1
#define GT_TUNER_DEFAULT_COST_BUDGET GT_TUNER_HARD_COST_FACTOR /* a stop is a hard episode */
#define GT_TUNER_DEFAULT_RISK_MAX 0.1         /* initial box cut while a face centre's P[ρ ≥ 1] > 10 % */
#define GT_TUNER_MAX_PRECHECK_SAMPLES GT_MAX_K_SAMPLES
/* A hard episode: aborted, or completed above this multiple of the reference (nominal) cost;
 * the pre-check's predicted episode uses the same factor against K_MAP's predicted cost. */
#define GT_TUNER_HARD_COST_FACTOR 3.0
#define GT_TUNER_MESSAGE_CAP 256

/* What a user sets. gt_tuner_settings_default gives every field its default (0 unless named
 * above); each field but vanilla_half also has a name (gt_tuner_settings_set). */
typedef struct gt_tuner_settings {
    gt_tuner_method method;      /* default k-pca-dda */
    double beta;                 /* K-domain half-width (std units), > 0 */
    gt_kdomain_scale scale;      /* PCA half-width rule: √λ ("std", default) or λ ("eigenvalue") */
    int model_samples;           /* posterior draws for domain selection, 2..GT_MAX_K_SAMPLES */
    gt_kdomain_kind base_domain; /* box that vd, ubq and rembo start from ("pca", default; "indep") */
    int rembo_dim;               /* REMBO d_e, 1..GT_MAX_DIM */
    double ab_beta;              /* AB box half-width in posterior std; ≤ 0 = gt_policy default */
    double qr_decades;           /* QR box half-width in decades; ≤ 0 = gt_policy default */
    double vanilla_half[GT_KDOMAIN_MAX_D]; /* vanilla: absolute half-widths (row-major K), ≥ 0 */
    double vanilla_rel;          /* vanilla when vanilla_half is all 0: half = rel·|K_MAP_ij|, > 0 */
    double k_abs_max;            /* reject any |K_ij| above, > 0; +inf = no bound */
    int precheck;                /* 1 (default): reject a K predicted unstable on the posterior */
    double precheck_threshold;   /* reject when P[ρ ≥ 1] > threshold, in [0, 1] */
    int precheck_hard;           /* 1: with an episode set (gt_tuner_set_episode) the pre-check
                                    rejects on P[hard] of the predicted episode, 0: on P[ρ ≥ 1]
                                    alone (the episode is ignored) */
    int precheck_samples;        /* posterior models of the pre-check, 1..GT_TUNER_MAX_PRECHECK_SAMPLES */
    double precheck_filter_hz;   /* > 0: the pre-check's loop is the rig's, K applied to estimated
                                    states whose velocities (x_{i+nx/2} = dx_i/dt, nx even) are
                                    the first-order low-pass at this corner [Hz] of the
                                    differenced positions (gt_sysid_filtered_radius); 0 = off,
                                    ρ(A − BK) */
    double precheck_dt;          /* that filter's tick [s]; > 0 when precheck_filter_hz > 0 */
    double penalty;              /* > 0: fixed penalty; 0 ("initial"): the initial policy's cost */
    gt_tuner_abort_cost abort_cost; /* what an aborted episode tells the GP ("penalty", default;
                                    "extrapolate") */
    double penalty_floor;        /* ≥ 0: lower bound of the penalty derived from an aborted
                                    initial episode (e.g. a multiple of the nominal design's
                                    cost), so a failure never looks cheaper than a good gain */
    double cost_budget;          /* ≥ 0 (default 3), 0 = off: the caller sends every episode after
                                    its reference a cost budget of cost_budget × its reference
                                    cost (the cost η is measured against: the nominal design's,
                                    or the initial policy's J when it has none); the rig stops
                                    the episode once J passes it, and the caller tells
                                    gt_tuner_tell_censored */
    double posterior_scale;      /* c applied to the posterior's spread for the K domain:
                                    0 = calibrated on the system-ID data (gt_calib.h; 1 when
                                    none are given), > 0 = that c (1 = the paper's rule) */
    gt_calib_settings calib;     /* the held-out prediction; named calib_folds, calib_horizon,
                                    calib_coverage, calib_marginal */
    int shrink_penalty;          /* 1 (default): an evaluation told the penalty (rejected,
                                    aborted) counts as a failure whatever its cost
                                    (gt_bo_observe_failed) */
    double risk_max;             /* in [0, 1), 0 = off: the K-box DDA methods with the pre-check
                                    on cut the initial box (every half-width × 0.8
                                    per step, down to the smaller of shrink_min of it and the
                                    paper's box, β = GT_TUNER_PAPER_BETA at c = 1) until no face
                                    centre z = ±h_i e_i has a pre-check P[ρ ≥ 1] above risk_max;
                                    the shrink floor stays shrink_min of the uncut box */
    gt_bo_adapt adapt;           /* the BO's acquisition β, refits, DDA, VD, growth when flat,
                                    shrink on failures (shrink: DDA methods only, fixed boxes stay
                                    fixed), lengthscale prior; gt_bo_adapt_default */
    uint64_t seed;               /* domain sampling, pre-check models, BO, REMBO matrix; default 1 */
} gt_tuner_settings;

/* One evaluation, filled by gt_tuner_ask. */
typedef struct gt_tuner_query {
    int index;                       /* 0-based evaluation number; 0 = the initial policy */
    int d;                           /* search dimension */
    double z[GT_MAX_DIM];            /* search coordinates (what the GP sees) */
    int param_dim;                   /* entries of theta */
    double theta[GT_POLICY_MAX_DIM]; /* method parameters (vec K, [A B], log10 diag Q,R) */
    int nx, nu;
    double K[GT_MAX_NU * GT_MAX_NX]; /* nu × nx row-major, u = −K x (valid unless infeasible) */
    gt_tuner_verdict verdict;
    gt_tuner_reason reason;          /* why rejected (NONE for GT_TUNER_RUN) */
    gt_lqr_reason lqr_reason;        /* REASON_DLQR_FAILED: what dlqr said (else GT_LQR_OK) */
    double unstable_fraction;        /* pre-check P[ρ ≥ 1] (NaN when not computed) */
    double hard_fraction;            /* pre-check P[hard] on the predicted episode
                                        (gt_tuner_set_episode; NaN when not computed) */
    char detail[GT_TUNER_MESSAGE_CAP];  /* the rejection in words, for people ("" for RUN) */
} gt_tuner_query;

/* Counts for reports and the pre-check study. */
typedef struct gt_tuner_info {
    gt_tuner_method method;
    int d, param_dim;                /* search and parameter dimension */
    int evaluations;                 /* told so far */
    int pending;                     /* asked, not yet told */
    int rollouts;                    /* GT_TUNER_RUN evaluations told (episodes actually run) */
    int aborted;                     /* of those, aborted episodes (budget stops included) */
    int budget_stops;                /* of those, stopped by a cost budget (gt_tuner_tell_censored) */
    int rejected_precheck, rejected_infeasible, rejected_invalid;
    int dda_events, vd_events;
    double penalty;                  /* current penalty (NaN before the initial cost is told) */
    double initial_cost;             /* J_0 (NaN before) */
    double best_cost;                /* lowest J of a completed episode (inf if none) */
    int best_index;                  /* its evaluation number (−1 if none) */
    int kd_accepted, kd_drawn;       /* domain selection: accepted / drawn model samples */
    double log10_volume;             /* current search box, own coordinates (REMBO: its base box) */
    int grow_events;                 /* growth-when-flat events */
    int shrink_events;               /* shrink-on-failures events */
    double risk_initial;             /* risk_max on: largest face-centre P[ρ ≥ 1] of the box before
                                        the cut (NaN when off) */
    double box_cut;                  /* half-width factor of that cut (1: none) */
    double posterior_scale;          /* c the K domain used (1 = the posterior as identified) */
    int calibrated;                  /* 1: c came from gt_calib on the system-ID data */
    gt_calib_result calib;           /* the calibration (zero unless calibrated) */
} gt_tuner_info;

void gt_tuner_settings_default(gt_tuner_settings *s);
/* The paper's domain rule over the current settings: posterior as identified (c = 1),
 * β = GT_TUNER_PAPER_BETA, no growth when flat, the GP's lengthscale prior not scaled with √d,
 * no shrink on failures, no risk cut of the initial box (the studies' "k-…-paper" methods). */
void gt_tuner_settings_paper(gt_tuner_settings *s);
/* GT_E_INVALID_ARG / GT_E_NOT_FINITE naming the first bad field in *why (static string): every
 * named setting's rule (gt_tuner_settings_set), vanilla_half, and precheck_dt > 0 when
 * precheck_filter_hz > 0. */
GT_NODISCARD gt_status gt_tuner_settings_validate(const gt_tuner_settings *s, const char **why);

/* The settings by name, one table for the API, gaintuned's [tuner] keys and `gaintune bench
 * --set`: a field's name is its own ("beta"; adapt.x is "x"; calib.x is "calib_x").
 * Sets one from text — a number (an integer for int fields), 0/1/true/false for switches, the
 * names above for enums, a method name (gt_tuner_method_parse; "remboN" also sets rembo_dim),
 * "initial" for penalty 0 — and checks it against the same rule as
 * gt_tuner_settings_validate. GT_E_INVALID_ARG (unknown name, malformed or out of range) with
 * *why (static, may be NULL) naming the setting and its rule; *s is unchanged on failure. */
GT_NODISCARD gt_status gt_tuner_settings_set(gt_tuner_settings *s, const char *name,
                                             const char *value, const char **why);
/* The value of a named setting as text that gt_tuner_settings_set reads back (reals %.17g,
 * enums by name) into buf (cap bytes). Returns the length, or −1 for an unknown name. */
int gt_tuner_settings_get(const gt_tuner_settings *s, const char *name, char *buf, size_t cap);
/* The i-th setting's name (0-based, table order), NULL past the last. */
const char *gt_tuner_settings_name(int i);

/* "k-pca-dda", "k-pca", "k-indep-dda", "k-indep", "vanilla", "vd", "ubq", "rembo", "ab", "qr". */
const char *gt_tuner_method_name(gt_tuner_method m);
/* Parses a method name, ignoring case: the names above, "k-ind-dda" and "k-ind" (the daemon
 * config's spellings of k-indep-dda and k-indep), and "remboN" (e.g. rembo10), which also sets
 * *rembo_dim = N (rembo_dim may be NULL; it is untouched for other names). Returns 0, or −1 for
 * an unknown name (*m untouched). */
int gt_tuner_method_parse(const char *name, gt_tuner_method *m, int *rembo_dim);
/* The accepted spellings, for messages: "k-pca-dda, k-pca, ..., qr". */
const char *gt_tuner_method_list(void);
const char *gt_tuner_verdict_name(gt_tuner_verdict v); /* "run", "rejected: infeasible", ... */
/* Blank-free names: "none", "dlqr-failed", "z-outside-domain", "K-not-finite",
 * "K-above-k_abs_max", "predicted-unstable"; "unknown" out of range. */
const char *gt_tuner_reason_name(gt_tuner_reason r);

typedef struct gt_tuner gt_tuner;

/* Runs domain selection, builds the BO and the pre-check models. post: the sysid posterior
 * (copied); Q nx×nx, R nu×nu the task weights (copied). NULL on failure with *st (may be NULL)
 * and err (cap bytes, may be NULL) saying why (bad settings, MAP not stabilisable, too few
 * accepted samples, method dimension above GT_MAX_DIM, ...). */
gt_tuner *gt_tuner_create(const gt_tuner_settings *s, const gt_sysid_post *post,
                          const double *Q, const double *R, gt_status *st, char *err, size_t cap);
/* The same with the system-ID transitions (data may be NULL: no calibration). When
 * settings.posterior_scale is 0 the posterior is calibrated on them with settings.calib
 * (gt_calib_set_settings + gt_calib_run: data's settings and scratch are used, its
 * transitions are not changed; data must have been created for at least those draws and
 * starts). A calibration failure fails the create (GT_E_DATA, err says why). */
gt_tuner *gt_tuner_create_calibrated(const gt_tuner_settings *s, const gt_sysid_post *post,
                                     gt_calib *data, const double *Q, const double *R,
                                     gt_status *st, char *err, size_t cap);
void gt_tuner_destroy(gt_tuner *t);

/* The next evaluation. Index 0 is the MAP LQR (GT_E_STATE if it is not runnable, unless
 * settings.penalty > 0). Calling ask again before tell returns the same
 * query (with several pending: the oldest). GT_E_CAPACITY when GT_MAX_OBS evaluations are told. */
GT_NODISCARD gt_status gt_tuner_ask(gt_tuner *t, gt_tuner_query *q);
/* A further evaluation while others are pending (their points are fantasised; the query
 * index is the number of queries asked before it). With none pending it is gt_tuner_ask.
 * GT_E_STATE while the initial policy (index 0) is untold (its cost sets the penalty every
 * later failure is told), GT_E_CAPACITY with GT_MAX_PENDING pending or GT_MAX_OBS used. */
GT_NODISCARD gt_status gt_tuner_ask_more(gt_tuner *t, gt_tuner_query *q);
/* Queries asked and not yet told, in ask order: copies up to cap into q (may be NULL), returns
 * how many are pending. */
int gt_tuner_pending(const gt_tuner *t, gt_tuner_query *q, int cap);
/* Outcome of a pending ask (q must be one of them; with several pending, in the order they
 * complete). verdict GT_TUNER_RUN: J is the episode cost
 * (finite; > 0 when completed) after `steps` of `horizon` ticks; steps < horizon means the
 * episode aborted; x_final (nx entries, may be NULL) is the state at the abort (the abort and
 * penalty rules are in lib/README.md). Rejected verdicts: J, steps, horizon and x_final are
 * ignored and the penalty is told. *told (may be NULL) receives the cost given to the GP (J,
 * the penalty, or the completed abort cost). GT_E_STATE if q is not a pending query;
 * GT_E_DATA when the initial policy aborts with no cost to derive a penalty from. */
GT_NODISCARD gt_status gt_tuner_tell(gt_tuner *t, const gt_tuner_query *q, double J, int steps,
                                     int horizon, const double *x_final, double *told);
/* Outcome of a pending GT_TUNER_RUN query whose episode the rig stopped on a cost budget b
 * (finite, > 0): the cost is censored, J_full ≥ b. The GP (which models y = log J) is told the
 * mean of its own predictive for y at the query's z truncated to y ≥ log b — μ + σ φ(α)/Q(α),
 * α = (log b − μ)/σ, μ and σ² the posterior mean and variance of y plus the noise, taken before
 * the observation — and never less than log b: exp of that is *told. No value is made up: with
 * a model that expects the cost far above b the told cost is its expectation, with one that
 * expects it near b it is just above b. It counts as an aborted episode (info.aborted,
 * info.budget_stops; never the best) and as a failure for the shrink rule when shrink_penalty
 * is on, like gt_bo_observe_failed for an abort. Deterministic (no random draw).
 * GT_E_STATE if q is not a pending query, is the initial policy (index 0: its cost sets the
 * penalty and must be measured in full) or was rejected; GT_E_INVALID_ARG for a budget not
 * finite and > 0. */
GT_NODISCARD gt_status gt_tuner_tell_censored(gt_tuner *t, const gt_tuner_query *q,
                                              double budget, double *told);
/* Best completed episode so far: K (nu × nx) and J. GT_E_STATE if none. */
GT_NODISCARD gt_status gt_tuner_best(const gt_tuner *t, double *K, double *J, int *index);
void gt_tuner_get_info(const gt_tuner *t, gt_tuner_info *info);
/* Current search box (d entries each). */
void gt_tuner_box(const gt_tuner *t, double *lo, double *hi);
/* The domain selection result (μ_K, Σ_K, both boxes, rejection counts). */
const gt_kdomain *gt_tuner_kdomain(const gt_tuner *t);
/* MAP LQR K_MAP (nu × nx). */
void gt_tuner_k_map(const gt_tuner *t, double *K);
/* Pops the oldest DDA/VD/growth event (1) or returns 0. */
int gt_tuner_next_event(gt_tuner *t, gt_bo_event *ev);
/* The episode every evaluation runs, for the pre-check's predicted episode: from x0, u =
 * sat(−K x) to [u_min, u_max], H ticks, aborted when x leaves [x_min, x_max] (±inf: no limit),
 * per tick cost xᵀQx + uᵀRu, noise-free, on each pre-check model (A, B). */
typedef struct gt_tuner_episode {
    int horizon;                                /* H ≥ 1 */
    double x0[GT_MAX_NX];
    double x_min[GT_MAX_NX], x_max[GT_MAX_NX];  /* the rig's abort limits, x_min < x_max */
    double u_min[GT_MAX_NU], u_max[GT_MAX_NU];  /* input saturation, u_min < u_max */
} gt_tuner_episode;
/* An episode with nothing set: horizon 1, x0 = 0, no state limits, no saturation. */
void gt_tuner_episode_default(gt_tuner_episode *e);
/* With an episode set (and the pre-check on), a proposal's pre-check probability is P[hard]:
 * the fraction of the pre-check models on which ρ(A − BK) ≥ 1, or the predicted episode
 * aborts (leaves the limits, or is not finite), or costs more than GT_TUNER_HARD_COST_FACTOR ×
 * the same model's predicted cost of K_MAP; it is rejected (GT_TUNER_REASON_PREDICTED_HARD)
 * above precheck_threshold. Without one the pre-check is P[ρ ≥ 1] alone. Call before the
 * first ask; copies *e. GT_E_INVALID_ARG / GT_E_NOT_FINITE (message names the entry),
 * GT_E_STATE after the first ask. Allocates nothing (H·models·nx² flops per proposal). */
GT_NODISCARD gt_status gt_tuner_set_episode(gt_tuner *t, const gt_tuner_episode *e);
/* P[hard] as above for any K (NaN without an episode or pre-check models). */
double gt_tuner_hard_fraction(const gt_tuner *t, const double *K);
/* P[ρ(A − BK) ≥ 1] over the pre-check models, for any K (nu × nx). */
double gt_tuner_unstable_fraction(const gt_tuner *t, const double *K);
const char *gt_tuner_message(const gt_tuner *t);
/* 64-bit FNV-1a, continued from `basis`, over what the tuner made of its inputs at create:
 * K_MAP, the initial search box and the K-domain boxes (centre, T, half-widths). A journal
 * stores it so a changed log or model is refused on resume instead of mixed in. */
uint64_t gt_tuner_fingerprint(const gt_tuner *t, uint64_t basis);

#ifdef __cplusplus
}
#endif
#endif
