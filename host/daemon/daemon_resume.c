/* gaintuned's resume: the journal opened (or created) and replayed through a fresh tuner — every
 * ask checked against the journaled z and verdict, every outcome told as live (eval_tell) and
 * checked against the journaled told cost — and the posterior scale checked and recorded
 * (daemon_internal.h). */
#include <math.h>
#include <string.h>
#include <unistd.h>

#include "daemon_internal.h"

/* Tells the tuner a journaled outcome on replay and checks it tells the journaled cost; an
 * outcome journaled without its told cost (the session stopped between the two) gets its T
 * record now. 0, or -1 with the message. */
static int tell_journaled(sess *s, const gt_tuner_query *q, const journal_eval *ev) {
    double told;
    gt_status r = eval_tell(s, q, ev, &told);
    if (r != GT_OK) {
        char when[CONFIG_STR_MAX + 48];
        snprintf(when, sizeof when, "%s: replaying evaluation %u: ", s->c->journal, ev->eval);
        return eval_tell_failed(s, q, ev, r, when);
    }
    if (isnan(ev->cost)) {
        char je[JOURNAL_ERR_MAX];
        if (journal_append_told(&s->j, ev->eval, told, je, sizeof je)) return fail(s, "%s", je);
    } else if (told != ev->cost) {
        return fail(s, "%s: evaluation %u: the tuner tells cost %.17g on replay, the journal "
                    "says %.17g: the journal was written by another pipeline", s->c->journal,
                    ev->eval, told, ev->cost);
    }
    if (ev->status != JOURNAL_OK) s->n_rejected++;
    return 0;
}

/* The verdict a journaled status implies (for the replay check). */
static int status_matches(gt_tuner_verdict v, journal_status st) {
    if (v == GT_TUNER_RUN) return st == JOURNAL_OK || st == JOURNAL_ABORTED || st == JOURNAL_REJECTED_RIG;
    if (v == GT_TUNER_REJECT_PRECHECK) return st == JOURNAL_REJECTED_PRECHECK;
    return st == JOURNAL_REJECTED_INVALID;
}

/* The journaled z of evaluation `eval` (its E record, or its open intent); NULL if none. */
static const double *journaled_z(const journal *j, uint32_t eval) {
    for (int i = 0; i < j->n_evals; ++i)
        if (j->evals[i].eval == eval) return j->evals[i].z;
    for (int i = 0; i < j->n_open; ++i)
        if (j->open[i].eval == eval) return j->open[i].z;
    return NULL;
}

/* Asks evaluation `asked + 1` on replay and checks it against the journal. */
static int replay_ask(sess *s, int asked) {
    gt_tuner_query q;
    gt_status r = asked == 0 ? gt_tuner_ask(s->tu, &q) : gt_tuner_ask_more(s->tu, &q);
    if (r != GT_OK)
        return fail(s, "%s: replaying the ask of evaluation %d: %s (%s)", s->c->journal, asked + 1,
                    gt_strerror(r), gt_tuner_message(s->tu));
    const double *z = journaled_z(&s->j, (uint32_t)asked + 1);
    if (q.index != asked || !z || memcmp(z, q.z, sizeof(double) * (size_t)q.d))
        return fail(s, "%s: evaluation %d does not match what the tuner asks on replay (z "
                    "differs): the journal was written by another pipeline; move it away to start "
                    "afresh", s->c->journal, asked + 1);
    return 0;
}

/* Several rigs: the journal's asks and tells in the order they happened (an evaluation is
 * asked after asked_after tells, its E record is its tell), through the same checks. */
static int replay_in_order(sess *s, int *journaled_events) {
    int asked = 0;
    static gt_tuner_query pend[GT_MAX_PENDING];
    for (int i = 0; i <= s->j.n_evals; ++i) {
        while (asked < s->j.n_asked && s->j.asked_after[asked + 1] <= i)
            if (replay_ask(s, asked++)) return -1;
        if (i == s->j.n_evals) break;
        const journal_eval *ev = &s->j.evals[i];
        int np = gt_tuner_pending(s->tu, pend, GT_MAX_PENDING), k = 0;
        while (k < np && pend[k].index + 1 != (int)ev->eval) ++k;
        if (k == np || !status_matches(pend[k].verdict, ev->status))
            return fail(s, "%s: evaluation %u does not match what the tuner asked on replay "
                        "(verdict differs, or it was never asked)", s->c->journal, ev->eval);
        if (tell_journaled(s, &pend[k], ev)) return -1;
        if (eval_journal_events(s, 1, journaled_events)) return -1;
    }
    if (s->j.n_evals) {
        s->last_cost = s->j.evals[s->j.n_evals - 1].cost;
        if (!s->o->quiet)
            fprintf(s->out, "journal: resumed %s: %d evaluations replayed in completion order\n",
                    s->c->journal, s->j.n_evals);
    }
    return 0;
}

int resume_check_scale(sess *s) {
    const config *c = s->c;
    char e[JOURNAL_ERR_MAX];
    /* unreadable journals are judged (and refused) by journal_open */
    if (access(c->journal, F_OK) != 0 || journal_read(&s->j, c->journal, e, sizeof e) ||
        !s->j.scale.present || s->j.scale.c == s->scale.c)
        return 0;
    const journal_scale *y = &s->j.scale;
    return fail(s, "%s: the journal was tuned with posterior scale c=%.17g (%s), this session's "
                "tuner has c=%.17g (%s) from %s: another search box; move the journal away to "
                "start a new session, or set [tuner] posterior_scale = %.17g to resume it",
                c->journal, y->c, journal_scale_source_name(y->source), s->scale.c,
                journal_scale_source_name(s->scale.source), c->sysid_log, y->c);
}

int resume_note_scale(sess *s) {
    if (s->j.scale.present) return 0; /* resume_check_scale compared it */
    char e[JOURNAL_ERR_MAX];
    if (journal_append_scale(&s->j, &s->scale, e, sizeof e)) return fail(s, "%s", e);
    return 0;
}

int resume_journal(sess *s) {
    journal_header h;
    memset(&h, 0, sizeof h);
    h.fingerprint = s->fingerprint;
    h.nx = s->c->nx;
    h.nu = s->c->nu;
    gt_tuner_info ti;
    gt_tuner_get_info(s->tu, &ti);
    h.dim = ti.d;
    snprintf(h.method, sizeof h.method, "%s", gt_tuner_method_name(s->c->tuner.method));
    char e[JOURNAL_ERR_MAX];
    if (journal_open(&s->j, s->c->journal, &h, e, sizeof e)) return fail(s, "%s", e);
    if (s->j.dropped_bytes && !s->o->quiet)
        fprintf(s->diag, "journal: dropped a torn last record (%ld bytes) left by a crash\n",
                s->j.dropped_bytes);
    int journaled_events = 0, has_init = 0;
    for (int i = 0; i < s->j.n_domain; ++i) {
        if (!strcmp(s->j.domain[i].kind, "init")) has_init = 1;
        else journaled_events++;
    }
    if (!has_init) {
        journal_domain d;
        memset(&d, 0, sizeof d);
        snprintf(d.kind, sizeof d.kind, "init");
        d.dim = h.dim;
        gt_tuner_box(s->tu, d.lo, d.hi);
        if (journal_append_domain(&s->j, &d, e, sizeof e)) return fail(s, "%s", e);
    }
    if (s->c->n_rigs > 1) return replay_in_order(s, &journaled_events);
    for (int i = 0; i < s->j.n_evals; ++i) {
        const journal_eval *ev = &s->j.evals[i];
        gt_tuner_query *q = &s->q;
        gt_status r = gt_tuner_ask(s->tu, q);
        if (r != GT_OK)
            return fail(s, "%s: replaying evaluation %u: %s (%s)", s->c->journal, ev->eval,
                        gt_strerror(r), gt_tuner_message(s->tu));
        if (ev->dim != q->d || memcmp(ev->z, q->z, sizeof(double) * (size_t)q->d) ||
            !status_matches(q->verdict, ev->status))
            return fail(s, "%s: evaluation %u does not match what the tuner asks on replay (z or "
                        "verdict %s differs): the journal was written by another pipeline; move "
                        "it away to start afresh", s->c->journal, ev->eval,
                        gt_tuner_verdict_name(q->verdict));
        if (tell_journaled(s, q, ev)) return -1;
        if (eval_journal_events(s, 1, &journaled_events)) return -1;
    }
    if (s->j.n_evals) {
        s->last_cost = s->j.evals[s->j.n_evals - 1].cost;
        if (!s->o->quiet)
            fprintf(s->out, "journal: resumed %s: %d evaluations replayed%s\n", s->c->journal,
                    s->j.n_evals, s->j.pending ? ", one episode in flight is re-requested with a "
                                                 "new sequence" : "");
    }
    return 0;
}
