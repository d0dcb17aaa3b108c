/* The journal's V record (journal.h): one confirmation episode of a candidate best gain.
 *   GTJ1 V eval=<candidate> seq=<n> status=ok|aborted|rejected-rig reason=<word> J=<%.17g>
 *          steps=<n> [rig=<id>] *CRC
 * The candidate is an evaluation of status ok, or 0 for the N record's gain. A sequence is one
 * episode: a second V record with it is refused (an episode is never counted twice). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "journal_internal.h"

/* NULL when v may be journaled after j's records. */
static const char *confirm_error(const journal *j, const journal_confirm *v) {
    if (j->n_confirm >= JOURNAL_MAX_CONFIRM) return "is one confirmation episode too many";
    if (v->status != JOURNAL_OK && v->status != JOURNAL_ABORTED && v->status != JOURNAL_REJECTED_RIG)
        return "has a status a confirmation episode cannot have";
    if (v->seq == 0) return "has no sequence";
    if (v->eval == 0) {
        if (!j->nominal.present || j->nominal.status != JOURNAL_OK)
            return "confirms the nominal gain, which has no completed N record";
    } else {
        int at = journal_find_eval(j, v->eval);
        if (at < 0 || j->evals[at].status != JOURNAL_OK)
            return "confirms an evaluation that has no E record of status ok";
    }
    for (int i = 0; i < j->n_confirm; ++i)
        if (j->confirm[i].seq == v->seq) return "repeats the sequence of another confirmation episode";
    return NULL;
}

static void note_confirm(journal *j, const journal_confirm *v) {
    j->confirm[j->n_confirm++] = *v;
    j->ended = 0; /* a confirmation after an X record (resumed into it): the next X ends it */
    if (v->seq > j->last_seq) j->last_seq = v->seq;
}

int journal_append_confirm(journal *j, const journal_confirm *v, char *err, size_t errcap) {
    static lbuf b;
    const char *why = confirm_error(j, v);
    if (!why && !jn_reason_ok(v->reason)) why = "has a reason with blanks";
    if (why) {
        jn_seterr(err, errcap, "%s: confirmation episode seq %" PRIu32 " of evaluation %" PRIu32
                  " %s", j->path, v->seq, v->eval, why);
        return -1;
    }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "V eval=%" PRIu32 " seq=%" PRIu32 " status=%s reason=%s J=%.17g steps=%d",
           v->eval, v->seq, journal_status_name(v->status), v->reason, v->J, v->steps);
    if (v->rig) jn_put(&b, " rig=%" PRIu32, v->rig);
    if (jn_emit(j, &b, err, errcap)) return -1;
    note_confirm(j, v);
    return 0;
}

int journal_parse_confirm(reader *r, const char *body, long off) {
    journal *j = r->j;
    journal_confirm v;
    memset(&v, 0, sizeof v);
    uint64_t ev, seq, rig = 0;
    char st[32], num[64], steps[32];
    if (jn_get_u(body, "eval", &ev) || jn_get_u(body, "seq", &seq) || ev > UINT32_MAX ||
        seq > UINT32_MAX || jn_get_str(body, "status", st, sizeof st) ||
        jn_get_str(body, "reason", v.reason, sizeof v.reason) ||
        jn_get_str(body, "J", num, sizeof num) || jn_get_str(body, "steps", steps, sizeof steps))
        return MALFORMED;
    if (strstr(body, " rig=") && (jn_get_u(body, "rig", &rig) || rig > UINT32_MAX)) return MALFORMED;
    char *end;
    v.J = strtod(num, &end);
    if (*end) return MALFORMED;
    long n = strtol(steps, &end, 10);
    if (*end || n < -1 || n > INT32_MAX) return MALFORMED;
    int s = jn_status_of(st);
    if (s < 0) return MALFORMED;
    v.eval = (uint32_t)ev;
    v.seq = (uint32_t)seq;
    v.status = (journal_status)s;
    v.steps = (int)n;
    v.rig = (uint32_t)rig;
    const char *why = confirm_error(j, &v);
    if (why) {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: confirmation episode seq %" PRIu64 " of "
                  "evaluation %" PRIu64 " %s", r->path, off, seq, ev, why);
        return -1;
    }
    note_confirm(j, &v);
    return 0;
}
