/* gaintune — links: one small interface to a rig, chosen by URL (prefix link_).
 *
 * A link carries messages. A message is (channel, payload): the channel is an LCM channel name
 * (firmware_iface/PROTOCOL.md lists them), the payload is the LCM encoding of one gtmsg type
 * (8-byte fingerprint first). The same payload bytes travel on every link: raw on LCM UDP, in a
 * COBS + CRC frame on serial, segmented by ISO-TP into 8-byte CAN frames on CAN (the codecs are
 * firmware_iface's; this module only moves bytes).
 *
 * URL forms (link_open):
 *   lcm://                      LCM udpm://239.255.76.67:7667?ttl=0 (the project default)
 *   lcm://memq                  LCM memq:// (in-process, for tests)
 *   lcm://PROVIDER-URL          any LCM URL, e.g. lcm://udpm://239.255.76.67:7667?ttl=0;
 *                               bare udpm://..., memq://, file://... are accepted too
 *   serial:///dev/ttyACM0?baud=115200
 *                               a tty; termios raw mode (cfmakeraw), 8N1, no flow control;
 *                               baud one of 9600 19200 38400 57600 115200 230400 460800
 *                               921600 (default 115200)
 *   pty://PATH[?once]           creates a pseudo-terminal (posix_openpt), puts it in raw mode,
 *                               talks on the master and exposes the slave at PATH (a symlink,
 *                               replaced if it is one, removed on close): the peer then opens
 *                               serial://PATH. For the simulated rig, tests and the relay.
 *                               It behaves like a device: it outlives its peer closing and
 *                               reopening (it holds a slave descriptor itself), and a frame the
 *                               peer does not take within 20 ms is dropped (tx_dropped), never
 *                               blocking the rig. With `once`, the peer closing is an error
 *                               (EIO) instead.
 *   can://IFACE[?rig=N]         SocketCAN raw socket on IFACE (AF_CAN probed at run time: an
 *                               error naming the URL if this kernel has none)
 *   can+fd://N[?rig=N]          CAN frames (16-byte struct can_frame records) over an inherited
 *                               file descriptor N, e.g. one end of
 *                               socketpair(AF_UNIX, SOCK_SEQPACKET); the link owns N after open
 *   can+unix://PATH[?listen[&once]][&rig=N][&wait_ms=T]
 *                               CAN frames over an AF_UNIX SOCK_SEQPACKET socket at PATH, so
 *                               two processes share a point-to-point "bus" where AF_CAN is
 *                               missing. With `listen` it binds PATH (removing a stale socket)
 *                               and returns at once; it accepts one peer when one connects, and
 *                               when that peer closes it waits for the next (a device outliving
 *                               its host; `once` makes the close an error); while no peer is
 *                               there, sends are dropped (tx_dropped); link_fd stays the same
 *                               number throughout. Without `listen` it connects, retrying for
 *                               up to T ms (default settings.wait_ms) while PATH does not exist
 *                               or refuses; the peer closing is an error.
 *   loop://NAME                 in-process pair for tests: the first open of NAME creates it,
 *                               the second (other role) attaches; a third open fails
 *
 * Roles. The host (the daemon) sends host->rig channels and receives rig->host channels; the
 * rig does the opposite; LINK_ROLE_MONITOR sends anything and receives every channel (not on
 * CAN, where the role picks the identifier: host sends on 0x300 + rig, rig on 0x380 + rig). On
 * LCM every process also hears its own publications, so the role filters received channels by
 * direction (link_channel_dir); dropped ones count as rx_ignored.
 *
 * Republish. With settings.republish_url set (an LCM URL as above), a serial, pty, CAN or loop
 * link republishes every message it sends or receives, after decoding, on that LCM URL under
 * settings.republish_prefix + channel, so lcm-spy and lcm-logger see every rig whatever its
 * link. Ignored on LCM links (their traffic is on LCM already).
 *
 * Tools on this interface: build/bin/gaintune-relay (fault injection between two links, CLI in
 * host/relay_main.c) and build/bin/gaintune-linkcat (send or check numbered messages).
 *
 * Multicast (checked on this machine). udpm://239.255.76.67:7667?ttl=0 works on plain
 * loopback here: the multicast default route (via eth0) lets LCM join the group, IP_MULTICAST_LOOP
 * delivers to every process on the host, and ttl=0 keeps packets off the wire. Where a machine
 * has no multicast route (no network at all, or a fresh network namespace) lcm_create fails and
 * link_open says so; the fix is a route on lo, e.g. in a private namespace
 *     unshare -n sh -c 'ip link set lo up; ip route add 224.0.0.0/4 dev lo; CMD'
 * (tests/sys_link_netns.sh checks both the failure and this fallback). Tests use the project
 * group on ports of their own (20000 + pid % 20000) so parallel test runs never cross-talk.
 *
 * Memory. link_open allocates the link once (its receive queue, frame buffers and codec state,
 * about LINK_QUEUE_DEPTH * sizeof(link_msg) + 4 * LINK_PAYLOAD_MAX bytes); send and receive
 * never allocate (LCM's own udpm receive path aside, which is LCM's). link_close frees it.
 *
 * Concurrency. One link is used by one thread at a time. Different links may be used from
 * different threads (loop:// pairs are meant for that: a sim thread and a daemon thread).
 *
 * Errors. Functions that can fail return gt_status (lib/include/gaintune/gt_status.h) or a
 * negative int, and leave the text in link_last_error(): it always names the URL and the
 * cause, e.g. "serial:///dev/ttyACM0?baud=115200: open: No such file or directory". Codes used:
 * GT_E_INVALID_ARG (bad URL, channel, role), GT_E_CAPACITY (payload over LINK_PAYLOAD_MAX or
 * over what the wire can carry), GT_E_IO (OS call failed, peer gone), GT_E_STATE (the link has
 * already failed).
 */
#ifndef GT_LINK_H
#define GT_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "gaintune/gt_status.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef LINK_CHANNEL_MAX
#define LINK_CHANNEL_MAX 64    /* channel name capacity including the NUL (LCM allows 63) */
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
    LINK_ROLE_HOST = 0,    /* the tuner side */
    LINK_ROLE_RIG = 1,     /* the controller / simulated rig side */
    LINK_ROLE_MONITOR = 2  /* receives every channel (LCM and loop only) */
} link_role;

typedef enum link_dir {
    LINK_DIR_UNKNOWN = 0,  /* not a protocol channel (e.g. tuner status, monitoring only) */
    LINK_DIR_TO_RIG = 1,
    LINK_DIR_TO_HOST = 2
} link_dir;

/* One received message. Caller-owned; link_recv fills it. */
typedef struct link_msg {
    char channel[LINK_CHANNEL_MAX];     /* NUL-terminated */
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
} link_settings;

/* Counters since open; non-fatal receive problems are counted here, never returned. */
typedef struct link_stats {
    uint64_t tx_msgs, rx_msgs;    /* whole messages sent / delivered to link_recv */
    uint64_t tx_bytes, rx_bytes;  /* wire bytes (serial bytes, CAN frames * 16, LCM payload) */
    uint64_t rx_bad;              /* frames that failed their check (CRC, ISO-TP sequence, ...) */
    uint64_t rx_ignored;          /* messages on channels this role does not receive */
    uint64_t rx_overflow;         /* messages dropped because the receive queue was full */
    uint64_t tx_dropped;          /* pty:// and can+unix listen: dropped, no peer reading */
    uint64_t republished;         /* messages republished on LCM */
} link_stats;

void link_settings_default(link_settings *s);
/* Checks role and wait_ms; writes the cause to err (may be NULL). */
GT_NODISCARD gt_status link_settings_validate(const link_settings *s, link_error *err);

typedef struct link link_t;  /* opaque (not "link": unistd.h declares link()) */

/* Opens the link named by url with default settings for role. NULL on failure, with the
 * reason (naming url) in err (may be NULL). */
link_t *link_open(const char *url, link_role role, link_error *err);
/* Same with explicit settings (validated first). */
link_t *link_open_with(const char *url, const link_settings *s, link_error *err);

/* Sends one message: channel (<= LINK_CHANNEL_MAX - 1 chars; on serial and CAN it must be a
 * protocol channel, see link_channel_dir), payload of len bytes (<= LINK_PAYLOAD_MAX, and
 * on serial/CAN <= what one frame / one ISO-TP message carries). Blocks until the message is
 * handed to the OS (on CAN this includes ISO-TP flow control from the peer, bounded by the
 * protocol's N_Bs timeout). Messages received meanwhile are queued for link_recv.
 * GT_TUNER_STATUS is for monitors only (PROTOCOL.md §2): on serial and CAN links it is only
 * republished (when republish_url is set), never put on the wire. */
GT_NODISCARD gt_status link_send(link_t *l, const char *channel, const void *payload, size_t len);

/* Receives one message into out. timeout_ms: 0 = do not wait, < 0 = wait forever.
 * Returns 1 (a message is in out), 0 (timeout, out untouched) or -1 (the link failed: the peer
 * is gone or an OS call failed; link_last_error() says which; every later call returns -1).
 * Frames with a bad check and channels this role does not receive are skipped and counted. */
GT_NODISCARD int link_recv(link_t *l, link_msg *out, int timeout_ms);

/* A file descriptor for poll/select: readable when link_recv may make progress. Because a
 * single read can complete several messages, drain with link_recv(l, m, 0) until it returns
 * 0 before polling again (link_pending says whether decoded messages are queued). */
int link_fd(const link_t *l);
/* Messages decoded and queued, ready for link_recv without I/O. */
int link_pending(const link_t *l);

/* The last error's text (names the URL and cause); "" when none. Never NULL. */
const char *link_last_error(const link_t *l);
/* 1 once the link has failed for good (peer gone, OS error): every later call fails too.
 * A send that returns an error while this is 0 lost only that message (e.g. CAN flow control
 * did not arrive within N_Bs) and the link may be used again. */
int link_failed(const link_t *l);
/* The URL the link was opened with. */
const char *link_url(const link_t *l);
void link_get_stats(const link_t *l, link_stats *out);

/* Closes the descriptors, removes a pty:// symlink or a listening can+unix:// path, and frees
 * the link. NULL is allowed. */
void link_close(link_t *l);

/* Which way a protocol channel flows (firmware_iface/PROTOCOL.md). */
link_dir link_channel_dir(const char *channel);

#ifdef __cplusplus
}
#endif
#endif
