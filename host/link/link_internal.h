/* gaintune — link internals shared by host/link/*.c and the fault relay. Not a public API. */
#ifndef GT_LINK_INTERNAL_H
#define GT_LINK_INTERNAL_H

#include <stdarg.h>
#include <stdbool.h>

#include "link.h"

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
/* Maps lcm://... to the LCM provider URL; false if url is not an LCM URL. */
bool link_lcm_provider(const char *url, char *out, size_t cap);

typedef struct link_ops {
    const char *kind;
    gt_status (*send)(link_t *l, const char *channel, const uint8_t *payload, size_t len);
    /* Waits up to timeout_ms (< 0 forever) for input, reads what is there, decodes and
     * delivers complete messages with link_deliver. 0 = ok (maybe nothing), -1 = link failed. */
    int (*pump)(link_t *l, int timeout_ms);
    void (*close)(link_t *l);
    /* Raw access for the fault relay (NULL where a transport has none): serial moves bytes,
     * CAN one 16-byte struct can_frame per call. raw_read waits up to timeout_ms and returns
     * bytes read (> 0), 0 (nothing yet) or -1 (link failed); raw_write returns GT_OK when the
     * bytes were handed to the OS or dropped for want of a peer (pty://, can+unix listen). */
    int (*raw_read)(link_t *l, uint8_t *buf, size_t cap, int timeout_ms);
    gt_status (*raw_write)(link_t *l, const uint8_t *buf, size_t len);
} link_ops;

struct link {
    const link_ops *ops;
    link_settings set;
    char url[LINK_URL_MAX];
    char err[LINK_ERROR_MAX];
    bool failed;
    int fd;                       /* pollable descriptor */
    void *impl;                   /* transport state, allocated at open */
    void *repub;                  /* lcm_t * for republishing, or NULL */
    char repub_prefix[LINK_CHANNEL_MAX];
    link_stats stats;
    int q_head, q_count;
    link_msg q[LINK_QUEUE_DEPTH];
};

/* Sets l->err to "URL: fmt..." and returns GT_E_IO-style failure helpers. */
void link_seterr(link_t *l, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void link_errv(char *dst, size_t cap, const char *url, const char *fmt, va_list ap);
void link_err_to(link_error *e, const char *url, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Marks the link failed with the message; returns -1. */
int link_fail(link_t *l, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Called by transports with one decoded message: filters by role, republishes, queues. */
void link_deliver(link_t *l, const char *channel, const uint8_t *payload, size_t len);
/* Called by transports after a message went out (republish + stats). */
void link_sent(link_t *l, const char *channel, const uint8_t *payload, size_t len);

int64_t link_now_us(void);
/* Milliseconds left until deadline_us (CLOCK_MONOTONIC); -1 when deadline_us < 0 (forever). */
int link_ms_left(int64_t deadline_us);
/* poll() one fd for events, retrying EINTR; returns revents, 0 on timeout, -1 on error. */
int link_poll1(int fd, short events, int timeout_ms);
/* Writes all of buf (fd may be non-blocking), polling for POLLOUT up to timeout_ms overall. */
gt_status link_write_all(link_t *l, int fd, const uint8_t *buf, size_t len, int timeout_ms);

/* Protocol channels <-> serial/CAN type bytes (firmware_iface/PROTOCOL.md); 0 = none. */
int link_channel_type(const char *channel);
const char *link_type_channel(int type);

/* Transport constructors: fill l->ops, l->impl, l->fd; on failure set l->err, return != OK. */
gt_status link_lcm_open(link_t *l, const char *provider);
gt_status link_loop_open(link_t *l, const char *name);
gt_status link_serial_open(link_t *l, const link_url_parts *u);
gt_status link_pty_open(link_t *l, const link_url_parts *u);
gt_status link_can_open(link_t *l, const link_url_parts *u);

/* Serial baud from "115200"; 0 if unsupported. Returns the termios speed_t via out. */
bool link_baud_lookup(long baud, unsigned *speed_out);
/* Raw mode 8N1, no flow control, VMIN=1/VTIME=0 (with O_NONBLOCK: EAGAIN when empty). */
int link_tty_raw(int fd, unsigned speed, bool set_speed);

#endif
