/* gaintune — CAN links: can://IFACE (SocketCAN raw), can+fd://N (inherited descriptor),
 * can+unix://PATH (AF_UNIX SOCK_SEQPACKET). All three move 16-byte struct can_frame records;
 * messages are firmware_iface link packets carried by its ISO-TP (fwi_isotp.h). */
#define _DEFAULT_SOURCE  /* struct ifreq, SIOCGIFINDEX */
#include <errno.h>
#include <fcntl.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>

#include "fwi_isotp.h"
#include "link_internal.h"

#ifndef AF_CAN
#define AF_CAN 29
#endif
#ifndef PF_CAN
#define PF_CAN AF_CAN
#endif

#define CAN_WRITE_TIMEOUT_MS 1000
#define CAN_READ_BURST 64

typedef struct can_impl {
    bool listen_mode;         /* can+unix://...?listen */
    bool once;                /* listen: the peer closing is an error */
    bool connected;           /* listen: a peer is attached (l->fd is the connection) */
    int listen_fd;            /* listen: the listening socket */
    char unix_path[sizeof(((struct sockaddr_un *)0)->sun_path)];
    uint32_t tx_id, rx_id;
    fwi_isotp_rx rx;
    fwi_isotp_tx tx;
    uint8_t rx_buf[FWI_PACKET_MAX];
    uint8_t pkt[FWI_PACKET_MAX];
} can_impl;

/* listen mode: the peer went away; wait for the next one on the same descriptor number. */
static void to_waiting(link_t *l, can_impl *im) {
    dup2(im->listen_fd, l->fd);
    im->connected = false;
    im->rx.active = 0;
    fwi_isotp_tx_init(&im->tx);
}

static int write_raw(link_t *l, can_impl *im, const uint8_t *buf, size_t len) {
    if (link_write_all(l, l->fd, buf, len, CAN_WRITE_TIMEOUT_MS) == GT_OK) {
        l->stats.tx_bytes += len;
        return 0;
    }
    if (!(im->listen_mode && !im->once && l->peer_closed)) return -1;
    l->failed = l->peer_closed = false;
    l->err[0] = '\0';
    to_waiting(l, im);
    l->stats.tx_dropped++;
    return 1;
}

/* 0 written; 1 lost because the host of a listening rig has left (the write sees it as a
 * read does: back to waiting, the frame dropped as on a bus with no other node); -1 failed. */
static int write_frame(link_t *l, can_impl *im, const fwi_can_frame *f) {
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & CAN_SFF_MASK;
    cf.can_dlc = f->dlc;
    memcpy(cf.data, f->data, 8);
    return write_raw(l, im, (const uint8_t *)&cf, sizeof cf);
}

static int accept_peer(link_t *l, can_impl *im) {
    int c = accept(im->listen_fd, NULL, NULL);
    if (c < 0) return (errno == EAGAIN || errno == EINTR) ? 0 : link_fail(l, "accept: %s", strerror(errno));
    fcntl(c, F_SETFL, O_NONBLOCK);
    dup2(c, l->fd);
    close(c);
    im->connected = true;
    return 0;
}

static void on_frame(link_t *l, can_impl *im, const struct can_frame *cf) {
    if ((cf->can_id & CAN_EFF_FLAG) || (cf->can_id & CAN_RTR_FLAG) || (cf->can_id & CAN_SFF_MASK) != im->rx_id)
        return;  /* another node's traffic (or error/remote frames): not ours */
    fwi_can_frame f = {cf->can_id & CAN_SFF_MASK, cf->can_dlc > 8 ? 8 : cf->can_dlc, {0}};
    memcpy(f.data, cf->data, 8);
    uint64_t now = (uint64_t)link_now_us();
    if (fwi_isotp_is_fc(&f)) {
        if (fwi_isotp_tx_busy(&im->tx)) {
            if (fwi_isotp_tx_on_fc(&im->tx, &f, now) < 0) l->stats.rx_bad++;
        }
        return;
    }
    fwi_can_frame fc;
    fwi_isotp_rx_result r = fwi_isotp_rx_frame(&im->rx, &f, now, &fc);
    if (r.send_fc) write_frame(l, im, &fc);
    if (r.status == FWI_OK) {
        link_deliver(l, r.type, r.payload, r.len);  /* counts a type byte of no type as bad */
    } else if (r.status < 0) {
        link_count_bad(l, r.status);
    }
}

/* Reads what is there (after poll said so), up to a full receive queue; while sending
 * (force) it reads on regardless, since the flow control it waits for may be behind a full
 * queue (data messages then overflow and are counted). 0 ok, -1 failed. */
static int read_frames_q(link_t *l, can_impl *im, bool force) {
    if (im->listen_mode && !im->connected) return accept_peer(l, im);
    for (int i = 0; i < CAN_READ_BURST && (force || l->q_count < LINK_QUEUE_DEPTH); ++i) {
        struct can_frame cf;
        ssize_t n = read(l->fd, &cf, sizeof cf);
        if (n == (ssize_t)sizeof cf) {
            l->stats.rx_bytes += sizeof cf;
            on_frame(l, im, &cf);
            continue;
        }
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
        if (n > 0) { l->stats.rx_bad++; continue; }  /* not a can_frame record */
        if (im->listen_mode && !im->once) { to_waiting(l, im); return 0; }
        if (n == 0) return link_fail_closed(l, "read: peer closed");
        return link_fail(l, "read: %s", strerror(errno));
    }
    return 0;
}

static int read_frames(link_t *l, can_impl *im) { return read_frames_q(l, im, false); }

static int can_pump(link_t *l, int timeout_ms) {
    can_impl *im = l->impl;
    int r = link_poll1(l->fd, POLLIN, timeout_ms);
    if (r < 0) return link_fail(l, "poll: %s", strerror(errno));
    if (fwi_isotp_rx_poll(&im->rx, (uint64_t)link_now_us()) < 0) link_count_bad(l, FWI_E_TIMEOUT);
    if (r == 0) return 0;
    return read_frames(l, im);
}

static gt_status can_send(link_t *l, int type, const uint8_t *payload, size_t len) {
    can_impl *im = l->impl;
    const char *name = fwi_type_name(type);
    int n = fwi_packet_build((uint8_t)type, payload, len, im->pkt, sizeof im->pkt);
    if (n < 0 || (size_t)n > FWI_ISOTP_MAX_LEN) {
        link_seterr(l, "send %s: %zu bytes do not fit one ISO-TP message (%s)", name, len,
                    n < 0 ? fwi_strerror(n) : "over 4095");
        return GT_E_CAPACITY;
    }
    if (im->listen_mode && !im->connected) {
        /* A bus with no other node: nobody acknowledges, the frames are lost. */
        if (link_poll1(l->fd, POLLIN, 0) > 0 && read_frames(l, im) < 0) return GT_E_IO;
        if (!im->connected) { l->stats.tx_dropped++; return GT_OK; }
    }
    fwi_isotp_tx_init(&im->tx);
    if (fwi_isotp_tx_start(&im->tx, im->tx_id, im->pkt, (size_t)n, (uint64_t)link_now_us()) != FWI_OK) {
        link_seterr(l, "send %s: ISO-TP start failed", name);
        return GT_E_STATE;
    }
    for (;;) {
        fwi_can_frame f;
        int r = fwi_isotp_tx_next(&im->tx, (uint64_t)link_now_us(), &f);
        if (r == FWI_ISOTP_TX_DONE) return GT_OK;
        if (r == FWI_ISOTP_TX_FRAME) {
            const int w = write_frame(l, im, &f);
            if (w < 0) return GT_E_IO;
            if (w > 0) return GT_OK; /* the host left: the message is lost with it */
            continue;
        }
        if (r == FWI_ISOTP_TX_WAIT) {
            /* Waiting for flow control or STmin: keep receiving (the peer may be sending too). */
            int pr = link_poll1(l->fd, POLLIN, 1);
            if (pr < 0) { link_fail(l, "poll: %s", strerror(errno)); return GT_E_IO; }
            if (pr > 0 && read_frames_q(l, im, true) < 0) return GT_E_IO;
            if (im->listen_mode && !im->connected) { l->stats.tx_dropped++; return GT_OK; }
            continue;
        }
        /* No FC within N_Bs, or the receiver overflowed: this message is lost, the link lives. */
        link_seterr(l, "send %s: ISO-TP %s", name, fwi_strerror(r));
        return GT_E_IO;
    }
}

static void can_close(link_t *l) {
    can_impl *im = l->impl;
    if (!im) return;
    if (l->fd >= 0) close(l->fd);
    if (im->listen_fd >= 0) close(im->listen_fd);
    if (im->listen_mode && im->unix_path[0]) unlink(im->unix_path);
    free(im);
    l->impl = NULL;
    l->fd = -1;
}

static int can_raw_read(link_t *l, uint8_t *buf, size_t cap, int timeout_ms) {
    can_impl *im = l->impl;
    if (l->failed) return -1;
    if (cap < sizeof(struct can_frame)) return link_fail(l, "raw read: buffer under 16 bytes");
    int r = link_poll1(l->fd, POLLIN, timeout_ms);
    if (r < 0) return link_fail(l, "poll: %s", strerror(errno));
    if (r == 0) return 0;
    if (im->listen_mode && !im->connected) return accept_peer(l, im);
    for (;;) {
        ssize_t n = read(l->fd, buf, sizeof(struct can_frame));
        if (n == (ssize_t)sizeof(struct can_frame)) { l->stats.rx_bytes += (uint64_t)n; return (int)n; }
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
        if (n > 0) { l->stats.rx_bad++; return 0; }
        if (im->listen_mode && !im->once) { to_waiting(l, im); return 0; }
        if (n == 0) return link_fail_closed(l, "read: peer closed");
        return link_fail(l, "read: %s", strerror(errno));
    }
}

static gt_status can_raw_write(link_t *l, const uint8_t *buf, size_t len) {
    can_impl *im = l->impl;
    if (l->failed) return GT_E_STATE;
    if (len != sizeof(struct can_frame)) { link_seterr(l, "raw write: %zu bytes is not one can_frame", len); return GT_E_INVALID_ARG; }
    if (im->listen_mode && !im->connected) { l->stats.tx_dropped++; return GT_OK; }
    return write_raw(l, im, buf, len) < 0 ? GT_E_IO : GT_OK;
}

static const link_ops can_ops = {"can", 0, LINK_RAW_FRAMES, can_send, can_pump, can_close,
                                 can_raw_read, can_raw_write};

static gt_status open_af_can(link_t *l, const char *iface) {
    int s = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
    if (s < 0) {
        link_seterr(l, "socket(AF_CAN): %s (this kernel has no SocketCAN; can+unix:// and "
                       "can+fd:// carry the same frames without it)", strerror(errno));
        return GT_E_IO;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    if (!*iface || strlen(iface) >= sizeof ifr.ifr_name) {
        link_seterr(l, "interface name '%s' is empty or longer than %zu chars", iface, sizeof ifr.ifr_name - 1);
        close(s);
        return GT_E_INVALID_ARG;
    }
    memcpy(ifr.ifr_name, iface, strlen(iface));
    if (ioctl(s, SIOCGIFINDEX, &ifr) < 0) {
        link_seterr(l, "interface %s: %s", iface, strerror(errno));
        close(s);
        return GT_E_IO;
    }
    can_impl *im = l->impl;
    struct can_filter flt = {im->rx_id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
    setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, &flt, sizeof flt);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(s, (struct sockaddr *)&addr, sizeof addr) < 0) {
        link_seterr(l, "bind %s: %s", iface, strerror(errno));
        close(s);
        return GT_E_IO;
    }
    l->fd = s;
    return GT_OK;
}

static gt_status open_unix(link_t *l, can_impl *im, const char *path, const char *query) {
    struct sockaddr_un a;
    memset(&a, 0, sizeof a);
    a.sun_family = AF_UNIX;
    if (!*path || strlen(path) >= sizeof a.sun_path) {
        link_seterr(l, "socket path empty or longer than %zu chars", sizeof a.sun_path - 1);
        return GT_E_INVALID_ARG;
    }
    strcpy(a.sun_path, path);
    int wait_ms = l->set.wait_ms;
    char v[32];
    if (link_query_get(query, "wait_ms", v, sizeof v)) {
        char *end;
        long w = strtol(v, &end, 10);
        if (*end || w < 0 || w > 3600000) { link_seterr(l, "wait_ms '%s' is not 0..3600000", v); return GT_E_INVALID_ARG; }
        wait_ms = (int)w;
    }
    int s = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (s < 0) { link_seterr(l, "socket(AF_UNIX): %s", strerror(errno)); return GT_E_IO; }
    if (im->listen_mode) {
        unlink(path);  /* a stale socket from a killed process */
        if (bind(s, (struct sockaddr *)&a, sizeof a) || listen(s, 1)) {
            link_seterr(l, "bind/listen %s: %s", path, strerror(errno));
            close(s);
            return GT_E_IO;
        }
        memcpy(im->unix_path, a.sun_path, sizeof im->unix_path);
        im->listen_fd = s;
        l->fd = dup(s);  /* the stable descriptor number; becomes the connection on accept */
        if (l->fd < 0) { link_seterr(l, "dup: %s", strerror(errno)); return GT_E_IO; }
        return GT_OK;
    }
    int64_t deadline = link_now_us() + (int64_t)wait_ms * 1000;
    for (;;) {
        if (connect(s, (struct sockaddr *)&a, sizeof a) == 0) break;
        int e = errno;
        if ((e == ENOENT || e == ECONNREFUSED || e == EAGAIN) && link_ms_left(deadline) > 0) {
            usleep(10000);
            continue;
        }
        link_seterr(l, "connect %s: %s (waited %d ms for a listener)", path, strerror(e), wait_ms);
        close(s);
        return GT_E_IO;
    }
    l->fd = s;
    return GT_OK;
}

/* An inherited descriptor: it must be a SOCK_SEQPACKET socket (a socketpair end). */
static gt_status open_inherited(link_t *l, const char *num) {
    char *end;
    long fd = strtol(num, &end, 10);
    int type = 0;
    socklen_t tl = sizeof type;
    if (!num[0] || *end || fd < 0 || fd > 65535) {
        link_seterr(l, "'%s' is not a descriptor number", num);
        return GT_E_INVALID_ARG;
    }
    if (getsockopt((int)fd, SOL_SOCKET, SO_TYPE, &type, &tl) || type != SOCK_SEQPACKET) {
        link_seterr(l, "descriptor %ld is not a SOCK_SEQPACKET socket (%s)", fd,
                    errno ? strerror(errno) : "other type");
        return GT_E_INVALID_ARG;
    }
    l->fd = (int)fd;
    fcntl(l->fd, F_SETFL, fcntl(l->fd, F_GETFL) | O_NONBLOCK);
    return GT_OK;
}

/* What every CAN scheme shares: the options, the role's identifiers, the ISO-TP state. */
static gt_status can_setup(link_t *l, const link_url_parts *u, can_impl **out) {
    static const char *const keys[] = {"rig", "listen", "once", "wait_ms", NULL};
    char bad[64], v[32];
    if (!link_query_only(u->query, keys, bad, sizeof bad)) {
        link_seterr(l, "unknown option '%s' (CAN takes rig, and for can+unix listen, once, wait_ms)", bad);
        return GT_E_INVALID_ARG;
    }
    if (l->set.role != LINK_ROLE_HOST && l->set.role != LINK_ROLE_RIG) {
        link_seterr(l, "CAN links need role host or rig (it picks the transmit identifier)");
        return GT_E_INVALID_ARG;
    }
    long rig = 0;
    if (link_query_get(u->query, "rig", v, sizeof v)) {
        char *end;
        rig = strtol(v, &end, 0);
        if (*end || rig < 0 || rig > FWI_CAN_RIG_ID_MAX) {
            link_seterr(l, "rig '%s' is not 0..%d", v, FWI_CAN_RIG_ID_MAX);
            return GT_E_INVALID_ARG;
        }
    }
    can_impl *im = calloc(1, sizeof *im);
    if (!im) { link_seterr(l, "out of memory"); return GT_E_IO; }
    im->listen_fd = -1;
    bool host = l->set.role == LINK_ROLE_HOST;
    im->tx_id = host ? FWI_CAN_ID_HOST_TO_RIG(rig) : FWI_CAN_ID_RIG_TO_HOST(rig);
    im->rx_id = host ? FWI_CAN_ID_RIG_TO_HOST(rig) : FWI_CAN_ID_HOST_TO_RIG(rig);
    fwi_isotp_tx_init(&im->tx);
    if (fwi_isotp_rx_init(&im->rx, im->rx_buf, sizeof im->rx_buf, im->tx_id, 0, 0) != FWI_OK) {
        link_seterr(l, "ISO-TP receiver init failed");
        free(im);
        return GT_E_STATE;
    }
    l->impl = im;
    *out = im;
    return GT_OK;
}

/* The last step of an open: on success the link is a CAN link, else nothing is left over. */
static gt_status can_finish(link_t *l, can_impl *im, gt_status st) {
    if (st != GT_OK) {
        if (im->listen_fd >= 0) close(im->listen_fd);
        free(im);
        l->impl = NULL;
        return st;
    }
    l->ops = &can_ops;
    return GT_OK;
}

gt_status link_can_open(link_t *l, const link_url_parts *u) {
    can_impl *im;
    gt_status st = can_setup(l, u, &im);
    return st != GT_OK ? st : can_finish(l, im, open_af_can(l, u->rest));
}

gt_status link_can_fd_open(link_t *l, const link_url_parts *u) {
    can_impl *im;
    gt_status st = can_setup(l, u, &im);
    return st != GT_OK ? st : can_finish(l, im, open_inherited(l, u->rest));
}

gt_status link_can_unix_open(link_t *l, const link_url_parts *u) {
    can_impl *im;
    gt_status st = can_setup(l, u, &im);
    if (st != GT_OK) return st;
    im->listen_mode = link_query_get(u->query, "listen", NULL, 0);
    im->once = link_query_get(u->query, "once", NULL, 0);
    return can_finish(l, im, open_unix(l, im, u->rest, u->query));
}
