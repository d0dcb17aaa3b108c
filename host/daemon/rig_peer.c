/* rig_peer — see rig_peer.h. */
#include "rig_peer.h"

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <string.h>

#define SAFE_CONFIRM_MS 1500   /* wait for the rig's SAFE after heartbeats stop */
#define NEW_SEQ_WAIT_MS 2000   /* transient refusal: wait this long for IDLE, then a new seq */
#define REGRESS_WINDOW_MS 5000 /* status counters going back twice within this: two rigs */

static int perr(rig_peer *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int perr(rig_peer *p, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->err, sizeof p->err, fmt, ap);
    va_end(ap);
    return -1;
}

void peer_clean_reason(char *dst, size_t cap, const char *src) {
    size_t n = 0;
    for (; *src && n + 1 < cap; ++src)
        dst[n++] = (*src == ' ' || *src == '\t' || *src == '=' || *src == '*') ? '-' : *src;
    dst[n] = 0;
    if (!n) snprintf(dst, cap, "unknown");
}

int peer_init(rig_peer *p, const config *c, uint32_t id, const uint8_t *key, size_t key_len,
              const char *key_name, FILE *diag, volatile sig_atomic_t *stop, char *err,
              size_t errcap) {
    memset(p, 0, sizeof *p);
    p->id = id;
    p->diag = diag;
    p->stop = stop;
    p->ack_timeout_ms = c->ack_timeout_ms;
    p->report_timeout_ms = c->report_timeout_ms;
    p->retries = c->retries;
    p->check_two_rigs = 1;
    return daemon_wire_init_key(&p->w, id, key, key_len, key_name, diag, err, errcap);
}

int peer_connect(rig_peer *p, const config *c) {
    link_settings ls;
    link_settings_default(&ls);
    ls.role = LINK_ROLE_HOST;
    if (c->status_url[0]) ls.republish_url = c->status_url; /* LCM links ignore it */
    const char *url = c->link;
    const int timeout_ms = c->report_timeout_ms;
    link_error le;
    p->lk = link_open_with(url, &ls, &le);
    if (!p->lk) { perr(p, "%s", le.text); return PEER_LINK; }
    p->owns_link = 1;
    p->heartbeats_on = 1;
    p->next_hb_ms = 0;
    /* the rig must be alive, and its last answered sequence known, before anything is sent */
    int r = peer_wait(p, PEER_WANT_STATUS, timeout_ms);
    if (r == PEER_TIMEOUT) {
        char hint[200];
        perr(p, "rig %u silent: no rig_status on %s within %d ms%s", p->id, url, timeout_ms,
             daemon_wire_hint(&p->w, hint, sizeof hint));
    }
    return r;
}

void peer_close(rig_peer *p) {
    if (p->lk && p->owns_link) link_close(p->lk);
    p->lk = NULL;
    p->owns_link = 0;
}

/* ---- sending ---------------------------------------------------------------------------------- */

int peer_send(rig_peer *p, int type, const void *m) {
    int n = fwi_msg_encode(type, m, p->sent, sizeof p->sent);
    p->sent_len = 0;
    if (n < 0) return perr(p, "encode %s: %s", fwi_type_name(type), fwi_strerror(n));
    if (daemon_wire_outgoing(&p->w, type, p->sent, (size_t)n, peer_now_ms())) return 1; /* held */
    if (link_send(p->lk, type, p->sent, (size_t)n) != GT_OK)
        return perr(p, "%s", link_last_error(p->lk));
    p->sent_len = (size_t)n;
    if (p->on_sent) p->on_sent(p->user, type, p->sent, (size_t)n);
    return 0;
}

int peer_heartbeat(rig_peer *p) {
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = (int32_t)p->id;
    hb.seq = ++p->hb_seq;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    hb.host_time_us = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    hb.report_ack_seq = p->w.report_ack_seq;
    return peer_send(p, FWI_MSG_HOST_HEARTBEAT, &hb) < 0 ? -1 : 0;
}

int peer_tick(rig_peer *p, int64_t now) {
    if (!p->heartbeats_on || now < p->next_hb_ms) return 0;
    p->next_hb_ms = now + DAEMON_HEARTBEAT_MS;
    return peer_heartbeat(p);
}

void peer_prepare_gains(rig_peer *p, int64_t episode_id, int nx, int nu, const double *K,
                        const double *x0, int horizon) {
    gtmsg_gains_t *g = &p->req.gains;
    memset(g, 0, sizeof *g);
    g->rig_id = (int32_t)p->id;
    g->seq = p->seq;
    g->episode_id = episode_id;
    g->n_x = nx;
    g->n_u = nu;
    for (int i = 0; i < nu; ++i)
        for (int k = 0; k < nx; ++k) g->K[i][k] = K[i * nx + k];
    for (int k = 0; k < nx; ++k) g->x0[k] = x0[k];
    g->horizon = horizon;
    g->cost_budget = p->cost_budget;
    g->auth = 0;
    p->req_type = FWI_MSG_GAINS;
}

int peer_resend(rig_peer *p) { return peer_send(p, p->req_type, &p->req) < 0 ? -1 : 0; }

int peer_send_gains(rig_peer *p, int64_t episode_id, int nx, int nu, const double *K,
                    const double *x0, int horizon) {
    peer_prepare_gains(p, episode_id, nx, nu, K, x0, horizon);
    return peer_resend(p);
}

int peer_request(rig_peer *p, int type, const void *m) {
    p->req_type = type;
    if (type == FWI_MSG_GAINS) p->req.gains = *(const gtmsg_gains_t *)m;
    else p->req.excite = *(const gtmsg_excite_t *)m;
    return peer_resend(p);
}

/* ---- sequences ------------------------------------------------------------------------------- */

int64_t peer_next_seq(const rig_peer *p, int64_t floor) {
    return (floor > p->rig_last_seq ? floor : p->rig_last_seq) + 1;
}

void peer_begin_seq(rig_peer *p, int64_t seq) {
    if (p->seq) { /* remember the last answers: a different late one means two rigs */
        p->done_seq = p->seq;
        p->done_have_ack = p->have_ack;
        p->done_ack = p->ack;
        p->done_have_report = p->have_report;
        p->done_report = p->report;
    }
    p->seq = seq;
    p->have_ack = p->have_report = 0;
}

/* ---- receiving ------------------------------------------------------------------------------- */

static int two_rigs(rig_peer *p, const char *what, int64_t seq) {
    if (seq)
        perr(p, "two rigs answer as rig %u on %s (two different %s for seq %" PRId64 "): rig ids "
             "must be unique on a link; refusing to go on", p->id, link_url(p->lk), what, seq);
    else
        perr(p, "two rigs answer as rig %u on %s (%s): rig ids must be unique on a link; "
             "refusing to go on", p->id, link_url(p->lk), what);
    return PEER_TAKE_TWO_RIGS;
}

static int take_status(rig_peer *p, const gtmsg_rig_status_t *st, int64_t now) {
    /* Two rigs with one id on one network interleave their status counters: one rig reboot
     * goes back once, two rigs go back again and again. Never tune then. */
    if (p->have_status && st->seq < p->status_seq && p->check_two_rigs) { /* equal: a duplicate */
        if (now - p->last_regress_ms < REGRESS_WINDOW_MS && ++p->regressions >= 2)
            return two_rigs(p, "their status counters interleave", 0);
        if (now - p->last_regress_ms >= REGRESS_WINDOW_MS) p->regressions = 1;
        p->last_regress_ms = now;
    }
    p->status_seq = st->seq;
    p->status = *st;
    p->have_status = 1;
    p->mode = st->mode;
    if (st->last_seq > p->rig_last_seq) p->rig_last_seq = st->last_seq;
    return PEER_TAKE_STATUS;
}

static int take_ack(rig_peer *p, const gtmsg_ack_t *a) {
    if (a->seq > p->rig_last_seq) p->rig_last_seq = a->seq;
    if (a->seq == p->done_seq && p->done_seq && p->done_have_ack &&
        (a->tick != p->done_ack.tick || a->accepted != p->done_ack.accepted))
        return two_rigs(p, "acks", a->seq);
    if (a->seq != p->seq || p->seq == 0) {
        p->ignored_acks++;
        return PEER_TAKE_NONE;
    }
    /* a re-sent ack is the rig's stored one (same tick); a different one is another rig */
    if (p->have_ack) {
        if (a->tick != p->ack.tick || a->accepted != p->ack.accepted) return two_rigs(p, "acks", a->seq);
        return PEER_TAKE_NONE;
    }
    p->ack = *a;
    p->have_ack = 1;
    return PEER_TAKE_ACK;
}

static int take_report(rig_peer *p, const gtmsg_report_t *rep) {
    /* a late report of an older sequence (e.g. from before a crash) never counts */
    if (rep->seq == p->done_seq && p->done_seq && p->done_have_report &&
        (rep->tick_end != p->done_report.tick_end || rep->cost != p->done_report.cost))
        return two_rigs(p, "reports", rep->seq);
    if (rep->seq != p->seq || p->seq == 0) {
        p->ignored_reports++;
        return PEER_TAKE_NONE;
    }
    if (p->have_report) {
        if (rep->tick_end != p->report.tick_end || rep->cost != p->report.cost)
            return two_rigs(p, "reports", rep->seq);
        return PEER_TAKE_NONE;
    }
    daemon_wire_report_first(&p->w, rep);
    p->report = *rep;
    p->have_report = 1;
    return PEER_TAKE_REPORT;
}

int peer_take(rig_peer *p, const link_msg *m, int64_t now) {
    const int take = daemon_wire_incoming(&p->w, m->type, m->payload, m->len, now);
    if (p->w.heartbeat_now) { /* a signed session was just established: confirm it at once */
        p->w.heartbeat_now = 0;
        if (p->heartbeats_on) {
            p->next_hb_ms = now + DAEMON_HEARTBEAT_MS;
            if (peer_heartbeat(p)) return PEER_TAKE_FAILED;
        }
    }
    if (!take) return PEER_TAKE_NONE; /* unsigned, forged, replayed, another session's, hello answer */
    union { gtmsg_rig_status_t st; gtmsg_ack_t a; gtmsg_report_t r; } u;
    switch (m->type) {
    case FWI_MSG_RIG_STATUS:
        if (fwi_msg_decode(m->type, m->payload, m->len, &u.st) != FWI_OK ||
            u.st.rig_id != (int32_t)p->id)
            return PEER_TAKE_NONE;
        p->last_heard_ms = now;
        return take_status(p, &u.st, now);
    case FWI_MSG_ACK:
        if (fwi_msg_decode(m->type, m->payload, m->len, &u.a) != FWI_OK || u.a.rig_id != (int32_t)p->id)
            return PEER_TAKE_NONE;
        p->last_heard_ms = now;
        return take_ack(p, &u.a);
    case FWI_MSG_REPORT:
        if (fwi_msg_decode(m->type, m->payload, m->len, &u.r) != FWI_OK || u.r.rig_id != (int32_t)p->id)
            return PEER_TAKE_NONE;
        p->last_heard_ms = now;
        return take_report(p, &u.r);
    default:
        return PEER_TAKE_OTHER;
    }
}

/* ---- blocking waits (the peer's own link) ----------------------------------------------------- */

int peer_wait(rig_peer *p, int want, int timeout_ms) {
    int64_t deadline = peer_now_ms() + timeout_ms;
    for (;;) {
        if (want != PEER_WANT_SAFE && p->stop && *p->stop) return PEER_STOP;
        int64_t t = peer_now_ms();
        if (peer_tick(p, t)) return PEER_LINK;
        if (t >= deadline) return PEER_TIMEOUT;
        int64_t until = deadline;
        if (p->heartbeats_on && p->next_hb_ms < until) until = p->next_hb_ms;
        int wait = (int)(until - t);
        if (wait > 50) wait = 50; /* re-check the stop flag often */
        int r = link_recv(p->lk, &p->msg, wait);
        if (r < 0) { perr(p, "%s", link_last_error(p->lk)); return PEER_LINK; }
        if (r == 0) continue;
        switch (peer_take(p, &p->msg, peer_now_ms())) {
        case PEER_TAKE_TWO_RIGS: return PEER_LINK;
        case PEER_TAKE_FAILED: return PEER_LINK;
        case PEER_TAKE_STATUS:
            if (want == PEER_WANT_STATUS) return PEER_GOT;
            if (want == PEER_WANT_SAFE && p->mode == FWI_MODE_SAFE) return PEER_GOT;
            break;
        case PEER_TAKE_ACK:
            if (want == PEER_WANT_ACK) return PEER_GOT;
            break;
        case PEER_TAKE_REPORT:
            if (want == PEER_WANT_REPORT || want == PEER_WANT_ACK) return PEER_GOT;
            break;
        case PEER_TAKE_OTHER:
            if (p->on_other && p->on_other(p->user, &p->msg, want) && want == PEER_WANT_STATE)
                return PEER_GOT;
            break;
        default: break;
        }
    }
}

int peer_await_ack(rig_peer *p, const char *what, const char *label) {
    for (int sends = 1;; ++sends) {
        int r = peer_wait(p, PEER_WANT_ACK, p->ack_timeout_ms);
        if (r != PEER_TIMEOUT) return r;
        if (sends > p->retries) {
            perr(p, "rig %u did not acknowledge %s after %d sends %d ms apart: stopping", p->id,
                 what, sends, p->ack_timeout_ms);
            return PEER_LINK;
        }
        fprintf(p->diag, "no ack for %s within %d ms: re-sending the same sequence\n", label,
                p->ack_timeout_ms);
        if (peer_resend(p)) return PEER_LINK;
    }
}

int peer_await_report(rig_peer *p, const char *what, const char *label) {
    for (int resends = 0; !p->have_report; ++resends) {
        int r = peer_wait(p, PEER_WANT_REPORT, p->report_timeout_ms);
        if (r != PEER_TIMEOUT) return r;
        if (resends >= p->retries) {
            perr(p, "no %s within %d ms after %d re-sends: stopping", what, p->report_timeout_ms,
                 resends);
            return PEER_LINK;
        }
        fprintf(p->diag, "no report for %s within %d ms: re-sending the same sequence (the rig "
                "answers a duplicate with its stored report)\n", label, p->report_timeout_ms);
        if (peer_resend(p)) return PEER_LINK;
    }
    return PEER_GOT;
}

int peer_wait_idle(rig_peer *p) {
    int64_t until = peer_now_ms() + NEW_SEQ_WAIT_MS;
    while (peer_now_ms() < until) {
        int r = peer_wait(p, PEER_WANT_STATUS, (int)(until - peer_now_ms()));
        if (r == PEER_STOP || r == PEER_LINK) return r;
        if (r == PEER_GOT && p->mode == FWI_MODE_IDLE) break;
    }
    return PEER_GOT;
}

void peer_status_summary(const rig_peer *p, FILE *f) {
    if (!p->have_status) return;
    const gtmsg_rig_status_t *st = &p->status;
    fprintf(f, "rig %u status: loop_overruns=%d loop_latency_max_us=%d swingups=%d falls=%d "
            "homing_last_s=%.3f\n", p->id, st->loop_overruns, st->loop_latency_max_us,
            st->n_swingups, st->n_falls, st->homing_last_us * 1e-6);
}

void peer_go_safe(rig_peer *p) {
    /* stopping the heartbeat is what puts the rig in SAFE (its watchdog aborts any episode) */
    p->heartbeats_on = 0;
    if (!p->lk) return;
    int r = (p->have_status && p->mode == FWI_MODE_SAFE) ? PEER_GOT
                                                         : peer_wait(p, PEER_WANT_SAFE, SAFE_CONFIRM_MS);
    fprintf(p->diag, "rig %u: heartbeats stopped; SAFE mode %s\n", p->id,
            r == PEER_GOT ? "confirmed by its status" : "not confirmed (no status within 1.5 s)");
    peer_status_summary(p, p->diag);
}

/* ---- outcomes -------------------------------------------------------------------------------- */

int peer_refusal_is_transient(int reason) {
    return reason == FWI_REASON_BUSY || reason == FWI_REASON_NO_HEARTBEAT ||
           reason == FWI_REASON_STALE_SEQ;
}

int peer_report_is_homing_fault(const gtmsg_report_t *rep) {
    return (rep->abort_reason == FWI_REASON_HOMING_TIMEOUT ||
            rep->abort_reason == FWI_REASON_HOMING_FAILED) && rep->steps == 0;
}

int peer_report_is_device_fault(const gtmsg_report_t *rep) {
    return rep->abort_reason == FWI_REASON_AMP_FAULT ||
           rep->abort_reason == FWI_REASON_STALL_DETECTED ||
           rep->abort_reason == FWI_REASON_STALL_ERROR;
}

void peer_reason_word(char *dst, size_t cap, int reason) {
    peer_clean_reason(dst, cap, fwi_reason_str(reason));
    for (char *c = dst; *c; ++c)
        if (*c >= 'A' && *c <= 'Z') *c = (char)(*c - 'A' + 'a');
}

void peer_device_fault_error(char *dst, size_t cap, uint32_t rig, const gtmsg_report_t *rep,
                             const char *what, const char *journal) {
    snprintf(dst, cap, "rig %u: device fault: %s (seq %" PRId64 ", %s, after %d steps): the "
             "hardware needs a person; no further gains are sent. Check the amplifier, the "
             "cabling and that the arm and pendulum move freely, power-cycle the device, then "
             "run gaintuned again: %s resumes (the stopped run is run again)", rig,
             fwi_reason_str(rep->abort_reason), rep->seq, what, rep->steps, journal);
}

void peer_homing_stop_error(char *dst, size_t cap, uint32_t rig, const gtmsg_report_t *rep,
                            int failures, const char *what, const char *journal) {
    snprintf(dst, cap, "rig %u: homing failed %d times in a row (last: %s, seq %" PRId64 ", %s; "
             "the gain never ran): the rig cannot bring the plant to x0. Check the rig (the "
             "pendulum free to swing, the homing settings and timeout, the state limits), then "
             "run gaintuned again: %s resumes", rig, failures,
             fwi_reason_str(rep->abort_reason), rep->seq, what, journal);
}

void peer_outcome_of_report(const gtmsg_report_t *rep, journal_eval *e) {
    e->seq = (uint32_t)rep->seq;
    e->J = rep->cost;
    e->steps = rep->steps;
    for (int i = 0; i < e->nx && i < GT_MAX_NX; ++i) e->x_final[i] = rep->x_final[i];
    if (rep->abort_reason == FWI_REASON_NONE && isfinite(rep->cost) && rep->cost > 0) {
        e->status = JOURNAL_OK;
        snprintf(e->reason, sizeof e->reason, "none");
    } else {
        e->status = JOURNAL_ABORTED;
        peer_clean_reason(e->reason, sizeof e->reason, rep->abort_reason == FWI_REASON_NONE
                          ? "cost-not-positive-finite" : fwi_reason_str(rep->abort_reason));
    }
}

int peer_outcome_is_budget(const journal_eval *e) {
    char w[JOURNAL_REASON_MAX];
    peer_clean_reason(w, sizeof w, fwi_reason_str(FWI_REASON_COST_BUDGET));
    return e->status == JOURNAL_ABORTED && !strcmp(e->reason, w);
}

void peer_outcome_of_refusal(const gtmsg_ack_t *a, uint32_t seq, journal_eval *e) {
    e->seq = seq;
    e->status = JOURNAL_REJECTED_RIG;
    e->steps = -1;
    peer_clean_reason(e->reason, sizeof e->reason, fwi_reason_str(a->reason));
}
