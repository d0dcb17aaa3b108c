/* daemon_wire — see daemon_wire.h. */
#include "daemon_wire.h"

#include <inttypes.h>
#include <string.h>
#include <sys/random.h>

static const char *const cause_names[DAEMON_WIRE_CAUSES] = {
    "crc", "framing", "oversize", "fingerprint", "foreign-rig", "auth", "stale-seq",
};

static int fresh_nonce(uint8_t nh[FWI_NONCE_LEN])
{
    size_t got = 0;
    while (got < FWI_NONCE_LEN) {
        ssize_t n = getrandom(nh + got, FWI_NONCE_LEN - got, 0);
        if (n <= 0) return -1;
        got += (size_t)n;
    }
    return 0;
}

int daemon_wire_init(daemon_wire *w, const config *c, FILE *diag, char *err, size_t errcap)
{
    return daemon_wire_init_key(w, c->rig_id, c->key, c->key_len, c->key_file, diag, err, errcap);
}

int daemon_wire_init_key(daemon_wire *w, uint32_t rig_id, const uint8_t *key, size_t key_len,
                         const char *key_name, FILE *diag, char *err, size_t errcap)
{
    memset(w, 0, sizeof *w);
    w->rig_id = (int32_t)rig_id;
    w->diag = diag;
    if (!key_len) return 0;
    uint8_t nh[FWI_NONCE_LEN];
    if (fresh_nonce(nh) != 0) {
        snprintf(err, errcap, "getrandom: no random host nonce for the signed session");
        return -1;
    }
    if (fwi_auth_host_init(&w->h, w->rig_id, key, key_len, nh) != FWI_OK) {
        snprintf(err, errcap, "[rig] key %s: unusable key", key_name);
        return -1;
    }
    w->auth = 1;
    return 0;
}

static void restart(daemon_wire *w, const char *why)
{
    uint8_t nh[FWI_NONCE_LEN];
    if (fresh_nonce(nh) != 0) return; /* keep the old session; try again next heartbeat */
    fwi_auth_host_restart(&w->h, nh);
    w->n_restarts++;
    if (w->diag) fprintf(w->diag, "rig %d: new signed session (%s)\n", w->rig_id, why);
}

int daemon_wire_outgoing(daemon_wire *w, int type, uint8_t *buf, size_t n, int64_t now_ms)
{
    if (!w->auth) return 0;
    if (type == FWI_MSG_HOST_HEARTBEAT && w->h.established &&
        now_ms - w->last_verified_ms > DAEMON_WIRE_RESTART_MS)
        restart(w, "no verified rig_status for 1 s: the rig lost the session");
    if (type != FWI_MSG_HOST_HEARTBEAT && type != FWI_MSG_GAINS && type != FWI_MSG_EXCITE)
        return 0;
    int st = fwi_auth_host_seal(&w->h, (uint8_t)type, buf, n);
    if (st == FWI_E_STATE) {
        w->n_held++;
        return 1;
    }
    return st == FWI_OK ? 0 : 1;
}

static int64_t be64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v = (v << 8) | p[i];
    return (int64_t)v;
}

static void log_rising(daemon_wire *w, int64_t now_ms)
{
    const uint64_t host = w->n_unsigned + w->n_bad_tag + w->n_other_session + w->n_stale;
    int rose = host > w->logged_host;
    for (int i = 0; i < DAEMON_WIRE_CAUSES; i++) rose |= w->rig_counts[i] > w->logged_counts[i];
    if (!rose || now_ms < w->next_log_ms || !w->diag) return;
    fprintf(w->diag, "rig %d: rejected input rising:", w->rig_id);
    for (int i = 0; i < DAEMON_WIRE_CAUSES; i++)
        if (w->rig_counts[i] > w->logged_counts[i])
            fprintf(w->diag, " %s +%d (%d)", cause_names[i], w->rig_counts[i] - w->logged_counts[i],
                    w->rig_counts[i]);
    if (host > w->logged_host)
        fprintf(w->diag, " refused here +%" PRIu64 " (unsigned %" PRIu64 ", bad tag %" PRIu64
                ", other session %" PRIu64 ", stale %" PRIu64 ")", host - w->logged_host,
                w->n_unsigned, w->n_bad_tag, w->n_other_session, w->n_stale);
    fputc('\n', w->diag);
    memcpy(w->logged_counts, w->rig_counts, sizeof w->rig_counts);
    w->logged_host = host;
    w->next_log_ms = now_ms + DAEMON_WIRE_LOG_MS;
}

static void take_counts(daemon_wire *w, const uint8_t *p, size_t n)
{
    gtmsg_rig_status_t st;
    if (fwi_msg_decode(FWI_MSG_RIG_STATUS, p, n, &st) != FWI_OK) return;
    const int32_t c[DAEMON_WIRE_CAUSES] = {st.n_crc_errors, st.n_framing_errors, st.n_oversize,
                                           st.n_bad_fingerprint, st.n_foreign_rig,
                                           st.n_auth_failures, st.n_stale_seq};
    memcpy(w->rig_counts, c, sizeof c);
    if (w->shared_link) w->rig_counts[4] = 0; /* foreign-rig: the other rigs' heartbeats */
    if (!w->have_counts) { /* counts from before this session are history, not a rise */
        memcpy(w->logged_counts, c, sizeof c);
        w->have_counts = 1;
    }
}

/* Without a key: everything of our rig is taken; note once that the rig wants a key. */
static int incoming_plain(daemon_wire *w, int type, const uint8_t *p, size_t n, int64_t now_ms)
{
    if (type == FWI_MSG_RIG_STATUS) take_counts(w, p, n);
    if (type == FWI_MSG_ACK && !w->said_needs_key) {
        gtmsg_ack_t a;
        if (fwi_msg_decode(type, p, n, &a) == FWI_OK && a.rig_id == w->rig_id &&
            (a.reason == FWI_REASON_AUTH_MISSING || a.reason == FWI_REASON_AUTH_BAD)) {
            w->said_needs_key = 1;
            if (w->diag)
                fprintf(w->diag, "rig %d requires authentication (ack: %s): set [rig] key_file "
                        "to the rig's key\n", w->rig_id, fwi_reason_str(a.reason));
        }
    }
    if (type == FWI_MSG_REPORT && n >= 20 && be64(p + 12) > w->report_ack_seq)
        w->report_ack_seq = be64(p + 12);
    log_rising(w, now_ms);
    return 1;
}

int daemon_wire_incoming(daemon_wire *w, int type, const uint8_t *p, size_t n, int64_t now_ms)
{
    if (!w->auth) return incoming_plain(w, type, p, n, now_ms);
    if (type != FWI_MSG_ACK && type != FWI_MSG_REPORT && type != FWI_MSG_RIG_STATUS) return 1;
    const int was_established = w->h.established;
    int st = fwi_auth_host_check(&w->h, (uint8_t)type, p, n);
    switch (st) {
    case FWI_OK: break;
    case FWI_AUTH_RESTART: restart(w, "the rig answered with a new rig nonce"); return 0;
    case FWI_E_NOT_MINE: w->n_other_rig++; return 0;
    case FWI_E_SESSION: w->n_other_session++; log_rising(w, now_ms); return 0;
    case FWI_E_STALE: w->n_stale++; log_rising(w, now_ms); return 0;
    default:
        if (n >= FWI_AUTH_OFF_FLAG && p[n - FWI_AUTH_OFF_FLAG] == 1) w->n_bad_tag++;
        else if (type == FWI_MSG_RIG_STATUS && !w->h.established) {
            w->n_unsigned_early++;  /* a keyed rig's periodic status before it has our hello */
            return 0;
        } else w->n_unsigned++;
        log_rising(w, now_ms);
        return 0;
    }
    if (type == FWI_MSG_RIG_STATUS) {
        w->last_verified_ms = now_ms;
        take_counts(w, p, n);
        if (!was_established) { /* the hello answer: confirm with a heartbeat at once */
            w->heartbeat_now = 1;
            return 0;
        }
    }
    if (type == FWI_MSG_REPORT && be64(p + 12) > w->report_ack_seq)
        w->report_ack_seq = be64(p + 12);
    log_rising(w, now_ms);
    return 1;
}

void daemon_wire_report_first(daemon_wire *w, const gtmsg_report_t *r)
{
    if (r->repeat > 0) w->n_reports_repeat++;
    else w->n_reports_first++;
}

/* Unsigned messages refused: before the session is established a keyed rig's statuses are
 * unsigned by design, so they count only while it never is (no key, or another key). */
static uint64_t refused_unsigned(const daemon_wire *w)
{
    return w->n_unsigned + (w->h.established ? 0 : w->n_unsigned_early);
}

const char *daemon_wire_hint(const daemon_wire *w, char *buf, size_t cap)
{
    buf[0] = 0;
    if (w->auth && refused_unsigned(w))
        snprintf(buf, cap, " (%" PRIu64 " unsigned messages refused: the rig runs without a key)",
                 refused_unsigned(w));
    else if (w->auth && w->n_bad_tag)
        snprintf(buf, cap, " (%" PRIu64 " messages with a tag that does not verify: the rig has "
                 "another key than [rig] key_file)", w->n_bad_tag);
    return buf;
}

void daemon_wire_summary(const daemon_wire *w, FILE *f)
{
    fprintf(f, "rig %d: reports %" PRIu64 " first transmission, %" PRIu64 " recovered by the "
            "rig's repeat", w->rig_id, w->n_reports_first, w->n_reports_repeat);
    if (w->auth)
        fprintf(f, "; signed session: %" PRIu64 " restarts, refused %" PRIu64 " unsigned, %"
                PRIu64 " bad tag, %" PRIu64 " other session, %" PRIu64 " stale", w->n_restarts,
                refused_unsigned(w), w->n_bad_tag, w->n_other_session, w->n_stale);
    fputc('\n', f);
}
