/* gaintune-rig real-time support (prefix rig_rt_): the process set-up cyclictest uses
 * (mlockall, SCHED_FIFO) and the loop's timing statistics.
 * Wake-up latency of a tick = the time it started − the time it was due (an absolute
 * CLOCK_MONOTONIC slot, or the device's sample time); an overrun is a tick whose work ended
 * after the next tick was due. Latencies go into a fixed histogram of 1 µs bins up to
 * RIG_RT_HIST_US (larger ones in the last bin, their maximum kept exactly), so p50/p99 need no
 * allocation after init. */
#ifndef GT_RIG_RT_H
#define GT_RIG_RT_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RIG_RT_HIST_US 20000

typedef struct rig_rt_stats {
    uint64_t ticks;         /* ticks timed (paced ticks only) */
    uint64_t overruns;
    uint64_t max_ns;        /* worst wake-up latency */
    uint64_t sum_ns;
    uint32_t hist[RIG_RT_HIST_US + 1];
} rig_rt_stats;

/* mlockall(MCL_CURRENT | MCL_FUTURE) and SCHED_FIFO at priority (1..99). Each that is not
 * permitted is said on `warn` (one line each: what failed, why, and what to grant) and the
 * program goes on. Returns a bit set: 1 = memory locked, 2 = SCHED_FIFO. */
int rig_rt_setup(int priority, FILE *warn);

uint64_t rig_rt_now_ns(void);
/* Sleeps until the absolute CLOCK_MONOTONIC time t_ns. */
void rig_rt_sleep_until(uint64_t t_ns);

void rig_rt_stats_reset(rig_rt_stats *s);
void rig_rt_record(rig_rt_stats *s, uint64_t latency_ns, int overrun);
/* Latency quantile q in [0, 1] in µs (histogram resolution; the last bin reports max). */
double rig_rt_quantile_us(const rig_rt_stats *s, double q);

#ifdef __cplusplus
}
#endif
#endif
