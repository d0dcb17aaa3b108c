/* gaintuned's side of the conversation with one rig (PROTOCOL.md §5, §6): heartbeats, sequence
 * numbers, gains and excite messages sent (signed through the peer's daemon_wire), the rig's
 * statuses, acks and reports taken (verified, matched to the sequence in flight, a second rig
 * answering with the same id caught), the blocking waits for an ack or a report with re-sends
 * of the same sequence, the report → journal outcome mapping and the set of transient refusals.
 * One peer per rig: the one-rig session and the excitation own one with its link
 * (peer_connect), a several-rig session keeps one per rig on links it owns and feeds each the
 * messages of its rig (peer_take). No allocation; used by the session's thread only.
 * Errors: PEER_LINK (or -1) with p->err filled.
 */
#ifndef GT_HOST_DAEMON_RIG_PEER_H
#define GT_HOST_DAEMON_RIG_PEER_H

#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <time.h>

#include "daemon.h"
#include "daemon_wire.h"
#include "fwi_proto.h"
#include "io/journal.h"
#include "link/link.h"

#ifdef __cplusplus
extern "C" {
#endif

/* peer_wait results */
enum { PEER_GOT = 0, PEER_TIMEOUT, PEER_STOP, PEER_LINK };
/* what peer_wait waits for */
enum { PEER_WANT_STATUS, PEER_WANT_ACK, PEER_WANT_REPORT, PEER_WANT_SAFE, PEER_WANT_STATE };
/* peer_take results: what a message of this rig was */
enum { PEER_TAKE_NONE = 0,  /* not ours, refused by the wire, a duplicate or another sequence's */
       PEER_TAKE_STATUS,    /* a status (mode, last_seq updated) */
       PEER_TAKE_ACK,       /* the first ack of the sequence in flight (p->ack) */
       PEER_TAKE_REPORT,    /* the first report of the sequence in flight (p->report) */
       PEER_TAKE_OTHER,     /* another type of this link (e.g. rig_state_t): the caller's */
       PEER_TAKE_TWO_RIGS = -1, /* two rigs answer with this id: p->err says how */
       PEER_TAKE_FAILED = -2    /* the heartbeat confirming a new signed session failed: p->err */ };

typedef struct rig_peer {
    uint32_t id;
    link_t *lk;                 /* its link; owned when opened by peer_connect */
    int owns_link;
    daemon_wire w;              /* signed session, report acks, rejected-input counters */
    FILE *diag;
    volatile sig_atomic_t *stop; /* peer_wait returns PEER_STOP when set (may be NULL) */
    /* the blocking waits' hook for other messages (rig_state_t): 1 = what PEER_WANT_STATE waits
     * for has arrived */
    int (*on_other)(void *user, const link_msg *m, int want);
    /* called with every message that went out (as encoded and signed), or NULL */
    void (*on_sent)(void *user, int type, const uint8_t *p, size_t n);
    void *user;
    int ack_timeout_ms, report_timeout_ms, retries;
    /* heartbeats */
    int heartbeats_on;
    int64_t hb_seq, next_hb_ms;
    /* what is known of the rig */
    int have_status, mode;
    int64_t status_seq, rig_last_seq; /* its last status counter; highest sequence it answered */
    gtmsg_rig_status_t status;  /* its last status taken */
    int64_t last_heard_ms;
    int check_two_rigs;         /* 0: status counters going back are not judged (stopping) */
    int64_t last_regress_ms;
    int regressions;
    /* the sequence in flight and its answers */
    int64_t seq;
    int have_ack, have_report;
    gtmsg_ack_t ack;
    gtmsg_report_t report;
    /* the previous sequence's answers: a different late one is a second rig */
    int64_t done_seq;
    int done_have_ack, done_have_report;
    gtmsg_ack_t done_ack;
    gtmsg_report_t done_report;
    long ignored_acks, ignored_reports;
    double cost_budget;         /* the next gains' cost_budget (0 = none; the session sets it) */
    int req_type;               /* the request in flight (gains or excite), for re-sends */
    union { gtmsg_gains_t gains; gtmsg_excite_t excite; } req;
    link_msg msg;               /* peer_wait's receive buffer */
    uint8_t sent[FWI_PAYLOAD_MAX]; /* the last message sent, as encoded and signed */
    size_t sent_len;
    char err[DAEMON_ERR_MAX];
} rig_peer;

static inline int64_t peer_now_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* A peer for rig `id` with its key (key_len 0: no authentication; key_name names it in errors)
 * and the config's timeouts and retries. -1 with err on a failed random source or bad key. */
int peer_init(rig_peer *p, const config *c, uint32_t id, const uint8_t *key, size_t key_len,
              const char *key_name, FILE *diag, volatile sig_atomic_t *stop, char *err,
              size_t errcap);
/* Opens [rig] link (host role; link traffic republished on [output] status_url where the
 * link does that) as the peer's own link, heartbeats on, and waits up to [safety]
 * report_timeout_ms for the rig's first status: PEER_GOT, PEER_TIMEOUT (p->err: "rig N
 * silent ..."), PEER_STOP or PEER_LINK. */
int peer_connect(rig_peer *p, const config *c);
/* Closes the link if the peer owns it. */
void peer_close(rig_peer *p);

/* Encodes m (a FWI_MSG_* struct), signs it and sends it: 0 sent, 1 held (gains or excite
 * before the signed session is established; the ack timeout re-sends), -1 with p->err.
 * p->sent holds the bytes that went out. */
int peer_send(rig_peer *p, int type, const void *m);
/* The next heartbeat (report_ack_seq: the highest report received). 0 or -1. */
int peer_heartbeat(rig_peer *p);
/* Heartbeat when one is due (heartbeats on). 0 or -1. */
int peer_tick(rig_peer *p, int64_t now);
/* Sends request m (FWI_MSG_GAINS or FWI_MSG_EXCITE, its seq set) and keeps it for the re-sends
 * of peer_await_ack / peer_await_report. 0 (sent or held) or -1. */
int peer_request(rig_peer *p, int type, const void *m);
/* The gains of episode `episode_id` with sequence p->seq — K (nu x nx row-major), x0, horizon,
 * and p->cost_budget as its cost_budget — as the request, not sent yet. */
void peer_prepare_gains(rig_peer *p, int64_t episode_id, int nx, int nu, const double *K,
                        const double *x0, int horizon);
/* Sends the request (again: the same sequence). 0 (sent or held) or -1. */
int peer_resend(rig_peer *p);
/* peer_prepare_gains, then peer_resend. */
int peer_send_gains(rig_peer *p, int64_t episode_id, int nx, int nu, const double *K,
                    const double *x0, int horizon);

/* The sequence after floor and after anything the rig answered. */
int64_t peer_next_seq(const rig_peer *p, int64_t floor);
/* seq is now the one acks and reports count for (the previous one's answers are kept). */
void peer_begin_seq(rig_peer *p, int64_t seq);

/* One received message m (of this peer's link): verified by the wire, then matched. A status
 * that establishes the signed session sends a heartbeat at once. PEER_TAKE_*. */
int peer_take(rig_peer *p, const link_msg *m, int64_t now);

/* Receives on the peer's own link until `want` arrives (PEER_GOT), or timeout / stop / link
 * failure, keeping the heartbeat going (PEER_WANT_SAFE ignores the stop flag). */
int peer_wait(rig_peer *p, int want, int timeout_ms);
/* Waits for the ack of p->seq, re-sending the request every ack_timeout_ms, `retries` times:
 * what names the request in the error ("gains seq 7 (evaluation 2)"), label in the diag line
 * ("seq 7"). The first send is peer_request's. PEER_GOT (ack, or report, arrived), PEER_STOP,
 * PEER_LINK. */
int peer_await_ack(rig_peer *p, const char *what, const char *label);
/* Waits for the report of p->seq, re-sending the request every report_timeout_ms `retries`
 * times (the rig answers a duplicate with its stored report, never a second run): what names
 * it in the error ("episode report for gains seq 7 (evaluation 2)"). PEER_GOT, PEER_STOP,
 * PEER_LINK. */
int peer_await_report(rig_peer *p, const char *what, const char *label);
/* After a transient refusal: waits up to 2 s for the rig to be IDLE. PEER_GOT (idle or not:
 * ask again), PEER_STOP, PEER_LINK. */
int peer_wait_idle(rig_peer *p);
/* One diag line of the rig's last status: its loop overruns and worst wake-up latency, its
 * swing-ups, falls and last homing time (nothing before a status). */
void peer_status_summary(const rig_peer *p, FILE *f);
/* Heartbeats off (the rig's watchdog then goes SAFE); waits up to 1.5 s for SAFE in its status
 * and says on diag whether it came. */
void peer_go_safe(rig_peer *p);

/* 1 for a refusal that burns the sequence but not the request: busy, no heartbeat yet, stale
 * sequence (ask again with a new sequence once the rig is idle). */
int peer_refusal_is_transient(int reason);
/* 1 for a report of an episode or experiment the rig never ran because its homing failed
 * (HOMING_TIMEOUT or HOMING_FAILED, steps 0): the rig's fault, not the gain's; the same request
 * runs again (a new sequence) once the rig is back. */
int peer_report_is_homing_fault(const gtmsg_report_t *rep);
/* 1 for a report aborted by a device fault (AMP_FAULT, STALL_DETECTED, STALL_ERROR): the
 * hardware needs a person; nothing more is sent. */
int peer_report_is_device_fault(const gtmsg_report_t *rep);
/* The journal's word for a report's abort reason: "homing-timeout", "amplifier-fault", ... */
void peer_reason_word(char *dst, size_t cap, int reason);
/* The session's stop message after a device-fault report of rig `rig` (what: "evaluation 3",
 * "experiment 2", "the nominal gain"): the rig, the fault, what to check, how to resume. */
void peer_device_fault_error(char *dst, size_t cap, uint32_t rig, const gtmsg_report_t *rep,
                             const char *what, const char *journal);
/* The session's stop message after `failures` consecutive homing failures of rig `rig`. */
void peer_homing_stop_error(char *dst, size_t cap, uint32_t rig, const gtmsg_report_t *rep,
                            int failures, const char *what, const char *journal);
/* The journal's view of a report: completed (no abort reason, J > 0 and finite) or aborted
 * with its reason; steps and the final state as the rig reported them. */
void peer_outcome_of_report(const gtmsg_report_t *rep, journal_eval *e);
/* 1 when a journaled outcome is an episode the rig stopped on its cost budget (aborted, reason
 * COST_BUDGET's word "cost-budget-passed"). */
int peer_outcome_is_budget(const journal_eval *e);
/* The journal's view of a refusal of the gains. */
void peer_outcome_of_refusal(const gtmsg_ack_t *a, uint32_t seq, journal_eval *e);

/* src with blanks, '=' and '*' as '-' (journal reasons have no blanks); "unknown" if empty */
void peer_clean_reason(char *dst, size_t cap, const char *src);

#ifdef __cplusplus
}
#endif
#endif
