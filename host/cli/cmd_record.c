/* gaintune record --link URL --out LOG.lcm [--rig N] [--samples N] [--timeout-ms T]
 *
 * Records the rig-state stream of a rig, over any link, into an LCM event log that
 * `gaintuned` ([sysid] log) and `gaintune sysid` read.
 *
 * It only listens (and sends host heartbeats so the controller's watchdog stays fed): it
 * starts nothing. The excitation experiment itself is an episode the host commands (excite_t,
 * firmware_iface/PROTOCOL.md 6.6): gaintuned runs it through its link and records it when
 * [sysid] record = true, and `gaintune-sim --excite` runs it on the simulated rig in process.
 * This tool is for a stream something else drives (a rig's own program, another host), from
 * any link (serial and CAN included).
 *
 * The log is written to LOG.lcm.part and renamed on success, so a log that exists is complete.
 * Stops after --samples rig_state_t messages (default 2000) or when none arrived for
 * --timeout-ms (default 3000) after the last one; an empty recording is an error.
 */
#include <errno.h>
#include <lcm/eventlog.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fwi_proto.h"
#include "link/link.h"

static long long mono_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

int gt_cmd_record(int argc, char **argv) {
    const char *url = NULL, *out = NULL;
    long samples = 2000, timeout_ms = 3000, rig = 1;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--link") && i + 1 < argc) url = argv[++i];
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
        else if (!strcmp(argv[i], "--rig") && i + 1 < argc) rig = strtol(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--samples") && i + 1 < argc) samples = strtol(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--timeout-ms") && i + 1 < argc) timeout_ms = strtol(argv[++i], NULL, 10);
        else { url = NULL; break; }
    }
    if (!url || !out || samples < 2 || timeout_ms < 1) {
        fprintf(stderr, "usage: gaintune record --link URL --out LOG.lcm [--rig N] [--samples N] "
                        "[--timeout-ms T]\n  (records the rig_state_t stream of a rig; to run "
                        "the excitation experiment\n   on a rig and record it, use gaintuned with "
                        "[sysid] record = true)\n");
        return 2;
    }
    char part[1024];
    snprintf(part, sizeof part, "%s.part", out);
    link_error le;
    link_t *lk = link_open(url, LINK_ROLE_HOST, &le);
    if (!lk) { fprintf(stderr, "record: %s\n", le.text); return 1; }
    lcm_eventlog_t *log = lcm_eventlog_create(part, "w");
    if (!log) {
        fprintf(stderr, "record: %s: %s\n", part, strerror(errno));
        link_close(lk);
        return 1;
    }
    static link_msg m;
    long got = 0;
    long long hb_at = 0, last = mono_ms();
    int64_t hb_seq = 0;
    int rc = 0;
    while (got < samples) {
        long long t = mono_ms();
        if (t >= hb_at) {
            gtmsg_host_heartbeat_t hb;
            memset(&hb, 0, sizeof hb);
            hb.rig_id = (int32_t)rig;
            hb.seq = ++hb_seq;
            hb.host_time_us = t * 1000;
            uint8_t b[FWI_RIG_PAYLOAD_MAX];
            int n = fwi_msg_encode(FWI_MSG_HOST_HEARTBEAT, &hb, b, sizeof b);
            if (n < 0 || link_send(lk, FWI_MSG_HOST_HEARTBEAT, b, (size_t)n) != GT_OK) {
                fprintf(stderr, "record: %s\n", link_last_error(lk));
                rc = 1;
                break;
            }
            hb_at = t + 100;
        }
        if (t - last > timeout_ms) break;
        int r = link_recv(lk, &m, 50);
        if (r < 0) { fprintf(stderr, "record: %s\n", link_last_error(lk)); rc = 1; break; }
        if (r == 0 || m.type != FWI_MSG_RIG_STATE) continue;
        gtmsg_rig_state_t st;
        if (fwi_msg_decode(FWI_MSG_RIG_STATE, m.payload, m.len, &st) != FWI_OK || st.rig_id != rig)
            continue;
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        char *ch = (char *)fwi_channel(FWI_MSG_RIG_STATE);  /* the log's channel, as LCM names it */
        lcm_eventlog_event_t ev = {0, (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000,
                                   (int32_t)strlen(ch), (int32_t)m.len, ch, m.payload};
        if (lcm_eventlog_write_event(log, &ev)) {
            fprintf(stderr, "record: %s: write failed\n", part);
            rc = 1;
            break;
        }
        ++got;
        last = mono_ms();
    }
    lcm_eventlog_destroy(log);
    link_close(lk);
    if (!rc && got == 0) {
        fprintf(stderr, "record: no rig_state_t from rig %ld on %s within %ld ms (is the rig "
                        "streaming on that link?)\n", rig, url, timeout_ms);
        rc = 1;
    }
    if (rc) { unlink(part); return rc; }
    if (rename(part, out)) {
        fprintf(stderr, "record: %s: %s\n", out, strerror(errno));
        return 1;
    }
    printf("recorded %ld rig_state_t samples of rig %ld into %s\n", got, rig, out);
    return 0;
}
