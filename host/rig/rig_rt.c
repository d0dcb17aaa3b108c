/* rig_rt: see rig_rt.h. */
#include "rig/rig_rt.h"

#include <errno.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

int rig_rt_setup(int priority, FILE *warn)
{
    int got = 0;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) got |= 1;
    else if (warn)
        fprintf(warn, "gaintune-rig: warning: mlockall: %s: pages may fault during ticks "
                "(raise RLIMIT_MEMLOCK, e.g. `ulimit -l unlimited`, or grant CAP_IPC_LOCK)\n",
                strerror(errno));
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) got |= 2;
    else if (warn)
        fprintf(warn, "gaintune-rig: warning: SCHED_FIFO priority %d: %s: running at normal "
                "priority, overruns are counted (grant CAP_SYS_NICE, e.g. `sudo setcap "
                "cap_sys_nice,cap_ipc_lock+ep gaintune-rig`, or an rtprio limit)\n",
                priority, strerror(errno));
    return got;
}

uint64_t rig_rt_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

void rig_rt_sleep_until(uint64_t t_ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(t_ns / 1000000000ull);
    ts.tv_nsec = (long)(t_ns % 1000000000ull);
    /* clock_nanosleep returns the error number (EINTR on a signal): sleep on to the slot */
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

void rig_rt_stats_reset(rig_rt_stats *s) { memset(s, 0, sizeof *s); }

void rig_rt_record(rig_rt_stats *s, uint64_t latency_ns, int overrun)
{
    s->ticks++;
    s->sum_ns += latency_ns;
    if (latency_ns > s->max_ns) s->max_ns = latency_ns;
    uint64_t us = latency_ns / 1000u;
    s->hist[us > RIG_RT_HIST_US ? RIG_RT_HIST_US : us]++;
    if (overrun) s->overruns++;
}

double rig_rt_quantile_us(const rig_rt_stats *s, double q)
{
    if (!s->ticks) return 0;
    const uint64_t want = (uint64_t)(q * (double)(s->ticks - 1)) + 1;
    uint64_t seen = 0;
    for (int b = 0; b <= RIG_RT_HIST_US; b++) {
        seen += s->hist[b];
        if (seen >= want) return b == RIG_RT_HIST_US ? (double)s->max_ns / 1e3 : (double)b;
    }
    return (double)s->max_ns / 1e3;
}
