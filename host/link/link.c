/* gaintune — link core: URL dispatch, receive queue, republish, errors. */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "fwi_proto.h"
#include "link_internal.h"

void link_settings_default(link_settings *s) {
    s->role = LINK_ROLE_HOST;
    s->republish_url = NULL;
    s->republish_prefix = "";
    s->wait_ms = LINK_WAIT_MS_DEFAULT;
}

gt_status link_settings_validate(const link_settings *s, link_error *err) {
    if (!s) { link_err_to(err, "(settings)", "settings is NULL"); return GT_E_INVALID_ARG; }
    if (s->role != LINK_ROLE_HOST && s->role != LINK_ROLE_RIG && s->role != LINK_ROLE_MONITOR) {
        link_err_to(err, "(settings)", "role %d is not host (0), rig (1) or monitor (2)", (int)s->role);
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
        link_fail(l, "write: %s", w < 0 ? strerror(errno) : "wrote nothing");
        return GT_E_IO;
    }
    return GT_OK;
}

static void republish(link_t *l, const char *channel, const uint8_t *payload, size_t len) {
    if (!l->repub) return;
    char ch[LINK_CHANNEL_MAX * 2];
    snprintf(ch, sizeof ch, "%s%s", l->repub_prefix, channel);
    if (lcm_publish((lcm_t *)l->repub, ch, payload, (unsigned)len) == 0) l->stats.republished++;
}

void link_deliver(link_t *l, const char *channel, const uint8_t *payload, size_t len) {
    if (l->set.role != LINK_ROLE_MONITOR) {
        link_dir want = l->set.role == LINK_ROLE_HOST ? LINK_DIR_TO_HOST : LINK_DIR_TO_RIG;
        if (link_channel_dir(channel) != want) { l->stats.rx_ignored++; return; }
    }
    if (len > LINK_PAYLOAD_MAX || strlen(channel) >= LINK_CHANNEL_MAX) { l->stats.rx_bad++; return; }
    l->stats.rx_msgs++;
    republish(l, channel, payload, len);
    if (l->q_count == LINK_QUEUE_DEPTH) { l->stats.rx_overflow++; return; }
    link_msg *m = &l->q[(l->q_head + l->q_count) % LINK_QUEUE_DEPTH];
    strcpy(m->channel, channel);
    m->len = len;
    m->recv_utime = link_now_us();
    memcpy(m->payload, payload, len);
    l->q_count++;
}

void link_sent(link_t *l, const char *channel, const uint8_t *payload, size_t len) {
    l->stats.tx_msgs++;
    republish(l, channel, payload, len);
}

static bool lcm_scheme(const char *s) {
    return !strcmp(s, "lcm") || !strcmp(s, "udpm") || !strcmp(s, "memq") || !strcmp(s, "file");
}

bool link_lcm_provider(const char *url, char *out, size_t cap) {
    link_url_parts u;
    if (!link_url_split(url, &u) || !lcm_scheme(u.scheme)) return false;
    const char *p = url;
    if (!strcmp(u.scheme, "lcm")) {
        p = url + strlen("lcm://");
        if (!*p) p = "udpm://239.255.76.67:7667?ttl=0";
        else if (!strcmp(p, "memq")) p = "memq://";
    }
    return (size_t)snprintf(out, cap, "%s", p) < cap;
}

link_t *link_open(const char *url, link_role role, link_error *err) {
    link_settings s;
    link_settings_default(&s);
    s.role = role;
    return link_open_with(url, &s, err);
}

link_t *link_open_with(const char *url, const link_settings *s, link_error *err) {
    if (err) err->text[0] = 0;
    if (!url) { link_err_to(err, "(null url)", "no URL given"); return NULL; }
    if (link_settings_validate(s, err) != GT_OK) return NULL;
    if (strlen(url) >= LINK_URL_MAX) {
        link_err_to(err, "(url)", "URL longer than %d chars", LINK_URL_MAX - 1);
        return NULL;
    }
    link_url_parts u;
    if (!link_url_split(url, &u)) {
        link_err_to(err, url, "not a link URL (want SCHEME://...; schemes lcm, serial, pty, can, "
                              "can+fd, can+unix, loop)");
        return NULL;
    }
    link_t *l = calloc(1, sizeof *l);
    if (!l) { link_err_to(err, url, "out of memory"); return NULL; }
    l->set = *s;
    l->fd = -1;
    strcpy(l->url, url);
    gt_status st;
    char provider[LINK_URL_MAX];
    if (link_lcm_provider(url, provider, sizeof provider)) st = link_lcm_open(l, provider);
    else if (!strcmp(u.scheme, "loop")) st = link_loop_open(l, u.rest);
    else if (!strcmp(u.scheme, "serial")) st = link_serial_open(l, &u);
    else if (!strcmp(u.scheme, "pty")) st = link_pty_open(l, &u);
    else if (!strncmp(u.scheme, "can", 3)) st = link_can_open(l, &u);
    else {
        link_seterr(l, "unknown scheme '%s' (want lcm, udpm, memq, file, serial, pty, can, "
                       "can+fd, can+unix, loop)", u.scheme);
        st = GT_E_INVALID_ARG;
    }
    if (st == GT_OK && s->republish_url && strcmp(l->ops->kind, "lcm")) {
        char rp[LINK_URL_MAX];
        if (!link_lcm_provider(s->republish_url, rp, sizeof rp)) {
            link_seterr(l, "republish URL '%s' is not an LCM URL", s->republish_url);
            st = GT_E_INVALID_ARG;
        } else if (!(l->repub = lcm_create(rp))) {
            link_seterr(l, "republish: lcm_create(%s) failed", rp);
            st = GT_E_IO;
        } else {
            snprintf(l->repub_prefix, sizeof l->repub_prefix, "%s",
                     s->republish_prefix ? s->republish_prefix : "");
        }
    }
    if (st != GT_OK) {
        if (err) snprintf(err->text, sizeof err->text, "%s", l->err);
        link_close(l);
        return NULL;
    }
    return l;
}

gt_status link_send(link_t *l, const char *channel, const void *payload, size_t len) {
    if (!l) return GT_E_INVALID_ARG;
    if (l->failed) return GT_E_STATE;
    if (!channel || !*channel || strlen(channel) >= LINK_CHANNEL_MAX) {
        link_seterr(l, "send: channel name empty or longer than %d chars", LINK_CHANNEL_MAX - 1);
        return GT_E_INVALID_ARG;
    }
    if (len > LINK_PAYLOAD_MAX) {
        link_seterr(l, "send %s: %zu payload bytes exceed LINK_PAYLOAD_MAX %d", channel, len, LINK_PAYLOAD_MAX);
        return GT_E_CAPACITY;
    }
    if (len && !payload) { link_seterr(l, "send %s: payload is NULL", channel); return GT_E_INVALID_ARG; }
    /* PROTOCOL.md §2: tuner status is for monitors on LCM only, never sent to a rig. On serial
     * and CAN it goes to the republish URL (if any) and not onto the wire. */
    if (strcmp(l->ops->kind, "lcm") && strcmp(l->ops->kind, "loop") &&
        link_channel_type(channel) == FWI_MSG_TUNER_STATUS) {
        link_sent(l, channel, payload, len);
        return GT_OK;
    }
    gt_status st = l->ops->send(l, channel, (const uint8_t *)payload, len);
    if (st == GT_OK) link_sent(l, channel, payload, len);
    return st;
}

int link_recv(link_t *l, link_msg *out, int timeout_ms) {
    if (!l || !out) return -1;
    int64_t deadline = timeout_ms < 0 ? -1 : link_now_us() + (int64_t)timeout_ms * 1000;
    for (;;) {
        if (l->q_count) {
            link_msg *m = &l->q[l->q_head];
            strcpy(out->channel, m->channel);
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
    if (l->repub) lcm_destroy((lcm_t *)l->repub);
    free(l);
}
