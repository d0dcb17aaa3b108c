/* gaintune — the transport interface inside host/link/ (not a public API).
 *
 * A transport is one entry in link.c's provider table, {scheme, open}, and its file. open
 * fills l->ops, l->impl and l->fd (or sets l->err and returns != GT_OK, leaving nothing to
 * free); the ops move whole messages of a type (send) and hand decoded ones to link_deliver
 * (pump). The core does everything else: settings, the role filter, the queue, republishing.
 */
#ifndef GT_LINK_INTERNAL_H
#define GT_LINK_INTERNAL_H

#include <stdarg.h>
#include <stdbool.h>

#include "link.h"
#include "link_raw.h"

#define LINK_URL_MAX 512

/* A parsed URL: scheme, the part after "://" up to '?', and the raw query. */
typedef struct link_url_parts {
    char scheme[16];
    char rest[LINK_URL_MAX];
    char query[LINK_URL_MAX];
} link_url_parts;

bool link_url_split(const char *url, link_url_parts *out);
/* Looks up key in a query "a=1&b&c=x": true if present; value copied ("" for a bare key). */
bool link_query_get(const char *query, const char *key, char *val, size_t cap);
/* True if every key of query is in the NULL-terminated list; else names the first stranger. */
bool link_query_only(const char *query, const char *const *keys, char *bad, size_t cap);

/* What a transport is, for the core's decisions. */
#define LINK_CAP_ON_LCM 1u        /* its traffic is on LCM already: no republishing; publish role */
#define LINK_CAP_MONITOR_TYPES 2u /* carries host -> monitor types (tuner status) on its wire */

typedef struct link_ops {
    const char *kind;             /* for messages: "lcm", "serial", "can", "loop" */
    unsigned caps;                /* LINK_CAP_* */
    link_raw_unit raw_unit;
    gt_status (*send)(link_t *l, int type, const uint8_t *payload, size_t len);
    /* Waits up to timeout_ms (< 0 forever) for input, reads what is there, decodes and
     * delivers complete messages with link_deliver. 0 = ok (maybe nothing), -1 = link failed. */
    int (*pump)(link_t *l, int timeout_ms);
    void (*close)(link_t *l);
    /* Raw access (link_raw.h); NULL where raw_unit is LINK_RAW_NONE. */
    int (*raw_read)(link_t *l, uint8_t *buf, size_t cap, int timeout_ms);
    gt_status (*raw_write)(link_t *l, const uint8_t *buf, size_t len);
} link_ops;

/* One URL scheme and the transport that opens it. */
typedef struct link_provider {
    const char *scheme;
    gt_status (*open)(link_t *l, const link_url_parts *u);
} link_provider;

struct link {
    const link_ops *ops;
    link_settings set;
    char url[LINK_URL_MAX];
    char err[LINK_ERROR_MAX];
    bool failed;
    bool peer_closed;             /* the failure was the other end closing the link */
    int fd;                       /* pollable descriptor */
    void *impl;                   /* transport state, allocated at open */
    void *repub;                  /* the republisher (link_lcm.c), or NULL */
    link_stats stats;
    int q_head, q_count;
    link_msg q[LINK_QUEUE_DEPTH];
};

/* Sets l->err to "URL: fmt...". */
void link_seterr(link_t *l, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void link_errv(char *dst, size_t cap, const char *url, const char *fmt, va_list ap);
void link_err_to(link_error *e, const char *url, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Marks the link failed with the message; returns -1. */
int link_fail(link_t *l, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The same, the failure being the other end closing the link (link_peer_closed). */
int link_fail_closed(link_t *l, const char *what);

/* Called by transports with one decoded message: checks the type, filters by role,
 * republishes, queues. */
/* A decoder error (fwi_status): rx_bad and its cause counter. */
void link_count_bad(link_t *l, int fwi_status);
void link_deliver(link_t *l, int type, const uint8_t *payload, size_t len);
/* True for FWI_MSG_TYPE_MIN..FWI_MSG_TYPE_MAX. */
bool link_type_valid(int type);

int64_t link_now_us(void);
/* Milliseconds left until deadline_us (CLOCK_MONOTONIC); -1 when deadline_us < 0 (forever). */
int link_ms_left(int64_t deadline_us);
/* poll() one fd for events, retrying EINTR; returns revents, 0 on timeout, -1 on error. */
int link_poll1(int fd, short events, int timeout_ms);
/* Writes all of buf (fd may be non-blocking), polling for POLLOUT up to timeout_ms overall. */
gt_status link_write_all(link_t *l, int fd, const uint8_t *buf, size_t len, int timeout_ms);

/* Transports (the provider table's open functions). */
gt_status link_lcm_open(link_t *l, const link_url_parts *u);
gt_status link_loop_open(link_t *l, const link_url_parts *u);
gt_status link_serial_open(link_t *l, const link_url_parts *u);
gt_status link_pty_open(link_t *l, const link_url_parts *u);
gt_status link_can_open(link_t *l, const link_url_parts *u);
gt_status link_can_fd_open(link_t *l, const link_url_parts *u);
gt_status link_can_unix_open(link_t *l, const link_url_parts *u);

/* LCM's edge (link_lcm.c). link_lcm_provider maps lcm://... (and bare udpm://, memq://,
 * file://) to the LCM provider URL; false if url is not an LCM URL. The republisher publishes
 * every sent and delivered message on settings.republish_url under republish_prefix + its
 * channel. */
bool link_lcm_provider(const char *url, char *out, size_t cap);
gt_status link_republish_open(link_t *l);
void link_republish(link_t *l, int type, const uint8_t *payload, size_t len);
void link_republish_close(link_t *l);

/* Serial baud from "115200"; false if unsupported. Returns the termios speed_t via out. */
bool link_baud_lookup(long baud, unsigned *speed_out);
/* Raw mode 8N1, no flow control, VMIN=1/VTIME=0 (with O_NONBLOCK: EAGAIN when empty). */
int link_tty_raw(int fd, unsigned speed, bool set_speed);

#endif
