/* gaintune — loop:// links: an in-process pair over socketpair(AF_UNIX, SOCK_SEQPACKET), so
 * each end has a real pollable descriptor and the kernel keeps record boundaries. A record is
 * type (1 byte) | payload. */
#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "link_internal.h"

#define LOOP_MAX 16
#define LOOP_NAME_MAX 64
#define LOOP_REC_MAX (1 + LINK_PAYLOAD_MAX)

typedef struct loop_slot {
    char name[LOOP_NAME_MAX];
    int fds[2];        /* [0] host side, [1] rig side (monitor takes the free one) */
    int taken[2];      /* 1 open, 0 free, -1 closed */
} loop_slot;

static loop_slot slots[LOOP_MAX];
static pthread_mutex_t slots_mu = PTHREAD_MUTEX_INITIALIZER;

typedef struct loop_impl {
    int slot, side;
    uint8_t rec[LOOP_REC_MAX];
} loop_impl;

static gt_status loop_send(link_t *l, int type, const uint8_t *payload, size_t len) {
    loop_impl *im = l->impl;
    im->rec[0] = (uint8_t)type;
    memcpy(im->rec + 1, payload, len);
    for (;;) {
        ssize_t w = send(l->fd, im->rec, 1 + len, MSG_NOSIGNAL);
        if (w >= 0) break;
        if (errno == EINTR) continue;
        if (errno == EPIPE) link_fail_closed(l, "send: peer closed");
        else link_fail(l, "send: %s", strerror(errno));
        return GT_E_IO;
    }
    l->stats.tx_bytes += 1 + len;
    return GT_OK;
}

static int loop_pump(link_t *l, int timeout_ms) {
    loop_impl *im = l->impl;
    int r = link_poll1(l->fd, POLLIN, timeout_ms);
    if (r < 0) return link_fail(l, "poll: %s", strerror(errno));
    if (r == 0) return 0;
    while (l->q_count < LINK_QUEUE_DEPTH) {
        ssize_t n = recv(l->fd, im->rec, sizeof im->rec, MSG_DONTWAIT);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
        if (n < 0) return link_fail(l, "recv: %s", strerror(errno));
        if (n == 0) return link_fail_closed(l, "peer closed");
        l->stats.rx_bytes += (uint64_t)n;
        link_deliver(l, im->rec[0], im->rec + 1, (size_t)n - 1);
    }
    return 0;
}

static void loop_close(link_t *l) {
    loop_impl *im = l->impl;
    if (!im) return;
    pthread_mutex_lock(&slots_mu);
    loop_slot *s = &slots[im->slot];
    close(s->fds[im->side]);
    s->taken[im->side] = -1;
    int other = 1 - im->side;
    if (s->taken[other] == 0) { close(s->fds[other]); s->taken[other] = -1; }
    if (s->taken[other] == -1) s->name[0] = 0; /* both ends gone: the name is free again */
    pthread_mutex_unlock(&slots_mu);
    free(im);
    l->impl = NULL;
}

static const link_ops loop_ops = {"loop", LINK_CAP_MONITOR_TYPES, LINK_RAW_NONE,
                                  loop_send, loop_pump, loop_close, NULL, NULL};

gt_status link_loop_open(link_t *l, const link_url_parts *u) {
    const char *name = u->rest;
    if (!*name || strlen(name) >= LOOP_NAME_MAX) {
        link_seterr(l, "loop name must be 1..%d chars", LOOP_NAME_MAX - 1);
        return GT_E_INVALID_ARG;
    }
    loop_impl *im = calloc(1, sizeof *im);
    if (!im) { link_seterr(l, "out of memory"); return GT_E_IO; }
    pthread_mutex_lock(&slots_mu);
    int found = -1, free_slot = -1;
    for (int i = 0; i < LOOP_MAX; ++i) {
        if (slots[i].name[0] && !strcmp(slots[i].name, name)) found = i;
        else if (!slots[i].name[0] && free_slot < 0) free_slot = i;
    }
    gt_status st = GT_OK;
    if (found < 0) {
        if (free_slot < 0) {
            link_seterr(l, "all %d loop slots are in use", LOOP_MAX);
            st = GT_E_CAPACITY;
        } else if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, slots[free_slot].fds)) {
            link_seterr(l, "socketpair: %s", strerror(errno));
            st = GT_E_IO;
        } else {
            found = free_slot;
            snprintf(slots[found].name, LOOP_NAME_MAX, "%s", name);
            slots[found].taken[0] = slots[found].taken[1] = 0;
        }
    }
    if (st == GT_OK) {
        loop_slot *s = &slots[found];
        int side = l->set.role == LINK_ROLE_RIG ? 1 : 0;
        if (l->set.role == LINK_ROLE_MONITOR && s->taken[side] != 0) side = 1 - side;
        if (s->taken[side] != 0) {
            link_seterr(l, "the %s end of loop '%s' is %s", side ? "rig" : "host", name,
                        s->taken[side] > 0 ? "already open" : "closed; reopen both ends");
            st = GT_E_INVALID_ARG;
        } else {
            s->taken[side] = 1;
            im->slot = found;
            im->side = side;
            l->fd = s->fds[side];
        }
    }
    pthread_mutex_unlock(&slots_mu);
    if (st != GT_OK) { free(im); return st; }
    l->impl = im;
    l->ops = &loop_ops;
    return GT_OK;
}
