/* gaintuned's session internals, shared by daemon.c (model, tuner, the evaluation loop),
 * daemon_rig.c (the rig session: heartbeats, gains, ack, report, retries), daemon_excite.c
 * (the excitation experiment recorded into the system-ID log), daemon_replay.c
 * (journal open, replay and resume) and daemon_report.c (status messages, progress lines,
 * summary, best K, plot). One sess per process (static storage: it holds the journal).
 * Functions returning int give 0 or -1 with s->err filled by fail().
 */
#ifndef GT_HOST_DAEMON_INTERNAL_H
#define GT_HOST_DAEMON_INTERNAL_H

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <time.h>

#include <lcm/eventlog.h>

#include "daemon.h"
#include "daemon_wire.h"
#include "fwi_proto.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"
#include "io/journal.h"
#include "io/rig_log.h"
#include "link/link.h"

/* tuner_status_t.state */
enum { ST_IDLE = 0, ST_SYSID = 1, ST_DOMAIN = 2, ST_OPT = 3, ST_DONE = 4, ST_FAILED = 5 };
/* rig_pump results and what it waits for */
enum { P_GOT = 0, P_TIMEOUT, P_STOP, P_LINK };
enum { W_STATUS, W_ACK, W_REPORT, W_SAFE, W_STATE_END };
/* rig_run_episode results */
enum { EP_DONE = 0, EP_REJECTED, EP_STOP, EP_FAIL, EP_CRASH };

/* The excitation being recorded (daemon_excite.c). */
typedef struct sess_rec {
    lcm_eventlog_t *log;       /* the log's .part file while recording, else NULL */
    int64_t seq, id;           /* the experiment in flight: sequence, experiment id */
    int64_t end_tick;          /* its report's tick_end (-1 until the report) */
    int seen_end;              /* the rig_state of the ending tick arrived */
    long samples, total;       /* rig_state_t recorded: this experiment, all of them */
    int64_t first_tick, last_tick; /* ticks of this experiment's first and last sample */
    int write_failed;
    int experiments;           /* experiments recorded */
    int64_t seq_first, seq_last;
    int recorded;              /* 1: this process recorded the log */
    double K[GT_MAX_NX * GT_MAX_NU]; /* the dither gain ([sysid] gain), nu x nx */
} sess_rec;

typedef struct sess {
    const config *c;
    const daemon_opts *o;
    FILE *out, *diag;
    link_t *lk;
    link_t *status_lk;         /* publishes the tuner status, or NULL */
    /* model */
    gt_sysid sid;
    gt_sysid_post post;
    rig_log_stats log_stats;
    gt_calib *cal;             /* the log's calibration data, until the tuner is created */
    journal_scale scale;       /* the posterior scale c the tuner used (present = 1) */
    gt_tuner *tu;              /* the method pipeline, shared with the studies */
    gt_tuner_query q;          /* the pending evaluation */
    uint64_t fingerprint;
    /* session */
    journal j;
    int64_t hb_seq, next_hb_ms;
    int heartbeats_on;
    int64_t rig_last_seq;
    int rig_mode, have_status;
    int64_t cur_seq;
    int have_ack, have_report;
    gtmsg_ack_t ack;
    gtmsg_report_t report;
    long ignored_reports, ignored_acks;
    int64_t status_seq;
    int dda_events, n_rejected;
    double last_cost;
    long outside_window;       /* transitions left out by [sysid] state_window */
    int64_t done_seq;          /* the previous sequence and its answers */
    int done_have_ack, done_have_report;
    gtmsg_ack_t done_ack;
    gtmsg_report_t done_report;
    int64_t status_seq_seen;   /* last rig_status.seq, to spot two rigs with one id */
    int64_t last_regress_ms;
    int regressions;
    link_msg msg;
    sess_rec rec;
    uint32_t status_rig;       /* rig id of the next tuner status (0: [rig] rig_id) */
    daemon_wire wire;          /* signed session, report acks, rejected-input counters */
    char err[DAEMON_ERR_MAX];
} sess;

static inline int64_t now_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static inline int fail(sess *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static inline int fail(sess *s, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->err, sizeof s->err, fmt, ap);
    va_end(ap);
    return -1;
}

static inline int stop_requested(const sess *s) { return s->o->stop && *s->o->stop; }

static inline int crash_here(const sess *s, daemon_crash_point p, uint32_t eval) {
    return s->o->crash_point == p && (uint32_t)s->o->crash_eval == eval;
}

/* src with blanks, '=' and '*' as '-' (journal reasons have no blanks); "unknown" if empty */
static inline void clean_reason(char *dst, size_t cap, const char *src) {
    size_t n = 0;
    for (; *src && n + 1 < cap; ++src)
        dst[n++] = (*src == ' ' || *src == '\t' || *src == '=' || *src == '*') ? '-' : *src;
    dst[n] = 0;
    if (!n) snprintf(dst, cap, "unknown");
}

/* daemon_rig.c */
/* Receive until `want` arrives (P_GOT), or timeout / stop / link failure, keeping the
 * heartbeat going; every rig_status updates what is known of the rig. */
int rig_pump(sess *s, int want, int timeout_ms);
/* One episode of evaluation `eval`: intent journaled, gains sent until acked, report awaited
 * (same sequence re-sent on silence); fills e->seq, status, J and reason. EP_* result. */
int rig_run_episode(sess *s, uint32_t eval, const double *z, const double *K, journal_eval *e);
/* Heartbeats off (the rig's watchdog then goes SAFE); waits for SAFE in its status. */
void rig_go_safe(sess *s);
/* Encodes and sends one message (0, or -1 with s->err). */
int rig_send_msg(sess *s, int type, const void *m);
/* seq is now the one acks and reports count for (the previous one's answers are kept to spot
 * a second rig answering for it). */
void rig_begin_seq(sess *s, int64_t seq);
/* After a transient refusal: waits up to 2 s for the rig to be IDLE. EP_DONE, EP_STOP, EP_FAIL. */
int rig_wait_idle(sess *s);

/* daemon.c */
/* Opens the link and waits for the rig's first status: SESS_GO_ON, or how the session ends. */
int daemon_connect_rig(sess *s);
#define SESS_GO_ON (-1)

/* daemon_excite.c */
/* Before identification: checks a journaled log against the file, and when the log is missing
 * and [sysid] record is on, runs the experiments on the rig (connecting it) and records the
 * log. SESS_GO_ON, or how the session ends. */
int excite_before_sysid(sess *s);
/* After the journal is open: the S record of the log (once per journal). 0 or -1. */
int excite_journal(sess *s);
/* Records an excite_t payload as it went out (while recording). */
void excite_log_sent(sess *s, const uint8_t *payload, size_t len);
/* rig_pump's rig_state_t handler: records the experiment's ticks; 1 when want is W_STATE_END
 * and the ending tick has arrived. */
int excite_on_state(sess *s, int want);

/* daemon_replay.c */
/* Open (or resume) the journal and replay it, in order, through the fresh tuner. */
int replay_open_journal(sess *s);
/* The journal's status and reason of a verdict (GT_TUNER_RUN: untouched). */
void replay_journal_verdict(const gt_tuner_query *q, journal_eval *e);
/* Tells the tuner a journaled outcome, the same call live and on resume; *cost = told cost. */
gt_status replay_tell(sess *s, const gt_tuner_query *q, const journal_eval *e, double *cost);
/* Journals the tuner's DDA/VD events (replaying: skip the first *skip already journaled). */
int replay_journal_events(sess *s, int replaying, int *skip);

/* Before the journal is opened: -1 (the message names the journal and both values) when the
 * journal to resume holds another posterior scale c than this session's tuner uses. */
int replay_check_scale(sess *s);
/* After the journal is open: the C record of this session's c (once per journal). 0 or -1. */
int replay_journal_scale(sess *s);

/* daemon_multi.c: the session with [rig] rig_ids of more than one rig (after the model and
 * the tuner are set up): journal replay in completion order, then every idle rig gets work. */
daemon_result multi_session(sess *s);

/* daemon_report.c */
void report_status(sess *s, int state);            /* tuner_status_t on the status link, if any */
void report_progress(sess *s, const journal_eval *e); /* one line per evaluation */
void report_setup(sess *s);                        /* sysid and domain lines after setup */
void report_scale(sess *s, const gt_tuner_info *ti); /* the posterior scale line at start */
daemon_result report_finish(sess *s);              /* end record, best K, plot, summary */

/* The journal record of query q as evaluation eval, before its outcome is known (daemon.c). */
void eval_of_query(const sess *s, const gt_tuner_query *q, uint32_t eval, journal_eval *e);

#endif
