/* gaintuned's session internals, shared by daemon.c (model, tuner, the one-rig evaluation loop),
 * daemon_multi.c (several rigs), daemon_excite.c (the excitation experiment recorded into the
 * system-ID log), daemon_eval.c (an evaluation's journal record, the tell, box events),
 * daemon_resume.c (journal open, replay and resume) and daemon_report.c (status messages,
 * progress lines, best and eta, summary, best K, plot). The rigs' protocol state is in their
 * rig_peer (rig_peer.h); the session holds the one-rig session's peer. One sess per process
 * (static storage: it holds the journal). Functions returning int give 0 or -1 with s->err
 * filled by fail().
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
#include "rig_peer.h"
#include "fwi_proto.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"
#include "io/journal.h"
#include "io/rig_log.h"
#include "link/link.h"

/* tuner_status_t.state */
enum { ST_IDLE = 0, ST_SYSID = 1, ST_DOMAIN = 2, ST_OPT = 3, ST_DONE = 4, ST_FAILED = 5 };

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
    link_t *status_lk;         /* publishes the tuner status, or NULL */
    /* model */
    gt_sysid sid;
    gt_sysid_post post;
    rig_log_stats log_stats;
    long outside_window;       /* transitions left out by [sysid] state_window */
    gt_calib *cal;             /* the log's calibration data, until the tuner is created */
    journal_scale scale;       /* the posterior scale c the tuner used (present = 1) */
    gt_tuner *tu;              /* the method pipeline, shared with the studies */
    gt_tuner_query q;          /* the pending evaluation (one rig) */
    uint64_t fingerprint;
    /* session */
    journal j;
    rig_peer rig;              /* the one rig (and the excitation's): link and protocol state */
    sess_rec rec;
    int dda_events, n_rejected;
    int homing_failures;       /* consecutive homing failures of the rig (one rig) */
    int confirm_ep;            /* one rig: the confirmation episode in flight (1-based), or 0 */
    double last_cost;
    int64_t status_seq;        /* tuner_status_t sent */
    uint32_t status_rig;       /* rig id of the next tuner status (0: [rig] rig_id) */
    char err[DAEMON_ERR_MAX];
} sess;

static inline int64_t now_ms(void) { return peer_now_ms(); }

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
    return !s->confirm_ep && s->o->crash_point == p && (uint32_t)s->o->crash_eval == eval;
}

/* The confirmation episode in flight (s->confirm_ep) is the test's crash point p. */
static inline int crash_confirm(const sess *s, daemon_crash_point p) {
    return s->confirm_ep && s->o->crash_point == p && s->o->crash_eval == s->confirm_ep;
}

#define SESS_GO_ON (-1) /* a step's "go on": not a daemon_result */

/* The one rig's link opened and its first status heard: SESS_GO_ON, or how the session ends. */
static inline int session_connect(sess *s) {
    int r = peer_connect(&s->rig, s->c);
    if (r == PEER_GOT) return SESS_GO_ON;
    fail(s, "%s", s->rig.err);
    if (r == PEER_STOP) { peer_go_safe(&s->rig); return DAEMON_STOPPED; }
    return DAEMON_FAILED;
}

/* daemon_excite.c */
/* Before identification: checks a journaled log against the file, and when the log is missing
 * and [sysid] record is on, runs the experiments on the rig (connecting it) and records the
 * log. SESS_GO_ON, or how the session ends. */
int excite_before_sysid(sess *s);
/* After the journal is open: the S record of the log (once per journal). 0 or -1. */
int excite_journal(sess *s);

/* daemon_eval.c */
/* The journal record of query q as evaluation eval, before its outcome is known (the verdict's
 * status and reason when the tuner rejected it). */
void eval_of_query(const sess *s, const gt_tuner_query *q, uint32_t eval, journal_eval *e);
/* The cost_budget of evaluation eval's gains: [tuner] cost_budget × eta's reference cost
 * (report_best) for evaluations after the initial policy once the reference is known; 0 (no
 * budget) otherwise, for the nominal gain's episode (eval 0) and the initial policy (eval 1). */
double eval_cost_budget(const sess *s, uint32_t eval);
/* Tells the tuner a journaled outcome, the same call live and on resume: J, the steps the rig
 * ran and its final state as journaled, or the censored cost of a budget stop
 * (gt_tuner_tell_censored with eval_cost_budget); *cost = the told cost. */
gt_status eval_tell(sess *s, const gt_tuner_query *q, const journal_eval *e, double *cost);
/* Journals the tuner's box events with their kind (resuming: skips the first *skip already
 * journaled). 0 or -1. */
int eval_journal_events(sess *s, int resuming, int *skip);
/* One finished evaluation (run or rejected): its E record on disk, then the tell, its T record,
 * the box events and the progress line. 0, 1 (a test crash point) or -1. */
int eval_finish(sess *s, const gt_tuner_query *q, journal_eval *e);
/* The message of a refused tell of evaluation e (live or on resume). -1. */
int eval_tell_failed(sess *s, const gt_tuner_query *q, const journal_eval *e, gt_status st,
                     const char *when);

/* daemon_resume.c */
/* Before the journal is opened: -1 (the message names the journal and both values) when the
 * journal to resume holds another posterior scale c than this session's tuner uses. */
int resume_check_scale(sess *s);
/* Opens (or creates) the journal and replays it, in order, through the fresh tuner. */
int resume_journal(sess *s);
/* After the journal is open: the C record of this session's c (once per journal). 0 or -1. */
int resume_note_scale(sess *s);

/* daemon_multi.c: the session with [rig] rig_ids of more than one rig (after the model and
 * the tuner are set up): journal replay in completion order, then every idle rig gets work. */
daemon_result multi_session(sess *s);

/* daemon_confirm.c: the confirmation of the best, all of it derived from the journal (its E, N
 * and V records) and [tuner] confirm_top, confirm_episodes. Candidates: first the nominal one
 * (the reference of eta: the N record's gain when it completed and no [task] lqr_cost is
 * given, else evaluation 1, the MAP LQR, when it completed), then the confirm_top cheapest
 * completed evaluations by their one observed J (ties: earliest) whose gain differs from every
 * candidate's so far; only gains within the tuner's k_abs_max and finite. Each runs
 * confirm_episodes episodes; one that does not complete (aborted, refused) takes its candidate
 * out (mean inf). The selection episode is not part of the mean. */
#define CONFIRM_MAX_CANDIDATES (CONFIG_CONFIRM_TOP_MAX + 1)
typedef struct confirm_cand {
    uint32_t eval;             /* its evaluation, or 0 = the N record's gain */
    const double *K;           /* its gain (nu x nx), in the journal */
    double J_sel;              /* the J of the episode that made it a candidate */
    int n;                     /* its V records of status ok */
    int out;                   /* a V record of it did not complete */
    double mean, sd, ss;       /* over its ok V records: mean (inf when out, NAN when none),
                                  sample sd (NAN below 2), sum of squared deviations */
} confirm_cand;
typedef struct confirm_plan {
    int on;                    /* confirm_top > 0 and confirm_episodes > 0 */
    int episodes;              /* confirm_episodes */
    int n;                     /* candidates */
    int nominal;               /* index of the nominal candidate, or -1 (none completed) */
    int done;                  /* V records of these candidates */
    confirm_cand c[CONFIRM_MAX_CANDIDATES];
} confirm_plan;
typedef struct confirm_result {
    int best;                  /* candidate of least mean (ties: first), or -1 */
    double mean, sd;           /* its mean and sd */
    int episodes;              /* its ok V records */
    double nominal;            /* the nominal candidate's mean (inf: out; NAN: none) */
    double noise;              /* pooled per-episode sd of the candidates not out (NAN: none) */
} confirm_result;
void confirm_plan_of(const sess *s, confirm_plan *p);
/* The candidate the next confirmation episode is for (the fewest episodes journaled plus
 * inflight[i] running, NULL = none; ties: first), or -1 when none needs one. */
int confirm_next(const confirm_plan *p, const int *inflight);
/* Index of the candidate of evaluation eval (0: the nominal gain), or -1. */
int confirm_index(const confirm_plan *p, uint32_t eval);
void confirm_result_of(const confirm_plan *p, confirm_result *r);
/* The outcome e of a confirmation episode of candidate eval journaled (V record), its progress
 * line. 0, 1 (a test crash point) or -1. */
int confirm_finish(sess *s, uint32_t eval, const journal_eval *e);
/* One line per candidate (before the summary). */
void confirm_print(sess *s);

/* daemon_report.c */
/* The best and eta the session reports. Before the confirmation is complete (or with it off):
 * best = the completed evaluation of least J (journal_best); J_ref = [task] lqr_cost when
 * given, else the N record's J when it completed, else the initial policy's J when it
 * completed; eta = (best - J_ref) / J_ref. Once every candidate is confirmed: best = the
 * confirmed candidate of least mean, eta = best / the nominal candidate's mean - 1 (relative to
 * J_ref when that mean is not finite). NAN where undefined. */
typedef struct report_figures {
    const double *K;           /* the best gain (nu x nx), or NULL */
    uint32_t eval;             /* its evaluation (0: the nominal gain) */
    double best, ref, eta;     /* ref: J_ref */
    int confirmed;             /* 1: best and eta are the confirmation's (res holds it) */
    confirm_result res;
} report_figures;
void report_best(const sess *s, report_figures *f);
/* The hard episodes of the session, counted from the journal (io/hard_episode.h; the factor
 * applies to J_ref): E, N and V records of episodes that ran on the rig. */
int report_hard(const sess *s);
void report_status(sess *s, int state);            /* tuner_status_t on the status link, if any */
void report_progress(sess *s, const journal_eval *e); /* one line per evaluation */
void report_scale(sess *s, const gt_tuner_info *ti); /* the posterior scale line at start */
daemon_result report_finish(sess *s);              /* end record, best K, plot, summary */

#endif
