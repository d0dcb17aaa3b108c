/* gaintune-relay — a fault-injecting relay between a host-facing and a rig-facing link.
 *
 *   gaintune-relay --from URL --to URL [--drop P] [--dup P] [--corrupt P] [--delay-ms D]
 *                  [--seed S] [--only to-rig|to-host] [--level auto|bytes|frames|messages]
 *                  [--duration-s T]
 *
 * --from URL   the side the host (gaintuned) talks to; the relay plays the rig there
 * --to URL     the side the rig (gaintune-rig) talks to; the relay plays the host there
 *              Both are link URLs (host/README.md, links). For processes that connect later, listen-style
 *              endpoints are handy: pty://PATH (the peer opens serial://PATH) and
 *              can+unix://PATH?listen (the peer opens can+unix://PATH). Both survive their
 *              peer closing and reopening, so a killed and restarted daemon reconnects.
 * --drop P     probability that a unit is dropped                            (default 0)
 * --dup P      probability that a forwarded unit is sent twice               (default 0)
 * --corrupt P  probability that one random bit of a unit is flipped          (default 0)
 * --delay-ms D each unit is held for a uniform random 0..D ms; order is kept (default 0)
 * --seed S     seed of the fault generator (xoshiro256**, lib/gt_rng); the same seed and the
 *              same traffic give the same faults                            (default 1)
 * --only DIR   inject faults in one direction only; the other is forwarded untouched
 * --level L    what a "unit" is. auto (default): bytes when both ends are serial/pty, frames
 *              when both are CAN, else messages.
 *                bytes    a serial frame as it appears on the wire: the bytes up to and
 *                         including a 0x00 delimiter, not decoded (a flipped bit is caught by
 *                         the receiver's COBS/CRC-32 check; a dropped delimiter merges frames)
 *                frames   one 16-byte struct can_frame (a flipped bit lands in the 11-bit id
 *                         or the data bytes; ISO-TP sequence and CRC-32 catch it)
 *                messages one (type, LCM payload) message through link_recv/link_send;
 *                         LCM has no checksum, so a flipped payload bit reaches the receiver
 *                         undetected unless the message is authenticated (gains_t.tag)
 * --duration-s T  exit after T seconds (default: run until SIGINT/SIGTERM)
 *
 * Output (stdout, one line each, flushed): at start
 *   relay ready level=L from=URL to=URL seed=S
 * and at exit one line per direction:
 *   relay to_rig units=N forwarded=N dropped=N duplicated=N corrupted=N overflow=N
 *   relay to_host units=N ...
 * (units counts what arrived; forwarded counts what was written, duplicates included.)
 * Errors go to stderr as one line naming the URL and the cause; exit status 0 after a signal
 * or --duration-s, 1 when an endpoint failed (e.g. a serial:// peer hung up), 2 for bad usage.
 *
 * Memory: two delay rings of RELAY_RING units are allocated at start; nothing after that.
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fwi_frame.h"
#include "gaintune/gt_rng.h"
#include "link/link.h"
#include "link/link_raw.h"

#define RELAY_RING 512
#define UNIT_MAX (LINK_PAYLOAD_MAX > FWI_FRAME_MAX ? LINK_PAYLOAD_MAX : FWI_FRAME_MAX)

enum level { LVL_AUTO, LVL_BYTES, LVL_FRAMES, LVL_MESSAGES };
static const char *const level_names[] = {"auto", "bytes", "frames", "messages"};

typedef struct unit {
    int64_t release_us;
    size_t len;
    int type;          /* the message type at message level; 0 = a raw wire unit */
    uint8_t data[UNIT_MAX];
} unit;

typedef struct direction {
    const char *name;
    link_t *in, *out;
    bool faults;
    unit *ring;
    int head, count;
    int64_t last_release;
    unit assembling;  /* bytes level: the frame being collected */
    uint64_t units, forwarded, dropped, duplicated, corrupted, overflow;
} direction;

typedef struct relay_opts {
    const char *from, *to;
    double drop, dup, corrupt;
    int delay_ms;
    uint64_t seed;
    int only;  /* 0 both, 1 to-rig, 2 to-host */
    enum level level;
    double duration_s;
} relay_opts;

static volatile sig_atomic_t stop_flag;  /* 1 = a signal or the duration, 2 = an end failed */
static void on_signal(int sig) { (void)sig; stop_flag = 1; }

static int64_t now_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int usage(const char *why) {
    fprintf(stderr, "gaintune-relay: %s\n"
            "usage: gaintune-relay --from URL --to URL [--drop P] [--dup P] [--corrupt P] "
            "[--delay-ms D] [--seed S] [--only to-rig|to-host] [--level auto|bytes|frames|messages] "
            "[--duration-s T]\n", why);
    return 2;
}

static bool parse_prob(const char *s, double *out) {
    char *end;
    double v = strtod(s, &end);
    if (*end || !(v >= 0.0 && v <= 1.0)) return false;
    *out = v;
    return true;
}

static int parse_args(int argc, char **argv, relay_opts *o) {
    memset(o, 0, sizeof *o);
    o->seed = 1;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        char msg[256];
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) return usage("fault-injecting relay");
        if (!v) { snprintf(msg, sizeof msg, "%s needs a value", a); return usage(msg); }
        ++i;
        if (!strcmp(a, "--from")) o->from = v;
        else if (!strcmp(a, "--to")) o->to = v;
        else if (!strcmp(a, "--drop") || !strcmp(a, "--dup") || !strcmp(a, "--corrupt")) {
            double *dst = a[2] == 'd' ? (a[3] == 'r' ? &o->drop : &o->dup) : &o->corrupt;
            if (!parse_prob(v, dst)) { snprintf(msg, sizeof msg, "%s '%s' is not a probability in [0, 1]", a, v); return usage(msg); }
        } else if (!strcmp(a, "--delay-ms")) {
            char *end;
            long d = strtol(v, &end, 10);
            if (*end || d < 0 || d > 60000) { snprintf(msg, sizeof msg, "--delay-ms '%s' is not 0..60000", v); return usage(msg); }
            o->delay_ms = (int)d;
        } else if (!strcmp(a, "--seed")) {
            char *end;
            o->seed = strtoull(v, &end, 0);
            if (*end || !*v) { snprintf(msg, sizeof msg, "--seed '%s' is not an integer", v); return usage(msg); }
        } else if (!strcmp(a, "--only")) {
            if (!strcmp(v, "to-rig")) o->only = 1;
            else if (!strcmp(v, "to-host")) o->only = 2;
            else { snprintf(msg, sizeof msg, "--only '%s' is not to-rig or to-host", v); return usage(msg); }
        } else if (!strcmp(a, "--level")) {
            int k = -1;
            for (int j = 0; j < 4; ++j) if (!strcmp(v, level_names[j])) k = j;
            if (k < 0) { snprintf(msg, sizeof msg, "--level '%s' is not auto, bytes, frames or messages", v); return usage(msg); }
            o->level = (enum level)k;
        } else if (!strcmp(a, "--duration-s")) {
            char *end;
            o->duration_s = strtod(v, &end);
            if (*end || !(o->duration_s > 0)) { snprintf(msg, sizeof msg, "--duration-s '%s' is not > 0", v); return usage(msg); }
        } else {
            snprintf(msg, sizeof msg, "unknown option '%s'", a);
            return usage(msg);
        }
    }
    if (!o->from || !o->to) return usage("--from and --to are required");
    return 0;
}

static void emit(direction *d, const unit *u) {
    gt_status st = u->type ? link_send(d->out, u->type, u->data, u->len)
                           : link_raw_write(d->out, u->data, u->len);
    /* A lost CAN flow control makes one ISO-TP send fail: that message is lost, as on a bus. */
    if (st == GT_OK) d->forwarded++;
    else if (link_failed(d->out)) stop_flag = 2;
    else d->dropped++;
}

static void emit_head(direction *d) {
    emit(d, &d->ring[d->head]);
    d->head = (d->head + 1) % RELAY_RING;
    d->count--;
}

static void enqueue(direction *d, const unit *u) {
    if (d->count == RELAY_RING) {  /* a full delay line: send the oldest now */
        d->overflow++;
        emit_head(d);
    }
    unit *slot = &d->ring[(d->head + d->count) % RELAY_RING];
    slot->release_us = u->release_us;
    slot->len = u->len;
    slot->type = u->type;
    memcpy(slot->data, u->data, u->len);
    d->count++;
}

static void submit(direction *d, unit *u, const relay_opts *o, gt_rng *rng) {
    d->units++;
    int64_t now = now_us();
    if (d->faults && o->drop > 0 && gt_rng_uniform(rng) < o->drop) { d->dropped++; return; }
    if (d->faults && o->corrupt > 0 && u->len && gt_rng_uniform(rng) < o->corrupt) {
        size_t bit;
        if (!u->type && u->len == 16 && link_raw_unit_of(d->in) == LINK_RAW_FRAMES) {
            /* a can_frame: 11 id bits (bytes 0-1, little endian) or the 64 data bits (bytes 8-15) */
            size_t k = (size_t)(gt_rng_u64(rng) % 75);
            bit = k < 11 ? k : 64 + (k - 11);
        } else {
            bit = (size_t)(gt_rng_u64(rng) % (u->len * 8));
        }
        u->data[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        d->corrupted++;
    }
    int64_t delay = d->faults && o->delay_ms > 0 ? (int64_t)(gt_rng_uniform(rng) * o->delay_ms * 1000.0) : 0;
    u->release_us = now + delay > d->last_release ? now + delay : d->last_release;
    d->last_release = u->release_us;
    enqueue(d, u);
    if (d->faults && o->dup > 0 && gt_rng_uniform(rng) < o->dup) { d->duplicated++; enqueue(d, u); }
}

static void flush_due(direction *d) {
    int64_t now = now_us();
    while (d->count && d->ring[d->head].release_us <= now && stop_flag != 2) emit_head(d);
}

/* Reads what the input side has and submits its units; -1 when the input link failed. */
static int take_input(direction *d, enum level lvl, const relay_opts *o, gt_rng *rng, uint8_t *scratch) {
    if (lvl == LVL_MESSAGES) {
        static link_msg m;
        for (int k = 0; k < 64; ++k) {
            int r = link_recv(d->in, &m, 0);
            if (r < 0) return -1;
            if (r == 0) return 0;
            static unit u;
            u.type = m.type;
            u.len = m.len;
            memcpy(u.data, m.payload, m.len);
            submit(d, &u, o, rng);
        }
        return 0;
    }
    for (int k = 0; k < 64; ++k) {
        int n = link_raw_read(d->in, scratch, lvl == LVL_FRAMES ? 16 : 512, 0);
        if (n < 0) return -1;
        if (n == 0) return 0;
        if (lvl == LVL_FRAMES) {
            static unit u;
            u.type = 0;
            u.len = (size_t)n;
            memcpy(u.data, scratch, (size_t)n);
            submit(d, &u, o, rng);
            continue;
        }
        unit *a = &d->assembling;
        a->type = 0;
        for (int i = 0; i < n; ++i) {
            a->data[a->len++] = scratch[i];
            if (scratch[i] == 0 || a->len == FWI_FRAME_MAX) {
                submit(d, a, o, rng);
                a->len = 0;
            }
        }
    }
    return 0;
}

/* Opens both ends and settles the level (auto picks the lowest both ends share). 0, or the
 * exit status after saying why. */
static int open_ends(const relay_opts *o, link_t **from, link_t **to, enum level *lvl) {
    link_error e;
    *from = link_open(o->from, LINK_ROLE_RIG, &e);
    if (!*from) { fprintf(stderr, "gaintune-relay: %s\n", e.text); return 1; }
    *to = link_open(o->to, LINK_ROLE_HOST, &e);
    if (!*to) { fprintf(stderr, "gaintune-relay: %s\n", e.text); link_close(*from); return 1; }
    link_raw_unit a = link_raw_unit_of(*from), b = link_raw_unit_of(*to);
    bool both_serial = a == LINK_RAW_BYTES && b == LINK_RAW_BYTES;
    bool both_can = a == LINK_RAW_FRAMES && b == LINK_RAW_FRAMES;
    *lvl = o->level;
    if (*lvl == LVL_AUTO) *lvl = both_serial ? LVL_BYTES : both_can ? LVL_FRAMES : LVL_MESSAGES;
    if ((*lvl == LVL_BYTES && !both_serial) || (*lvl == LVL_FRAMES && !both_can)) {
        fprintf(stderr, "gaintune-relay: --level %s needs both ends %s (got %s and %s)\n",
                level_names[*lvl], *lvl == LVL_BYTES ? "serial/pty" : "CAN", link_kind(*from),
                link_kind(*to));
        link_close(*from);
        link_close(*to);
        return 2;
    }
    return 0;
}

static void on_signals(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
}

/* Poll timeout: until the next held unit is due (at most 50 ms), 0 when messages are queued. */
static int next_timeout(const direction *dirs, enum level lvl) {
    int timeout = 50;
    int64_t now = now_us();
    for (int i = 0; i < 2; ++i) {
        if (dirs[i].count) {
            int64_t w = (dirs[i].ring[dirs[i].head].release_us - now + 999) / 1000;
            if (w < timeout) timeout = w < 0 ? 0 : (int)w;
        }
        if (lvl == LVL_MESSAGES && link_pending(dirs[i].in)) timeout = 0;
    }
    return timeout;
}

/* Forwards until a signal, the duration or a failed end; returns the failed end's error text
 * (NULL when none failed). */
static const char *relay(direction *dirs, enum level lvl, const relay_opts *o, gt_rng *rng) {
    static uint8_t scratch[512];
    int64_t end_us = o->duration_s > 0 ? now_us() + (int64_t)(o->duration_s * 1e6) : -1;
    const char *failed = NULL;
    while (!stop_flag) {
        int timeout = next_timeout(dirs, lvl);
        if (end_us >= 0 && now_us() >= end_us) break;
        struct pollfd p[2] = {{link_fd(dirs[0].in), POLLIN, 0}, {link_fd(dirs[1].in), POLLIN, 0}};
        int r = poll(p, 2, timeout);
        if (r < 0 && errno != EINTR) { perror("gaintune-relay: poll"); break; }
        for (int i = 0; i < 2 && r >= 0; ++i) {
            bool ready = (p[i].revents & (POLLIN | POLLHUP | POLLERR)) ||
                         (lvl == LVL_MESSAGES && link_pending(dirs[i].in));
            if (ready && take_input(&dirs[i], lvl, o, rng, scratch) < 0) {
                failed = link_last_error(dirs[i].in);
                stop_flag = 2;
            }
        }
        for (int i = 0; i < 2; ++i) flush_due(&dirs[i]);
        if (stop_flag == 2 && !failed)
            for (int i = 0; i < 2; ++i)
                if (link_failed(dirs[i].out)) failed = link_last_error(dirs[i].out);
    }
    return failed;
}

static void print_counts(const direction *d) {
    printf("relay %s units=%llu forwarded=%llu dropped=%llu duplicated=%llu corrupted=%llu overflow=%llu\n",
           d->name, (unsigned long long)d->units, (unsigned long long)d->forwarded,
           (unsigned long long)d->dropped, (unsigned long long)d->duplicated,
           (unsigned long long)d->corrupted, (unsigned long long)d->overflow);
}

int main(int argc, char **argv) {
    relay_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc) return rc;
    link_t *from, *to;
    enum level lvl;
    if ((rc = open_ends(&o, &from, &to, &lvl))) return rc;
    direction dirs[2] = {
        {.name = "to_rig", .in = from, .out = to, .faults = o.only != 2},
        {.name = "to_host", .in = to, .out = from, .faults = o.only != 1},
    };
    for (int i = 0; i < 2; ++i) {
        dirs[i].ring = calloc(RELAY_RING, sizeof(unit));
        if (!dirs[i].ring) { fprintf(stderr, "gaintune-relay: out of memory\n"); return 1; }
    }
    gt_rng rng;
    gt_rng_seed(&rng, o.seed);
    on_signals();
    printf("relay ready level=%s from=%s to=%s seed=%llu\n", level_names[lvl], o.from, o.to,
           (unsigned long long)o.seed);
    fflush(stdout);
    const char *failed = relay(dirs, lvl, &o, &rng);
    /* Deliver what is still in the delay lines (unless an end failed). */
    if (stop_flag != 2)
        for (int i = 0; i < 2; ++i)
            while (dirs[i].count) emit_head(&dirs[i]);
    for (int i = 0; i < 2; ++i) {
        print_counts(&dirs[i]);
        free(dirs[i].ring);
    }
    fflush(stdout);
    if (failed) fprintf(stderr, "gaintune-relay: %s\n", failed);
    link_close(from);
    link_close(to);
    return failed ? 1 : 0;
}
