/* gaintuned's session: identify → select the domain → start from the MAP LQR → loop
 *   suggest → validate → pre-check → journal intent → send gains → ack → report → journal → observe
 * over one link to one rig, with the journal making every step crash-safe (docs/DAEMON.md).
 * The method pipeline (domain, BO, z → K, validation and pre-check verdicts, penalties) is
 * host/tuner.h, the code the paper studies run; the config's [tuner]/[precheck] keys map onto
 * tuner_settings, and a resume replays the journal through tuner_ask/tuner_tell in order.
 *
 * Safety rules the loop enforces (each is tested in tests/daemon_test.c or tests/sys_daemon_*):
 *  - nothing leaves unvalidated: K finite, nu x nx, every |K_ij| <= k_abs_max, z inside the
 *    current box (hard-box methods); a K that fails is journaled "rejected-invalid" with the
 *    penalty and never sent;
 *  - model pre-check: P[rho(A - B K) >= 1] over the session's posterior models (drawn once)
 *    above the threshold → never sent, journaled "rejected-precheck" (reason
 *    predicted-unstable) with the penalty; the initial policy is always checked, never refused;
 *  - the gains' sequence number is journaled (intent) before the message is sent; after a crash
 *    the episode is re-requested with a NEW, higher sequence (above both the journal's and the
 *    rig's last answered one), and reports of any other sequence are ignored, so an episode is
 *    never counted twice;
 *  - no ack within ack_timeout_ms or no report within report_timeout_ms → the SAME sequence is
 *    re-sent (the rig answers a duplicate with its stored ack/report, never a second episode)
 *    up to `retries` times, then the session stops with a message naming the sequence;
 *  - penalty for rejected/aborted episodes: [tuner] penalty, default the initial policy's cost;
 *  - a stop request (SIGINT/SIGTERM set *stop) is honoured between steps and inside every wait:
 *    the current journal write completes (writes are never interrupted), host heartbeats stop so
 *    the rig's watchdog aborts any episode and enters SAFE (confirmed from rig_status when the
 *    rig reports it), and daemon_run returns DAEMON_STOPPED. The journal resumes it later.
 * Host heartbeats are sent every DAEMON_HEARTBEAT_MS while the session runs.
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
    DAEMON_CRASH_AFTER_EVAL      /* evaluation journaled, not yet observed */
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

/* Runs (or resumes) the session the config describes. err (DAEMON_ERR_MAX) gets one line on
 * DAEMON_FAILED. The final stdout line on DAEMON_DONE is
 *   best_cost=<J> eta=<(J - J_ref)/J_ref> evaluations=<n>
 * with J_ref = [task] lqr_cost when given, else the initial policy's cost (a line before it
 * says which). */
daemon_result daemon_run(const daemon_opts *o, char *err, size_t errcap);

#ifdef __cplusplus
}
#endif
#endif
