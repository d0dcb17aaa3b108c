/* gaintune-linkcat — send or receive gaintune messages on any link; a probe for rigs and the
 * traffic source/sink of the link system tests (tests/sys_link_*.sh).
 *
 *   gaintune-linkcat --url URL --role host|rig|monitor --send TYPE [--count N] [--interval-ms I]
 *                    [--start-ms S]    (wait S ms after opening, e.g. for a peer to connect)
 *   gaintune-linkcat --url URL --role host|rig|monitor --recv [--count N] [--idle-ms T] [--print]
 *   either with [--republish LCM_URL] (link_settings.republish_url: serial and CAN traffic is
 *   republished there)
 *
 * TYPE is gains, ack, report, rig_state, rig_status, host_heartbeat or tuner_status.
 * --send sends N (default 10) messages numbered 1..N (the type's seq field; tick for rig_state)
 * whose every other field is a fixed function of that number, so a receiver can rebuild the
 * exact bytes each one must have.
 * --recv takes messages until N have arrived (default: no limit) or none arrived for T ms
 * (default 2000), decodes each (fwi_msg_decode), rebuilds the expected encoding from its number
 * and compares byte for byte. It prints one line
 *   linkcat received=N valid=N corrupt=N duplicates=N unique=N first=A last=B foreign=N
 * (foreign: messages on channels that are not gaintune's, e.g. LCM_SELF_TEST, skipped) where
 * corrupt counts messages that decoded but differ from what their number implies, or did
 * not decode at all (what an undetected transmission error looks like), and duplicates counts
 * (type, number) pairs seen before. --print also prints each message as `CHANNEL seq=N len=N ok|CORRUPT`.
 * Exit status 0, 1 on a link error (one line on stderr naming the URL), 2 for bad usage.
 */
#define _DEFAULT_SOURCE
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fwi_proto.h"
#include "link/link.h"

#define SEEN_MAX 16384  /* message numbers tracked per type for duplicates */

static int type_by_name(const char *s) {
    for (int t = FWI_MSG_TYPE_MIN; t <= FWI_MSG_TYPE_MAX; ++t)
        if (!strcmp(s, fwi_type_name(t))) return t;
    return -1;
}

typedef union any_msg {
    gtmsg_gains_t g; gtmsg_ack_t a; gtmsg_report_t r; gtmsg_rig_state_t st;
    gtmsg_rig_status_t ss; gtmsg_host_heartbeat_t hb; gtmsg_tuner_status_t ts;
} any_msg;

/* The message number n of a type: every field a fixed function of n. */
static void build(int type, int64_t n, any_msg *m) {
    memset(m, 0, sizeof *m);
    switch (type) {
    case FWI_MSG_GAINS:
        m->g.rig_id = 1; m->g.seq = n; m->g.episode_id = n; m->g.n_x = 4; m->g.n_u = 1;
        for (int j = 0; j < 4; ++j) m->g.K[0][j] = (double)n + 0.001 * j;
        m->g.x0[0] = 0.1; m->g.horizon = 100;
        break;
    case FWI_MSG_ACK: m->a.rig_id = 1; m->a.seq = n; m->a.episode_id = n; m->a.accepted = 1; m->a.tick = 10 * n; break;
    case FWI_MSG_REPORT:
        m->r.rig_id = 1; m->r.seq = n; m->r.episode_id = n; m->r.cost = 1.5 * (double)n; m->r.steps = 100;
        m->r.n_x = 4; m->r.x_final[0] = 1e-3 * (double)n; m->r.tick_start = n; m->r.tick_end = n + 100;
        break;
    case FWI_MSG_RIG_STATE:
        m->st.rig_id = 1; m->st.tick = n; m->st.t_us = 1000 * n; m->st.n_x = 4; m->st.n_u = 1;
        for (int j = 0; j < 4; ++j) m->st.x[j] = 0.01 * (double)n + j;
        m->st.u[0] = -(double)n;
        break;
    case FWI_MSG_RIG_STATUS: m->ss.rig_id = 1; m->ss.seq = n; m->ss.tick = n; m->ss.heartbeat_age_us = -1; break;
    case FWI_MSG_HOST_HEARTBEAT: m->hb.rig_id = 1; m->hb.seq = n; m->hb.host_time_us = 1000 * n; break;
    case FWI_MSG_TUNER_STATUS:
        m->ts.rig_id = 1; m->ts.seq = n; m->ts.iteration = (int32_t)n; m->ts.best_cost = (double)n; m->ts.dim = 2;
        m->ts.box_lo[0] = -1; m->ts.box_hi[0] = 1; m->ts.box_lo[1] = -2; m->ts.box_hi[1] = 2;
        break;
    }
}

static int64_t number_of(int type, const any_msg *m) {
    switch (type) {
    case FWI_MSG_GAINS: return m->g.seq;
    case FWI_MSG_ACK: return m->a.seq;
    case FWI_MSG_REPORT: return m->r.seq;
    case FWI_MSG_RIG_STATE: return m->st.tick;
    case FWI_MSG_RIG_STATUS: return m->ss.seq;
    case FWI_MSG_HOST_HEARTBEAT: return m->hb.seq;
    case FWI_MSG_TUNER_STATUS: return m->ts.seq;
    }
    return -1;
}

static int usage(const char *why) {
    fprintf(stderr, "gaintune-linkcat: %s\nusage: gaintune-linkcat --url URL --role host|rig|monitor "
            "(--send TYPE [--count N] [--interval-ms I] | --recv [--count N] [--idle-ms T] [--print])\n", why);
    return 2;
}

static void sleep_ms(int ms) {
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

int main(int argc, char **argv) {
    const char *url = NULL, *send_type = NULL, *republish = NULL;
    int role = -1, recv_mode = 0, print = 0;
    long count = -1, interval_ms = 0, idle_ms = 2000, start_ms = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--recv")) { recv_mode = 1; continue; }
        if (!strcmp(a, "--print")) { print = 1; continue; }
        if (!v) return usage("an option is missing its value");
        ++i;
        if (!strcmp(a, "--url")) url = v;
        else if (!strcmp(a, "--role")) role = !strcmp(v, "host") ? LINK_ROLE_HOST : !strcmp(v, "rig") ? LINK_ROLE_RIG
                                              : !strcmp(v, "monitor") ? LINK_ROLE_MONITOR : -2;
        else if (!strcmp(a, "--send")) send_type = v;
        else if (!strcmp(a, "--republish")) republish = v;
        else if (!strcmp(a, "--count")) count = strtol(v, NULL, 10);
        else if (!strcmp(a, "--interval-ms")) interval_ms = strtol(v, NULL, 10);
        else if (!strcmp(a, "--start-ms")) start_ms = strtol(v, NULL, 10);
        else if (!strcmp(a, "--idle-ms")) idle_ms = strtol(v, NULL, 10);
        else return usage("unknown option");
    }
    if (!url || role < 0 || (!send_type) == (!recv_mode)) return usage("need --url, --role and one of --send/--recv");
    link_error e;
    link_settings set;
    link_settings_default(&set);
    set.role = (link_role)role;
    set.republish_url = republish;
    link_t *l = link_open_with(url, &set, &e);
    if (!l) { fprintf(stderr, "gaintune-linkcat: %s\n", e.text); return 1; }
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int rc = 0;
    if (send_type) {
        int type = type_by_name(send_type);
        if (type < 0) { link_close(l); return usage("unknown type"); }
        if (count < 0) count = 10;
        if (start_ms > 0) sleep_ms((int)start_ms);  /* let a peer that connects to us arrive */
        for (long n = 1; n <= count; ++n) {
            any_msg m;
            build(type, n, &m);
            int len = fwi_msg_encode(type, &m, buf, sizeof buf);
            if (len < 0 || link_send(l, fwi_channel(type), buf, (size_t)len) != GT_OK) {
                /* An ISO-TP message whose flow control was lost fails alone; go on. */
                if (len < 0 || link_failed(l)) {
                    fprintf(stderr, "gaintune-linkcat: %s\n", link_last_error(l));
                    rc = 1;
                    break;
                }
            }
            if (interval_ms > 0) sleep_ms((int)interval_ms);
        }
        /* Let the last bytes leave (ptys and sockets buffer them; closing a pty drops them). */
        sleep_ms(200);
        printf("linkcat sent=%ld\n", count);
    } else {
        static link_msg m;
        static uint8_t seen[FWI_MSG_TYPE_MAX + 1][SEEN_MAX];
        long received = 0, valid = 0, corrupt = 0, dups = 0, unique = 0, foreign = 0;
        int64_t first = -1, last = -1;
        while (count < 0 || received < count) {
            int r = link_recv(l, &m, (int)idle_ms);
            if (r == 0) break;
            if (r < 0) { fprintf(stderr, "gaintune-linkcat: %s\n", link_last_error(l)); rc = 1; break; }
            int type = fwi_type_of_channel(m.channel);
            if (type < 0) { foreign++; continue; }  /* e.g. LCM_SELF_TEST in a logger's log */
            received++;
            any_msg got, want;
            int64_t n = -1;
            bool ok = false;
            if (fwi_msg_decode(type, m.payload, m.len, &got) == FWI_OK) {
                n = number_of(type, &got);
                build(type, n, &want);
                int len = fwi_msg_encode(type, &want, buf, sizeof buf);
                ok = len == (int)m.len && !memcmp(buf, m.payload, m.len);
            }
            if (ok) {
                valid++;
                if (first < 0) first = n;
                last = n;
                if (n >= 0 && n < SEEN_MAX) {
                    if (seen[type][n]) dups++;
                    else { seen[type][n] = 1; unique++; }
                }
            } else {
                corrupt++;
            }
            if (print) printf("%s seq=%lld len=%zu %s\n", m.channel, (long long)n, m.len, ok ? "ok" : "CORRUPT");
        }
        printf("linkcat received=%ld valid=%ld corrupt=%ld duplicates=%ld unique=%ld first=%lld last=%lld foreign=%ld\n",
               received, valid, corrupt, dups, unique, (long long)first, (long long)last, foreign);
    }
    fflush(stdout);
    link_close(l);
    return rc;
}
