/* gaintune-linkcat — send or receive gaintune messages on any link; a probe for rigs and the
 * traffic source/sink of the link system tests (tests/sys_link_*.sh).
 *
 *   gaintune-linkcat --url URL --role host|rig|monitor|publish --send TYPE [--count N]
 *                    [--interval-ms I] [--start-ms S]  (wait S ms after opening, e.g. for a peer)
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
 * (foreign: LCM messages on channels of no gaintune type, e.g. LCM_SELF_TEST, skipped) where
 * corrupt counts messages that decoded but differ from what their number implies, or did
 * not decode at all (what an undetected transmission error looks like), and duplicates counts
 * (type, number) pairs seen before. --print also prints each message as
 * `CHANNEL seq=N len=N ok|CORRUPT` (CHANNEL: the type's default LCM channel, e.g. GT_GAINS).
 * --ready FILE creates FILE once the link is open (for an LCM receiver: subscribed), so a
 * sender started after it is heard.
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

typedef struct cat_opts {
    const char *url, *send_type, *republish, *ready;
    int role, recv_mode, print;
    long count, interval_ms, idle_ms, start_ms;
} cat_opts;

static int usage(const char *why) {
    fprintf(stderr, "gaintune-linkcat: %s\nusage: gaintune-linkcat --url URL --role host|rig|monitor|publish "
            "(--send TYPE [--count N] [--interval-ms I] [--start-ms S] | --recv [--count N] [--idle-ms T] "
            "[--print] [--ready FILE]) [--republish LCM_URL]\n", why);
    return 2;
}

static int role_by_name(const char *v) {
    static const char *const names[] = {"host", "rig", "monitor", "publish"};
    static const link_role roles[] = {LINK_ROLE_HOST, LINK_ROLE_RIG, LINK_ROLE_MONITOR, LINK_ROLE_PUBLISH};
    for (int i = 0; i < 4; ++i)
        if (!strcmp(v, names[i])) return (int)roles[i];
    return -2;
}

/* 0, or the exit status for bad usage. */
static int parse_args(int argc, char **argv, cat_opts *o) {
    memset(o, 0, sizeof *o);
    o->role = -1;
    o->count = -1;
    o->idle_ms = 2000;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--recv")) { o->recv_mode = 1; continue; }
        if (!strcmp(a, "--print")) { o->print = 1; continue; }
        if (!v) return usage("an option is missing its value");
        ++i;
        if (!strcmp(a, "--url")) o->url = v;
        else if (!strcmp(a, "--role")) o->role = role_by_name(v);
        else if (!strcmp(a, "--send")) o->send_type = v;
        else if (!strcmp(a, "--republish")) o->republish = v;
        else if (!strcmp(a, "--ready")) o->ready = v;
        else if (!strcmp(a, "--count")) o->count = strtol(v, NULL, 10);
        else if (!strcmp(a, "--interval-ms")) o->interval_ms = strtol(v, NULL, 10);
        else if (!strcmp(a, "--start-ms")) o->start_ms = strtol(v, NULL, 10);
        else if (!strcmp(a, "--idle-ms")) o->idle_ms = strtol(v, NULL, 10);
        else return usage("unknown option");
    }
    if (!o->url || o->role < 0 || (!o->send_type) == (!o->recv_mode))
        return usage("need --url, --role and one of --send/--recv");
    return 0;
}

static void sleep_ms(int ms) {
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* Sends messages 1..count of type; 0, or 1 when the link failed. */
static int send_numbered(link_t *l, int type, const cat_opts *o) {
    static uint8_t buf[FWI_PAYLOAD_MAX];
    long count = o->count < 0 ? 10 : o->count;
    int rc = 0;
    if (o->start_ms > 0) sleep_ms((int)o->start_ms);  /* let a peer that connects to us arrive */
    for (long n = 1; n <= count; ++n) {
        any_msg m;
        build(type, n, &m);
        int len = fwi_msg_encode(type, &m, buf, sizeof buf);
        if (len < 0 || link_send(l, type, buf, (size_t)len) != GT_OK) {
            /* An ISO-TP message whose flow control was lost fails alone; go on. */
            if (len < 0 || link_failed(l)) {
                fprintf(stderr, "gaintune-linkcat: %s\n", link_last_error(l));
                rc = 1;
                break;
            }
        }
        if (o->interval_ms > 0) sleep_ms((int)o->interval_ms);
    }
    /* Let the last bytes leave (ptys and sockets buffer them; closing a pty drops them). */
    sleep_ms(200);
    printf("linkcat sent=%ld\n", count);
    return rc;
}

typedef struct tally {
    long received, valid, corrupt, dups, unique;
    int64_t first, last;
} tally;

/* Decodes m, rebuilds what its number implies and counts it; returns its number (-1 if it
 * did not decode) and whether the bytes matched. */
static int64_t check_one(const link_msg *m, tally *t, bool *ok) {
    static uint8_t buf[FWI_PAYLOAD_MAX];
    static uint8_t seen[FWI_MSG_TYPE_MAX + 1][SEEN_MAX];
    any_msg got, want;
    int64_t n = -1;
    *ok = false;
    t->received++;
    if (fwi_msg_decode(m->type, m->payload, m->len, &got) == FWI_OK) {
        n = number_of(m->type, &got);
        build(m->type, n, &want);
        int len = fwi_msg_encode(m->type, &want, buf, sizeof buf);
        *ok = len == (int)m->len && !memcmp(buf, m->payload, m->len);
    }
    if (!*ok) { t->corrupt++; return n; }
    t->valid++;
    if (t->first < 0) t->first = n;
    t->last = n;
    if (n >= 0 && n < SEEN_MAX) {
        if (seen[m->type][n]) t->dups++;
        else { seen[m->type][n] = 1; t->unique++; }
    }
    return n;
}

/* Receives and checks until count messages or idle_ms of silence; 0, or 1 on a link error. */
static int recv_check(link_t *l, const cat_opts *o) {
    static link_msg m;
    tally t = {0, 0, 0, 0, 0, -1, -1};
    int rc = 0;
    while (o->count < 0 || t.received < o->count) {
        int r = link_recv(l, &m, (int)o->idle_ms);
        if (r == 0) break;
        if (r < 0) { fprintf(stderr, "gaintune-linkcat: %s\n", link_last_error(l)); rc = 1; break; }
        bool ok;
        int64_t n = check_one(&m, &t, &ok);
        if (o->print) printf("%s seq=%lld len=%zu %s\n", fwi_channel(m.type), (long long)n, m.len, ok ? "ok" : "CORRUPT");
    }
    link_stats st;
    link_get_stats(l, &st);
    printf("linkcat received=%ld valid=%ld corrupt=%ld duplicates=%ld unique=%ld first=%lld last=%lld foreign=%llu\n",
           t.received, t.valid, t.corrupt, t.dups, t.unique, (long long)t.first, (long long)t.last,
           (unsigned long long)st.rx_foreign);
    return rc;
}

int main(int argc, char **argv) {
    cat_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc) return rc;
    int type = o.send_type ? type_by_name(o.send_type) : 0;
    if (type < 0) return usage("unknown type");
    link_error e;
    link_settings set;
    link_settings_default(&set);
    set.role = (link_role)o.role;
    set.republish_url = o.republish;
    link_t *l = link_open_with(o.url, &set, &e);
    if (!l) { fprintf(stderr, "gaintune-linkcat: %s\n", e.text); return 1; }
    if (o.ready) {  /* the link is open (an LCM subscription is in place): a sender may start */
        FILE *f = fopen(o.ready, "w");
        if (!f || fclose(f) != 0) {
            fprintf(stderr, "gaintune-linkcat: --ready %s: cannot create it\n", o.ready);
            link_close(l);
            return 1;
        }
    }
    rc = o.send_type ? send_numbered(l, type, &o) : recv_check(l, &o);
    fflush(stdout);
    link_close(l);
    return rc;
}
