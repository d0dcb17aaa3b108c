/* gaintuned's confirmation of the best (daemon_internal.h): the candidates and what their
 * journaled confirmation episodes (V records) say. Everything here is derived from the journal
 * and the config, so a resume knows what is left without any state of its own. */
#include <inttypes.h>
#include <math.h>
#include <string.h>

#include "daemon_internal.h"

/* The gain may go to the rig: every entry finite and within the tuner's k_abs_max (the bound the
 * tuner's validation holds every evaluation to). */
static int gain_sendable(const sess *s, const double *K) {
    for (int i = 0; i < s->c->nx * s->c->nu; ++i)
        if (!isfinite(K[i]) || fabs(K[i]) > s->c->tuner.k_abs_max) return 0;
    return 1;
}

static int same_gain(const sess *s, const double *a, const double *b) {
    return !memcmp(a, b, sizeof(double) * (size_t)(s->c->nx * s->c->nu));
}

static void add_candidate(const sess *s, confirm_plan *p, uint32_t eval, const double *K,
                          double J) {
    if (p->n >= CONFIRM_MAX_CANDIDATES || !gain_sendable(s, K)) return;
    for (int i = 0; i < p->n; ++i)
        if (same_gain(s, p->c[i].K, K)) return;
    confirm_cand *c = &p->c[p->n++];
    memset(c, 0, sizeof *c);
    c->eval = eval;
    c->K = K;
    c->J_sel = J;
    c->mean = c->sd = NAN;
}

/* Its V records: episodes that completed, and out once one did not. */
static void tally(const sess *s, confirm_plan *p) {
    for (int i = 0; i < p->n; ++i) {
        confirm_cand *c = &p->c[i];
        double sum = 0, ss = 0;
        for (int k = 0; k < s->j.n_confirm; ++k) {
            const journal_confirm *v = &s->j.confirm[k];
            if (v->eval != c->eval) continue;
            p->done++;
            if (v->status != JOURNAL_OK) { c->out = 1; continue; }
            c->n++;
            sum += v->J;
        }
        if (c->out) { c->mean = INFINITY; continue; }
        if (c->n == 0) continue;
        c->mean = sum / c->n;
        for (int k = 0; k < s->j.n_confirm; ++k) {
            const journal_confirm *v = &s->j.confirm[k];
            if (v->eval == c->eval && v->status == JOURNAL_OK) ss += (v->J - c->mean) * (v->J - c->mean);
        }
        c->ss = ss;
        c->sd = c->n > 1 ? sqrt(ss / (c->n - 1)) : NAN;
    }
}

void confirm_plan_of(const sess *s, confirm_plan *p) {
    memset(p, 0, sizeof *p);
    p->nominal = -1;
    p->episodes = s->c->confirm_episodes;
    p->on = s->c->confirm_top > 0 && s->c->confirm_episodes > 0;
    if (!p->on) return;
    const journal *j = &s->j;
    /* the nominal candidate is the reference of eta: the N record's gain when it completed (and
     * no [task] lqr_cost), else the initial policy's (the MAP LQR, evaluation 1) */
    int first = journal_find_eval(j, 1);
    if (isnan(s->c->lqr_cost) && j->nominal.present && j->nominal.status == JOURNAL_OK)
        add_candidate(s, p, 0, j->nominal.K, j->nominal.J);
    else if (first >= 0 && j->evals[first].status == JOURNAL_OK)
        add_candidate(s, p, 1, j->evals[first].K, j->evals[first].J);
    if (p->n) p->nominal = 0;
    /* then the cheapest distinct completed gains, by their one observed cost (ties: earliest) */
    for (int t = 0; t < s->c->confirm_top; ++t) {
        int best = -1;
        for (int i = 0; i < j->n_evals; ++i) {
            const journal_eval *e = &j->evals[i];
            if (e->status != JOURNAL_OK || !gain_sendable(s, e->K)) continue;
            int taken = 0;
            for (int k = 0; k < p->n && !taken; ++k) taken = same_gain(s, p->c[k].K, e->K);
            if (!taken && (best < 0 || e->J < j->evals[best].J)) best = i;
        }
        if (best < 0) break;
        add_candidate(s, p, j->evals[best].eval, j->evals[best].K, j->evals[best].J);
    }
    tally(s, p);
}

int confirm_next(const confirm_plan *p, const int *inflight) {
    if (!p->on) return -1;
    int pick = -1, pick_have = 0;
    for (int i = 0; i < p->n; ++i) {
        const confirm_cand *c = &p->c[i];
        int have = c->n + (inflight ? inflight[i] : 0);
        if (c->out || have >= p->episodes) continue;
        /* round robin: the candidate with the fewest episodes (a drift of the rig spreads over
         * all of them alike) */
        if (pick < 0 || have < pick_have) { pick = i; pick_have = have; }
    }
    return pick;
}

int confirm_index(const confirm_plan *p, uint32_t eval) {
    for (int i = 0; i < p->n; ++i)
        if (p->c[i].eval == eval) return i;
    return -1;
}

void confirm_result_of(const confirm_plan *p, confirm_result *r) {
    memset(r, 0, sizeof *r);
    r->best = -1;
    r->mean = r->sd = r->nominal = r->noise = NAN;
    double ss = 0;
    int dof = 0;
    for (int i = 0; i < p->n; ++i) {
        const confirm_cand *c = &p->c[i];
        if (c->out || c->n == 0) continue;
        if (r->best < 0 || c->mean < p->c[r->best].mean) r->best = i;
        if (c->n > 1) { ss += c->ss; dof += c->n - 1; }
    }
    if (r->best >= 0) {
        r->mean = p->c[r->best].mean;
        r->sd = p->c[r->best].sd;
        r->episodes = p->c[r->best].n;
    }
    if (p->nominal >= 0) r->nominal = p->c[p->nominal].mean; /* inf when it aborted */
    if (dof > 0) r->noise = sqrt(ss / dof);
}

int confirm_finish(sess *s, uint32_t eval, const journal_eval *e) {
    journal_confirm v;
    memset(&v, 0, sizeof v);
    v.eval = eval;
    v.seq = e->seq;
    v.status = e->status;
    snprintf(v.reason, sizeof v.reason, "%s", e->reason);
    v.J = e->J;
    v.steps = e->steps;
    v.rig = e->rig;
    char je[JOURNAL_ERR_MAX];
    if (journal_append_confirm(&s->j, &v, je, sizeof je)) return fail(s, "%s", je);
    if (crash_confirm(s, DAEMON_CRASH_CONFIRM_AFTER_RECORD)) return 1;
    if (!s->o->quiet) {
        static confirm_plan p;
        confirm_plan_of(s, &p);
        int total = 0;
        for (int i = 0; i < p.n; ++i) total += p.c[i].out ? p.c[i].n + 1 : p.episodes;
        char who[48];
        if (eval) snprintf(who, sizeof who, "evaluation %" PRIu32, eval);
        else snprintf(who, sizeof who, "the nominal gain");
        fprintf(s->out, "confirm %d/%d %s seq=%" PRIu32 " %s J=%.6g reason=%s%s\n", p.done, total,
                who, v.seq, journal_status_name(v.status), v.J, v.reason,
                v.status == JOURNAL_OK ? "" : ": this candidate is out");
        fflush(s->out);
    }
    return 0;
}

void confirm_print(sess *s) {
    static confirm_plan p;
    confirm_plan_of(s, &p);
    if (!p.on || s->o->quiet) return;
    for (int i = 0; i < p.n; ++i) {
        const confirm_cand *c = &p.c[i];
        char who[48];
        if (c->eval) snprintf(who, sizeof who, "evaluation %" PRIu32, c->eval);
        else snprintf(who, sizeof who, "the nominal gain");
        fprintf(s->out, "confirmed: %s%s (selection J=%.6g): mean J=%.6g sd=%.6g over %d "
                "episodes%s\n", who, i == p.nominal ? " (nominal)" : "", c->J_sel, c->mean, c->sd,
                c->n, c->out ? "; out: a confirmation episode did not complete" : "");
    }
}
