// The method pipeline (contract in gt_tuner.h; stages and rules in lib/README.md).
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <new>

#include "gaintune/gt_hash.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"
#include "tuner_internal.hpp"

using namespace gt_tuner_detail;

void gt_tuner_detail::setmsg(gt_tuner *t, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(t->msg, sizeof t->msg, fmt, ap);
    va_end(ap);
}

namespace {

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
    t->risk_initial = NAN;
    t->box_cut = 1;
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
    precheck_fractions(t, n->K, &n->unstable_fraction, &n->hard_fraction);
    if (n->index == 0) return;
    if (t->has_episode && t->s.precheck_hard && n->hard_fraction > t->s.precheck_threshold)
        reject(n, GT_TUNER_REJECT_PRECHECK, GT_TUNER_REASON_PREDICTED_HARD,
               "predicted hard (unstable, aborted or above %g x K_MAP's cost) on %.0f%% of %d "
               "posterior models (threshold %.0f%%; unstable on %.0f%%)", GT_TUNER_HARD_COST_FACTOR,
               100 * n->hard_fraction, t->npre, 100 * t->s.precheck_threshold,
               100 * n->unstable_fraction);
    else if (n->unstable_fraction > t->s.precheck_threshold)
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
        else if (ev.kind == GT_BO_EVENT_GROW) ++t->grow_events;
        else if (ev.kind == GT_BO_EVENT_SHRINK) ++t->shrink_events;
        int slot = (t->ev_head + t->ev_n) % EVQ;
        if (t->ev_n == EVQ) t->ev_head = (t->ev_head + 1) % EVQ;
        else ++t->ev_n;
        t->evq[slot] = ev;
    }
}

// The posterior scale c: calibrated on the system-ID data (posterior_scale 0 with data), as
// set (> 0), or 1 (no data).
gt_status posterior_scale(gt_tuner *t, gt_calib *data, Msg &buf) {
    const gt_tuner_settings *s = &t->s;
    t->post_scale = s->posterior_scale > 0 ? s->posterior_scale : 1.0;
    if (s->posterior_scale > 0 || !data) return GT_OK;
    if (gt_calib_nx(data) != t->nx || gt_calib_nu(data) != t->nu) {
        std::snprintf(buf, sizeof buf, "calibration data have nx=%d nu=%d, the posterior nx=%d nu=%d",
                      gt_calib_nx(data), gt_calib_nu(data), t->nx, t->nu);
        return GT_E_DIMENSION;
    }
    gt_status st = gt_calib_set_settings(data, &s->calib);
    if (st == GT_OK) st = gt_calib_run(data, &t->calib);
    if (st != GT_OK) {
        std::snprintf(buf, sizeof buf, "calibration: %.200s", gt_calib_message(data));
        return st;
    }
    t->post_scale = t->calib.factor;
    t->calibrated = true;
    return GT_OK;
}

}  // namespace

namespace gt_tuner_detail {

bool model_unstable(const gt_tuner *t, int i, const double *K) {
    // With precheck_filter_hz the loop is the rig's: K on estimated states, every velocity
    // x_{i+nx/2} the low-passed difference of x_i (create checks that nx is even).
    if (t->s.precheck_filter_hz > 0) {
        int vel[GT_MAX_NX];
        for (int k = 0; k < t->nx; ++k) vel[k] = k >= t->nx / 2 ? k - t->nx / 2 : -1;
        const double pole = std::exp(-2 * M_PI * t->s.precheck_filter_hz * t->s.precheck_dt);
        return !(gt_sysid_filtered_radius(t->nx, t->nu, t->preA[i], t->preB[i], K, vel, pole,
                                          t->s.precheck_dt) < 1);  // NaN counts as unstable
    }
    return !(gt_closed_loop_radius(t->nx, t->nu, t->preA[i], t->preB[i], K) < 1);
}

}  // namespace gt_tuner_detail

extern "C" {

gt_tuner *gt_tuner_create(const gt_tuner_settings *s, const gt_sysid_post *post,
                          const double *Q, const double *R, gt_status *stp, char *err, size_t cap) {
    return gt_tuner_create_calibrated(s, post, nullptr, Q, R, stp, err, cap);
}

gt_tuner *gt_tuner_create_calibrated(const gt_tuner_settings *s, const gt_sysid_post *post,
                                     gt_calib *data, const double *Q, const double *R,
                                     gt_status *stp, char *err, size_t cap) {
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
    if (s->precheck_filter_hz > 0 && nx % 2) {
        std::snprintf(buf, sizeof buf, "precheck_filter_hz needs the [positions; velocities] layout (nx even), not nx=%d", nx);
        return fail(GT_E_INVALID_ARG);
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
    if ((st = posterior_scale(t, data, buf)) != GT_OK) return fail(st);
    gt_bo_settings b;
    const gt_tuner_method m = s->method;
    st = is_kbox_method(m)        ? bo_of_kdomain(t, post, Q, R, &b, buf)
         : m == GT_TUNER_VANILLA ? bo_of_vanilla(t, &b, buf)
                                 : bo_of_policy(t, post, A, B, Q, R, &b, buf);
    if (st != GT_OK) return fail(st);
    bo_apply_settings(s, &b);
    draw_precheck_models(t, post);
    cut_by_risk(t, &b);
    t->bo = gt_bo_create(&b, &st);
    if (!t->bo) {
        const char *w2 = nullptr;
        if (gt_bo_settings_validate(&b, &w2) == GT_OK) w2 = nullptr;
        std::snprintf(buf, sizeof buf, "BO: %s (%s)", gt_strerror(st), w2 ? w2 : "create failed");
        return fail(st);
    }
    gt_bo_box(t->bo, t->init_lo, t->init_hi);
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
    for (int i = 0; i < t->npre; ++i) bad += gt_tuner_detail::model_unstable(t, i, K);
    return (double)bad / t->npre;
}

} /* extern "C" */

namespace {

// A new query (index = queries asked so far) with the pending ones fantasised by the BO.
gt_status ask_new(gt_tuner *t, gt_tuner_query *q) {
    if (gt_bo_count(t->bo) + t->npend >= GT_MAX_OBS) {
        setmsg(t, "tuner: all %d observations of the GP are used", GT_MAX_OBS);
        return GT_E_CAPACITY;
    }
    gt_tuner_query n;
    std::memset(&n, 0, sizeof n);
    n.index = t->asked;
    n.d = gt_bo_dim(t->bo);
    n.param_dim = gt_bo_param_dim(t->bo);
    n.nx = t->nx;
    n.nu = t->nu;
    n.unstable_fraction = NAN;
    n.hard_fraction = NAN;
    n.verdict = GT_TUNER_RUN;
    n.reason = GT_TUNER_REASON_NONE;
    n.lqr_reason = GT_LQR_OK;
    gt_status st;
    double pz[GT_MAX_PENDING * GT_MAX_DIM];
    for (int i = 0; i < t->npend; ++i) std::memcpy(pz + (size_t)i * n.d, t->pend[i].z, sizeof(double) * n.d);
    if (n.index == 0) initial_point(t, n.z);
    else if ((st = t->npend ? gt_bo_suggest_pending(t->bo, pz, t->npend, n.z) : gt_bo_suggest(t->bo, n.z)) != GT_OK) {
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
    t->pend[t->npend++] = n;
    ++t->asked;
    *q = n;
    t->msg[0] = 0;
    return GT_OK;
}

}  // namespace

extern "C" {

gt_status gt_tuner_ask(gt_tuner *t, gt_tuner_query *q) {
    if (!t || !q) return GT_E_INVALID_ARG;
    if (t->npend) {
        *q = t->pend[0];
        return GT_OK;
    }
    return ask_new(t, q);
}

gt_status gt_tuner_ask_more(gt_tuner *t, gt_tuner_query *q) {
    if (!t || !q) return GT_E_INVALID_ARG;
    if (t->npend == 0) return ask_new(t, q);
    if (t->evals == 0) {
        setmsg(t, "tuner: ask_more: the initial policy (evaluation 0) must be told first; its cost sets the penalty");
        return GT_E_STATE;
    }
    if (t->npend >= GT_MAX_PENDING) {
        setmsg(t, "tuner: ask_more: %d evaluations pending, GT_MAX_PENDING is %d", t->npend, GT_MAX_PENDING);
        return GT_E_CAPACITY;
    }
    return ask_new(t, q);
}

int gt_tuner_pending(const gt_tuner *t, gt_tuner_query *q, int cap) {
    if (!t) return 0;
    for (int i = 0; q && i < t->npend && i < cap; ++i) q[i] = t->pend[i];
    return t->npend;
}

namespace {

// The pending query q answers (its slot), or -1.
int pending_slot(const gt_tuner *t, const gt_tuner_query *q) {
    for (int i = 0; i < t->npend; ++i)
        if (q->index == t->pend[i].index && !std::memcmp(q->z, t->pend[i].z, sizeof(double) * t->pend[i].d)) return i;
    return -1;
}

// E[y | y >= a] for y ~ N(m, s²): m + s·φ(α)/Q(α), α = (a − m)/s (the inverse Mills ratio by
// its asymptotic series where Q(α) underflows); max(m, a) when s is 0.
double truncated_normal_mean(double m, double s, double a) {
    if (!(s > 0)) return std::fmax(m, a);
    const double al = (a - m) / s;
    double lambda;
    if (al > 25) {
        lambda = al + 1 / al - 2 / (al * al * al);
    } else {
        const double q = 0.5 * std::erfc(al / std::sqrt(2.0));
        lambda = std::exp(-0.5 * al * al) / std::sqrt(2 * M_PI) / q;
    }
    return m + s * lambda;
}

}  // namespace

gt_status gt_tuner_tell_censored(gt_tuner *t, const gt_tuner_query *q, double budget, double *told) {
    if (!t || !q) return GT_E_INVALID_ARG;
    const int slot = pending_slot(t, q);
    if (slot < 0) {
        setmsg(t, "tuner: censored tell does not answer a pending ask (evaluation %d; %d pending)", q->index, t->npend);
        return GT_E_STATE;
    }
    if (t->pend[slot].verdict != GT_TUNER_RUN || t->pend[slot].index == 0) {
        setmsg(t, "tuner: evaluation %d: a censored cost needs an episode that ran after the initial policy", q->index);
        return GT_E_STATE;
    }
    if (!(budget > 0) || !std::isfinite(budget)) {
        setmsg(t, "tuner: evaluation %d: cost budget %g must be > 0 and finite", q->index, budget);
        return GT_E_INVALID_ARG;
    }
    t->q = t->pend[slot];
    // The GP models y = log J (gt_bo's log_cost, which the tuner never turns off).
    const double a = std::log(budget);
    double y = a;
    gt_gp *gp = gt_bo_gp(t->bo);
    double mu, var;
    if (gt_bo_count(t->bo) > 0 && gt_gp_predict(gp, t->q.z, &mu, &var, nullptr, nullptr) == GT_OK) {
        double ym, ys, h[GT_MAX_DIM + 2];
        gt_gp_standardisation(gp, &ym, &ys);
        gt_gp_hyper(gp, h);
        const double sn = std::exp(h[gt_gp_hyper_count(gp) - 1]);
        const double e = truncated_normal_mean(ym + ys * mu, ys * std::sqrt(std::fmax(var, 0.0) + sn * sn), a);
        if (std::isfinite(e) && e > y && std::isfinite(std::exp(e))) y = e;
    }
    const double Jt = std::exp(y);
    gt_status st = t->s.shrink_penalty ? gt_bo_observe_failed(t->bo, t->q.z, Jt) : gt_bo_observe(t->bo, t->q.z, Jt);
    if (st != GT_OK) {
        setmsg(t, "tuner: observe: %s", gt_bo_message(t->bo));
        return st;
    }
    if (told) *told = Jt;
    ++t->evals;
    ++t->budget_stops;
    count_outcome(t, true, true, Jt);
    queue_events(t);
    --t->npend;
    for (int i = slot; i < t->npend; ++i) t->pend[i] = t->pend[i + 1];
    t->msg[0] = 0;
    return GT_OK;
}

gt_status gt_tuner_tell(gt_tuner *t, const gt_tuner_query *q, double J, int steps, int horizon,
                        const double *x_final, double *told) {
    if (!t || !q) return GT_E_INVALID_ARG;
    const int slot = pending_slot(t, q);
    if (slot < 0) {
        setmsg(t, "tuner: tell does not answer a pending ask (evaluation %d; %d pending)", q->index, t->npend);
        return GT_E_STATE;
    }
    t->q = t->pend[slot];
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
        if (run && aborted && t->s.abort_cost == GT_TUNER_ABORT_EXTRAPOLATE) {
            double c = complete();
            if (std::isfinite(c)) y = std::fmax(pen, c);
        }
    }
    const bool failed = t->s.shrink_penalty && (!run || aborted);
    gt_status st = failed ? gt_bo_observe_failed(t->bo, t->q.z, y) : gt_bo_observe(t->bo, t->q.z, y);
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
    --t->npend;
    for (int i = slot; i < t->npend; ++i) t->pend[i] = t->pend[i + 1];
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
    i->pending = t->npend;
    i->rollouts = t->rollouts;
    i->aborted = t->aborted;
    i->budget_stops = t->budget_stops;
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
    i->grow_events = t->grow_events;
    i->shrink_events = t->shrink_events;
    i->risk_initial = t->risk_initial;
    i->box_cut = t->box_cut;
    i->posterior_scale = t->post_scale;
    i->calibrated = t->calibrated;
    i->calib = t->calib;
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
