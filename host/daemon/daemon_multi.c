/* gaintuned with several rigs ([rig] rig_ids; daemon_internal.h), on one link or each on its
 * own ([rig] rig_links; daemon_links.h): every idle rig is given the next evaluation
 * (gt_tuner_ask_more: the BO fantasises the ones in flight), outcomes are told and journaled in
 * the order they arrive. A rig that stops answering, or whose link fails, is taken out (journal
 * R state=out) and its evaluation re-queued (Q, on disk before it is asked of another rig); it
 * rejoins when it is heard again (R state=in). Heartbeats, sequences, acks, reports and re-sends
 * work per rig as for one rig (one rig_peer each); resume replays the journal's asks and tells in
 * their order (daemon_resume.c's checks), re-queues every evaluation that was in flight and
 * keeps the rigs the journal left out without heartbeats until they are heard. Reports are
 * acknowledged per rig (heartbeat report_ack_seq). Once every evaluation is told, the
 * confirmation episodes of the best's candidates (daemon_confirm.c) go to the idle rigs the
 * same way (no intent: a confirmation episode lost with its rig is planned again from the
 * journal's V records, never re-queued). Signed sessions: [rig] key_dir gives every
 * rig its key, and every rig its own daemon_wire (session nonces, signing, verification,
 * rejected-input counters); one key_file for several rigs is refused. */
#include <inttypes.h>
#include <math.h>
#include <string.h>

#include "daemon_internal.h"
#include "daemon_links.h"

enum { R_DOWN = 0, R_IDLE, R_ACK, R_REPORT }; /* DOWN: never heard, or taken out */

typedef struct mrig {
    rig_peer p;                 /* its conversation: heartbeats (off while taken out: its
                                   watchdog goes SAFE), sequences, acks, reports, its wire */
    int state, joined;
    int sends;                  /* sends of the sequence in flight */
    int64_t deadline_ms;        /* when to act on silence */
    gt_tuner_query q;           /* its evaluation */
    journal_eval e;
    int li;                     /* its link (daemon_links.h) */
    int homing_failures;        /* consecutive homing failures */
    int conf;                   /* its episode is confirmation episode conf (1-based), or 0 */
    uint32_t conf_eval;         /* ... of this candidate's gain (0: the nominal gain) */
} mrig;

static struct {
    mrig r[GT_MAX_PENDING];
    int n;
    gt_tuner_query queue[GT_MAX_PENDING]; /* asked, to be (re-)sent to the next idle rig */
    int nq;
    int first_untold;           /* evaluation 1 is asked and not told: nothing else is asked */
    int stopping;               /* heartbeats off for good: every rig goes SAFE */
} M;

static int silent_ms(const sess *s) {
    int t = s->c->ack_timeout_ms * (s->c->retries + 1);
    return t > 1000 ? t : 1000;
}

/* ---- sending ----------------------------------------------------------------------------------- */

static int link_down(sess *s, int li, const char *why);

/* A peer's send failed (-1): the only link, or a link that still works, stops the session; one
 * of several links that failed takes its rigs out. 0 or -1. */
static int send_failed(sess *s, mrig *r) {
    link_t *lk = links_get(r->li);
    if (links_count() == 1 || !link_failed(lk)) return fail(s, "%s", r->p.err);
    links_mark_dead(r->li);
    return link_down(s, r->li, link_last_error(lk));
}

/* The peer's link is the current one of its index (a re-opened link changes). */
static int usable(mrig *r) {
    if (links_dead(r->li)) return 0; /* its rigs are out; the link is re-opened by timers() */
    r->p.lk = links_get(r->li);
    return 1;
}

static int heartbeat(sess *s, mrig *r) {
    if (!usable(r)) return 0;
    return peer_heartbeat(&r->p) ? send_failed(s, r) : 0;
}

/* The gains of r's evaluation (prepared by start()), sent again: the same sequence. */
static int send_gains_to(sess *s, mrig *r) {
    r->sends++;
    if (!usable(r)) return 0;
    return peer_resend(&r->p) ? send_failed(s, r) : 0;
}

/* ---- evaluations --------------------------------------------------------------------------- */

static void queue_front(gt_tuner_query *q) {
    memmove(&M.queue[1], &M.queue[0], sizeof M.queue[0] * (size_t)M.nq);
    M.queue[0] = *q;
    M.nq++;
}

/* The journal record of a query before its outcome, sent to rig (0: none). */
static void record_of(const sess *s, const gt_tuner_query *q, uint32_t rig, journal_eval *e) {
    eval_of_query(s, q, (uint32_t)q->index + 1, e);
    e->rig = rig;
}

/* One finished evaluation (run or rejected): journaled, told, reported. 0, 1 (crash point) or -1. */
static int finish(sess *s, const gt_tuner_query *q, journal_eval *e) {
    int rc = eval_finish(s, q, e);
    if (rc) return rc;
    if (q->index == 0) M.first_untold = 0;
    if (!s->o->quiet && e->rig) fprintf(s->out, "  (evaluation %u ran on rig %u)\n", e->eval, e->rig);
    fflush(s->out);
    for (int i = 0; i < M.n; ++i) {
        s->status_rig = M.r[i].p.id;
        report_status(s, ST_OPT);
    }
    s->status_rig = 0;
    return 0;
}

/* The next query for an idle rig: a re-queued one, else a new ask. 1 = got one, 0 = none now. */
static int next_query(sess *s, gt_tuner_query *q) {
    if (M.nq) {
        *q = M.queue[0];
        memmove(&M.queue[0], &M.queue[1], sizeof M.queue[0] * (size_t)--M.nq);
        return 1;
    }
    gt_tuner_info ti;
    gt_tuner_get_info(s->tu, &ti);
    if (M.first_untold || ti.evaluations + ti.pending >= s->c->evaluations) return 0;
    gt_status st = ti.evaluations + ti.pending == 0 ? gt_tuner_ask(s->tu, q) : gt_tuner_ask_more(s->tu, q);
    if (st != GT_OK) return fail(s, "optimiser: %s", gt_tuner_message(s->tu));
    if (q->index == 0) M.first_untold = 1;
    return 1;
}

static int start(sess *s, mrig *r, const gt_tuner_query *q) {
    int64_t seq = (int64_t)s->j.last_seq;
    for (int i = 0; i < M.n; ++i)
        if (M.r[i].p.rig_last_seq > seq) seq = M.r[i].p.rig_last_seq;
    if (++seq > UINT32_MAX) return fail(s, "sequence numbers exhausted");
    char je[JOURNAL_ERR_MAX];
    if (journal_append_intent_rig(&s->j, (uint32_t)q->index + 1, r->p.id, (uint32_t)seq, q->z, q->d, je, sizeof je))
        return fail(s, "%s", je);
    if (crash_here(s, DAEMON_CRASH_AFTER_INTENT, (uint32_t)q->index + 1)) return 1;
    r->q = *q;
    record_of(s, q, r->p.id, &r->e);
    peer_begin_seq(&r->p, seq);
    r->p.cost_budget = eval_cost_budget(s, (uint32_t)q->index + 1);
    peer_prepare_gains(&r->p, (int64_t)q->index + 1, s->c->nx, s->c->nu, q->K, s->c->x0,
                       s->c->horizon);
    r->sends = 0;
    r->state = R_ACK;
    r->deadline_ms = now_ms() + s->c->ack_timeout_ms;
    if (send_gains_to(s, r)) return -1;
    return crash_here(s, DAEMON_CRASH_AFTER_SEND, (uint32_t)q->index + 1) ? 1 : 0;
}

/* Confirmation episodes running on the rigs: per candidate of p (inflight), in all (returned). */
static int confirm_inflight(const confirm_plan *p, int *inflight) {
    int n = 0;
    memset(inflight, 0, sizeof(int) * CONFIRM_MAX_CANDIDATES);
    for (int i = 0; i < M.n; ++i) {
        if (!M.r[i].conf || M.r[i].state < R_ACK) continue;
        int k = confirm_index(p, M.r[i].conf_eval);
        if (k >= 0) inflight[k]++;
        n++;
    }
    return n;
}

/* A confirmation episode of the next candidate that needs one on idle rig r (every evaluation
 * told): a new sequence, no intent. 0 (started, or none needed: *none = 1), 1 (crash point), -1. */
static int start_confirm(sess *s, mrig *r, int *none) {
    static confirm_plan p;
    int inflight[CONFIRM_MAX_CANDIDATES];
    *none = 0;
    confirm_plan_of(s, &p);
    int running = confirm_inflight(&p, inflight);
    int k = confirm_next(&p, inflight);
    if (k < 0) { *none = 1; return 0; }
    int64_t seq = (int64_t)s->j.last_seq;
    for (int i = 0; i < M.n; ++i)
        if (M.r[i].p.rig_last_seq > seq) seq = M.r[i].p.rig_last_seq;
    for (int i = 0; i < M.n; ++i)
        if (M.r[i].state >= R_ACK && M.r[i].p.seq > seq) seq = M.r[i].p.seq;
    if (++seq > UINT32_MAX) return fail(s, "sequence numbers exhausted");
    r->conf = s->j.n_confirm + running + 1;
    r->conf_eval = p.c[k].eval;
    memset(&r->e, 0, sizeof r->e);
    r->e.nx = s->c->nx;
    r->e.nu = s->c->nu;
    r->e.J = NAN;
    r->e.steps = -1;
    r->e.rig = r->p.id;
    peer_begin_seq(&r->p, seq);
    peer_prepare_gains(&r->p, (int64_t)r->conf_eval, s->c->nx, s->c->nu, p.c[k].K, s->c->x0,
                       s->c->horizon);
    r->sends = 0;
    r->state = R_ACK;
    r->deadline_ms = now_ms() + s->c->ack_timeout_ms;
    if (send_gains_to(s, r)) return -1;
    s->confirm_ep = r->conf;
    int crash = crash_confirm(s, DAEMON_CRASH_CONFIRM_AFTER_SEND);
    s->confirm_ep = 0;
    return crash;
}

/* r's confirmation episode ended (outcome in r->e): its V record, the rig idle. 0, 1, -1. */
static int finish_confirm(sess *s, mrig *r) {
    s->confirm_ep = r->conf;
    r->conf = 0;
    r->state = R_IDLE;
    int rc = confirm_finish(s, r->conf_eval, &r->e);
    s->confirm_ep = 0;
    if (rc) return rc;
    if (!s->o->quiet) fprintf(s->out, "  (confirmation ran on rig %u)\n", r->p.id);
    fflush(s->out);
    return 0;
}

/* Every idle rig gets work. 0, 1 (crash point), or -1. */
static int dispatch(sess *s) {
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        while (r->state == R_IDLE) {
            if (s->j.n_evals >= s->c->evaluations) {
                int none, rc = start_confirm(s, r, &none);
                if (rc || none) return rc;
                continue;
            }
            gt_tuner_query q;
            int got = next_query(s, &q);
            if (got <= 0) return got;
            if (q.verdict != GT_TUNER_RUN) {  /* never sent: told now */
                journal_eval e;
                record_of(s, &q, 0, &e);
                int rc = finish(s, &q, &e);
                if (rc) return rc;
                continue;
            }
            int rc = start(s, r, &q);
            if (rc) return rc;
        }
    }
    return 0;
}

/* Q record, then the evaluation of r goes to the front of the queue. 0 or -1. */
static int requeue(sess *s, mrig *r, const char *reason) {
    char je[JOURNAL_ERR_MAX];
    if (journal_append_requeue(&s->j, (uint32_t)r->q.index + 1, r->p.id, reason, je, sizeof je))
        return fail(s, "%s", je);
    queue_front(&r->q);
    return 0;
}

/* A rig that stopped answering (`reason`: the journal's word for `why`): journaled out, its
 * evaluation journaled re-queued and given to the next idle rig; no more heartbeats for it, so
 * its watchdog puts it in SAFE. It rejoins when it is heard again. 0 or -1. */
static int take_out(sess *s, mrig *r, const char *why, const char *reason) {
    fprintf(s->diag, "rig %u: %s: taken out%s\n", r->p.id, why,
            r->state < R_ACK ? "" : r->conf ? "; its confirmation episode is run again"
                                            : "; its evaluation is re-queued");
    char je[JOURNAL_ERR_MAX];
    if (journal_append_rig(&s->j, r->p.id, 1, reason, je, sizeof je)) return fail(s, "%s", je);
    if (r->state >= R_ACK && r->conf) {
        fprintf(s->out, "rig %u out: its confirmation episode is run again (%s)\n", r->p.id, why);
        r->conf = 0;
    } else if (r->state >= R_ACK) {
        if (requeue(s, r, reason)) return -1;
        fprintf(s->out, "rig %u out: evaluation %d re-queued (%s)\n", r->p.id, r->q.index + 1, why);
    } else {
        fprintf(s->out, "rig %u out (%s)\n", r->p.id, why);
    }
    fflush(s->out);
    r->state = R_DOWN;
    r->p.heartbeats_on = 0;
    return 0;
}

/* ---- receiving ----------------------------------------------------------------------------- */

static mrig *rig_of(int32_t id) {
    for (int i = 0; i < M.n; ++i)
        if ((int32_t)M.r[i].p.id == id) return &M.r[i];
    return NULL;
}

static int on_status(sess *s, mrig *r) {
    if (!r->p.heartbeats_on && !M.stopping) { /* heard again after it was taken out: heartbeats resume */
        char je[JOURNAL_ERR_MAX];
        if (journal_append_rig(&s->j, r->p.id, 0, "heard", je, sizeof je)) return fail(s, "%s", je);
        fprintf(s->out, "rig %u answers again: heartbeats resume, it rejoins when IDLE\n", r->p.id);
        fflush(s->out);
        r->p.heartbeats_on = 1;
    }
    if (r->state == R_DOWN && r->p.mode == FWI_MODE_IDLE) {
        if (!r->joined && !s->o->quiet) fprintf(s->out, "rig %u is up\n", r->p.id);
        r->joined = 1;
        r->state = R_IDLE;
    }
    return 0;
}

static int on_ack(sess *s, mrig *r) {
    if (r->state != R_ACK) return 0; /* an ack of an episode already running, or of no request */
    const gtmsg_ack_t *a = &r->p.ack;
    if (a->accepted) {
        r->state = R_REPORT;
        r->sends = 0;
        r->deadline_ms = now_ms() + s->c->report_timeout_ms;
        return 0;
    }
    int why = a->reason;
    if (r->conf && peer_refusal_is_transient(why)) {
        fprintf(s->diag, "rig %u refused seq %" PRId64 " (%s): its confirmation episode is run "
                "again\n", r->p.id, r->p.seq, fwi_reason_str(why));
        r->conf = 0;
        r->state = R_DOWN; /* back when its status says IDLE */
        return 0;
    }
    if (r->conf) {
        peer_outcome_of_refusal(a, (uint32_t)r->p.seq, &r->e);
        return finish_confirm(s, r);
    }
    if (peer_refusal_is_transient(why)) {
        /* transient: the evaluation waits for the next idle rig, with a new sequence */
        fprintf(s->diag, "rig %u refused seq %" PRId64 " (%s): evaluation %d re-queued\n", r->p.id,
                r->p.seq, fwi_reason_str(why), r->q.index + 1);
        char reason[JOURNAL_REASON_MAX] = "refused-";
        peer_clean_reason(reason + 8, sizeof reason - 8, fwi_reason_str(why));
        if (requeue(s, r, reason)) return -1;
        r->state = R_DOWN; /* back when its status says IDLE */
        return 0;
    }
    peer_outcome_of_refusal(a, (uint32_t)r->p.seq, &r->e);
    r->state = R_IDLE;
    return finish(s, &r->q, &r->e);
}

static int on_report(sess *s, mrig *r) {
    if (r->state < R_ACK) return 0;
    if (!r->conf && crash_here(s, DAEMON_CRASH_AFTER_REPORT, (uint32_t)r->q.index + 1)) return 1;
    const gtmsg_report_t *rep = &r->p.report;
    char what[64];
    if (r->conf) snprintf(what, sizeof what, "confirmation %d (of evaluation %u's gain)", r->conf, r->conf_eval);
    else snprintf(what, sizeof what, "evaluation %d", r->q.index + 1);
    if (peer_report_is_device_fault(rep)) {
        peer_device_fault_error(s->err, sizeof s->err, r->p.id, rep, what, s->c->journal);
        return -1;
    }
    if (peer_report_is_homing_fault(rep)) {
        /* the rig's fault, not the gain's: re-queued (journaled), never told */
        if (++r->homing_failures > s->c->homing_retries) {
            peer_homing_stop_error(s->err, sizeof s->err, r->p.id, rep, r->homing_failures, what,
                                   s->c->journal);
            return -1;
        }
        char reason[JOURNAL_REASON_MAX];
        peer_reason_word(reason, sizeof reason, rep->abort_reason);
        if (r->conf) r->conf = 0; /* planned again from the journal */
        else if (requeue(s, r, reason)) return -1;
        fprintf(s->out, "rig %u: homing failed for seq %" PRId64 " (%s): %s never ran; re-queued "
                "(%d of %d)\n", r->p.id, r->p.seq, fwi_reason_str(rep->abort_reason), what,
                r->homing_failures, s->c->homing_retries);
        fflush(s->out);
        r->state = R_DOWN; /* back when its status says IDLE */
        return 0;
    }
    r->homing_failures = 0;
    peer_outcome_of_report(&r->p.report, &r->e);
    if (r->conf) return finish_confirm(s, r);
    r->state = R_IDLE;
    return finish(s, &r->q, &r->e);
}

/* One of several links failed: its rigs are taken out (journaled); timers() re-opens it. */
static int link_down(sess *s, int li, const char *why) {
    fprintf(s->diag, "link %s failed (%s): its rigs are taken out; re-opening it every second\n",
            link_url(links_get(li)), why);
    s->err[0] = 0;
    for (int i = 0; i < M.n; ++i)
        if (M.r[i].li == li && M.r[i].p.heartbeats_on && take_out(s, &M.r[i], "its link failed", "link-failed"))
            return -1;
    return 0;
}

static void reopen_links(sess *s) {
    static int64_t next_ms;
    int64_t t = now_ms();
    if (t < next_ms) return;
    next_ms = t + 1000;
    for (int i = 0; i < links_count(); ++i) {
        char e[DAEMON_ERR_MAX];
        if (!links_dead(i) || links_reopen(i, e, sizeof e)) continue;
        fprintf(s->diag, "link %s re-opened: its rigs rejoin when they are heard\n", link_url(links_get(i)));
    }
}

/* Re-sends on silence, take-outs, dead links re-opened. 0 or -1. */
static int timers(sess *s) {
    int64_t t = now_ms();
    reopen_links(s);
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        if (r->state != R_DOWN && r->p.have_status && t - r->p.last_heard_ms > silent_ms(s)) {
            if (take_out(s, r, "silent (no message within the silence limit)", "silent")) return -1;
            continue;
        }
        if (r->state < R_ACK || t < r->deadline_ms) continue;
        /* ACK: sends counts the first send too; REPORT: only the re-sends (reset on the ack) */
        if (r->sends > s->c->retries - (r->state == R_REPORT)) {
            int ack = r->state == R_ACK;
            if (take_out(s, r, ack ? "no ack after every re-send" : "no report after every re-send",
                         ack ? "no-ack" : "no-report"))
                return -1;
            continue;
        }
        fprintf(s->diag, "rig %u: no %s for seq %" PRId64 ": re-sending the same sequence\n", r->p.id,
                r->state == R_ACK ? "ack" : "report", r->p.seq);
        if (send_gains_to(s, r)) return -1;
        r->deadline_ms = t + (r->state == R_ACK ? s->c->ack_timeout_ms : s->c->report_timeout_ms);
    }
    return 0;
}

/* The rig id of a status, ack or report (-1 for anything else or undecodable). */
static int32_t rig_id_of(const link_msg *m) {
    union { gtmsg_rig_status_t st; gtmsg_ack_t a; gtmsg_report_t r; } u;
    if (m->type != FWI_MSG_RIG_STATUS && m->type != FWI_MSG_ACK && m->type != FWI_MSG_REPORT) return -1;
    if (fwi_msg_decode(m->type, m->payload, m->len, &u) != FWI_OK) return -1;
    switch (m->type) {
    case FWI_MSG_RIG_STATUS: return u.st.rig_id;
    case FWI_MSG_ACK: return u.a.rig_id;
    case FWI_MSG_REPORT: return u.r.rig_id;
    default: return -1;
    }
}

/* Heartbeats for every rig not taken out, then one receive. 0, 1 (crash point) or -1. */
static int pump(sess *s, int wait_ms) {
    int64_t t = now_ms();
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        if (!r->p.heartbeats_on || t < r->p.next_hb_ms) continue;
        r->p.next_hb_ms = t + DAEMON_HEARTBEAT_MS;
        if (heartbeat(s, r)) return -1;
    }
    int li = 0;
    int r = links_recv(&s->rig.msg, wait_ms, &li, s->err, sizeof s->err);
    if (r < 0) return -1;
    if (r == 2) return link_down(s, li, s->err);
    if (r == 0) return 0;
    const link_msg *m = &s->rig.msg;
    mrig *from = rig_of(rig_id_of(m));
    if (!from || from->li != li || !usable(from)) return 0; /* not ours, or one of our ids on another link */
    switch (peer_take(&from->p, m, now_ms())) {
    case PEER_TAKE_TWO_RIGS: return fail(s, "%s", from->p.err);
    case PEER_TAKE_FAILED: return send_failed(s, from);
    case PEER_TAKE_STATUS: return on_status(s, from);
    case PEER_TAKE_ACK: return M.stopping ? 0 : on_ack(s, from);       /* stopping: nothing is told any more, */
    case PEER_TAKE_REPORT: return M.stopping ? 0 : on_report(s, from); /* what is in flight is re-run on resume */
    default: return 0;
    }
}

/* Heartbeats off; waits (up to 1.5 s) for every heard rig to report SAFE. */
static void all_safe(sess *s) {
    M.stopping = 1;
    for (int i = 0; i < M.n; ++i) {
        M.r[i].p.heartbeats_on = 0;
        M.r[i].p.check_two_rigs = 0;
    }
    int64_t until = now_ms() + 1500;
    for (;;) {
        int left = 0;
        for (int i = 0; i < M.n; ++i) left += M.r[i].p.have_status && M.r[i].p.mode != FWI_MODE_SAFE;
        if (!left || now_ms() >= until || !links_count()) break;
        if (pump(s, 50) < 0) break;
    }
    for (int i = 0; i < M.n; ++i) {
        fprintf(s->diag, "rig %u: heartbeats stopped; SAFE mode %s\n", M.r[i].p.id,
                M.r[i].p.mode == FWI_MODE_SAFE ? "confirmed by its status" : "not confirmed");
        peer_status_summary(&M.r[i].p, s->diag);
        daemon_wire_summary(&M.r[i].p.w, s->diag);
    }
}

/* ---- the session ----------------------------------------------------------------------------- */

/* After replay: the journal's re-queues and rig records on stdout, and the rigs it left out stay
 * out (no heartbeats) until they are heard again. */
static void resume_rigs(sess *s) {
    const journal *j = &s->j;
    for (int i = 0; i < j->n_rig_events && !s->o->quiet; ++i) {
        const journal_rig_event *ev = &j->rig_events[i];
        if (ev->kind == JOURNAL_REQUEUE)
            fprintf(s->out, "journal: evaluation %u was re-queued off rig %u (%s) after %d "
                    "evaluations\n", ev->eval, ev->rig, ev->reason, ev->after_evals);
        else
            fprintf(s->out, "journal: rig %u %s (%s) after %d evaluations\n", ev->rig,
                    ev->kind == JOURNAL_RIG_OUT ? "taken out" : "back", ev->reason, ev->after_evals);
    }
    for (int i = 0; i < M.n; ++i) {
        int out = journal_rig_is_out(j, M.r[i].p.id);
        M.r[i].p.heartbeats_on = !out;
        if (out && !s->o->quiet)
            fprintf(s->out, "journal: rig %u is out: no heartbeats until it is heard again\n", M.r[i].p.id);
    }
    fflush(s->out);
}

/* The rigs of rig_ids, each with its wire: its key from [rig] key_dir, or none. 0 or -1. */
static int init_rigs(sess *s) {
    const config *c = s->c;
    if (c->key_len > 0 && !c->key_dir[0])
        return fail(s, "%s: [rig] key_file with several rig_ids: each rig has its own key; set "
                    "[rig] key_dir to a directory holding rig<ID>.key for every rig id instead",
                    c->path);
    M.n = c->n_rigs;
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        uint32_t id = c->rig_ids[i];
        char name[CONFIG_STR_MAX + 32], e[DAEMON_ERR_MAX];
        snprintf(name, sizeof name, "%s/rig%u.key", c->key_dir, id);
        size_t len = c->key_dir[0] ? c->rig_key_lens[i] : 0;
        if (peer_init(&r->p, c, id, c->rig_keys[i], len, name, s->diag, s->o->stop, e, sizeof e))
            return fail(s, "%s: %s", c->path, e);
        r->p.w.shared_link = 1;
        r->p.heartbeats_on = 1;
    }
    return 0;
}

/* Every evaluation told and every confirmation episode journaled. */
static int multi_done(const sess *s) {
    static confirm_plan p;
    if (s->j.n_evals < s->c->evaluations) return 0;
    confirm_plan_of(s, &p);
    return confirm_next(&p, NULL) < 0;
}

static daemon_result run_session(sess *s) {
    const config *c = s->c;
    memset(&M, 0, sizeof M);
    if (init_rigs(s)) return DAEMON_FAILED;
    if (resume_check_scale(s) || resume_journal(s) || excite_journal(s) || resume_note_scale(s))
        return DAEMON_FAILED;
    /* every evaluation in flight when the journal stopped is run again, in ask order */
    static gt_tuner_query pend[GT_MAX_PENDING];
    int np = gt_tuner_pending(s->tu, pend, GT_MAX_PENDING);
    for (int i = 0; i < np; ++i) M.queue[M.nq++] = pend[i];
    M.first_untold = np > 0 && pend[0].index == 0;
    if (np && !s->o->quiet) fprintf(s->out, "journal: %d evaluations in flight are re-queued\n", np);
    resume_rigs(s);
    fflush(s->out);
    if (multi_done(s)) return report_finish(s);
    int rig_link[GT_MAX_PENDING];
    if (links_open(c, rig_link, s->err, sizeof s->err)) return DAEMON_FAILED;
    for (int i = 0; i < M.n; ++i) {
        M.r[i].li = rig_link[i];
        M.r[i].p.lk = links_get(rig_link[i]);
    }
    int64_t t0 = now_ms();
    for (int i = 0; i < M.n; ++i) { s->status_rig = M.r[i].p.id; report_status(s, ST_OPT); }
    s->status_rig = 0;
    while (!multi_done(s)) {
        if (stop_requested(s)) { all_safe(s); return DAEMON_STOPPED; }
        int rc = dispatch(s);
        if (rc == 0) rc = pump(s, 20);
        if (rc == 0) rc = timers(s);
        if (rc > 0) return DAEMON_STOPPED; /* a test crash point: no cleanup */
        if (rc < 0) { all_safe(s); return DAEMON_FAILED; }
        int up = 0;
        for (int i = 0; i < M.n; ++i) up += M.r[i].state != R_DOWN;
        if (!up && now_ms() - t0 > c->report_timeout_ms) {
            int64_t last = 0;
            for (int i = 0; i < M.n; ++i) if (M.r[i].p.last_heard_ms > last) last = M.r[i].p.last_heard_ms;
            if (now_ms() - (last ? last : t0) > c->report_timeout_ms) {
                char hint[160] = "";
                for (int i = 0; i < M.n && !hint[0]; ++i) daemon_wire_hint(&M.r[i].p.w, hint, sizeof hint);
                char where[CONFIG_STR_MAX + 64];
                fail(s, "no rig of %d answers on %s (none heard within %d ms)%s", M.n,
                     links_describe(where, sizeof where), c->report_timeout_ms, hint);
                all_safe(s);
                return DAEMON_FAILED;
            }
        }
    }
    daemon_result res = report_finish(s);
    all_safe(s);
    return res;
}

daemon_result multi_session(sess *s) {
    daemon_result res = run_session(s);
    links_close();
    return res;
}
