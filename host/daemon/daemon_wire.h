/* The daemon's side of the rig exchange that is not the tuning loop itself:
 *  - the signed session (firmware_iface/fwi_auth.h, PROTOCOL.md §5) when [rig] key_file is set:
 *    heartbeats, gains and excite are signed (a heartbeat before the session is the hello), acks,
 *    reports and statuses are taken only when they verify; a status of our host nonce with a
 *    new rig nonce, or no verified status for DAEMON_WIRE_RESTART_MS, starts a new session
 *    with a fresh nonce from getrandom();
 *  - report acknowledgement: report_ack_seq (the highest report seq received) for every
 *    heartbeat, so the rig stops repeating that report (PROTOCOL.md §6.4);
 *  - the rig's rejected-input counters (rig_status_t n_crc_errors ... n_stale_seq) and the
 *    host's own refusals, logged to diag when they rise (at most once per
 *    DAEMON_WIRE_LOG_MS, with the increase and the totals).
 * No allocation; one object per session, used by the session's thread only.
 */
#ifndef GT_HOST_DAEMON_WIRE_H
#define GT_HOST_DAEMON_WIRE_H

#include <stdint.h>
#include <stdio.h>

#include "config.h"
#include "fwi_auth.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DAEMON_WIRE_RESTART_MS 1000 /* established, no verified status this long: new session */
#define DAEMON_WIRE_LOG_MS 1000
#define DAEMON_WIRE_CAUSES 7        /* crc, framing, oversize, fingerprint, foreign, auth, stale */

typedef struct daemon_wire {
    int auth;                       /* 1 with a key */
    fwi_auth_host h;
    int32_t rig_id;
    FILE *diag;
    int64_t last_verified_ms;       /* last verified rig_status (auth) */
    int64_t report_ack_seq;         /* highest report seq received */
    /* refused here, by cause */
    uint64_t n_unsigned, n_bad_tag, n_other_session, n_stale, n_other_rig, n_held;
    uint64_t n_unsigned_early;  /* unsigned statuses before the session: the rig has none yet */
    uint64_t n_restarts;
    /* reports: the first copy received was the first transmission / a repeat */
    uint64_t n_reports_first, n_reports_repeat;
    int said_needs_key;
    int heartbeat_now;              /* a session was just established: confirm it at once */
    int shared_link;                /* several rigs on the link: each hears the others' heartbeats,
                                       so its foreign-rig count is not logged */
    /* rising-counter log */
    int32_t rig_counts[DAEMON_WIRE_CAUSES], logged_counts[DAEMON_WIRE_CAUSES];
    uint64_t logged_host;
    int have_counts;
    int64_t next_log_ms;
} daemon_wire;

/* With c->key_len > 0 starts the session state (host nonce from getrandom). -1 with err on a
 * failed random source. */
int daemon_wire_init(daemon_wire *w, const config *c, FILE *diag, char *err, size_t errcap);
/* The same for rig `rig_id` with its own key (key_len 0: no authentication); key_name names
 * the key in errors. */
int daemon_wire_init_key(daemon_wire *w, uint32_t rig_id, const uint8_t *key, size_t key_len,
                         const char *key_name, FILE *diag, char *err, size_t errcap);
/* An outgoing encoded message: signs heartbeats and gains with a key. Returns 0 = send it,
 * 1 = hold it (gains while no session is established: the ack timeout re-sends it later). */
int daemon_wire_outgoing(daemon_wire *w, int type, uint8_t *buf, size_t n, int64_t now_ms);
/* An incoming encoded message: 1 = take it, 0 = drop it (counted). The status that answers
 * the hello only establishes the session (0, heartbeat_now set: send a heartbeat at once; the
 * rig leaves SAFE with it and its next status is signed in the session). */
int daemon_wire_incoming(daemon_wire *w, int type, const uint8_t *p, size_t n, int64_t now_ms);
/* A report the loop takes for its current sequence for the first time. */
void daemon_wire_report_first(daemon_wire *w, const gtmsg_report_t *r);
/* One line explaining why no status was taken (e.g. unsigned statuses from a rig without a
 * key), or "" — for the "rig silent" message. */
const char *daemon_wire_hint(const daemon_wire *w, char *buf, size_t cap);
/* The closing summary line (reports first/repeated, refusals, restarts) to f. */
void daemon_wire_summary(const daemon_wire *w, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
