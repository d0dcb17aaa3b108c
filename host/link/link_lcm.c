/* gaintune — LCM's edge: lcm:// links (udpm, memq and file providers) and the republisher.
 * The only place where a message type becomes an LCM channel name and back: each type has one
 * channel (fwi_channel's, or settings.lcm_channel's), and a channel of no type is foreign. */
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "link_internal.h"

#define LCM_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"

/* Channel names by type, prefix included. */
typedef struct lcm_names {
    char of[FWI_MSG_TYPE_MAX + 1][LINK_CHANNEL_MAX];
} lcm_names;

static gt_status names_init(link_t *l, lcm_names *n, const char *prefix) {
    memset(n, 0, sizeof *n);
    for (int t = FWI_MSG_TYPE_MIN; t <= FWI_MSG_TYPE_MAX; ++t) {
        const char *ch = l->set.lcm_channel[t] ? l->set.lcm_channel[t] : fwi_channel(t);
        if ((size_t)snprintf(n->of[t], sizeof n->of[t], "%s%s", prefix, ch) >= sizeof n->of[t]) {
            link_seterr(l, "LCM channel '%s%s' is longer than %d chars", prefix, ch, LINK_CHANNEL_MAX - 1);
            return GT_E_INVALID_ARG;
        }
    }
    return GT_OK;
}

static int names_type(const lcm_names *n, const char *channel) {
    for (int t = FWI_MSG_TYPE_MIN; t <= FWI_MSG_TYPE_MAX; ++t)
        if (!strcmp(n->of[t], channel)) return t;
    return -1;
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
        if (!*p) p = LCM_DEFAULT_URL;
        else if (!strcmp(p, "memq")) p = "memq://";
    }
    return (size_t)snprintf(out, cap, "%s", p) < cap;
}

/* ---- lcm:// links ------------------------------------------------------------------------ */

typedef struct lcm_impl {
    lcm_t *lc;
    lcm_subscription_t *sub;
    link_t *owner;
    bool is_file;   /* file:// playback: lcm_handle fails at the end of the log */
    lcm_names names;
} lcm_impl;

static void on_msg(const lcm_recv_buf_t *rb, const char *channel, void *user) {
    lcm_impl *im = user;
    int type = names_type(&im->names, channel);
    if (type < 0) im->owner->stats.rx_foreign++;
    else link_deliver(im->owner, type, rb->data, rb->data_size);
}

static gt_status lcm_send(link_t *l, int type, const uint8_t *payload, size_t len) {
    lcm_impl *im = l->impl;
    const char *channel = im->names.of[type];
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

static const link_ops lcm_ops = {"lcm", LINK_CAP_ON_LCM | LINK_CAP_MONITOR_TYPES, LINK_RAW_NONE,
                                 lcm_send, lcm_pump, lcm_close_impl, NULL, NULL};

/* Every channel, so the core can count what this role does not take; LCM drops the newest
 * message when a subscription queue is full: deep enough for a 1 kHz rig-state stream between
 * two reads of a busy daemon. */
static gt_status subscribe_all(link_t *l, lcm_impl *im) {
    im->sub = lcm_subscribe(im->lc, ".*", on_msg, im);
    if (!im->sub) { link_seterr(l, "lcm_subscribe(.*) failed"); return GT_E_IO; }
    lcm_subscription_set_queue_capacity(im->sub, 1000);
    l->fd = lcm_get_fileno(im->lc);
    return GT_OK;
}

gt_status link_lcm_open(link_t *l, const link_url_parts *u) {
    (void)u;
    char provider[LINK_URL_MAX];
    if (!link_lcm_provider(l->url, provider, sizeof provider)) {
        link_seterr(l, "not an LCM URL");
        return GT_E_INVALID_ARG;
    }
    lcm_impl *im = calloc(1, sizeof *im);
    if (!im) { link_seterr(l, "out of memory"); return GT_E_IO; }
    im->owner = l;
    im->is_file = !strncmp(provider, "file://", 7);
    gt_status st = names_init(l, &im->names, "");
    if (st != GT_OK) { free(im); return st; }
    im->lc = lcm_create(provider);
    if (!im->lc) {
        link_seterr(l, "lcm_create(%s) failed (is there a multicast route? see host/README.md, links)", provider);
        free(im);
        return GT_E_IO;
    }
    /* A publish link never subscribes: LCM then starts no receive thread for it. */
    if (l->set.role != LINK_ROLE_PUBLISH && (st = subscribe_all(l, im)) != GT_OK) {
        lcm_destroy(im->lc);
        free(im);
        return st;
    }
    l->impl = im;
    l->ops = &lcm_ops;
    return GT_OK;
}

/* ---- the republisher --------------------------------------------------------------------- */

typedef struct republisher {
    lcm_t *lc;
    lcm_names names;
} republisher;

gt_status link_republish_open(link_t *l) {
    char rp[LINK_URL_MAX];
    if (!link_lcm_provider(l->set.republish_url, rp, sizeof rp)) {
        link_seterr(l, "republish URL '%s' is not an LCM URL", l->set.republish_url);
        return GT_E_INVALID_ARG;
    }
    republisher *r = calloc(1, sizeof *r);
    if (!r) { link_seterr(l, "out of memory"); return GT_E_IO; }
    gt_status st = names_init(l, &r->names, l->set.republish_prefix ? l->set.republish_prefix : "");
    if (st != GT_OK) { free(r); return st; }
    if (!(r->lc = lcm_create(rp))) {
        link_seterr(l, "republish: lcm_create(%s) failed", rp);
        free(r);
        return GT_E_IO;
    }
    l->repub = r;
    return GT_OK;
}

void link_republish(link_t *l, int type, const uint8_t *payload, size_t len) {
    republisher *r = l->repub;
    if (r && lcm_publish(r->lc, r->names.of[type], payload, (unsigned)len) == 0) l->stats.republished++;
}

void link_republish_close(link_t *l) {
    republisher *r = l->repub;
    if (!r) return;
    lcm_destroy(r->lc);
    free(r);
    l->repub = NULL;
}
