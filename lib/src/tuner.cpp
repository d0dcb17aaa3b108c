// The method pipeline (contract in gt_tuner.h; stages and rules in lib/README.md).
#include "gaintune/gt_tuner.h"

#include <cctype>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#include "gaintune/gt_hash.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"

namespace {

constexpr int MAXK = GT_MAX_NU * GT_MAX_NX;
constexpr int EVQ = 16;
// rng streams of the seed: one per consumer so adding one never shifts another.
constexpr uint64_t STREAM_KDOMAIN = 1, STREAM_PRECHECK = 2, STREAM_BO = 3;

const char *const NAMES[GT_TUNER_METHOD_COUNT] = {"k-pca-dda", "k-pca", "k-indep-dda", "k-indep",
                                                  "vanilla", "vd", "ubq", "rembo", "ab", "qr"};
// Further accepted spellings (the daemon config's historical names).
struct Alias {
    const char *name;
    gt_tuner_method method;
};
const Alias ALIASES[] = {{"k-ind-dda", GT_TUNER_K_INDEP_DDA}, {"k-ind", GT_TUNER_K_INDEP}};
const char *const METHOD_LIST =
    "k-pca-dda, k-pca, k-indep-dda (k-ind-dda), k-indep (k-ind), vanilla, vd, ubq, rembo, remboN, ab, qr";

const char *const REASON_NAMES[GT_TUNER_REASON_COUNT] = {
    "none", "dlqr-failed", "z-outside-domain", "K-not-finite", "K-above-k_abs_max",
    "predicted-unstable"};

bool same_name(const char *a, const char *b) {
    for (; *a && *b; ++a, ++b)
        if (std::tolower((unsigned char)*a) != std::tolower((unsigned char)*b)) return false;
    return *a == *b;
}

// Methods whose BO box is a hard bound on z (DDA and VD grow it; UBQ and REMBO have none).
bool is_hard_box_method(gt_tuner_method m) {
    return m != GT_TUNER_UBQ && m != GT_TUNER_REMBO;
}

bool is_kbox_method(gt_tuner_method m) {
    return m == GT_TUNER_K_PCA_DDA || m == GT_TUNER_K_PCA || m == GT_TUNER_K_INDEP_DDA || m == GT_TUNER_K_INDEP ||
           m == GT_TUNER_VD || m == GT_TUNER_UBQ || m == GT_TUNER_REMBO;
}

}  // namespace

struct gt_tuner {
    gt_tuner_settings s;
    int nx, nu, D;                  // D = nu·nx
    double Q[GT_MAX_NX * GT_MAX_NX], R[GT_MAX_NU * GT_MAX_NU];
    double Kmap[MAXK];
    gt_kdomain kd;                  // K methods only (kd_built)
    bool kd_built;
    const gt_kdomain_box *box;      // base box of a K method
    double rembo_c[GT_MAX_DIM];     // REMBO: base-box coordinates of K_MAP (clipped)
    gt_policy pol;                  // AB / QR
    gt_bo *bo;
    int npre;
    double preA[GT_TUNER_MAX_PRECHECK_SAMPLES][GT_MAX_NX * GT_MAX_NX];
    double preB[GT_TUNER_MAX_PRECHECK_SAMPLES][GT_MAX_NX * GT_MAX_NU];
    bool pending;
    gt_tuner_query q;               // the pending query
    double init_lo[GT_MAX_DIM], init_hi[GT_MAX_DIM];  // the search box at create
    int evals, rollouts, aborted, rej_pre, rej_inf, rej_inv, dda_events, vd_events;
    double J0, penalty, best_J;
    int best_index;
    double best_K[MAXK];
    gt_bo_event evq[EVQ];
    int ev_head, ev_n;
    char msg[GT_TUNER_MESSAGE_CAP];
};

namespace {

uint64_t stream_seed(uint64_t seed, uint64_t stream) {
    gt_rng r;
    gt_rng_seed_stream(&r, seed, stream);
    return gt_rng_u64(&r);
}

void setmsg(gt_tuner *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void setmsg(gt_tuner *t, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(t->msg, sizeof t->msg, fmt, ap);
    va_end(ap);
}

// K (nu×nx) of a K method from its search point z.
gt_status k_of_z(gt_tuner *t, const double *z, double *theta, double *K) {
    gt_status st = gt_bo_to_param(t->bo, z, theta);
    if (st != GT_OK) return st;
    if (t->s.method == GT_TUNER_REMBO) {
        gt_kdomain_box_map(t->box, theta, K);  // theta = base-box coordinates
    } else {
        std::memcpy(K, theta, sizeof(double) * t->D);
    }
    return GT_OK;
}


// Search spaces of the methods: each fills the BO settings b and its dimension, or writes why
// not into buf and returns the status.
using Msg = char[GT_TUNER_MESSAGE_CAP + 64];

// K methods (k-*, vd, ubq, rembo): domain selection, then the box of the method.
gt_status bo_of_kdomain(gt_tuner *t, const gt_sysid_post *post, const double *Q, const double *R,
                        gt_bo_settings *b, Msg &buf) {
    const gt_tuner_settings *s = &t->s;
    const gt_tuner_method m = s->method;
    gt_status st;
    gt_kdomain_settings ks;
    gt_kdomain_settings_default(&ks);
    ks.n_samples = s->model_samples;
    ks.beta = s->beta;
    ks.scale = s->scale;
    ks.seed = stream_seed(s->seed, STREAM_KDOMAIN);
    if ((st = gt_kdomain_build_from_posterior(&t->kd, post, Q, R, &ks)) != GT_OK) {
        std::snprintf(buf, sizeof buf, "domain selection: %.200s", t->kd.message);
        return st;
    }
    t->kd_built = true;
    gt_kdomain_kind kind = (m == GT_TUNER_K_INDEP || m == GT_TUNER_K_INDEP_DDA) ? GT_KDOMAIN_INDEP
                         : (m == GT_TUNER_K_PCA || m == GT_TUNER_K_PCA_DDA)     ? GT_KDOMAIN_PCA
                                                                                : s->base_domain;
    t->box = gt_kdomain_get(&t->kd, kind);
    const int db = t->box->d;
    if (db < 1) {
        std::snprintf(buf, sizeof buf, "domain selection left no direction with spread");
        return GT_E_DATA;
    }
    if (m == GT_TUNER_REMBO) {
        int d = s->rembo_dim;
        if (d > db) d = db;  // an embedding larger than the space is the space
        gt_bo_settings_default(b, d);
        b->domain = GT_BO_REMBO;
        b->param_dim = db;
        double zm[GT_MAX_DIM];
        gt_kdomain_box_project(t->box, t->Kmap, zm);
        for (int i = 0; i < db; ++i) {
            double h = t->box->half[i];
            t->rembo_c[i] = zm[i] < -h ? -h : zm[i] > h ? h : zm[i];
            b->map_c[i] = t->rembo_c[i];
            b->rembo_half[i] = h;
        }
        return GT_OK;
    }
    const int d = db;
    gt_bo_settings_default(b, d);
    b->domain = (m == GT_TUNER_K_PCA_DDA || m == GT_TUNER_K_INDEP_DDA) ? GT_BO_DDA
              : m == GT_TUNER_VD                                        ? GT_BO_VD
              : m == GT_TUNER_UBQ                                       ? GT_BO_UBQ
                                                                        : GT_BO_VANILLA;
    for (int i = 0; i < d; ++i) {
        b->lo[i] = -t->box->half[i];
        b->hi[i] = t->box->half[i];
    }
    b->map = GT_BO_MAP_AFFINE;
    b->param_dim = t->D;
    std::memcpy(b->map_c, t->box->center, sizeof(double) * t->D);
    std::memcpy(b->map_T, t->box->T, sizeof(double) * t->D * d);
    return GT_OK;
}

// vanilla: the K entries in a hand-set (or relative) box around K_MAP.
gt_status bo_of_vanilla(gt_tuner *t, gt_bo_settings *b, Msg &buf) {
    const gt_tuner_settings *s = &t->s;
    const int d = t->D;
    if (d > GT_MAX_DIM) {
        std::snprintf(buf, sizeof buf, "vanilla: %d gains exceed GT_MAX_DIM", d);
        return GT_E_DIMENSION;
    }
    gt_bo_settings_default(b, d);
    b->domain = GT_BO_VANILLA;
    bool hand = false;
    for (int i = 0; i < d; ++i) hand |= s->vanilla_half[i] > 0;
    double kmax = 0;
    for (int i = 0; i < d; ++i) kmax = std::fmax(kmax, std::fabs(t->Kmap[i]));
    for (int i = 0; i < d; ++i) {
        double h = hand ? s->vanilla_half[i] : s->vanilla_rel * std::fabs(t->Kmap[i]);
        if (!(h > 0)) h = hand ? 1e-3 * (kmax > 0 ? kmax : 1) : s->vanilla_rel * 1e-3 * (kmax > 0 ? kmax : 1);
        b->lo[i] = t->Kmap[i] - h;
        b->hi[i] = t->Kmap[i] + h;
    }
    return GT_OK;
}

// AB and QR: gt_policy's parameterisation and its default box.
gt_status bo_of_policy(gt_tuner *t, const gt_sysid_post *post, const double *A, const double *B,
                       const double *Q, const double *R, gt_bo_settings *b, Msg &buf) {
    const gt_tuner_settings *s = &t->s;
    const gt_tuner_method m = s->method;
    gt_status st = m == GT_TUNER_AB ? gt_policy_init_ab(&t->pol, post, Q, R, s->ab_beta, nullptr)
                                    : gt_policy_init_qr(&t->pol, t->nx, t->nu, A, B, Q, R,
                                                        s->qr_decades, nullptr);
    if (st != GT_OK) {
        std::snprintf(buf, sizeof buf, "%s parameterisation: %s", NAMES[m], gt_strerror(st));
        return st;
    }
    const int d = gt_policy_dim(&t->pol);
    if (d > GT_MAX_DIM) {
        std::snprintf(buf, sizeof buf, "%s: %d parameters exceed GT_MAX_DIM = %d", NAMES[m], d, GT_MAX_DIM);
        return GT_E_DIMENSION;
    }
    gt_bo_settings_default(b, d);
    b->domain = GT_BO_VANILLA;
    gt_policy_default_box(&t->pol, b->lo, b->hi);
    return GT_OK;
}

// The tuner's settings that gt_bo takes over unchanged, whatever the method.
void bo_apply_settings(const gt_tuner_settings *s, gt_bo_settings *b) {
    b->ucb_schedule = s->ucb_schedule;
    b->ucb_beta = s->ucb_beta;
    b->refit_every = s->refit_every;
    b->refit_full_every = s->refit_full_every;
    b->dda_gamma = s->dda_gamma;
    b->dda_cap = s->dda_cap;
    b->vd_period = s->vd_every;
    b->seed = stream_seed(s->seed, STREAM_BO);
}

// The pre-check models, drawn once from their own rng stream.
void draw_precheck_models(gt_tuner *t, const gt_sysid_post *post) {
    t->npre = t->s.precheck ? t->s.precheck_samples : 0;
    if (!t->npre) return;
    gt_rng r;
    gt_rng_seed_stream(&r, t->s.seed, STREAM_PRECHECK);
    for (int i = 0; i < t->npre; ++i) gt_sysid_sample(post, &r, t->preA[i], t->preB[i], nullptr);
}

// A tuner object with its inputs copied and nothing built yet.
gt_tuner *tuner_new(const gt_tuner_settings *s, const double *Q, const double *R, int nx, int nu) {
    gt_tuner *t = new (std::nothrow) gt_tuner;
    if (!t) return nullptr;
    std::memset(static_cast<void *>(t), 0, sizeof *t);
    t->s = *s;
    t->nx = nx;
    t->nu = nu;
    t->D = nx * nu;
    std::memcpy(t->Q, Q, sizeof(double) * nx * nx);
    std::memcpy(t->R, R, sizeof(double) * nu * nu);
    t->J0 = t->penalty = NAN;
    t->best_J = INFINITY;
    t->best_index = -1;
    return t;
}


// The search coordinates of the MAP LQR (evaluation 0).
void initial_point(const gt_tuner *t, double *z) {
    const gt_tuner_method m = t->s.method;
    const int d = gt_bo_dim(t->bo);
    if (is_kbox_method(m) && m != GT_TUNER_REMBO) {
        gt_kdomain_box_project(t->box, t->Kmap, z);
    } else if (m == GT_TUNER_REMBO) {
        for (int i = 0; i < d; ++i) z[i] = 0;
    } else {  // vanilla, AB, QR: the box centre is K_MAP's parameter
        double lo[GT_MAX_DIM], hi[GT_MAX_DIM];
        gt_bo_box(t->bo, lo, hi);
        for (int i = 0; i < d; ++i) z[i] = 0.5 * (lo[i] + hi[i]);
    }
}

void reject(gt_tuner_query *n, gt_tuner_verdict v, gt_tuner_reason r, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
void reject(gt_tuner_query *n, gt_tuner_verdict v, gt_tuner_reason r, const char *fmt, ...) {
    n->verdict = v;
    n->reason = r;
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(n->detail, sizeof n->detail, fmt, ap);
    va_end(ap);
}

// theta and K of the query's z; AB/QR may find θ infeasible (a verdict, not an error).
gt_status gains_of_point(gt_tuner *t, gt_tuner_query *n) {
    const gt_tuner_method m = t->s.method;
    gt_status st;
    if (m != GT_TUNER_AB && m != GT_TUNER_QR) {
        if ((st = k_of_z(t, n->z, n->theta, n->K)) != GT_OK) setmsg(t, "tuner: map: %s", gt_bo_message(t->bo));
        return st;
    }
    if ((st = gt_bo_to_param(t->bo, n->z, n->theta)) != GT_OK) return st;
    gt_policy_result pr;
    if ((st = gt_policy_map(&t->pol, n->theta, n->K, &pr)) != GT_OK) {
        setmsg(t, "tuner: policy map: %s", gt_strerror(st));
        return st;
    }
    if (!pr.feasible) {
        n->lqr_reason = pr.lqr.reason;
        reject(n, GT_TUNER_REJECT_INFEASIBLE, GT_TUNER_REASON_DLQR_FAILED, "dlqr of theta: %s",
               gt_lqr_reason_name(pr.lqr.reason));
    }
    if (n->index == 0 && !pr.feasible) {
        setmsg(t, "tuner: the initial parameter gives no LQR (%s)", pr.lqr.message);
        return GT_E_STATE;
    }
    if (n->index == 0) std::memcpy(n->K, t->Kmap, sizeof(double) * t->D);  // same K, no round-off
    return GT_OK;
}

// Hard-box methods: z must lie in the current box (within 1e-9 of its width).
void check_box(const gt_tuner *t, gt_tuner_query *n) {
    double lo[GT_MAX_DIM], hi[GT_MAX_DIM];
    gt_bo_box(t->bo, lo, hi);
    for (int i = 0; i < n->d; ++i) {
        double tol = 1e-9 * (hi[i] - lo[i]);
        if (!std::isfinite(n->z[i]) || n->z[i] < lo[i] - tol || n->z[i] > hi[i] + tol) {
            reject(n, GT_TUNER_REJECT_INVALID, GT_TUNER_REASON_Z_OUTSIDE_BOX,
                   "z[%d] = %g outside the search box [%g, %g]", i, n->z[i], lo[i], hi[i]);
            return;
        }
    }
}

// K finite and every |K_ij| ≤ k_abs_max; a non-finite entry anywhere names the reason.
void check_gains(const gt_tuner *t, gt_tuner_query *n) {
    int first = -1;
    bool nonfinite = false;
    for (int i = 0; i < t->D; ++i) {
        const bool bad_i = !std::isfinite(n->K[i]);
        nonfinite |= bad_i;
        if (first < 0 && (bad_i || std::fabs(n->K[i]) > t->s.k_abs_max)) first = i;
    }
    if (first < 0) return;
    reject(n, GT_TUNER_REJECT_INVALID,
           nonfinite ? GT_TUNER_REASON_K_NOT_FINITE : GT_TUNER_REASON_K_ABOVE_MAX,
           "K[%d][%d] = %g is not finite or beyond k_abs_max %g", first / t->nx, first % t->nx,
           n->K[first], t->s.k_abs_max);
}

// The model-based pre-check; the initial policy is measured, never refused.
void precheck(const gt_tuner *t, gt_tuner_query *n) {
    n->unstable_fraction = gt_tuner_unstable_fraction(t, n->K);
    if (n->index > 0 && n->unstable_fraction > t->s.precheck_threshold)
        reject(n, GT_TUNER_REJECT_PRECHECK, GT_TUNER_REASON_PREDICTED_UNSTABLE,
               "predicted unstable on %.0f%% of %d posterior models (threshold %.0f%%)",
               100 * n->unstable_fraction, t->npre, 100 * t->s.precheck_threshold);
}


// The counters and the best policy after the pending query was told.
void count_outcome(gt_tuner *t, bool run, bool aborted, double J) {
    if (run) {
        ++t->rollouts;
        if (aborted) ++t->aborted;
        else if (J < t->best_J) {
            t->best_J = J;
            t->best_index = t->q.index;
            std::memcpy(t->best_K, t->q.K, sizeof(double) * t->D);
        }
    } else if (t->q.verdict == GT_TUNER_REJECT_PRECHECK) ++t->rej_pre;
    else if (t->q.verdict == GT_TUNER_REJECT_INFEASIBLE) ++t->rej_inf;
    else ++t->rej_inv;
}

// Moves gt_bo's DDA/VD events into the tuner's queue (full: the oldest is dropped).
void queue_events(gt_tuner *t) {
    gt_bo_event ev;
    while (gt_bo_next_event(t->bo, &ev)) {
        if (ev.kind == GT_BO_EVENT_DDA) ++t->dda_events;
        else if (ev.kind == GT_BO_EVENT_VD) ++t->vd_events;
        int slot = (t->ev_head + t->ev_n) % EVQ;
        if (t->ev_n == EVQ) t->ev_head = (t->ev_head + 1) % EVQ;
        else ++t->ev_n;
        t->evq[slot] = ev;
    }
}

}  // namespace

extern "C" {

void gt_tuner_settings_default(gt_tuner_settings *s) {
    std::memset(s, 0, sizeof *s);
    s->method = GT_TUNER_K_PCA_DDA;
    s->beta = GT_TUNER_DEFAULT_BETA;
    s->scale = GT_KDOMAIN_SCALE_STD;
    s->model_samples = GT_TUNER_DEFAULT_MODEL_SAMPLES;
    s->base_domain = GT_KDOMAIN_PCA;
    s->dda_gamma = GT_TUNER_DEFAULT_DDA_GAMMA;
    s->dda_cap = GT_TUNER_DEFAULT_DDA_CAP;
    s->vd_every = 0;
    s->rembo_dim = GT_TUNER_DEFAULT_REMBO_DIM;
    s->ab_beta = 0;
    s->qr_decades = 0;
    s->vanilla_rel = GT_TUNER_DEFAULT_VANILLA_REL;
    s->ucb_schedule = GT_BO_UCB_CONSTANT;
    s->ucb_beta = GT_TUNER_DEFAULT_UCB_BETA;
    s->refit_every = 1;
    s->refit_full_every = GT_TUNER_DEFAULT_REFIT_FULL_EVERY;
    s->k_abs_max = GT_TUNER_DEFAULT_K_ABS_MAX;
    s->precheck = GT_TUNER_DEFAULT_PRECHECK;
    s->precheck_threshold = GT_TUNER_DEFAULT_PRECHECK_THRESHOLD;
    s->precheck_samples = GT_TUNER_DEFAULT_PRECHECK_SAMPLES;
    s->penalty = 0;
    s->abort_cost = GT_TUNER_DEFAULT_ABORT_COST;
    s->penalty_floor = GT_TUNER_DEFAULT_PENALTY_FLOOR;
    s->seed = 1;
}

gt_status gt_tuner_settings_validate(const gt_tuner_settings *s, const char **why) {
    const char *w = nullptr;
    gt_status st = GT_E_INVALID_ARG;
#define BAD(cond, text) do { if (!w && (cond)) w = text; } while (0)
    BAD(!s, "settings is NULL");
    if (!w) {
        if (!std::isfinite(s->beta) || !std::isfinite(s->dda_gamma) || !std::isfinite(s->dda_cap) ||
            !std::isfinite(s->ucb_beta) || !std::isfinite(s->precheck_threshold) ||
            !std::isfinite(s->vanilla_rel) || std::isnan(s->k_abs_max) || !std::isfinite(s->penalty) ||
            !std::isfinite(s->ab_beta) || !std::isfinite(s->qr_decades) || !std::isfinite(s->penalty_floor)) {
            w = "a real-valued setting is NaN or infinite";
            st = GT_E_NOT_FINITE;
        }
        BAD(s->method < 0 || s->method >= GT_TUNER_METHOD_COUNT, "method is not a gt_tuner_method");
        BAD(!(s->beta > 0), "beta must be > 0");
        BAD(s->scale != GT_KDOMAIN_SCALE_STD && s->scale != GT_KDOMAIN_SCALE_EIGENVALUE, "scale is not a gt_kdomain_scale");
        BAD(s->model_samples < 2 || s->model_samples > GT_MAX_K_SAMPLES, "model_samples must be in 2..GT_MAX_K_SAMPLES");
        BAD(s->base_domain != GT_KDOMAIN_INDEP && s->base_domain != GT_KDOMAIN_PCA, "base_domain is not a gt_kdomain_kind");
        BAD(!(s->dda_gamma > 0), "dda_gamma must be > 0");
        BAD(!(s->dda_cap > 0), "dda_cap must be > 0");
        BAD(s->vd_every < 0, "vd_every must be >= 0");
        BAD(s->rembo_dim < 1 || s->rembo_dim > GT_MAX_DIM, "rembo_dim must be in 1..GT_MAX_DIM");
        BAD(!(s->vanilla_rel > 0), "vanilla_rel must be > 0");
        for (int i = 0; i < GT_KDOMAIN_MAX_D && !w; ++i)
            BAD(!(s->vanilla_half[i] >= 0) || !std::isfinite(s->vanilla_half[i]), "vanilla_half entries must be finite and >= 0");
        BAD(s->ucb_schedule != GT_BO_UCB_CONSTANT && s->ucb_schedule != GT_BO_UCB_SRINIVAS, "ucb_schedule is not a gt_bo_ucb_schedule");
        BAD(!(s->ucb_beta > 0), "ucb_beta must be > 0");
        BAD(s->refit_every < 0 || s->refit_full_every < 0, "refit_every and refit_full_every must be >= 0");
        BAD(!(s->k_abs_max > 0), "k_abs_max must be > 0 (inf = no bound)");
        BAD(s->penalty_floor < 0, "penalty_floor must be >= 0");
        BAD(s->abort_cost < GT_TUNER_ABORT_PENALTY || s->abort_cost > GT_TUNER_ABORT_EXTRAPOLATE_UNTIL_COMPLETED, "abort_cost is not a gt_tuner_abort_cost");
        BAD(s->precheck != 0 && s->precheck != 1, "precheck must be 0 or 1");
        BAD(!(s->precheck_threshold >= 0 && s->precheck_threshold <= 1), "precheck_threshold must be in [0, 1]");
        BAD(s->precheck_samples < 1 || s->precheck_samples > GT_TUNER_MAX_PRECHECK_SAMPLES, "precheck_samples must be in 1..GT_TUNER_MAX_PRECHECK_SAMPLES");
    }
#undef BAD
    if (why) *why = w;
    return w ? st : GT_OK;
}

const char *gt_tuner_method_name(gt_tuner_method m) {
    return (m >= 0 && m < GT_TUNER_METHOD_COUNT) ? NAMES[m] : "unknown";
}

int gt_tuner_method_parse(const char *name, gt_tuner_method *m, int *rembo_dim) {
    if (!name || !m) return -1;
    for (int i = 0; i < GT_TUNER_METHOD_COUNT; ++i)
        if (same_name(name, NAMES[i])) { *m = (gt_tuner_method)i; return 0; }
    for (const Alias &a : ALIASES)
        if (same_name(name, a.name)) { *m = a.method; return 0; }
    if (!std::strncmp(name, "rembo", 5) && name[5]) {
        char *end;
        long v = std::strtol(name + 5, &end, 10);
        if (*end || v < 1 || v > GT_MAX_DIM) return -1;
        *m = GT_TUNER_REMBO;
        if (rembo_dim) *rembo_dim = (int)v;
        return 0;
    }
    return -1;
}

const char *gt_tuner_method_list(void) { return METHOD_LIST; }

const char *gt_tuner_reason_name(gt_tuner_reason r) {
    return (r >= 0 && r < GT_TUNER_REASON_COUNT) ? REASON_NAMES[r] : "unknown";
}

const char *gt_tuner_verdict_name(gt_tuner_verdict v) {
    switch (v) {
    case GT_TUNER_RUN: return "run";
    case GT_TUNER_REJECT_INFEASIBLE: return "rejected: infeasible";
    case GT_TUNER_REJECT_INVALID: return "rejected: invalid gains";
    case GT_TUNER_REJECT_PRECHECK: return "rejected: predicted unstable";
    }
    return "unknown";
}

gt_tuner *gt_tuner_create(const gt_tuner_settings *s, const gt_sysid_post *post,
                          const double *Q, const double *R, gt_status *stp, char *err, size_t cap) {
    gt_status st = GT_OK;
    const char *why = nullptr;
    Msg buf = "";
    gt_tuner *t = nullptr;
    auto fail = [&](gt_status code) -> gt_tuner * {
        if (stp) *stp = code;
        if (err && cap) std::snprintf(err, cap, "tuner: %s", buf);
        if (t) {
            gt_bo_destroy(t->bo);
            delete t;
        }
        return nullptr;
    };
    if ((st = gt_tuner_settings_validate(s, &why)) != GT_OK) {
        std::snprintf(buf, sizeof buf, "settings: %s", why ? why : "invalid");
        return fail(st);
    }
    if (!post || !Q || !R) {
        std::snprintf(buf, sizeof buf, "posterior, Q and R are required");
        return fail(GT_E_INVALID_ARG);
    }
    const int nx = post->nx, nu = post->nu;
    if (nx < 1 || nx > GT_MAX_NX || nu < 1 || nu > GT_MAX_NU) {
        std::snprintf(buf, sizeof buf, "posterior sizes nx=%d nu=%d out of range", nx, nu);
        return fail(GT_E_DIMENSION);
    }
    if (!(t = tuner_new(s, Q, R, nx, nu))) {
        std::snprintf(buf, sizeof buf, "out of memory");
        return fail(GT_E_CAPACITY);
    }
    // Initial policy: the LQR of the MAP model.
    double A[GT_MAX_NX * GT_MAX_NX], B[GT_MAX_NX * GT_MAX_NU];
    gt_sysid_map(post, A, B);
    gt_lqr_info li;
    if ((st = gt_dlqr(nx, nu, A, B, Q, R, t->Kmap, nullptr, &li)) != GT_OK) {
        std::snprintf(buf, sizeof buf, "LQR of the MAP model: %s", li.message);
        return fail(st);
    }
    gt_bo_settings b;
    const gt_tuner_method m = s->method;
    st = is_kbox_method(m)        ? bo_of_kdomain(t, post, Q, R, &b, buf)
         : m == GT_TUNER_VANILLA ? bo_of_vanilla(t, &b, buf)
                                 : bo_of_policy(t, post, A, B, Q, R, &b, buf);
    if (st != GT_OK) return fail(st);
    bo_apply_settings(s, &b);
    t->bo = gt_bo_create(&b, &st);
    if (!t->bo) {
        const char *w2 = nullptr;
        if (gt_bo_settings_validate(&b, &w2) == GT_OK) w2 = nullptr;
        std::snprintf(buf, sizeof buf, "BO: %s (%s)", gt_strerror(st), w2 ? w2 : "create failed");
        return fail(st);
    }
    gt_bo_box(t->bo, t->init_lo, t->init_hi);
    draw_precheck_models(t, post);
    if (stp) *stp = GT_OK;
    if (err && cap) err[0] = 0;
    return t;
}

void gt_tuner_destroy(gt_tuner *t) {
    if (!t) return;
    gt_bo_destroy(t->bo);
    delete t;
}

double gt_tuner_unstable_fraction(const gt_tuner *t, const double *K) {
    if (!t || !K || t->npre == 0) return NAN;
    int bad = 0;
    for (int i = 0; i < t->npre; ++i) {
        double rho = gt_closed_loop_radius(t->nx, t->nu, t->preA[i], t->preB[i], K);
        if (!(rho < 1)) ++bad;  // NaN counts as unstable
    }
    return (double)bad / t->npre;
}

gt_status gt_tuner_ask(gt_tuner *t, gt_tuner_query *q) {
    if (!t || !q) return GT_E_INVALID_ARG;
    if (t->pending) {
        *q = t->q;
        return GT_OK;
    }
    if (gt_bo_count(t->bo) >= GT_MAX_OBS) {
        setmsg(t, "tuner: all %d observations of the GP are used", GT_MAX_OBS);
        return GT_E_CAPACITY;
    }
    gt_tuner_query n;
    std::memset(&n, 0, sizeof n);
    n.index = t->evals;
    n.d = gt_bo_dim(t->bo);
    n.param_dim = gt_bo_param_dim(t->bo);
    n.nx = t->nx;
    n.nu = t->nu;
    n.unstable_fraction = NAN;
    n.verdict = GT_TUNER_RUN;
    n.reason = GT_TUNER_REASON_NONE;
    n.lqr_reason = GT_LQR_OK;
    gt_status st;
    if (n.index == 0) initial_point(t, n.z);
    else if ((st = gt_bo_suggest(t->bo, n.z)) != GT_OK) {
        setmsg(t, "tuner: suggest: %s", gt_bo_message(t->bo));
        return st;
    }
    if ((st = gains_of_point(t, &n)) != GT_OK) return st;
    if (n.verdict == GT_TUNER_RUN && n.index > 0 && is_hard_box_method(t->s.method)) check_box(t, &n);
    if (n.verdict == GT_TUNER_RUN) check_gains(t, &n);
    if (n.verdict == GT_TUNER_RUN && t->npre) precheck(t, &n);
    if (n.index == 0 && n.verdict != GT_TUNER_RUN && !(t->s.penalty > 0)) {
        setmsg(t, "tuner: the initial policy is %s (%s)", gt_tuner_verdict_name(n.verdict), n.detail);
        return GT_E_STATE;
    }
    t->q = n;
    t->pending = true;
    *q = n;
    t->msg[0] = 0;
    return GT_OK;
}

gt_status gt_tuner_tell(gt_tuner *t, const gt_tuner_query *q, double J, int steps, int horizon,
                        const double *x_final, double *told) {
    if (!t || !q) return GT_E_INVALID_ARG;
    if (!t->pending || q->index != t->q.index || std::memcmp(q->z, t->q.z, sizeof(double) * t->q.d)) {
        setmsg(t, "tuner: tell does not answer the pending ask (evaluation %d)", t->evals);
        return GT_E_STATE;
    }
    const bool run = t->q.verdict == GT_TUNER_RUN;
    bool aborted = false;
    if (run) {
        if (!std::isfinite(J)) { setmsg(t, "tuner: cost of evaluation %d is not finite", q->index); return GT_E_NOT_FINITE; }
        if (horizon < 1 || steps < 0 || steps > horizon) {
            setmsg(t, "tuner: evaluation %d: steps %d of horizon %d out of range", q->index, steps, horizon);
            return GT_E_INVALID_ARG;
        }
        aborted = steps < horizon;
        if (!(J > 0) && !aborted) { setmsg(t, "tuner: cost of evaluation %d must be > 0", q->index); return GT_E_NOT_POSITIVE; }
    }
    // An aborted episode completed at its abort state (lib/README.md, the penalty rule).
    auto complete = [&](void) -> double {
        if (x_final) {
            double l = 0;
            for (int a = 0; a < t->nx; ++a)
                for (int b = 0; b < t->nx; ++b) l += x_final[a] * t->Q[a * t->nx + b] * x_final[b];
            if (std::isfinite(l)) return J + (double)(horizon - steps) * l;
        }
        return steps > 0 ? J * horizon / steps : NAN;
    };
    double y;
    double J0 = t->J0, pen = t->penalty;
    if (q->index == 0) {
        J0 = !run ? NAN : aborted ? std::fmax(complete(), t->s.penalty_floor) : J;
        if ((!(J0 > 0) || !std::isfinite(J0)) && t->s.penalty > 0) {
            J0 = NAN;  // a fixed penalty needs no initial cost (info.initial_cost stays NaN)
        } else if (!(J0 > 0) || !std::isfinite(J0)) {
            setmsg(t, "tuner: the initial policy aborted after %d steps with cost %g: no penalty can be derived", steps, J);
            return GT_E_DATA;
        }
        pen = t->s.penalty > 0 ? t->s.penalty : J0;
        y = (run && !aborted) ? J : pen;
    } else {
        y = (run && !aborted) ? J : pen;
        const bool extrap = t->s.abort_cost == GT_TUNER_ABORT_EXTRAPOLATE ||
                            (t->s.abort_cost == GT_TUNER_ABORT_EXTRAPOLATE_UNTIL_COMPLETED && t->best_index < 0);
        if (run && aborted && extrap) {
            double c = complete();
            if (std::isfinite(c)) y = std::fmax(pen, c);
        }
    }
    gt_status st = gt_bo_observe(t->bo, t->q.z, y);
    if (st != GT_OK) {
        setmsg(t, "tuner: observe: %s", gt_bo_message(t->bo));
        return st;
    }
    if (told) *told = y;
    t->J0 = J0;
    t->penalty = pen;
    ++t->evals;
    count_outcome(t, run, aborted, J);
    queue_events(t);
    t->pending = false;
    t->msg[0] = 0;
    return GT_OK;
}

gt_status gt_tuner_best(const gt_tuner *t, double *K, double *J, int *index) {
    if (!t) return GT_E_INVALID_ARG;
    if (t->best_index < 0) return GT_E_STATE;
    if (K) std::memcpy(K, t->best_K, sizeof(double) * t->D);
    if (J) *J = t->best_J;
    if (index) *index = t->best_index;
    return GT_OK;
}

void gt_tuner_get_info(const gt_tuner *t, gt_tuner_info *i) {
    std::memset(i, 0, sizeof *i);
    i->method = t->s.method;
    i->d = gt_bo_dim(t->bo);
    i->param_dim = gt_bo_param_dim(t->bo);
    i->evaluations = t->evals;
    i->rollouts = t->rollouts;
    i->aborted = t->aborted;
    i->rejected_precheck = t->rej_pre;
    i->rejected_infeasible = t->rej_inf;
    i->rejected_invalid = t->rej_inv;
    i->dda_events = t->dda_events;
    i->vd_events = t->vd_events;
    i->penalty = t->penalty;
    i->initial_cost = t->J0;
    i->best_cost = t->best_J;
    i->best_index = t->best_index;
    i->kd_accepted = t->kd_built ? t->kd.n_accepted : 0;
    i->kd_drawn = t->kd_built ? t->kd.n_drawn : 0;
    double lo[GT_MAX_DIM], hi[GT_MAX_DIM];
    gt_bo_box(t->bo, lo, hi);
    if (t->s.method == GT_TUNER_REMBO) {
        i->log10_volume = t->box->log10_volume;
    } else {
        double v = 0;
        for (int k = 0; k < i->d; ++k) v += std::log10(hi[k] - lo[k]);
        i->log10_volume = v;
    }
}

void gt_tuner_box(const gt_tuner *t, double *lo, double *hi) { gt_bo_box(t->bo, lo, hi); }

const gt_kdomain *gt_tuner_kdomain(const gt_tuner *t) { return t->kd_built ? &t->kd : nullptr; }

void gt_tuner_k_map(const gt_tuner *t, double *K) { std::memcpy(K, t->Kmap, sizeof(double) * t->D); }

int gt_tuner_next_event(gt_tuner *t, gt_bo_event *ev) {
    if (!t->ev_n) return 0;
    *ev = t->evq[t->ev_head];
    t->ev_head = (t->ev_head + 1) % EVQ;
    --t->ev_n;
    return 1;
}

const char *gt_tuner_message(const gt_tuner *t) { return t ? t->msg : "tuner is NULL"; }

uint64_t gt_tuner_fingerprint(const gt_tuner *t, uint64_t basis) {
    const int d = gt_bo_dim(t->bo);
    uint64_t h = gt_fnv1a64(basis, t->Kmap, sizeof(double) * (size_t)t->D);
    h = gt_fnv1a64(h, t->init_lo, sizeof(double) * (size_t)d);
    h = gt_fnv1a64(h, t->init_hi, sizeof(double) * (size_t)d);
    for (int k = 0; t->kd_built && k < 2; ++k) {
        const gt_kdomain_box *b = gt_kdomain_get(&t->kd, k ? GT_KDOMAIN_INDEP : GT_KDOMAIN_PCA);
        h = gt_fnv1a64(h, b->center, sizeof(double) * (size_t)t->D);
        h = gt_fnv1a64(h, b->T, sizeof(double) * (size_t)(t->D * b->d));
        h = gt_fnv1a64(h, b->half, sizeof(double) * (size_t)b->d);
    }
    return h;
}

}  // extern "C"
