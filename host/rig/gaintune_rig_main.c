/* gaintune-rig: firmware_iface's controller against a device chosen by URL, serving gaintuned
 * on a link (usage: rig_args.c; the loop: rig_loop.h; devices: rig_dev.h; docs/RIG.md).
 * Exit status: 0 stopped (signal, --duration, the host closed the link); 1 the link failed;
 * 2 bad arguments or configuration; 3 the device failed (open, start, read or write);
 * 4 the device reported a fault (amplifier fault, stall). Every path leaves the device at 0 V
 * with the amplifier off. */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "link/link.h"
#include "rig/rig_args.h"
#include "rig/rig_dev.h"
#include "rig/rig_guard.h"
#include "rig/rig_loop.h"
#include "rig/rig_rt.h"

static volatile sig_atomic_t g_stop = 0;
static void on_signal(int sig) { (void)sig; g_stop = 1; }

/* The rig line, then the controller's counters (the last line: scripts read it). */
static void summary(const rig_args *a, const rig_loop *lp, const link_t *l)
{
    const fwi_ctrl_stats *cs = fwi_ctrl_get_stats(rig_loop_ctrl(lp));
    const rig_loop_counters *n = rig_loop_get_counters(lp);
    const rig_rt_stats *t = rig_loop_timing(lp);
    (void)l;
    fprintf(stderr,
            "gaintune-rig: rig %s reset=%s homings=%u swingups=%u teleports=%u homing_s_mean=%.3f "
            "homing_s_max=%.3f ticks=%llu timed=%llu overruns=%llu tx_dropped=%llu latency_us_p50=%.0f "
            "latency_us_p99=%.0f latency_us_max=%.1f\n",
            a->device, a->loop.teleport ? "teleport" : "physical", n->homings, n->swingups, n->teleports,
            n->homings ? n->homing_s_total / n->homings : 0.0, n->homing_s_max,
            (unsigned long long)n->ticks, (unsigned long long)t->ticks,
            (unsigned long long)t->overruns, (unsigned long long)n->tx_dropped, rig_rt_quantile_us(t, 0.5),
            rig_rt_quantile_us(t, 0.99), (double)t->max_ns / 1e3);
    fprintf(stderr,
            "gaintune-rig: stopped: %u accepted, %u rejected, %u completed, %u aborted, "
            "%llu send errors, %u reports repeated; refused: %u crc, %u framing, %u oversize, "
            "%u fingerprint, %u foreign, %u auth, %u stale\n",
            cs->n_accepted, cs->n_rejected, cs->n_completed, cs->n_aborted,
            (unsigned long long)n->send_errors, cs->n_report_repeats, cs->n_crc, cs->n_framing,
            cs->n_oversize, cs->n_fingerprint, cs->n_foreign, cs->n_auth, cs->n_stale);
}

int main(int argc, char **argv)
{
    rig_args a;
    char err[RIG_ARGS_ERR_CAP];
    const int pr = rig_args_parse(argc, argv, &a, err);
    if (pr == 1) return 0;
    if (pr != 0) {
        fprintf(stderr, "gaintune-rig: %s\n", err);
        return 2;
    }
    const char *rest = NULL;
    const rig_dev_ops *ops = rig_dev_find(a.device, &rest, err);
    if (a.guard && ops->guard_reset && rig_guard_start(ops, rest, &a.dev, a.device, err) != 0) {
        fprintf(stderr, "gaintune-rig: %s\n", err);
        return 3;
    }
    rig_dev *dev = rig_dev_open(a.device, &a.dev, err);
    if (!dev) {
        fprintf(stderr, "gaintune-rig: %s\n", err);
        return 3;
    }
    if (dev->info.plant[0] && strcmp(dev->info.plant, a.plant)) {
        fprintf(stderr, "gaintune-rig: device %s is a %s, the configuration a %s\n", a.device,
                dev->info.plant, a.plant);
        dev->ops->close(dev);
        return 2;
    }
    link_error lerr;
    link_t *l = link_open(a.link, LINK_ROLE_RIG, &lerr);
    if (!l) {
        fprintf(stderr, "gaintune-rig: %s\n", lerr.text);
        dev->ops->close(dev);
        return 2;
    }
    rig_loop *lp = rig_loop_create(&a.loop, dev, l, err);
    if (!lp) {
        fprintf(stderr, "gaintune-rig: %s\n", err);
        link_close(l);
        dev->ops->close(dev);
        return 2;
    }
    if (dev->ops->start(dev, err) != 0) {
        fprintf(stderr, "gaintune-rig: %s\n", err);
        rig_loop_destroy(lp);
        link_close(l);
        dev->ops->close(dev);
        return 3;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    const int paced = dev->info.paced || !dev->info.simulated || a.loop.realtime;
    if (a.rt && paced) (void)rig_rt_setup(a.priority, stderr);
    fprintf(stderr, "gaintune-rig: %s rig %d on %s, device %s (dt %g s, homing %s, %s%s)\n",
            a.plant, (int)a.loop.ctrl.rig_id, a.link, a.device, a.loop.ctrl.dt,
            a.loop.teleport ? "by teleport" : "physical",
            paced ? "real time" : "episodes as fast as possible",
            a.key_file ? ", signed sessions" : "");
    const rig_exit ex = rig_loop_run(lp, &g_stop);
    summary(&a, lp, l);
    int rc = 0;
    switch (ex) {
    case RIG_EXIT_SIGNAL:
    case RIG_EXIT_DURATION: break;
    case RIG_EXIT_HOST_CLOSED:
        fprintf(stderr, "gaintune-rig: the host closed link %s (%s): stopping\n", a.link,
                link_last_error(l));
        break;
    case RIG_EXIT_LINK:
        fprintf(stderr, "gaintune-rig: link %s failed: %s\n", a.link, link_last_error(l));
        rc = 1;
        break;
    case RIG_EXIT_DEVICE:
        fprintf(stderr, "gaintune-rig: device %s: %s; stopped safely (0 V, amplifier off)\n",
                a.device, rig_loop_detail(lp));
        rc = 3;
        break;
    case RIG_EXIT_FAULT:
        fprintf(stderr, "gaintune-rig: device %s: %s; stopped safely (0 V, amplifier off)\n",
                a.device, rig_loop_detail(lp));
        rc = 4;
        break;
    }
    rig_loop_destroy(lp);
    link_close(l);
    dev->ops->close(dev);
    return rc;
}
