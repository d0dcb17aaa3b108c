/* gaintuned's evaluations on the journal's side: the record of a query, the tell the live
 * session and a resume both make, the box events with their kind, and the order that makes an
 * outcome durable before the tuner hears of it (daemon_internal.h). */
#include <math.h>
#include <string.h>

#include "daemon_internal.h"

void eval_of_query(const sess *s, const gt_tuner_query *q, uint32_t eval, journal_eval *e) {
    memset(e, 0, sizeof *e);
    e->eval = eval;
    e->dim = q->d;
    memcpy(e->z, q->z, sizeof(double) * (size_t)q->d);
    e->ntheta = q->param_dim;
    memcpy(e->theta, q->theta, sizeof(double) * (size_t)q->param_dim);
    e->nx = s->c->nx;
    e->nu = s->c->nu;
    memcpy(e->K, q->K, sizeof(double) * (size_t)(s->c->nx * s->c->nu));
    e->J = NAN;
    e->steps = -1;
    e->cost = NAN;
    e->p_unstable = q->unstable_fraction;
    if (q->verdict == GT_TUNER_RUN) return;
    e->status = q->verdict == GT_TUNER_REJECT_PRECHECK ? JOURNAL_REJECTED_PRECHECK
                                                       : JOURNAL_REJECTED_INVALID;
    if (q->reason == GT_TUNER_REASON_DLQR_FAILED) {
        char t[48];
        peer_clean_reason(t, sizeof t, gt_lqr_reason_name(q->lqr_reason));
        snprintf(e->reason, sizeof e->reason, "dlqr-%s", t);
    } else {
        snprintf(e->reason, sizeof e->reason, "%s", gt_tuner_reason_name(q->reason));
    }
}

double eval_cost_budget(const sess *s, uint32_t eval) {
    if (!(s->c->tuner.cost_budget > 0) || eval < 2) return 0;
    static report_figures f;
    report_best(s, &f);
    const double budget = s->c->tuner.cost_budget * f.ref;
    return budget > 0 && isfinite(budget) ? budget : 0;
}

/* The tuner hears what the rig reported: a completed episode its J over the whole horizon, an
 * aborted one its J, the steps it ran and its final state (the tuner's abort rule decides the
 * cost), one the rig stopped on its cost budget that its cost is at least that budget (a
 * censored tell). An outcome with no usable report — refused by the rig, a completed report
 * whose cost is not positive and finite, a journal from before steps were recorded — is an
 * abort after 0 steps. Rejected verdicts ignore all of it. */
gt_status eval_tell(sess *s, const gt_tuner_query *q, const journal_eval *e, double *cost) {
    const int H = s->c->horizon;
    if (e->status == JOURNAL_OK) return gt_tuner_tell(s->tu, q, e->J, H, H, NULL, cost);
    const double budget = eval_cost_budget(s, e->eval);
    if (peer_outcome_is_budget(e) && budget > 0) return gt_tuner_tell_censored(s->tu, q, budget, cost);
    if (e->status == JOURNAL_ABORTED && e->steps >= 0 && e->steps < H && isfinite(e->J))
        return gt_tuner_tell(s->tu, q, e->J, e->steps, H, e->x_final, cost);
    return gt_tuner_tell(s->tu, q, 0.0, 0, H, NULL, cost);
}

static const char *event_kind(gt_bo_event_kind k) {
    switch (k) {
    case GT_BO_EVENT_DDA: return "dda";
    case GT_BO_EVENT_VD: return "vd";
    case GT_BO_EVENT_GROW: return "grow";
    case GT_BO_EVENT_SHRINK: return "shrink";
    default: return "unknown";
    }
}

int eval_journal_events(sess *s, int resuming, int *skip) {
    gt_bo_event ev;
    while (gt_tuner_next_event(s->tu, &ev)) {
        s->dda_events++;
        if (resuming && *skip > 0) { --*skip; continue; }
        journal_domain d;
        memset(&d, 0, sizeof d);
        d.eval = (uint32_t)ev.iteration;
        snprintf(d.kind, sizeof d.kind, "%s", event_kind(ev.kind));
        d.dim = ev.dim;
        memcpy(d.lo, ev.lo_new, sizeof(double) * (size_t)ev.dim);
        memcpy(d.hi, ev.hi_new, sizeof(double) * (size_t)ev.dim);
        char e[JOURNAL_ERR_MAX];
        if (journal_append_domain(&s->j, &d, e, sizeof e)) return fail(s, "%s", e);
    }
    return 0;
}

int eval_tell_failed(sess *s, const gt_tuner_query *q, const journal_eval *e, gt_status st,
                     const char *when) {
    if (st == GT_E_DATA && q->index == 0)
        return fail(s, "%sthe initial policy (MAP LQR) was %s (%s), so the default penalty (its "
                    "cost) is undefined: set [tuner] penalty, or record more system-ID data (the "
                    "journal keeps the outcome)", when, journal_status_name(e->status), e->reason);
    return fail(s, "%soptimiser refused evaluation %u: %s (%s)", when, e->eval, gt_strerror(st),
                gt_tuner_message(s->tu));
}

int eval_finish(sess *s, const gt_tuner_query *q, journal_eval *e) {
    char je[JOURNAL_ERR_MAX];
    /* the outcome is on disk before the tuner hears it: a refused tell loses no episode, and a
     * resume tells it from the journal */
    if (journal_append_eval(&s->j, e, je, sizeof je)) return fail(s, "%s", je);
    if (crash_here(s, DAEMON_CRASH_AFTER_JOURNAL, e->eval)) return 1;
    gt_status st = eval_tell(s, q, e, &e->cost);
    if (st != GT_OK) return eval_tell_failed(s, q, e, st, "");
    if (journal_append_told(&s->j, e->eval, e->cost, je, sizeof je)) return fail(s, "%s", je);
    if (e->status != JOURNAL_OK) s->n_rejected++;
    if (crash_here(s, DAEMON_CRASH_AFTER_EVAL, e->eval)) return 1;
    int none = 0;
    if (eval_journal_events(s, 0, &none)) return -1;
    s->last_cost = e->cost;
    report_progress(s, e);
    return 0;
}
