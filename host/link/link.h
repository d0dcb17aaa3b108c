/* gaintune — links: one interface to a rig whatever carries the bytes (prefix link_).
 *
 * A link moves messages. A message is (type, payload): type is a firmware_iface message type
 * (fwi_msg_type, FWI_MSG_TYPE_MIN..FWI_MSG_TYPE_MAX), payload is that type's LCM encoding
 * (8-byte fingerprint first), at most LINK_PAYLOAD_MAX bytes. The URL's scheme picks the
 * transport: lcm:// (also bare udpm://, memq://, file://), serial://, pty://, can://, can+fd://,
 * can+unix://, loop://. Only LCM names channels (type <-> channel at the LCM edge); serial and
 * CAN carry the type byte. host/README.md lists the URL forms, roles, republishing and the
 * multicast set-up.
 *
 * Ownership and memory: link_open allocates the link once (queue, buffers, codec state); send
 * and receive never allocate (LCM's own udpm receive path aside); link_close frees it.
 * Concurrency: one link is used by one thread at a time; different links by different threads.
 * Errors: functions return gt_status or a negative int and leave the text in link_last_error()
 * (link_error for link_open), naming the URL and the cause. GT_E_INVALID_ARG (bad URL, type,
 * role), GT_E_CAPACITY (payload too large for the link or its wire), GT_E_IO (OS call failed,
 * peer gone), GT_E_STATE (the link has already failed).
 */
#ifndef GT_LINK_H
#define GT_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_proto.h"
#include "gaintune/gt_status.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef LINK_CHANNEL_MAX
#define LINK_CHANNEL_MAX 64    /* LCM channel name capacity including the NUL (LCM allows 63) */
#endif
#ifndef LINK_PAYLOAD_MAX
#define LINK_PAYLOAD_MAX 4096  /* payload capacity, bytes; the largest gtmsg is well below */
#endif
#ifndef LINK_QUEUE_DEPTH
#define LINK_QUEUE_DEPTH 16    /* decoded messages a link holds before link_recv takes them */
#endif
#define LINK_ERROR_MAX 320     /* error text capacity including the NUL */
#define LINK_WAIT_MS_DEFAULT 10000 /* can+unix:// connect: how long to wait for a listener */

typedef enum link_role {
    LINK_ROLE_HOST = 0,    /* the tuner side: receives the rig->host types */
    LINK_ROLE_RIG = 1,     /* the controller / simulated rig side: receives host->rig types */
    LINK_ROLE_MONITOR = 2, /* receives every type (not on CAN, where the role picks the id) */
    LINK_ROLE_PUBLISH = 3  /* sends any type, receives nothing; LCM only (a status publisher) */
} link_role;

typedef enum link_dir {
    LINK_DIR_NONE = 0,     /* not rig traffic: tuner status is host -> monitors */
    LINK_DIR_TO_RIG = 1,
    LINK_DIR_TO_HOST = 2
} link_dir;

/* One received message. Caller-owned; link_recv fills it. */
typedef struct link_msg {
    int type;                           /* fwi_msg_type */
    size_t len;                         /* payload bytes used */
    int64_t recv_utime;                 /* CLOCK_MONOTONIC at receipt, microseconds */
    uint8_t payload[LINK_PAYLOAD_MAX];  /* LCM encoding, fingerprint first */
} link_msg;

/* Error text for link_open failures (when there is no link to ask). */
typedef struct link_error {
    char text[LINK_ERROR_MAX];
} link_error;

typedef struct link_settings {
    link_role role;               /* default LINK_ROLE_HOST */
    const char *republish_url;    /* NULL (default) = do not republish; else an LCM URL */
    const char *republish_prefix; /* prepended to republished channel names; default "" */
    int wait_ms;                  /* can+unix:// connect wait; default LINK_WAIT_MS_DEFAULT */
    /* LCM channel of type t on LCM links and when republishing; NULL (default) =
     * fwi_channel(t). Copied at open. */
    const char *lcm_channel[FWI_MSG_TYPE_MAX + 1];
} link_settings;

/* Counters since open; non-fatal receive problems are counted here, never returned. */
typedef struct link_stats {
    uint64_t tx_msgs, rx_msgs;    /* whole messages sent / delivered to link_recv */
    uint64_t tx_bytes, rx_bytes;  /* wire bytes (serial bytes, CAN frames * 16, LCM payload) */
    uint64_t rx_bad;              /* frames that failed their check (CRC, ISO-TP sequence, ...) */
    uint64_t rx_crc, rx_framing, rx_oversize; /* rx_bad of the serial/ISO-TP decoders by cause:
                                     CRC; COBS/PCI/truncated/sequence/timeout; too large */
    uint64_t rx_ignored;          /* messages of types this role does not receive */
    uint64_t rx_foreign;          /* LCM messages on channels of no gaintune type */
    uint64_t rx_overflow;         /* messages dropped because the receive queue was full */
    uint64_t tx_dropped;          /* pty:// and can+unix listen: dropped, no peer reading */
    uint64_t republished;         /* messages republished on LCM */
} link_stats;

void link_settings_default(link_settings *s);
/* Checks role, wait_ms, the prefix and channel names; writes the cause to err (may be NULL). */
GT_NODISCARD gt_status link_settings_validate(const link_settings *s, link_error *err);

typedef struct link link_t;  /* opaque (not "link": unistd.h declares link()) */

/* Opens the link named by url with default settings for role. NULL on failure, with the
 * reason (naming url) in err (may be NULL). */
link_t *link_open(const char *url, link_role role, link_error *err);
/* Same with explicit settings (validated first). */
link_t *link_open_with(const char *url, const link_settings *s, link_error *err);

/* Sends one message of type (FWI_MSG_TYPE_MIN..MAX) with len payload bytes (<= LINK_PAYLOAD_MAX,
 * and on serial/CAN <= what one frame / one ISO-TP message carries). Blocks until the message
 * is handed to the OS (on CAN including ISO-TP flow control, bounded by N_Bs). Messages received
 * meanwhile are queued for link_recv. FWI_MSG_TUNER_STATUS is for monitors: on serial and CAN it
 * is only republished (when republish_url is set), never put on the wire. */
GT_NODISCARD gt_status link_send(link_t *l, int type, const void *payload, size_t len);

/* Receives one message into out. timeout_ms: 0 = do not wait, < 0 = wait forever.
 * Returns 1 (a message is in out), 0 (timeout, out untouched) or -1 (the link failed, see
 * link_last_error(); every later call returns -1; a publish link always returns -1).
 * Bad frames, types this role does not receive and foreign LCM channels are counted, skipped. */
GT_NODISCARD int link_recv(link_t *l, link_msg *out, int timeout_ms);

/* A descriptor for poll/select, readable when link_recv may make progress; -1 for a publish
 * link. A read can complete several messages: drain with link_recv(l, m, 0) until it returns 0
 * before polling again (link_pending counts the queued ones). */
int link_fd(const link_t *l);
/* Messages decoded and queued, ready for link_recv without I/O. */
int link_pending(const link_t *l);

/* The last error's text (names the URL and cause); "" when none. Never NULL. */
const char *link_last_error(const link_t *l);
/* 1 once the link has failed for good (peer gone, OS error): every later call fails too.
 * A send that fails while this is 0 lost only that message (e.g. CAN flow control did not
 * arrive within N_Bs) and the link may be used again. */
int link_failed(const link_t *l);
/* 1 when that failure was the other end closing the link (end of file, EPIPE or ECONNRESET on a
 * write, a pty's EIO once its other side has closed): the peer left, no fault of this end. */
int link_peer_closed(const link_t *l);
/* The URL the link was opened with. */
const char *link_url(const link_t *l);
void link_get_stats(const link_t *l, link_stats *out);

/* Closes the descriptors, removes a pty:// symlink or a listening can+unix:// path, and frees
 * the link. NULL is allowed. */
void link_close(link_t *l);

/* Which way a message type flows; LINK_DIR_NONE for tuner status and non-types. */
link_dir link_type_dir(int type);

#ifdef __cplusplus
}
#endif
#endif
