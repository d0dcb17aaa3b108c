/* Reading an LCM log of rig-state messages (gtmsg rig_state_t) into episodes of (x, u) for
 * system identification.
 *
 * The log is any LCM event log (lcm-logger, `gaintune record`, `gaintune-sim --record`):
 * events are read with lcm/eventlog.h. An event counts when its channel is GT_RIG_STATE (or
 * ends with it: republished traffic may carry a prefix) and its payload decodes as rig_state_t
 * (fingerprint and length). Other channels (LCM_SELF_TEST, gains, ...) and fingerprint
 * mismatches are skipped and counted.
 * Episodes: consecutive events of one rig whose controller ticks increase by exactly 1 and whose
 * active_seq (the run or episode) stays the same form an episode; a tick gap, a repeated or
 * backward tick, or a change of active_seq ends it (gaintune-sim --record restarts the tick at
 * every run and numbers the runs in active_seq). Each pair of
 * consecutive samples (x_t, u_t) -> x_{t+1} in an episode is one transition (u_t is the input
 * applied at tick t, after saturation). Log timestamps are not used: the messages carry the
 * controller's own tick and clock (t_us, which the feeder below reads for the period).
 *
 * Errors name the file and the byte offset: an event cut short ("truncated event at byte N"),
 * bytes that are not an LCM event ("byte N: not an LCM event (no sync word 0xEDA1DA01)"), a
 * log with no usable rig_state_t ("no gtmsg.rig_state_t events: 12 on other channels, 3
 * fingerprint mismatches"), or dimensions other than the caller's.
 * Memory: streaming; the callback gets each transition; nothing is kept (the feeder below
 * keeps the identifier's fixed sample ring).
 */
#ifndef GT_HOST_RIG_LOG_H
#define GT_HOST_RIG_LOG_H

#include <stddef.h>
#include <stdint.h>

#include "gaintune/gt_sysid.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RIG_LOG_ERR_MAX 400

typedef struct rig_log_stats {
    long events;          /* events read */
    long used;            /* rig_state_t events of the wanted rig */
    long other_channel;   /* skipped: not a rig-state channel */
    long bad_fingerprint; /* skipped: rig-state channel, payload not a rig_state_t */
    long other_rig;       /* skipped: rig_id differs */
    long episodes;        /* episodes with >= 1 transition */
    long transitions;
} rig_log_stats;

/* Called for every transition; `episode` counts from 0. Non-zero return stops the read (the
 * call then fails with "stopped by the consumer" unless err was filled by it). */
typedef int (*rig_log_fn)(void *user, long episode, const double *x, const double *u,
                          const double *x_next);

/* Read PATH. rig_id < 0: any rig (the first one seen decides). nx, nu: the expected dimensions
 * (> 0), a mismatch is an error naming the offset. Returns 0, or -1 with err filled. */
int rig_log_read(const char *path, int rig_id, int nx, int nu, rig_log_fn fn, void *user,
                 rig_log_stats *stats, char *err, size_t errcap);

/* Sample-level callback: every used sample in file order; new_segment = 1 when it does not
 * continue the previous one (first sample, tick gap, new active_seq). Non-zero return stops. */
typedef int (*rig_log_sample_fn)(void *user, int new_segment, int64_t tick, int64_t t_us,
                                 const double *x, const double *u);

/* The system-ID feeder: every path that identifies from a rig-state log (gaintuned, the
 * studies, `gaintune sysid --log`) goes through rig_log_identify.
 *   reconstruct RIG_LOG_REBUILD: velocities rebuilt offline from the logged positions
 *     (gt_sysid_set_recon with `recon`; default layout [positions; their velocities] for even
 *     nx), so the rig's real-time velocity filter and the encoders' quantisation are undone and
 *     compensated (gaintune/gt_sysid.h); κ from the data (gt_sysid_kappa_*) unless
 *     kappa_from_data = 0. dt 0 = the control period from the log's controller clock t_us (the
 *     step between consecutive ticks; an uneven clock, > 1 % off the first step, is an error
 *     naming the tick);
 *   RIG_LOG_AUTO (default): rebuild when the log is an encoder log — a position of the layout
 *     moves only by whole multiples of one step (checked on its first 64 moves) — else face
 *     value (true-state logs, e.g. `gaintune-sim --record --no-quantize`, or states that are not
 *     encoder angles); dt_used reports which (0 = face value);
 *   RIG_LOG_FACE_VALUE: the logged state at face value (a diagnostic).
 *   window: transitions with |x_i| > window[i] at either end are skipped (default +inf). */
enum { RIG_LOG_FACE_VALUE = 0, RIG_LOG_REBUILD = 1, RIG_LOG_AUTO = 2 };
typedef struct rig_log_sysid_opts {
    int rig_id;                 /* < 0: any rig (the first one seen decides) */
    int reconstruct;            /* RIG_LOG_AUTO (default), RIG_LOG_REBUILD, RIG_LOG_FACE_VALUE */
    double dt;                  /* control period [s]; 0 = from the log */
    int kappa_from_data;        /* 1 (default): recon.kappa from gt_sysid_kappa_* on the log */
    gt_sysid_recon recon;       /* layout, window half-width, compensation (dt ignored) */
    double window[GT_MAX_NX];   /* state window, +inf = none */
} rig_log_sysid_opts;

void rig_log_sysid_opts_default(rig_log_sysid_opts *o, int nx);

/* Read PATH into id (gt_sysid_init'ed with the log's nx, nu; empty). Returns 0, or -1 with err
 * filled (the reader's errors above, the clock, a sample the identifier refused); dt_used and
 * kappa_used (may be NULL) get the period (0 for face value) and κ used. Reads the file twice
 * unless face value is asked for. The caller then calls gt_sysid_posterior, whose GT_E_DATA message names what the
 * data lack. */
int rig_log_identify(const char *path, const rig_log_sysid_opts *o, gt_sysid *id,
                     rig_log_stats *stats, double *dt_used, double *kappa_used, char *err,
                     size_t errcap);

#ifdef __cplusplus
}
#endif
#endif
