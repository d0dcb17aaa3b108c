/* gaintune — lcm:// links: LCM (udpm, memq, file providers). One subscription to every
 * channel; the core filters by role. */
#include <poll.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "link_internal.h"

typedef struct lcm_impl {
    lcm_t *lc;
    lcm_subscription_t *sub;
    link_t *owner;
    bool is_file;   /* file:// playback: lcm_handle fails at the end of the log */
} lcm_impl;

static void on_msg(const lcm_recv_buf_t *rb, const char *channel, void *user) {
    lcm_impl *im = user;
    link_deliver(im->owner, channel, rb->data, rb->data_size);
}

static gt_status lcm_send(link_t *l, const char *channel, const uint8_t *payload, size_t len) {
    lcm_impl *im = l->impl;
    if (lcm_publish(im->lc, channel, payload, (unsigned)len) != 0) {
        link_seterr(l, "lcm_publish on %s (%zu bytes) failed", channel, len);
        return GT_E_IO;
    }
    l->stats.tx_bytes += len;
    return GT_OK;
}

static int lcm_pump(link_t *l, int timeout_ms) {
    lcm_impl *im = l->impl;
    int r = link_poll1(l->fd, POLLIN, timeout_ms);
    if (r < 0) return link_fail(l, "poll on the LCM descriptor failed");
    if (!(r & POLLIN)) return 0;
    /* lcm_handle takes one datagram. Drain everything already readable (bounded, and only while
     * the queue has room): a rig polling once per tick would otherwise fall behind its own
     * echoed rig-state traffic by one message a tick and miss gains and heartbeats (seen as
     * lost acks in a 250 Hz session). The kernel buffer keeps what is left for the next call. */
    for (int n = 0; n < 4 * LINK_QUEUE_DEPTH; ++n) {
        if (lcm_handle(im->lc) != 0)
            return link_fail(l, im->is_file ? "end of the log (or a read error)" : "lcm_handle failed");
        if (im->is_file || l->q_count == LINK_QUEUE_DEPTH) break;
        if (link_poll1(l->fd, POLLIN, 0) <= 0) break;
    }
    return 0;
}

static void lcm_close_impl(link_t *l) {
    lcm_impl *im = l->impl;
    if (!im) return;
    if (im->sub) lcm_unsubscribe(im->lc, im->sub);
    lcm_destroy(im->lc);
    free(im);
    l->impl = NULL;
}

static const link_ops lcm_ops = {"lcm", lcm_send, lcm_pump, lcm_close_impl, NULL, NULL};

gt_status link_lcm_open(link_t *l, const char *provider) {
    lcm_impl *im = calloc(1, sizeof *im);
    if (!im) { link_seterr(l, "out of memory"); return GT_E_IO; }
    im->owner = l;
    im->is_file = !strncmp(provider, "file://", 7);
    im->lc = lcm_create(provider);
    if (!im->lc) {
        link_seterr(l, "lcm_create(%s) failed (is there a multicast route? see Multicast in host/link.h)", provider);
        free(im);
        return GT_E_IO;
    }
    im->sub = lcm_subscribe(im->lc, ".*", on_msg, im);
    if (!im->sub) {
        link_seterr(l, "lcm_subscribe(.*) failed");
        lcm_destroy(im->lc);
        free(im);
        return GT_E_IO;
    }
    /* LCM drops the newest message when a subscription queue is full: make it deep enough
     * for a 1 kHz rig-state stream between two reads of a busy daemon. */
    lcm_subscription_set_queue_capacity(im->sub, 1000);
    l->impl = im;
    l->fd = lcm_get_fileno(im->lc);
    l->ops = &lcm_ops;
    return GT_OK;
}
