/* gaintune — serial:// (a tty) and pty:// (a pseudo-terminal we create) links. Bytes carry
 * firmware_iface frames: COBS(type | LCM payload | CRC-32) 0x00 (fwi_frame.h); a 0x00 on open
 * ends any partial frame the peer holds. */
#define _DEFAULT_SOURCE  /* cfmakeraw, posix_openpt helpers */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include "fwi_frame.h"
#include "link_internal.h"

#define SERIAL_WRITE_TIMEOUT_MS 2000
#define SERIAL_READ_CHUNK 512
#define PTY_DEVICE_WAIT_MS 20

typedef struct serial_impl {
    bool is_pty;
    bool once;               /* pty://...?once: the peer closing is an error */
    int held_slave;          /* pty:// without once: our own slave fd, so no hangup */
    bool cut;                /* pty:// device: the last frame was cut short */
    char link_path[LINK_URL_MAX];
    fwi_frame_decoder dec;
    uint8_t dec_buf[FWI_PACKET_MAX];
    uint8_t tx[FWI_FRAME_MAX];
    uint8_t rx[SERIAL_READ_CHUNK];
    size_t rx_off, rx_len;   /* read but not yet decoded (the queue was full) */
} serial_impl;

static const struct { long baud; speed_t sp; } bauds[] = {
    {9600, B9600}, {19200, B19200}, {38400, B38400}, {57600, B57600}, {115200, B115200},
    {230400, B230400}, {460800, B460800}, {921600, B921600},
};

bool link_baud_lookup(long baud, unsigned *speed_out) {
    for (size_t i = 0; i < sizeof bauds / sizeof bauds[0]; ++i)
        if (bauds[i].baud == baud) { *speed_out = (unsigned)bauds[i].sp; return true; }
    return false;
}

int link_tty_raw(int fd, unsigned speed, bool set_speed) {
    struct termios t;
    if (tcgetattr(fd, &t)) return -1;
    cfmakeraw(&t);            /* pseudo-terminals start cooked: 0x0A would become 0D 0A */
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~(tcflag_t)(CSTOPB | CRTSCTS);
    t.c_iflag &= ~(tcflag_t)(IXON | IXOFF | IXANY);
    /* VMIN 1 with O_NONBLOCK: an empty tty reads EAGAIN; VMIN 0 would read 0, which is also
     * what a hung-up tty reads. */
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    if (set_speed && (cfsetispeed(&t, (speed_t)speed) || cfsetospeed(&t, (speed_t)speed))) return -1;
    return tcsetattr(fd, TCSANOW, &t);
}

static gt_status serial_write_bytes(link_t *l, serial_impl *im, const uint8_t *buf, size_t n) {
    if (im->is_pty && !im->once) {
        /* A device: like a UART it never waits long for a host that does not read (or is not
         * there); what does not fit within PTY_DEVICE_WAIT_MS is dropped. A frame cut short is
         * closed by a 0x00 before the next one, so the host loses only that frame. */
        int64_t deadline = link_now_us() + PTY_DEVICE_WAIT_MS * 1000;
        size_t done = 0;
        if (im->cut) {
            static const uint8_t zero = 0;
            if (write(l->fd, &zero, 1) != 1) { l->stats.tx_dropped++; return GT_OK; }
            im->cut = false;
        }
        while (done < n) {
            ssize_t w = write(l->fd, buf + done, n - done);
            if (w > 0) { done += (size_t)w; continue; }
            if (w < 0 && errno == EINTR) continue;
            if (w < 0 && errno == EAGAIN && link_ms_left(deadline) > 0) {
                link_poll1(l->fd, POLLOUT, link_ms_left(deadline));
                continue;
            }
            break;
        }
        l->stats.tx_bytes += done;
        if (done < n) {
            l->stats.tx_dropped++;
            im->cut = done > 0;
        }
        return GT_OK;
    }
    gt_status st = link_write_all(l, l->fd, buf, n, SERIAL_WRITE_TIMEOUT_MS);
    if (st == GT_OK) l->stats.tx_bytes += n;
    return st;
}

static gt_status serial_send(link_t *l, int type, const uint8_t *payload, size_t len) {
    serial_impl *im = l->impl;
    if (len > FWI_PAYLOAD_MAX) {
        link_seterr(l, "send %s: %zu bytes exceed the protocol maximum %d", fwi_type_name(type), len, FWI_PAYLOAD_MAX);
        return GT_E_CAPACITY;
    }
    int n = fwi_frame_encode((uint8_t)type, payload, len, im->tx, sizeof im->tx);
    if (n < 0) {
        link_seterr(l, "send %s: frame encode: %s", fwi_type_name(type), fwi_strerror(n));
        return GT_E_CAPACITY;
    }
    return serial_write_bytes(l, im, im->tx, (size_t)n);
}

/* Decodes the bytes held in im->rx[rx_off..rx_len) until they are used up or the receive
 * queue is full (the rest waits for the next call, so nothing is dropped for want of room). */
static void feed(link_t *l, serial_impl *im) {
    while (im->rx_off < im->rx_len && l->q_count < LINK_QUEUE_DEPTH) {
        fwi_frame_result r = fwi_frame_decode(&im->dec, im->rx + im->rx_off, im->rx_len - im->rx_off);
        im->rx_off += r.consumed;
        if (r.status == FWI_OK) {
            link_deliver(l, r.type, r.payload, r.len);  /* counts a type byte of no type as bad */
        } else if (r.status < 0) {
            link_count_bad(l, r.status);
        }
        if (r.consumed == 0) break; /* defensive: the decoder always consumes */
    }
}

/* One read: bytes (> 0), 0 when nothing is there, -1 when the link failed. */
static int serial_read_some(link_t *l, serial_impl *im, uint8_t *buf, size_t cap) {
    for (;;) {
        ssize_t n = read(l->fd, buf, cap);
        if (n > 0) { l->stats.rx_bytes += (uint64_t)n; return (int)n; }
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
        /* A pty master reads EIO once the slave side has closed; a tty reads 0 (VMIN 1) or EIO
         * when the other end hung up. */
        if (n == 0) return link_fail_closed(l, "read: end of file (the other end hung up)");
        if (errno == EIO)
            return link_fail_closed(l, im->is_pty ? "read: EIO (the other end closed the pseudo-terminal)"
                                                  : "read: EIO (the other end closed the tty)");
        return link_fail(l, "read: %s", strerror(errno));
    }
}

static int serial_pump(link_t *l, int timeout_ms) {
    serial_impl *im = l->impl;
    if (im->rx_off < im->rx_len) {  /* bytes left from the last read come first */
        feed(l, im);
        if (l->q_count) return 0;
        timeout_ms = 0;
    }
    int r = link_poll1(l->fd, POLLIN, timeout_ms);
    if (r < 0) return link_fail(l, "poll: %s", strerror(errno));
    if (r == 0) return 0;
    while (l->q_count < LINK_QUEUE_DEPTH) {
        int n = serial_read_some(l, im, im->rx, sizeof im->rx);
        if (n <= 0) return n;
        im->rx_off = 0;
        im->rx_len = (size_t)n;
        feed(l, im);
    }
    return 0;
}

static int serial_raw_read(link_t *l, uint8_t *buf, size_t cap, int timeout_ms) {
    if (l->failed) return -1;
    int r = link_poll1(l->fd, POLLIN, timeout_ms);
    if (r < 0) return link_fail(l, "poll: %s", strerror(errno));
    if (r == 0) return 0;
    return serial_read_some(l, l->impl, buf, cap);
}

static gt_status serial_raw_write(link_t *l, const uint8_t *buf, size_t len) {
    if (l->failed) return GT_E_STATE;
    return serial_write_bytes(l, l->impl, buf, len);
}

static void serial_close(link_t *l) {
    serial_impl *im = l->impl;
    if (!im) return;
    if (l->fd >= 0) close(l->fd);
    if (im->held_slave >= 0) close(im->held_slave);
    if (im->link_path[0]) unlink(im->link_path);
    free(im);
    l->impl = NULL;
    l->fd = -1;
}

static const link_ops serial_ops = {"serial", 0, LINK_RAW_BYTES, serial_send, serial_pump,
                                    serial_close, serial_raw_read, serial_raw_write};

static serial_impl *impl_new(link_t *l) {
    serial_impl *im = calloc(1, sizeof *im);
    if (!im) { link_seterr(l, "out of memory"); return NULL; }
    im->held_slave = -1;
    if (fwi_frame_decoder_init(&im->dec, im->dec_buf, sizeof im->dec_buf) != FWI_OK) {
        link_seterr(l, "frame decoder init failed");
        free(im);
        return NULL;
    }
    return im;
}

static bool baud_of(link_t *l, const char *query, unsigned *sp) {
    char v[32] = "115200";
    link_query_get(query, "baud", v, sizeof v);
    char *end;
    long b = strtol(v, &end, 10);
    if (*end || !link_baud_lookup(b, sp)) {
        link_seterr(l, "baud '%s' not supported (9600 19200 38400 57600 115200 230400 460800 921600)", v);
        return false;
    }
    return true;
}

gt_status link_serial_open(link_t *l, const link_url_parts *u) {
    static const char *const keys[] = {"baud", NULL};
    char bad[64];
    if (!link_query_only(u->query, keys, bad, sizeof bad)) {
        link_seterr(l, "unknown option '%s' (serial takes baud)", bad);
        return GT_E_INVALID_ARG;
    }
    if (!u->rest[0]) { link_seterr(l, "no device path (want serial:///dev/ttyACM0)"); return GT_E_INVALID_ARG; }
    unsigned sp;
    if (!baud_of(l, u->query, &sp)) return GT_E_INVALID_ARG;
    serial_impl *im = impl_new(l);
    if (!im) return GT_E_IO;
    int fd = open(u->rest, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        link_seterr(l, "open %s: %s", u->rest, strerror(errno));
        free(im);
        return GT_E_IO;
    }
    if (!isatty(fd) || link_tty_raw(fd, sp, true)) {
        link_seterr(l, "%s is not a terminal or refuses raw mode: %s", u->rest, strerror(errno));
        close(fd);
        free(im);
        return GT_E_IO;
    }
    tcflush(fd, TCIOFLUSH);
    l->fd = fd;
    l->impl = im;
    l->ops = &serial_ops;
    static const uint8_t zero = 0;  /* ends any partial frame the peer holds */
    if (write(fd, &zero, 1) == 1) l->stats.tx_bytes++;
    return GT_OK;
}

gt_status link_pty_open(link_t *l, const link_url_parts *u) {
    static const char *const keys[] = {"once", "baud", NULL};
    char bad[64];
    if (!link_query_only(u->query, keys, bad, sizeof bad)) {
        link_seterr(l, "unknown option '%s' (pty takes once, baud)", bad);
        return GT_E_INVALID_ARG;
    }
    if (!u->rest[0] || strlen(u->rest) >= LINK_URL_MAX - 1) {
        link_seterr(l, "no path for the slave's symlink (want pty:///tmp/rig.tty)");
        return GT_E_INVALID_ARG;
    }
    unsigned sp;
    if (!baud_of(l, u->query, &sp)) return GT_E_INVALID_ARG;
    serial_impl *im = impl_new(l);
    if (!im) return GT_E_IO;
    im->is_pty = true;
    im->once = link_query_get(u->query, "once", NULL, 0);
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    const char *sn = NULL;
    if (m < 0 || grantpt(m) || unlockpt(m) || !(sn = ptsname(m))) {
        link_seterr(l, "posix_openpt: %s", strerror(errno));
        if (m >= 0) close(m);
        free(im);
        return GT_E_IO;
    }
    int fl = fcntl(m, F_GETFL);
    if (fl < 0 || fcntl(m, F_SETFL, fl | O_NONBLOCK) || fcntl(m, F_SETFD, FD_CLOEXEC) ||
        link_tty_raw(m, sp, true)) {
        link_seterr(l, "raw mode on the pty master: %s", strerror(errno));
        close(m);
        free(im);
        return GT_E_IO;
    }
    if (!im->once) {
        im->held_slave = open(sn, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
        if (im->held_slave < 0) {
            link_seterr(l, "open %s: %s", sn, strerror(errno));
            close(m);
            free(im);
            return GT_E_IO;
        }
    }
    struct stat st;
    if (lstat(u->rest, &st) == 0 && S_ISLNK(st.st_mode)) unlink(u->rest);
    if (symlink(sn, u->rest)) {
        link_seterr(l, "symlink %s -> %s: %s", u->rest, sn, strerror(errno));
        if (im->held_slave >= 0) close(im->held_slave);
        close(m);
        free(im);
        return GT_E_IO;
    }
    snprintf(im->link_path, sizeof im->link_path, "%s", u->rest);
    l->fd = m;
    l->impl = im;
    l->ops = &serial_ops;
    return GT_OK;
}
