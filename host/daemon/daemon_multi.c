/* gaintuned with several rigs ([rig] rig_ids; daemon_internal.h), on one link or each on its
 * own ([rig] rig_links; daemon_links.h): every idle rig is given the next evaluation
 * (gt_tuner_ask_more: the BO fantasises the ones in flight), outcomes are told and journaled in
 * the order they arrive. A rig that stops answering, or whose link fails, is taken out (journal
 * R state=out) and its evaluation re-queued (Q, on disk before it is asked of another rig); it
 * rejoins when it is heard again (R state=in). Heartbeats, sequences, acks, reports and re-sends
 * work per rig as for one rig (daemon_rig.c); resume replays the journal's asks and tells in
 * their order (daemon_replay.c's checks), re-queues every evaluation that was in flight and
 * keeps the rigs the journal left out without heartbeats until they are heard. Reports are
 * acknowledged per rig (heartbeat report_ack_seq). Signed sessions: [rig] key_dir gives every
 * rig its key, and every rig its own daemon_wire (session nonces, signing, verification,
 * rejected-input counters); one key_file for several rigs is refused. */
#include <inttypes.h>
#include <math.h>
#include <string.h>

#include "daemon_internal.h"
#include "daemon_links.h"

enum { R_DOWN = 0, R_IDLE, R_ACK, R_REPORT }; /* DOWN: never heard, or taken out */

typedef struct mrig {
    uint32_t id;
    int state, out, heard, joined; /* out: taken out (no heartbeats: its watchdog goes SAFE) */
    int64_t last_heard_ms, hb_seq, rig_last_seq, status_seq, last_regress_ms;
    int regressions, mode, sends;
    int64_t seq, deadline_ms;   /* the sequence in flight and when to act on silence */
    gt_tuner_query q;           /* its evaluation */
    journal_eval e;
    int64_t done_seq;           /* its last answered sequence and that report's cost */
    double done_cost;
    int have_ack, ack_accepted; /* the ack of the sequence in flight (a different one: two rigs) */
    int64_t ack_tick;
    int64_t report_ack_seq;     /* highest report seq heard from it: the rig stops repeating it */
    daemon_wire w;              /* its signed session (with a key) and rejected-input counters */
    int li;                     /* its link (daemon_links.h) */
} mrig;

static struct {
    mrig r[GT_MAX_PENDING];
    int n;
    gt_tuner_query queue[GT_MAX_PENDING]; /* asked, to be (re-)sent to the next idle rig */
    int nq;
    int64_t next_hb_ms;
    int first_untold;           /* evaluation 1 is asked and not told: nothing else is asked */
    int stopping;               /* heartbeats off for good: every rig goes SAFE */
} M;

static int silent_ms(const sess *s) {
    int t = s->c->ack_timeout_ms * (s->c->retries + 1);
    return t > 1000 ? t : 1000;
}

/* ---- wire ------------------------------------------------------------------------------------ */

static int link_down(sess *s, int li, const char *why);

static int send_to(sess *s, mrig *r, int type, const void *m) {
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, m, buf, sizeof buf);
    if (n < 0) return fail(s, "encode %s: %s", fwi_type_name(type), fwi_strerror(n));
    if (daemon_wire_outgoing(&r->w, type, buf, (size_t)n, now_ms())) return 0; /* held: no session yet */
    link_t *lk = links_get(r->li);
    if (links_dead(r->li)) return 0; /* its rigs are out; the link is re-opened by timers() */
    if (link_send(lk, type, buf, (size_t)n) != GT_OK) {
        if (links_count() == 1 || !link_failed(lk)) return fail(s, "%s", link_last_error(lk));
        links_mark_dead(r->li);
        return link_down(s, r->li, link_last_error(lk));
    }
    return 0;
}

static int heartbeat(sess *s, mrig *r) {
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = (int32_t)r->id;
    hb.seq = ++r->hb_seq;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    hb.host_time_us = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    hb.report_ack_seq = r->report_ack_seq;
    return send_to(s, r, FWI_MSG_HOST_HEARTBEAT, &hb);
}

static int send_gains_to(sess *s, mrig *r) {
    const config *c = s->c;
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = (int32_t)r->id;
    g.seq = r->seq;
    g.episode_id = (int64_t)r->q.index + 1;
    g.n_x = c->nx;
    g.n_u = c->nu;
    for (int i = 0; i < c->nu; ++i)
        for (int k = 0; k < c->nx; ++k) g.K[i][k] = r->q.K[i * c->nx + k];
    for (int k = 0; k < c->nx; ++k) g.x0[k] = c->x0[k];
    g.horizon = c->horizon;
    r->sends++;
    return send_to(s, r, FWI_MSG_GAINS, &g);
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

/* Tell, journal, report: one finished evaluation (run or rejected). 0, 1 (crash point) or -1. */
static int finish(sess *s, const gt_tuner_query *q, journal_eval *e) {
    gt_status st = replay_tell(s, q, e, &e->cost);
    if (st == GT_E_DATA && q->index == 0)
        return fail(s, "the initial policy (MAP LQR) was %s (%s), so the default penalty (its "
                    "cost) is undefined: set [tuner] penalty, or record more system-ID data",
                    journal_status_name(e->status), e->reason);
    if (st != GT_OK)
        return fail(s, "optimiser refused evaluation %d: %s (%s)", q->index + 1, gt_strerror(st),
                    gt_tuner_message(s->tu));
    if (e->status != JOURNAL_OK) s->n_rejected++;
    char je[JOURNAL_ERR_MAX];
    if (journal_append_eval(&s->j, e, je, sizeof je)) return fail(s, "%s", je);
    if (crash_here(s, DAEMON_CRASH_AFTER_EVAL, e->eval)) return 1;
    if (q->index == 0) M.first_untold = 0;
    int none = 0;
    if (replay_journal_events(s, 0, &none)) return -1;
    s->last_cost = e->cost;
    report_progress(s, e);
    if (!s->o->quiet && e->rig) fprintf(s->out, "  (evaluation %u ran on rig %u)\n", e->eval, e->rig);
    fflush(s->out);
    for (int i = 0; i < M.n; ++i) {
        s->status_rig = M.r[i].id;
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
        if (M.r[i].rig_last_seq > seq) seq = M.r[i].rig_last_seq;
    if (++seq > UINT32_MAX) return fail(s, "sequence numbers exhausted");
    char je[JOURNAL_ERR_MAX];
    if (journal_append_intent_rig(&s->j, (uint32_t)q->index + 1, r->id, (uint32_t)seq, q->z, q->d, je, sizeof je))
        return fail(s, "%s", je);
    if (crash_here(s, DAEMON_CRASH_AFTER_INTENT, (uint32_t)q->index + 1)) return 1;
    r->q = *q;
    record_of(s, q, r->id, &r->e);
    r->seq = seq;
    r->sends = 0;
    r->have_ack = 0;
    r->state = R_ACK;
    r->deadline_ms = now_ms() + s->c->ack_timeout_ms;
    if (send_gains_to(s, r)) return -1;
    return crash_here(s, DAEMON_CRASH_AFTER_SEND, (uint32_t)q->index + 1) ? 1 : 0;
}

/* Every idle rig gets work. 0, 1 (crash point), or -1. */
static int dispatch(sess *s) {
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        while (r->state == R_IDLE) {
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
    if (journal_append_requeue(&s->j, (uint32_t)r->q.index + 1, r->id, reason, je, sizeof je))
        return fail(s, "%s", je);
    queue_front(&r->q);
    return 0;
}

/* A rig that stopped answering (`reason`: the journal's word for `why`): journaled out, its
 * evaluation journaled re-queued and given to the next idle rig; no more heartbeats for it, so
 * its watchdog puts it in SAFE. It rejoins when it is heard again. 0 or -1. */
static int take_out(sess *s, mrig *r, const char *why, const char *reason) {
    fprintf(s->diag, "rig %u: %s: taken out%s\n", r->id, why,
            r->state >= R_ACK ? "; its evaluation is re-queued" : "");
    char je[JOURNAL_ERR_MAX];
    if (journal_append_rig(&s->j, r->id, 1, reason, je, sizeof je)) return fail(s, "%s", je);
    if (r->state >= R_ACK) {
        if (requeue(s, r, reason)) return -1;
        fprintf(s->out, "rig %u out: evaluation %d re-queued (%s)\n", r->id, r->q.index + 1, why);
    } else {
        fprintf(s->out, "rig %u out (%s)\n", r->id, why);
    }
    fflush(s->out);
    r->state = R_DOWN;
    r->out = 1;
    return 0;
}

/* ---- receiving ----------------------------------------------------------------------------- */

static mrig *rig_of(int32_t id) {
    for (int i = 0; i < M.n; ++i)
        if ((int32_t)M.r[i].id == id) return &M.r[i];
    return NULL;
}

static int two_rigs(sess *s, const mrig *r, const char *what) {
    return fail(s, "two rigs answer as rig %u on %s (%s): rig ids must be unique on a link; "
                "refusing to go on", r->id, link_url(links_get(r->li)), what);
}

static int on_status(sess *s) {
    gtmsg_rig_status_t st;
    if (fwi_msg_decode(FWI_MSG_RIG_STATUS, s->msg.payload, s->msg.len, &st) != FWI_OK) return 0;
    mrig *r = rig_of(st.rig_id);
    if (!r) return 0;
    int64_t t = now_ms();
    if (r->heard && st.seq < r->status_seq && !M.stopping) { /* one reboot goes back once; two rigs again and again */
        if (t - r->last_regress_ms < 5000 && ++r->regressions >= 2)
            return two_rigs(s, r, "their status counters interleave");
        if (t - r->last_regress_ms >= 5000) r->regressions = 1;
        r->last_regress_ms = t;
    }
    r->status_seq = st.seq;
    r->mode = st.mode;
    if (st.last_seq > r->rig_last_seq) r->rig_last_seq = st.last_seq;
    if (r->out && !M.stopping) { /* heard again after it was taken out: heartbeats resume */
        char je[JOURNAL_ERR_MAX];
        if (journal_append_rig(&s->j, r->id, 0, "heard", je, sizeof je)) return fail(s, "%s", je);
        fprintf(s->out, "rig %u answers again: heartbeats resume, it rejoins when IDLE\n", r->id);
        fflush(s->out);
        r->out = 0;
    }
    if (r->state == R_DOWN && st.mode == FWI_MODE_IDLE) {
        if (!r->joined && !s->o->quiet) fprintf(s->out, "rig %u is up\n", r->id);
        r->joined = 1;
        r->state = R_IDLE;
    }
    r->heard = 1;
    r->last_heard_ms = t;
    return 0;
}

static int on_ack(sess *s) {
    gtmsg_ack_t a;
    if (fwi_msg_decode(FWI_MSG_ACK, s->msg.payload, s->msg.len, &a) != FWI_OK) return 0;
    mrig *r = rig_of(a.rig_id);
    if (!r) return 0;
    r->last_heard_ms = now_ms();
    if (a.seq > r->rig_last_seq) r->rig_last_seq = a.seq;
    if (r->state < R_ACK || a.seq != r->seq) return 0;
    if (r->have_ack && (a.tick != r->ack_tick || a.accepted != r->ack_accepted))
        return two_rigs(s, r, "two different acks for one sequence");
    r->have_ack = 1;
    r->ack_tick = a.tick;
    r->ack_accepted = a.accepted;
    if (r->state != R_ACK) return 0; /* a re-sent ack of an episode already running */
    if (a.accepted) {
        r->state = R_REPORT;
        r->sends = 0;
        r->deadline_ms = now_ms() + s->c->report_timeout_ms;
        return 0;
    }
    int why = a.reason;
    if (why == FWI_REASON_BUSY || why == FWI_REASON_NO_HEARTBEAT || why == FWI_REASON_STALE_SEQ) {
        /* transient: the evaluation waits for the next idle rig, with a new sequence */
        fprintf(s->diag, "rig %u refused seq %" PRId64 " (%s): evaluation %d re-queued\n", r->id,
                r->seq, fwi_reason_str(why), r->q.index + 1);
        char reason[JOURNAL_REASON_MAX] = "refused-";
        clean_reason(reason + 8, sizeof reason - 8, fwi_reason_str(why));
        if (requeue(s, r, reason)) return -1;
        r->state = R_DOWN; /* back when its status says IDLE */
        return 0;
    }
    r->e.seq = (uint32_t)r->seq;
    r->e.status = JOURNAL_REJECTED_RIG;
    clean_reason(r->e.reason, sizeof r->e.reason, fwi_reason_str(why));
    r->state = R_IDLE;
    return finish(s, &r->q, &r->e);
}

static int on_report(sess *s) {
    gtmsg_report_t rep;
    if (fwi_msg_decode(FWI_MSG_REPORT, s->msg.payload, s->msg.len, &rep) != FWI_OK) return 0;
    mrig *r = rig_of(rep.rig_id);
    if (!r) return 0;
    r->last_heard_ms = now_ms();
    if (rep.seq > r->report_ack_seq) r->report_ack_seq = rep.seq;
    if (rep.seq == r->done_seq && r->done_seq && rep.cost != r->done_cost)
        return two_rigs(s, r, "two different reports for one sequence");
    if (r->state < R_ACK || rep.seq != r->seq) return 0;
    if (crash_here(s, DAEMON_CRASH_AFTER_REPORT, (uint32_t)r->q.index + 1)) return 1;
    r->e.seq = (uint32_t)r->seq;
    r->e.J = rep.cost;
    if (rep.abort_reason == FWI_REASON_NONE && isfinite(rep.cost) && rep.cost > 0) {
        r->e.status = JOURNAL_OK;
        snprintf(r->e.reason, sizeof r->e.reason, "none");
    } else {
        r->e.status = JOURNAL_ABORTED;
        clean_reason(r->e.reason, sizeof r->e.reason, rep.abort_reason == FWI_REASON_NONE
                     ? "cost-not-positive-finite" : fwi_reason_str(rep.abort_reason));
    }
    daemon_wire_report_first(&r->w, &rep);
    r->done_seq = r->seq;
    r->done_cost = rep.cost;
    r->state = R_IDLE;
    return finish(s, &r->q, &r->e);
}

/* One of several links failed: its rigs are taken out (journaled); timers() re-opens it. */
static int link_down(sess *s, int li, const char *why) {
    fprintf(s->diag, "link %s failed (%s): its rigs are taken out; re-opening it every second\n",
            link_url(links_get(li)), why);
    s->err[0] = 0;
    for (int i = 0; i < M.n; ++i)
        if (M.r[i].li == li && !M.r[i].out && take_out(s, &M.r[i], "its link failed", "link-failed"))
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
        if (i == 0) s->lk = links_get(0);
    }
}

/* Re-sends on silence, take-outs, dead links re-opened. 0 or -1. */
static int timers(sess *s) {
    int64_t t = now_ms();
    reopen_links(s);
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        if (r->state != R_DOWN && r->heard && t - r->last_heard_ms > silent_ms(s)) {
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
        fprintf(s->diag, "rig %u: no %s for seq %" PRId64 ": re-sending the same sequence\n", r->id,
                r->state == R_ACK ? "ack" : "report", r->seq);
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
    if (t >= M.next_hb_ms) {
        for (int i = 0; i < M.n; ++i)
            if (!M.r[i].out && heartbeat(s, &M.r[i])) return -1;
        M.next_hb_ms = t + DAEMON_HEARTBEAT_MS;
    }
    int li = 0;
    int r = links_recv(&s->msg, wait_ms, &li, s->err, sizeof s->err);
    if (r < 0) return -1;
    if (r == 2) return link_down(s, li, s->err);
    if (r == 0) return 0;
    mrig *from = rig_of(rig_id_of(&s->msg));
    if (!from || from->li != li) return 0; /* not ours, or one of our ids on another link */
    int take = daemon_wire_incoming(&from->w, s->msg.type, s->msg.payload, s->msg.len, now_ms());
    if (from->w.heartbeat_now) { /* its signed session was just established: confirm it */
        from->w.heartbeat_now = 0;
        if (!from->out && heartbeat(s, from)) return -1;
    }
    if (!take) return 0; /* unsigned, forged, replayed, another session's, the hello answer */
    switch (s->msg.type) {
    case FWI_MSG_RIG_STATUS: return on_status(s);
    case FWI_MSG_ACK: return M.stopping ? 0 : on_ack(s);     /* stopping: nothing is told any more, */
    case FWI_MSG_REPORT: return M.stopping ? 0 : on_report(s); /* what is in flight is re-run on resume */
    default: return 0;
    }
}

/* Heartbeats off; waits (up to 1.5 s) for every heard rig to report SAFE. */
static void all_safe(sess *s) {
    M.stopping = 1;
    for (int i = 0; i < M.n; ++i) M.r[i].out = 1;
    int64_t until = now_ms() + 1500;
    for (;;) {
        int left = 0;
        for (int i = 0; i < M.n; ++i) left += M.r[i].heard && M.r[i].mode != FWI_MODE_SAFE;
        if (!left || now_ms() >= until || !s->lk) break;
        if (pump(s, 50) < 0) break;
    }
    for (int i = 0; i < M.n; ++i) {
        fprintf(s->diag, "rig %u: heartbeats stopped; SAFE mode %s\n", M.r[i].id,
                M.r[i].mode == FWI_MODE_SAFE ? "confirmed by its status" : "not confirmed");
        daemon_wire_summary(&M.r[i].w, s->diag);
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
        M.r[i].out = journal_rig_is_out(j, M.r[i].id);
        if (M.r[i].out && !s->o->quiet)
            fprintf(s->out, "journal: rig %u is out: no heartbeats until it is heard again\n", M.r[i].id);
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
        r->id = c->rig_ids[i];
        char name[CONFIG_STR_MAX + 32], e[DAEMON_ERR_MAX];
        snprintf(name, sizeof name, "%s/rig%u.key", c->key_dir, r->id);
        size_t len = c->key_dir[0] ? c->rig_key_lens[i] : 0;
        if (daemon_wire_init_key(&r->w, r->id, c->rig_keys[i], len, name, s->diag, e, sizeof e))
            return fail(s, "%s: %s", c->path, e);
        r->w.shared_link = 1;
    }
    return 0;
}

static daemon_result run_session(sess *s) {
    const config *c = s->c;
    memset(&M, 0, sizeof M);
    if (init_rigs(s)) return DAEMON_FAILED;
    if (replay_check_scale(s) || replay_open_journal(s) || excite_journal(s) ||
        replay_journal_scale(s))
        return DAEMON_FAILED;
    /* every evaluation in flight when the journal stopped is run again, in ask order */
    static gt_tuner_query pend[GT_MAX_PENDING];
    int np = gt_tuner_pending(s->tu, pend, GT_MAX_PENDING);
    for (int i = 0; i < np; ++i) M.queue[M.nq++] = pend[i];
    M.first_untold = np > 0 && pend[0].index == 0;
    if (np && !s->o->quiet) fprintf(s->out, "journal: %d evaluations in flight are re-queued\n", np);
    resume_rigs(s);
    fflush(s->out);
    if (s->j.n_evals >= c->evaluations) return report_finish(s);
    int rig_link[GT_MAX_PENDING];
    if (links_open(c, rig_link, s->err, sizeof s->err)) return DAEMON_FAILED;
    for (int i = 0; i < M.n; ++i) M.r[i].li = rig_link[i];
    s->lk = links_get(0); /* daemon.c closes it; the others are closed by multi_session */
    int64_t t0 = now_ms();
    for (int i = 0; i < M.n; ++i) { s->status_rig = M.r[i].id; report_status(s, ST_OPT); }
    s->status_rig = 0;
    while (s->j.n_evals < c->evaluations) {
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
            for (int i = 0; i < M.n; ++i) if (M.r[i].last_heard_ms > last) last = M.r[i].last_heard_ms;
            if (now_ms() - (last ? last : t0) > c->report_timeout_ms) {
                char hint[160] = "";
                for (int i = 0; i < M.n && !hint[0]; ++i) daemon_wire_hint(&M.r[i].w, hint, sizeof hint);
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
    links_release(); /* link 0 is s->lk: daemon.c closes it */
    return res;
}
