/* gaintuned's session: identify the model from the system-ID log, build the tuner (gt_tuner),
 * then evaluate until [tuner] evaluations are journaled — ask → verdict → journal intent → gains
 * → ack → report → journal the outcome → tell → journal the told cost — over one link to one
 * rig (several rigs: daemon_multi.c); then confirm the best: the nominal gain and the
 * [tuner] confirm_top cheapest distinct completed gains each run [tuner] confirm_episodes more
 * times as fresh episodes (V records; never told to the tuner), and the best is the candidate of
 * least mean over those episodes. Every step is crash-safe through
 * the journal, and a resume replays it through a fresh tuner. The safety rules (validation,
 * pre-check, sequences, retries, SAFE on stop) are listed in docs/DAEMON.md.
 * One session per process (static storage); not thread-safe. Errors: DAEMON_FAILED with one
 * line in err.
 */
#ifndef GT_HOST_DAEMON_H
#define GT_HOST_DAEMON_H

#include <signal.h>
#include <stdio.h>

#include "config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DAEMON_HEARTBEAT_MS 100
#define DAEMON_ERR_MAX 640

typedef enum daemon_result {
    DAEMON_DONE = 0,     /* all evaluations journaled; summary printed, outputs written */
    DAEMON_FAILED = 1,   /* a clear stop: err says why (rig silent, bad model, journal refused) */
    DAEMON_STOPPED = 2   /* stop requested (signal); resume by running again */
} daemon_result;

/* Test-only crash points: daemon_run returns DAEMON_STOPPED at once, without any cleanup
 * message to the rig, as if killed -9 there (the journal is what a kill would leave). */
typedef enum daemon_crash_point {
    DAEMON_CRASH_NONE = 0,
    DAEMON_CRASH_AFTER_INTENT,   /* intent on disk, gains not sent */
    DAEMON_CRASH_AFTER_SEND,     /* gains sent, no ack/report read */
    DAEMON_CRASH_AFTER_REPORT,   /* report received, evaluation not journaled */
    DAEMON_CRASH_AFTER_EVAL,     /* evaluation journaled and told, its box events not yet */
    DAEMON_CRASH_AFTER_JOURNAL,  /* evaluation journaled (E), the tuner not yet told */
    /* the confirmation episode crash_eval (1-based, in the order they are started) */
    DAEMON_CRASH_CONFIRM_AFTER_SEND,   /* its gains sent, no report read */
    DAEMON_CRASH_CONFIRM_AFTER_RECORD  /* its V record on disk */
} daemon_crash_point;

typedef struct daemon_opts {
    const config *cfg;
    volatile sig_atomic_t *stop; /* may be NULL */
    FILE *out;                   /* progress lines and the final summary (stdout) */
    FILE *diag;                  /* diagnostics (stderr); NULL = out */
    int quiet;                   /* 1: no progress lines (the final line is still printed) */
    daemon_crash_point crash_point; /* tests: crash at this point ... */
    int crash_eval;              /* ... of this evaluation number (1-based) */
} daemon_opts;

/* The config's tuner settings (config.tuner): what the session creates its tuner with. */
void daemon_tuner_settings(const config *c, gt_tuner_settings *ts);
/* The episode the tuner's pre-check predicts: [rig] x0 and horizon, [task] x_limit and u_limit
 * (none when not given). */
void daemon_tuner_episode(const config *c, gt_tuner_episode *e);

/* Runs (or resumes) the session the config describes. err (DAEMON_ERR_MAX) gets one line on
 * DAEMON_FAILED. The final stdout line on DAEMON_DONE is, with the confirmation off
 * ([tuner] confirm_top or confirm_episodes = 0),
 *   best_cost=<J> eta=<(J - J_ref)/J_ref> evaluations=<n> hard=<h>
 * with J the least J of a completed episode, J_ref = [task] lqr_cost when given, else the cost
 * of the [sysid] gain (the rig's balance gain) measured on the rig once before evaluation 1
 * (journaled: N record), else the initial policy's J when it completed (a line before it says
 * which); nan where undefined. With the confirmation on,
 *   best_cost=<mean> best_episodes=<m> best_sd=<sd> nominal_cost=<mean> noise=<sd> eta=<e>
 *   evaluations=<n> hard=<h>
 * (one line): the candidate of least mean over its m confirmation episodes, their sample sd, the
 * nominal candidate's mean (inf when one of its episodes aborted), the pooled per-episode sd of
 * all candidates, and eta = best mean / nominal mean - 1 (when the nominal candidate has a
 * finite mean; else relative to J_ref as above). h: the hard episodes (io/hard_episode.h) of the
 * session: every episode run on the rig (evaluations, the nominal gain's, confirmations) that
 * aborted, or completed above 3 J_ref; counted from the journal. */
daemon_result daemon_run(const daemon_opts *o, char *err, size_t errcap);

#ifdef __cplusplus
}
#endif
#endif
