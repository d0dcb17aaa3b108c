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
 * applied at tick t, after saturation). Log timestamps are not used (FACTS.md).
 *
 * Errors name the file and the byte offset: an event cut short ("truncated event at byte N"),
 * bytes that are not an LCM event ("byte N: not an LCM event (no sync word 0xEDA1DA01)"), a
 * log with no usable rig_state_t ("no gtmsg.rig_state_t events: 12 on other channels, 3
 * fingerprint mismatches"), or dimensions other than the caller's.
 * Memory: streaming; the callback gets each transition; nothing is kept.
 */
#ifndef GT_HOST_RIG_LOG_H
#define GT_HOST_RIG_LOG_H

#include <stddef.h>
#include <stdint.h>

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

#ifdef __cplusplus
}
#endif
#endif
