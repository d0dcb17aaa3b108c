/* The rig session of gaintuned: heartbeats, gains, ack, report, retries (daemon_internal.h). */
#include <inttypes.h>
#include <math.h>
#include <string.h>

#include "daemon_internal.h"

#define SAFE_CONFIRM_MS 1500   /* wait for the rig's SAFE after heartbeats stop */
#define NEW_SEQ_WAIT_MS 2000   /* BUSY / NO_HEARTBEAT: wait this long for IDLE, then a new seq */
#define KEEP_WAITING (-1)      /* a message handler's "not what we wait for" */

/* ---- wire ----------------------------------------------------------------------------------- */

static int send_msg(sess *s, int type, const void *m) {
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, m, buf, sizeof buf);
    if (n < 0) return fail(s, "encode %s: %s", fwi_type_name(type), fwi_strerror(n));
    if (daemon_wire_outgoing(&s->wire, type, buf, (size_t)n, now_ms())) return 0; /* held */
    if (link_send(s->lk, type, buf, (size_t)n) != GT_OK)
        return fail(s, "%s", link_last_error(s->lk));
    if (type == FWI_MSG_EXCITE) excite_log_sent(s, buf, (size_t)n); /* as sent, tag included */
    return 0;
}

int rig_send_msg(sess *s, int type, const void *m) { return send_msg(s, type, m); }

static int send_heartbeat(sess *s) {
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = (int32_t)s->c->rig_id;
    hb.seq = ++s->hb_seq;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    hb.host_time_us = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    hb.report_ack_seq = s->wire.report_ack_seq;
    return send_msg(s, FWI_MSG_HOST_HEARTBEAT, &hb);
}

static int send_gains(sess *s, uint32_t eval, int64_t seq, const double *K) {
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = (int32_t)s->c->rig_id;
    g.seq = seq;
    g.episode_id = eval;
    g.n_x = s->c->nx;
    g.n_u = s->c->nu;
    for (int i = 0; i < s->c->nu; ++i)
        for (int k = 0; k < s->c->nx; ++k) g.K[i][k] = K[i * s->c->nx + k];
    for (int k = 0; k < s->c->nx; ++k) g.x0[k] = s->c->x0[k];
    g.horizon = s->c->horizon;
    g.auth = 0;
    return send_msg(s, FWI_MSG_GAINS, &g);
}

/* ---- receiving ------------------------------------------------------------------------------ */

static int two_rigs(sess *s, const char *what, int64_t seq) {
    fail(s, "two rigs answer as rig %u on %s (two different %s for gains seq %" PRId64 "): rig "
         "ids must be unique on a link; refusing to go on", s->c->rig_id, s->c->link, what, seq);
    return P_LINK;
}

static int on_status(sess *s, int want) {
    gtmsg_rig_status_t st;
    if (fwi_msg_decode(FWI_MSG_RIG_STATUS, s->msg.payload, s->msg.len, &st) != FWI_OK)
        return KEEP_WAITING;
    if (st.rig_id != (int32_t)s->c->rig_id) return KEEP_WAITING;
    /* Two rigs with one id on one network interleave their status counters: one rig reboot
     * goes back once, two rigs go back again and again. Never tune then. */
    if (s->have_status && st.seq < s->status_seq_seen) { /* equal = a duplicate */
        int64_t t = now_ms();
        if (t - s->last_regress_ms < 5000 && ++s->regressions >= 2) {
            fail(s, "two rigs answer as rig %u on %s (their status counters interleave): rig ids "
                 "must be unique on a link; refusing to go on", s->c->rig_id, s->c->link);
            return P_LINK;
        }
        if (t - s->last_regress_ms >= 5000) s->regressions = 1;
        s->last_regress_ms = t;
    }
    s->status_seq_seen = st.seq;
    s->have_status = 1;
    s->rig_mode = st.mode;
    if (st.last_seq > s->rig_last_seq) s->rig_last_seq = st.last_seq;
    if (want == W_STATUS) return P_GOT;
    if (want == W_SAFE && st.mode == FWI_MODE_SAFE) return P_GOT;
    return KEEP_WAITING;
}

static int on_ack(sess *s, int want) {
    gtmsg_ack_t a;
    if (fwi_msg_decode(FWI_MSG_ACK, s->msg.payload, s->msg.len, &a) != FWI_OK) return KEEP_WAITING;
    if (a.rig_id != (int32_t)s->c->rig_id) return KEEP_WAITING;
    if (a.seq > s->rig_last_seq) s->rig_last_seq = a.seq;
    if (a.seq == s->done_seq && s->done_seq && s->done_have_ack &&
        (a.tick != s->done_ack.tick || a.accepted != s->done_ack.accepted))
        return two_rigs(s, "acks", a.seq);
    if (a.seq != s->cur_seq || s->cur_seq == 0) {
        s->ignored_acks++;
        return KEEP_WAITING;
    }
    /* a re-sent ack is the rig's stored one (same tick); a different one is another rig */
    if (s->have_ack && (a.tick != s->ack.tick || a.accepted != s->ack.accepted))
        return two_rigs(s, "acks", a.seq);
    s->ack = a;
    s->have_ack = 1;
    return want == W_ACK ? P_GOT : KEEP_WAITING;
}

static int on_report(sess *s, int want) {
    gtmsg_report_t rep;
    if (fwi_msg_decode(FWI_MSG_REPORT, s->msg.payload, s->msg.len, &rep) != FWI_OK)
        return KEEP_WAITING;
    if (rep.rig_id != (int32_t)s->c->rig_id) return KEEP_WAITING;
    /* a late report of an older sequence (e.g. from before a crash) never counts */
    if (rep.seq == s->done_seq && s->done_seq && s->done_have_report &&
        (rep.tick_end != s->done_report.tick_end || rep.cost != s->done_report.cost))
        return two_rigs(s, "reports", rep.seq);
    if (rep.seq != s->cur_seq || s->cur_seq == 0) {
        s->ignored_reports++;
        return KEEP_WAITING;
    }
    if (s->have_report && (rep.tick_end != s->report.tick_end || rep.cost != s->report.cost))
        return two_rigs(s, "reports", rep.seq);
    if (!s->have_report) daemon_wire_report_first(&s->wire, &rep);
    s->report = rep;
    s->have_report = 1;
    return (want == W_REPORT || want == W_ACK) ? P_GOT : KEEP_WAITING;
}

int rig_pump(sess *s, int want, int timeout_ms) {
    int64_t deadline = now_ms() + timeout_ms;
    for (;;) {
        if (want != W_SAFE && stop_requested(s)) return P_STOP;
        int64_t t = now_ms();
        if (s->heartbeats_on && t >= s->next_hb_ms) {
            if (send_heartbeat(s)) return P_LINK;
            s->next_hb_ms = t + DAEMON_HEARTBEAT_MS;
        }
        if (t >= deadline) return P_TIMEOUT;
        int64_t until = deadline;
        if (s->heartbeats_on && s->next_hb_ms < until) until = s->next_hb_ms;
        int wait = (int)(until - t);
        if (wait > 50) wait = 50; /* re-check the stop flag often */
        int r = link_recv(s->lk, &s->msg, wait);
        if (r < 0) { fail(s, "%s", link_last_error(s->lk)); return P_LINK; }
        if (r == 0) continue;
        const int take =
            daemon_wire_incoming(&s->wire, s->msg.type, s->msg.payload, s->msg.len, now_ms());
        if (s->wire.heartbeat_now) { /* a signed session was just established */
            s->wire.heartbeat_now = 0;
            s->next_hb_ms = 0;
        }
        if (!take) continue; /* unsigned, forged, replayed, another session's, the hello answer */
        int type = s->msg.type;
        r = type == FWI_MSG_RIG_STATUS ? on_status(s, want)
            : type == FWI_MSG_ACK      ? on_ack(s, want)
            : type == FWI_MSG_REPORT   ? on_report(s, want)
            : type == FWI_MSG_RIG_STATE ? (excite_on_state(s, want) ? P_GOT : KEEP_WAITING)
                                       : KEEP_WAITING;
        if (r != KEEP_WAITING) return r;
    }
}

/* ---- one episode ---------------------------------------------------------------------------- */

/* A new sequence above the journal's and the rig's last, journaled as intent before use. */
static int new_sequence(sess *s, uint32_t eval, const double *z, int64_t *seq) {
    char je[JOURNAL_ERR_MAX];
    *seq = ((int64_t)s->j.last_seq > s->rig_last_seq ? (int64_t)s->j.last_seq : s->rig_last_seq) + 1;
    if (*seq > UINT32_MAX) { fail(s, "sequence numbers exhausted"); return EP_FAIL; }
    if (journal_append_intent(&s->j, (uint32_t)*seq, z, s->q.d, je, sizeof je)) {
        fail(s, "%s", je);
        return EP_FAIL;
    }
    if (crash_here(s, DAEMON_CRASH_AFTER_INTENT, eval)) return EP_CRASH;
    rig_begin_seq(s, *seq);
    return EP_DONE;
}

void rig_begin_seq(sess *s, int64_t seq) {
    if (s->cur_seq) { /* remember the last answers: a different late one means two rigs */
        s->done_seq = s->cur_seq;
        s->done_have_ack = s->have_ack;
        s->done_ack = s->ack;
        s->done_have_report = s->have_report;
        s->done_report = s->report;
    }
    s->cur_seq = seq;
    s->have_ack = s->have_report = 0;
}

/* Sends the gains until the rig acknowledges them (the same sequence each time). */
static int send_until_acked(sess *s, uint32_t eval, int64_t seq, const double *K) {
    const config *c = s->c;
    for (int sends = 1;; ++sends) {
        if (send_gains(s, eval, seq, K)) return EP_FAIL;
        if (crash_here(s, DAEMON_CRASH_AFTER_SEND, eval)) return EP_CRASH;
        int r = rig_pump(s, W_ACK, c->ack_timeout_ms);
        if (r == P_STOP) return EP_STOP;
        if (r == P_LINK) return EP_FAIL;
        if (r == P_GOT) return EP_DONE;
        if (sends > c->retries) {
            fail(s, "rig %u did not acknowledge gains seq %" PRId64 " (evaluation %u) after %d "
                 "sends %d ms apart: stopping", c->rig_id, seq, eval, sends, c->ack_timeout_ms);
            return EP_FAIL;
        }
        fprintf(s->diag, "no ack for seq %" PRId64 " within %d ms: re-sending the same sequence\n",
                seq, c->ack_timeout_ms);
    }
}

/* After a transient refusal: wait (up to NEW_SEQ_WAIT_MS) for the rig to be IDLE. */
static int wait_idle(sess *s) {
    int64_t until = now_ms() + NEW_SEQ_WAIT_MS;
    while (now_ms() < until) {
        int r = rig_pump(s, W_STATUS, (int)(until - now_ms()));
        if (r == P_STOP) return EP_STOP;
        if (r == P_LINK) return EP_FAIL;
        if (r == P_GOT && s->rig_mode == FWI_MODE_IDLE) break;
    }
    return EP_DONE;
}

int rig_wait_idle(sess *s) { return wait_idle(s); }

/* Waits for the report, re-sending the same sequence on silence. */
static int wait_report(sess *s, uint32_t eval, int64_t seq, const double *K) {
    const config *c = s->c;
    int resends = 0;
    while (!s->have_report) {
        int r = rig_pump(s, W_REPORT, c->report_timeout_ms);
        if (r == P_STOP) return EP_STOP;
        if (r == P_LINK) return EP_FAIL;
        if (r == P_GOT) break;
        if (resends >= c->retries) {
            fail(s, "no episode report for gains seq %" PRId64 " (evaluation %u) within %d ms "
                 "after %d re-sends: stopping", seq, eval, c->report_timeout_ms, resends);
            return EP_FAIL;
        }
        ++resends;
        fprintf(s->diag, "no report for seq %" PRId64 " within %d ms: re-sending the same "
                "sequence (the rig answers a duplicate with its stored report)\n", seq,
                c->report_timeout_ms);
        if (send_gains(s, eval, seq, K)) return EP_FAIL;
    }
    return crash_here(s, DAEMON_CRASH_AFTER_REPORT, eval) ? EP_CRASH : EP_DONE;
}

/* The journal's view of the report: completed (J > 0, finite) or aborted with its reason. */
static void outcome_of_report(const gtmsg_report_t *rep, journal_eval *e) {
    e->J = rep->cost;
    if (rep->abort_reason == FWI_REASON_NONE && isfinite(rep->cost) && rep->cost > 0) {
        e->status = JOURNAL_OK;
        snprintf(e->reason, sizeof e->reason, "none");
    } else {
        e->status = JOURNAL_ABORTED;
        if (rep->abort_reason == FWI_REASON_NONE)
            snprintf(e->reason, sizeof e->reason, "cost-not-positive-finite");
        else
            clean_reason(e->reason, sizeof e->reason, fwi_reason_str(rep->abort_reason));
    }
}

int rig_run_episode(sess *s, uint32_t eval, const double *z, const double *K, journal_eval *e) {
    int64_t seq;
    int r;
    for (int new_seqs = 0;; ++new_seqs) {
        if ((r = new_sequence(s, eval, z, &seq)) != EP_DONE) return r;
        if ((r = send_until_acked(s, eval, seq, K)) != EP_DONE) return r;
        if (s->have_report || !s->have_ack || s->ack.accepted) break;
        int why = s->ack.reason;
        if ((why == FWI_REASON_BUSY || why == FWI_REASON_NO_HEARTBEAT ||
             why == FWI_REASON_STALE_SEQ) && new_seqs < s->c->retries) {
            /* a transient refusal burns this sequence: wait for IDLE, then ask with a new one */
            fprintf(s->diag, "rig refused seq %" PRId64 " (%s): waiting for IDLE, then a new "
                    "sequence\n", seq, fwi_reason_str(why));
            if ((r = wait_idle(s)) != EP_DONE) return r;
            continue;
        }
        e->seq = (uint32_t)seq;
        e->status = JOURNAL_REJECTED_RIG;
        clean_reason(e->reason, sizeof e->reason, fwi_reason_str(why));
        return EP_REJECTED;
    }
    if ((r = wait_report(s, eval, seq, K)) != EP_DONE) return r;
    e->seq = (uint32_t)seq;
    outcome_of_report(&s->report, e);
    return EP_DONE;
}

void rig_go_safe(sess *s) {
    /* Stopping the heartbeat is what puts the rig in SAFE (its watchdog aborts any episode). */
    s->heartbeats_on = 0;
    if (!s->lk) return;
    int r = (s->have_status && s->rig_mode == FWI_MODE_SAFE) ? P_GOT
                                                             : rig_pump(s, W_SAFE, SAFE_CONFIRM_MS);
    fprintf(s->diag, "rig %u: heartbeats stopped; SAFE mode %s\n", s->c->rig_id,
            r == P_GOT ? "confirmed by its status" : "not confirmed (no status within 1.5 s)");
}
