/* gaintune — link core: the provider table, settings, the role filter, the receive queue,
 * errors and the OS helpers the transports share. */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "link_internal.h"

void link_settings_default(link_settings *s) {
    s->role = LINK_ROLE_HOST;
    s->republish_url = NULL;
    s->republish_prefix = "";
    s->wait_ms = LINK_WAIT_MS_DEFAULT;
    for (int t = 0; t <= FWI_MSG_TYPE_MAX; ++t) s->lcm_channel[t] = NULL;
}

gt_status link_settings_validate(const link_settings *s, link_error *err) {
    if (!s) { link_err_to(err, "(settings)", "settings is NULL"); return GT_E_INVALID_ARG; }
    if (s->role != LINK_ROLE_HOST && s->role != LINK_ROLE_RIG && s->role != LINK_ROLE_MONITOR &&
        s->role != LINK_ROLE_PUBLISH) {
        link_err_to(err, "(settings)", "role %d is not host (0), rig (1), monitor (2) or publish (3)",
                    (int)s->role);
        return GT_E_INVALID_ARG;
    }
    if (s->wait_ms < 0) {
        link_err_to(err, "(settings)", "wait_ms %d is negative", s->wait_ms);
        return GT_E_INVALID_ARG;
    }
    if (s->republish_prefix && strlen(s->republish_prefix) >= LINK_CHANNEL_MAX / 2) {
        link_err_to(err, "(settings)", "republish_prefix longer than %d chars", LINK_CHANNEL_MAX / 2 - 1);
        return GT_E_INVALID_ARG;
    }
    for (int t = 0; t <= FWI_MSG_TYPE_MAX; ++t) {
        const char *ch = s->lcm_channel[t];
        if (ch && (!link_type_valid(t) || !*ch || strlen(ch) >= LINK_CHANNEL_MAX)) {
            link_err_to(err, "(settings)", "lcm_channel[%d] '%s': %s", t, ch,
                        link_type_valid(t) ? "empty or too long for LCM" : "not a message type");
            return GT_E_INVALID_ARG;
        }
    }
    return GT_OK;
}

void link_errv(char *dst, size_t cap, const char *url, const char *fmt, va_list ap) {
    int n = snprintf(dst, cap, "%s: ", url ? url : "(null url)");
    if (n < 0) n = 0;
    if ((size_t)n < cap) vsnprintf(dst + n, cap - (size_t)n, fmt, ap);
}

void link_err_to(link_error *e, const char *url, const char *fmt, ...) {
    if (!e) return;
    va_list ap;
    va_start(ap, fmt);
    link_errv(e->text, sizeof e->text, url, fmt, ap);
    va_end(ap);
}

void link_seterr(link_t *l, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    link_errv(l->err, sizeof l->err, l->url, fmt, ap);
    va_end(ap);
}

int link_fail(link_t *l, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    link_errv(l->err, sizeof l->err, l->url, fmt, ap);
    va_end(ap);
    l->failed = true;
    return -1;
}

int link_fail_closed(link_t *l, const char *what) {
    link_fail(l, "%s", what);
    l->peer_closed = true;
    return -1;
}

int link_peer_closed(const link_t *l) { return l && l->failed && l->peer_closed; }

int64_t link_now_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int link_ms_left(int64_t deadline_us) {
    if (deadline_us < 0) return -1;
    int64_t left = deadline_us - link_now_us();
    if (left <= 0) return 0;
    return (int)((left + 999) / 1000);
}

int link_poll1(int fd, short events, int timeout_ms) {
    int64_t deadline = timeout_ms < 0 ? -1 : link_now_us() + (int64_t)timeout_ms * 1000;
    for (;;) {
        struct pollfd p = {fd, events, 0};
        int r = poll(&p, 1, link_ms_left(deadline));
        if (r > 0) return p.revents;
        if (r == 0) return 0;
        if (errno != EINTR) return -1;
    }
}

/* send() with MSG_NOSIGNAL where fd is a socket (a gone peer is EPIPE, never a SIGPIPE that
 * would kill the daemon), write() for ttys. */
static ssize_t os_write(int fd, const uint8_t *buf, size_t n) {
    ssize_t w = send(fd, buf, n, MSG_NOSIGNAL);
    if (w < 0 && errno == ENOTSOCK) w = write(fd, buf, n);
    return w;
}

gt_status link_write_all(link_t *l, int fd, const uint8_t *buf, size_t len, int timeout_ms) {
    int64_t deadline = link_now_us() + (int64_t)timeout_ms * 1000;
    size_t done = 0;
    while (done < len) {
        ssize_t w = os_write(fd, buf + done, len - done);
        if (w > 0) { done += (size_t)w; continue; }
        if (w < 0 && errno == EINTR) continue;
        if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
            /* ENOBUFS: a SocketCAN transmit queue is full; POLLOUT does not wait for it. */
            int left = link_ms_left(deadline);
            int r = left <= 0 ? 0 : errno == ENOBUFS ? (nanosleep(&(struct timespec){0, 1000000}, NULL), 1) : link_poll1(fd, POLLOUT, left);
            if (r <= 0) {
                link_fail(l, "write: timed out after %d ms with %zu of %zu bytes sent", timeout_ms, done, len);
                return GT_E_IO;
            }
            continue;
        }
        if (w < 0 && (errno == EPIPE || errno == ECONNRESET)) {
            char what[96];
            snprintf(what, sizeof what, "write: %s (peer closed)", strerror(errno));
            link_fail_closed(l, what);
        } else
            link_fail(l, "write: %s", w < 0 ? strerror(errno) : "wrote nothing");
        return GT_E_IO;
    }
    return GT_OK;
}


/* ---- transports ------------------------------------------------------------------------- */

/* One entry per URL scheme. A new transport is an entry here and its file. */
static const link_provider providers[] = {
    {"lcm", link_lcm_open},       {"udpm", link_lcm_open},         {"memq", link_lcm_open},
    {"file", link_lcm_open},      {"serial", link_serial_open},    {"pty", link_pty_open},
    {"can", link_can_open},       {"can+fd", link_can_fd_open},    {"can+unix", link_can_unix_open},
    {"loop", link_loop_open},
};
#define N_PROVIDERS (sizeof providers / sizeof providers[0])

static const link_provider *provider_of(const char *scheme) {
    for (size_t i = 0; i < N_PROVIDERS; ++i)
        if (!strcmp(providers[i].scheme, scheme)) return &providers[i];
    return NULL;
}

/* "lcm, udpm, ..., loop" for error messages. */
static void scheme_list(char *out, size_t cap) {
    size_t n = 0;
    out[0] = 0;
    for (size_t i = 0; i < N_PROVIDERS && n < cap; ++i) {
        int w = snprintf(out + n, cap - n, "%s%s", i ? ", " : "", providers[i].scheme);
        if (w < 0) break;
        n += (size_t)w;
    }
}

/* ---- messages --------------------------------------------------------------------------- */

bool link_type_valid(int type) { return type >= FWI_MSG_TYPE_MIN && type <= FWI_MSG_TYPE_MAX; }

link_dir link_type_dir(int type) {
    switch (type) {
    case FWI_MSG_GAINS:
    case FWI_MSG_EXCITE:
    case FWI_MSG_HOST_HEARTBEAT: return LINK_DIR_TO_RIG;
    case FWI_MSG_ACK:
    case FWI_MSG_REPORT:
    case FWI_MSG_RIG_STATE:
    case FWI_MSG_RIG_STATUS: return LINK_DIR_TO_HOST;
    default: return LINK_DIR_NONE;  /* tuner status, and anything that is not a type */
    }
}

static bool role_receives(link_role role, int type) {
    switch (role) {
    case LINK_ROLE_MONITOR: return true;
    case LINK_ROLE_HOST: return link_type_dir(type) == LINK_DIR_TO_HOST;
    case LINK_ROLE_RIG: return link_type_dir(type) == LINK_DIR_TO_RIG;
    default: return false;
    }
}

void link_count_bad(link_t *l, int fwi_status) {
    l->stats.rx_bad++;
    if (fwi_status == FWI_E_CRC) l->stats.rx_crc++;
    else if (fwi_status == FWI_E_OVERSIZE) l->stats.rx_oversize++;
    else l->stats.rx_framing++;
}

void link_deliver(link_t *l, int type, const uint8_t *payload, size_t len) {
    if (len > LINK_PAYLOAD_MAX) { link_count_bad(l, FWI_E_OVERSIZE); return; }
    if (!link_type_valid(type)) { l->stats.rx_bad++; return; }
    if (!role_receives(l->set.role, type)) { l->stats.rx_ignored++; return; }
    l->stats.rx_msgs++;
    link_republish(l, type, payload, len);
    if (l->q_count == LINK_QUEUE_DEPTH) { l->stats.rx_overflow++; return; }
    link_msg *m = &l->q[(l->q_head + l->q_count) % LINK_QUEUE_DEPTH];
    m->type = type;
    m->len = len;
    m->recv_utime = link_now_us();
    memcpy(m->payload, payload, len);
    l->q_count++;
}

/* ---- open, send, receive ---------------------------------------------------------------- */

link_t *link_open(const char *url, link_role role, link_error *err) {
    link_settings s;
    link_settings_default(&s);
    s.role = role;
    return link_open_with(url, &s, err);
}

/* The transport named by the URL's scheme, then what the settings ask of it. */
static gt_status open_transport(link_t *l) {
    char schemes[160];
    link_url_parts u;
    if (!link_url_split(l->url, &u)) {
        scheme_list(schemes, sizeof schemes);
        link_seterr(l, "not a link URL (want SCHEME://...; schemes %s)", schemes);
        return GT_E_INVALID_ARG;
    }
    const link_provider *p = provider_of(u.scheme);
    if (!p) {
        scheme_list(schemes, sizeof schemes);
        link_seterr(l, "unknown scheme '%s' (want %s)", u.scheme, schemes);
        return GT_E_INVALID_ARG;
    }
    gt_status st = p->open(l, &u);
    if (st != GT_OK) return st;
    bool on_lcm = l->ops->caps & LINK_CAP_ON_LCM;
    if (l->set.role == LINK_ROLE_PUBLISH && !on_lcm) {
        link_seterr(l, "the publish role needs an LCM URL (%s links carry rig traffic)", l->ops->kind);
        return GT_E_INVALID_ARG;
    }
    if (l->set.republish_url && !on_lcm) return link_republish_open(l);
    return GT_OK;
}

link_t *link_open_with(const char *url, const link_settings *s, link_error *err) {
    if (err) err->text[0] = 0;
    if (!url) { link_err_to(err, "(null url)", "no URL given"); return NULL; }
    if (link_settings_validate(s, err) != GT_OK) return NULL;
    if (strlen(url) >= LINK_URL_MAX) {
        link_err_to(err, "(url)", "URL longer than %d chars", LINK_URL_MAX - 1);
        return NULL;
    }
    link_t *l = calloc(1, sizeof *l);
    if (!l) { link_err_to(err, url, "out of memory"); return NULL; }
    l->set = *s;
    l->fd = -1;
    strcpy(l->url, url);
    if (open_transport(l) != GT_OK) {
        if (err) snprintf(err->text, sizeof err->text, "%s", l->err);
        link_close(l);
        return NULL;
    }
    return l;
}

gt_status link_send(link_t *l, int type, const void *payload, size_t len) {
    if (!l) return GT_E_INVALID_ARG;
    if (l->failed) return GT_E_STATE;
    if (!link_type_valid(type)) {
        link_seterr(l, "send: %d is not a message type (%d..%d)", type, FWI_MSG_TYPE_MIN, FWI_MSG_TYPE_MAX);
        return GT_E_INVALID_ARG;
    }
    const char *name = fwi_type_name(type);
    if (len > LINK_PAYLOAD_MAX) {
        link_seterr(l, "send %s: %zu payload bytes exceed LINK_PAYLOAD_MAX %d", name, len, LINK_PAYLOAD_MAX);
        return GT_E_CAPACITY;
    }
    if (len && !payload) { link_seterr(l, "send %s: payload is NULL", name); return GT_E_INVALID_ARG; }
    /* Tuner status is for monitors, never sent to a rig: where the wire leads to a rig it goes
     * to the republish URL (if any) only. */
    bool to_wire = type != FWI_MSG_TUNER_STATUS || (l->ops->caps & LINK_CAP_MONITOR_TYPES);
    gt_status st = to_wire ? l->ops->send(l, type, (const uint8_t *)payload, len) : GT_OK;
    if (st == GT_OK) {
        l->stats.tx_msgs++;
        link_republish(l, type, payload, len);
    }
    return st;
}

int link_recv(link_t *l, link_msg *out, int timeout_ms) {
    if (!l || !out) return -1;
    if (l->set.role == LINK_ROLE_PUBLISH) {
        link_seterr(l, "recv: a publish link receives nothing");
        return -1;
    }
    int64_t deadline = timeout_ms < 0 ? -1 : link_now_us() + (int64_t)timeout_ms * 1000;
    for (;;) {
        if (l->q_count) {
            link_msg *m = &l->q[l->q_head];
            out->type = m->type;
            out->len = m->len;
            out->recv_utime = m->recv_utime;
            memcpy(out->payload, m->payload, m->len);
            l->q_head = (l->q_head + 1) % LINK_QUEUE_DEPTH;
            l->q_count--;
            return 1;
        }
        if (l->failed) return -1;
        int left = link_ms_left(deadline);
        if (l->ops->pump(l, left) < 0) { l->failed = true; if (!l->q_count) return -1; continue; }
        if (!l->q_count && deadline >= 0 && link_ms_left(deadline) == 0) {
            /* One last non-blocking look so a timeout of 0 still drains what is readable. */
            if (left > 0 && l->ops->pump(l, 0) < 0) l->failed = true;
            if (!l->q_count) return l->failed ? -1 : 0;
        }
    }
}

int link_fd(const link_t *l) { return l ? l->fd : -1; }
int link_pending(const link_t *l) { return l ? l->q_count : 0; }
int link_failed(const link_t *l) { return l ? l->failed : 1; }
const char *link_last_error(const link_t *l) { return l ? l->err : "(null link)"; }
const char *link_url(const link_t *l) { return l ? l->url : ""; }

void link_get_stats(const link_t *l, link_stats *out) {
    if (l) *out = l->stats;
    else memset(out, 0, sizeof *out);
}

void link_close(link_t *l) {
    if (!l) return;
    if (l->ops && l->ops->close) l->ops->close(l);
    link_republish_close(l);
    free(l);
}

/* ---- raw access ------------------------------------------------------------------------- */

link_raw_unit link_raw_unit_of(const link_t *l) { return l && l->ops ? l->ops->raw_unit : LINK_RAW_NONE; }
const char *link_kind(const link_t *l) { return l && l->ops ? l->ops->kind : ""; }

int link_raw_read(link_t *l, uint8_t *buf, size_t cap, int timeout_ms) {
    if (!l || !l->ops->raw_read) {
        if (l) link_seterr(l, "raw read: %s links have no raw access", l->ops->kind);
        return -1;
    }
    return l->ops->raw_read(l, buf, cap, timeout_ms);
}

gt_status link_raw_write(link_t *l, const uint8_t *buf, size_t len) {
    if (!l || !l->ops->raw_write) {
        if (l) link_seterr(l, "raw write: %s links have no raw access", l->ops->kind);
        return GT_E_INVALID_ARG;
    }
    return l->ops->raw_write(l, buf, len);
}
