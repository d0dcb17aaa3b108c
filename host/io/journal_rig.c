/* The journal's records of several rigs (journal.h): Q, an evaluation in flight taken off a rig
 * before it is asked of another, and R, a rig taken out or heard again.
 *   GTJ1 Q eval=<k> seq=<its intent's seq> from_rig=<id> reason=<why> *CRC
 *   GTJ1 R rig=<id> state=out|in reason=<why> *CRC
 * Both are checked against the state the records before them leave (an open evaluation on that
 * rig; a rig out before it comes back), written and read back by the same rules. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "journal_internal.h"

static journal_open_eval *open_of(journal *j, uint32_t eval) {
    for (int i = 0; i < j->n_open; ++i)
        if (j->open[i].eval == eval) return &j->open[i];
    return NULL;
}

static int out_index(const journal *j, uint32_t rig) {
    for (int i = 0; i < j->n_out; ++i)
        if (j->out[i] == rig) return i;
    return -1;
}

int journal_rig_is_out(const journal *j, uint32_t rig) { return out_index(j, rig) >= 0; }

/* NULL when the Q record may follow; else what is wrong with it. */
static const char *requeue_error(journal *j, uint32_t eval, uint32_t from_rig) {
    const journal_open_eval *o = open_of(j, eval);
    if (!o) return "is not in flight (no intent without its evaluation record)";
    if (o->queued) return "is re-queued twice without an intent between";
    if (o->rig != from_rig) return "was last sent to another rig";
    return NULL;
}

static const char *rig_error(const journal *j, uint32_t rig, int out) {
    if (rig == 0) return "has rig id 0";
    int k = out_index(j, rig);
    if (out && k >= 0) return "takes out a rig that is out";
    if (out && j->n_out >= GT_MAX_PENDING) return "takes out more than GT_MAX_PENDING rigs";
    if (!out && k < 0) return "brings back a rig that is not out";
    return NULL;
}

static void note_event(journal *j, journal_rig_kind kind, uint32_t rig, uint32_t eval,
                       uint32_t seq, const char *reason) {
    j->rig_events_total++;
    if (kind == JOURNAL_REQUEUE) {
        open_of(j, eval)->queued = 1;
    } else if (kind == JOURNAL_RIG_OUT) {
        j->out[j->n_out++] = rig;
    } else {
        int k = out_index(j, rig);
        j->out[k] = j->out[--j->n_out];
    }
    if (j->n_rig_events >= JOURNAL_MAX_RIG_EVENTS) return;
    journal_rig_event *ev = &j->rig_events[j->n_rig_events++];
    memset(ev, 0, sizeof *ev);
    ev->kind = kind;
    ev->rig = rig;
    ev->eval = eval;
    ev->seq = seq;
    ev->after_evals = j->n_evals;
    snprintf(ev->reason, sizeof ev->reason, "%s", reason);
}

static int reason_fits(const char *reason) {
    return jn_reason_ok(reason) && strlen(reason) < JOURNAL_REASON_MAX;
}

int journal_append_requeue(journal *j, uint32_t eval, uint32_t from_rig, const char *reason,
                           char *err, size_t errcap) {
    static lbuf b;
    const char *why = requeue_error(j, eval, from_rig);
    if (why) {
        jn_seterr(err, errcap, "%s: re-queue of evaluation %u from rig %u: it %s", j->path, eval,
                  from_rig, why);
        return -1;
    }
    if (!reason_fits(reason)) { jn_seterr(err, errcap, "%s: bad re-queue reason", j->path); return -1; }
    uint32_t seq = open_of(j, eval)->seq;
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "Q eval=%" PRIu32 " seq=%" PRIu32 " from_rig=%" PRIu32 " reason=%s", eval,
           seq, from_rig, reason);
    if (jn_emit(j, &b, err, errcap)) return -1;
    note_event(j, JOURNAL_REQUEUE, from_rig, eval, seq, reason);
    return 0;
}

int journal_append_rig(journal *j, uint32_t rig, int out, const char *reason, char *err,
                       size_t errcap) {
    static lbuf b;
    const char *why = rig_error(j, rig, out);
    if (why) { jn_seterr(err, errcap, "%s: rig record for rig %u: it %s", j->path, rig, why); return -1; }
    if (!reason_fits(reason)) { jn_seterr(err, errcap, "%s: bad rig record reason", j->path); return -1; }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "R rig=%" PRIu32 " state=%s reason=%s", rig, out ? "out" : "in", reason);
    if (jn_emit(j, &b, err, errcap)) return -1;
    note_event(j, out ? JOURNAL_RIG_OUT : JOURNAL_RIG_IN, rig, 0, 0, reason);
    return 0;
}

int journal_parse_rig_record(reader *r, char t, const char *body, long off) {
    journal *j = r->j;
    char reason[JOURNAL_REASON_MAX], state[8];
    uint64_t ev = 0, seq = 0, rig = 0;
    if (jn_get_str(body, "reason", reason, sizeof reason)) return MALFORMED;
    if (t == 'Q') {
        if (jn_get_u(body, "eval", &ev) || jn_get_u(body, "seq", &seq) ||
            jn_get_u(body, "from_rig", &rig) || ev > UINT32_MAX || seq > UINT32_MAX || rig > UINT32_MAX)
            return MALFORMED;
        const char *why = requeue_error(j, (uint32_t)ev, (uint32_t)rig);
        if (!why && open_of(j, (uint32_t)ev)->seq != seq) why = "names another sequence than its intent";
        if (why) {
            jn_seterr(r->err, r->errcap, "%s: byte %ld: re-queue of evaluation %" PRIu64 " from "
                      "rig %" PRIu64 ": it %s", r->path, off, ev, rig, why);
            return -1;
        }
        note_event(j, JOURNAL_REQUEUE, (uint32_t)rig, (uint32_t)ev, (uint32_t)seq, reason);
        return 0;
    }
    if (jn_get_u(body, "rig", &rig) || rig > UINT32_MAX || jn_get_str(body, "state", state, sizeof state) ||
        (strcmp(state, "out") && strcmp(state, "in")))
        return MALFORMED;
    int out = !strcmp(state, "out");
    const char *why = rig_error(j, (uint32_t)rig, out);
    if (why) {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: rig record for rig %" PRIu64 ": it %s",
                  r->path, off, rig, why);
        return -1;
    }
    note_event(j, out ? JOURNAL_RIG_OUT : JOURNAL_RIG_IN, (uint32_t)rig, 0, 0, reason);
    return 0;
}
