/* Links with real parts, on the wire: serial over real pseudo-terminals (raw mode, partial
 * reads, corruption, hang-ups, a device outliving its host), CAN frames over socketpair and
 * AF_UNIX (ISO-TP segmentation, lost frames, foreign ids, peers gone), a real SocketCAN bus
 * where the kernel has one, bursts beyond the queue, and no allocation after open. */
#define _DEFAULT_SOURCE
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cmocka.h>
#include <linux/can.h>

#include "fwi_frame.h"
#include "fwi_proto.h"
#include "link/link.h"
#include "link/link_raw.h"
#include "link_samples.h"

/* ---- allocation counting (this executable is linked with --wrap=malloc,calloc,realloc) ---- */
static long n_allocs;
void *__real_malloc(size_t n);
void *__real_calloc(size_t a, size_t b);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n) { n_allocs++; return __real_malloc(n); }
void *__wrap_calloc(size_t a, size_t b) { n_allocs++; return __real_calloc(a, b); }
void *__wrap_realloc(void *p, size_t n) { n_allocs++; return __real_realloc(p, n); }

/* ---- serial over a real pseudo-terminal pair ---- */
static char pty_path[64];

static void test_serial_over_a_pty_pair_carries_every_type(void **st) {
    (void)st;
    snprintf(pty_path, sizeof pty_path, "/tmp/gt-link-test-%d.tty", (int)getpid());
    char url[128];
    snprintf(url, sizeof url, "pty://%s", pty_path);
    link_error e;
    link_t *rig = link_open(url, LINK_ROLE_RIG, &e);
    if (!rig) fail_msg("%s", e.text);
    snprintf(url, sizeof url, "serial://%s?baud=115200", pty_path);
    link_t *host = link_open(url, LINK_ROLE_HOST, &e);
    if (!host) fail_msg("%s", e.text);
    /* The opened tty is raw: no canonical mode, no echo, no output processing (0x0A stays). */
    struct termios t;
    assert_int_equal(tcgetattr(link_fd(host), &t), 0);
    assert_int_equal(t.c_lflag & (ICANON | ECHO | ISIG), 0);
    assert_int_equal(t.c_oflag & OPOST, 0);
    assert_int_equal(t.c_iflag & (ICRNL | INLCR | IXON), 0);
    assert_int_equal(cfgetospeed(&t), B115200);
    assert_int_equal(link_raw_unit_of(host), LINK_RAW_BYTES);  /* what the relay forwards */
    assert_string_equal(link_kind(rig), "serial");
    for (int salt = 0; salt < 3; ++salt) roundtrip_all(host, rig, salt);
    link_stats s;
    link_get_stats(host, &s);
    assert_int_equal(s.rx_msgs, 12);
    assert_int_equal(s.rx_bad, 0);
    link_close(host);
    link_close(rig);
    assert_int_equal(access(pty_path, F_OK), -1);  /* symlink removed */
}

/* Bytes written to the raw master one at a time and in odd chunks, with a corrupted frame and
 * line noise in between: the link reassembles the good frames and counts the bad one. */
static void test_serial_reassembles_frames_from_partial_reads_and_skips_a_corrupt_one(void **st) {
    (void)st;
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    assert_true(m >= 0);
    assert_int_equal(grantpt(m), 0);
    assert_int_equal(unlockpt(m), 0);
    char url[128];
    snprintf(url, sizeof url, "serial://%s", ptsname(m));
    link_error e;
    link_t *host = link_open(url, LINK_ROLE_HOST, &e);
    if (!host) fail_msg("%s", e.text);
    struct termios t;
    tcgetattr(m, &t);
    cfmakeraw(&t);
    tcsetattr(m, TCSANOW, &t);
    sample a, b;
    make_sample(FWI_MSG_REPORT, 1, &a);
    make_sample(FWI_MSG_RIG_STATE, 2, &b);
    static uint8_t fa[FWI_FRAME_MAX], fb[FWI_FRAME_MAX];
    int na = fwi_frame_encode(FWI_MSG_REPORT, a.buf, a.len, fa, sizeof fa);
    int nb = fwi_frame_encode(FWI_MSG_RIG_STATE, b.buf, b.len, fb, sizeof fb);
    assert_true(na > 0 && nb > 0);
    /* frame a byte by byte, each byte its own read on the host */
    link_msg msg;
    for (int i = 0; i < na; ++i) {
        assert_int_equal(write(m, fa + i, 1), 1);
        if (i + 1 < na) assert_int_equal(link_recv(host, &msg, 2), 0);
    }
    expect_msg(host, &a, 1000);
    /* noise, a corrupted copy of b, then b in chunks of 7 */
    static const uint8_t noise[] = {0x13, 0x37, 0x0A, 0x0D, 0x00};
    assert_int_equal(write(m, noise, sizeof noise), (ssize_t)sizeof noise);
    fb[nb / 2] ^= 0x10;
    assert_int_equal(write(m, fb, (size_t)nb), nb);
    fb[nb / 2] ^= 0x10;
    for (int i = 0; i < nb; i += 7) {
        int k = nb - i < 7 ? nb - i : 7;
        assert_int_equal(write(m, fb + i, (size_t)k), k);
        usleep(200);
    }
    expect_msg(host, &b, 1000);
    assert_int_equal(link_recv(host, &msg, 20), 0);
    link_stats s;
    link_get_stats(host, &s);
    assert_int_equal(s.rx_msgs, 2);
    assert_true(s.rx_bad >= 2);  /* the noise frame and the corrupted frame */
    /* the master closes: the tty side reads a hangup and says so */
    close(m);
    assert_int_equal(link_recv(host, &msg, 1000), -1);
    assert_non_null(strstr(link_last_error(host), url));
    assert_true(strstr(link_last_error(host), "EIO") || strstr(link_last_error(host), "hung up"));
    assert_int_equal(link_send(host, FWI_MSG_GAINS, a.buf, a.len), GT_E_STATE);
    link_close(host);
}

static void test_pty_once_reports_eio_when_the_peer_closes(void **st) {
    (void)st;
    char path[64], url[128];
    snprintf(path, sizeof path, "/tmp/gt-link-once-%d.tty", (int)getpid());
    snprintf(url, sizeof url, "pty://%s?once", path);
    link_error e;
    link_t *rig = link_open(url, LINK_ROLE_RIG, &e);
    if (!rig) fail_msg("%s", e.text);
    char surl[128];
    snprintf(surl, sizeof surl, "serial://%s", path);
    link_t *host = link_open(surl, LINK_ROLE_HOST, &e);
    assert_non_null(host);
    sample g;
    make_sample(FWI_MSG_GAINS, 0, &g);
    assert_int_equal(link_send(host, FWI_MSG_GAINS, g.buf, g.len), GT_OK);
    expect_msg(rig, &g, 1000);
    link_close(host);
    link_msg m;
    assert_int_equal(link_recv(rig, &m, 1000), -1);
    assert_non_null(strstr(link_last_error(rig), url));
    assert_non_null(strstr(link_last_error(rig), "EIO"));
    link_close(rig);
}

static void test_pty_device_survives_a_host_reconnect(void **st) {
    (void)st;
    char path[64], url[128], surl[128];
    snprintf(path, sizeof path, "/tmp/gt-link-dev-%d.tty", (int)getpid());
    snprintf(url, sizeof url, "pty://%s", path);
    snprintf(surl, sizeof surl, "serial://%s", path);
    link_error e;
    link_t *rig = link_open(url, LINK_ROLE_RIG, &e);
    assert_non_null(rig);
    for (int round = 0; round < 2; ++round) {
        link_t *host = link_open(surl, LINK_ROLE_HOST, &e);
        assert_non_null(host);
        roundtrip_all(host, rig, round);
        link_close(host);
        link_msg m;
        assert_int_equal(link_recv(rig, &m, 50), 0);  /* no error: a device outlives its host */
    }
    /* No host: sending is dropped, never blocks the rig, never fails. */
    sample s;
    make_sample(FWI_MSG_RIG_STATE, 0, &s);
    for (int i = 0; i < 200; ++i) assert_int_equal(link_send(rig, FWI_MSG_RIG_STATE, s.buf, s.len), GT_OK);
    link_stats st2;
    link_get_stats(rig, &st2);
    assert_true(st2.tx_dropped > 0);
    link_close(rig);
}

/* ---- CAN frames over a socketpair ---- */
static void can_pair(link_t **host, link_t **rig, const char *q) {
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    char url[64];
    link_error e;
    snprintf(url, sizeof url, "can+fd://%d%s", sv[0], q);
    *host = link_open(url, LINK_ROLE_HOST, &e);
    if (!*host) fail_msg("%s", e.text);
    snprintf(url, sizeof url, "can+fd://%d%s", sv[1], q);
    *rig = link_open(url, LINK_ROLE_RIG, &e);
    if (!*rig) fail_msg("%s", e.text);
}

static void test_can_socketpair_carries_every_type_with_isotp(void **st) {
    (void)st;
    link_t *h, *r;
    can_pair(&h, &r, "?rig=5");
    assert_int_equal(link_raw_unit_of(h), LINK_RAW_FRAMES);
    assert_string_equal(link_kind(r), "can");
    for (int salt = 0; salt < 3; ++salt) roundtrip_all(h, r, salt);
    link_stats s;
    link_get_stats(r, &s);
    assert_int_equal(s.rx_msgs, 6);
    assert_int_equal(s.rx_bad, 0);
    link_close(h);
    link_close(r);
}

/* A 4x12 gain (the largest rig message, 561 + 5 bytes) is 1 FF + 80 CFs of 16-byte records on
 * id 0x300 + rig, after one FC CTS back on 0x380 + rig; the bytes are the link packet. */
typedef struct send_ctx { link_t *l; const sample *s; gt_status st; } send_ctx;

static void *send_thread(void *arg) {
    send_ctx *c = arg;
    c->st = link_send(c->l, c->s->type, c->s->buf, c->s->len);
    return NULL;
}

static int read_frame(int fd, struct can_frame *f) {
    for (int i = 0; i < 200; ++i) {
        ssize_t n = recv(fd, f, sizeof *f, MSG_DONTWAIT);
        if (n == (ssize_t)sizeof *f) return 0;
        usleep(5000);
    }
    return -1;
}

static void test_can_gains_are_81_frames_on_the_rigs_ids(void **st) {
    (void)st;
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    char url[64];
    link_error e;
    snprintf(url, sizeof url, "can+fd://%d?rig=9", sv[0]);
    link_t *h = link_open(url, LINK_ROLE_HOST, &e);
    assert_non_null(h);
    static sample g;
    make_sample(FWI_MSG_GAINS, 0, &g);
    assert_int_equal(g.len, 561);
    static uint8_t pkt[FWI_PACKET_MAX], got[FWI_PACKET_MAX];
    int np = fwi_packet_build(FWI_MSG_GAINS, g.buf, g.len, pkt, sizeof pkt);
    assert_int_equal(np, 566);
    send_ctx c = {h, &g, GT_E_STATE};
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, send_thread, &c), 0);
    struct can_frame f;
    assert_int_equal(read_frame(sv[1], &f), 0);
    assert_int_equal(f.can_id, 0x309);
    assert_int_equal(f.can_dlc, 8);
    assert_int_equal(f.data[0] >> 4, 1);                        /* first frame */
    assert_int_equal(((f.data[0] & 0xF) << 8) | f.data[1], 566);
    memcpy(got, f.data + 2, 6);
    size_t have = 6;
    struct can_frame fc;
    memset(&fc, 0, sizeof fc);
    fc.can_id = 0x389;
    fc.can_dlc = 8;
    fc.data[0] = 0x30;  /* CTS, BS 0, STmin 0 */
    memset(fc.data + 3, 0xCC, 5);
    assert_int_equal(send(sv[1], &fc, sizeof fc, 0), (ssize_t)sizeof fc);
    int n_cf = 0;
    while (have < 566) {
        assert_int_equal(read_frame(sv[1], &f), 0);
        assert_int_equal(f.can_id, 0x309);
        assert_int_equal(f.data[0], 0x20 | ((n_cf + 1) & 0xF));  /* sequence 1..15, 0, 1... */
        size_t k = 566 - have < 7 ? 566 - have : 7;
        memcpy(got + have, f.data + 1, k);
        have += k;
        n_cf++;
    }
    pthread_join(t, NULL);
    assert_int_equal(c.st, GT_OK);
    assert_int_equal(n_cf, 80);
    assert_memory_equal(got, pkt, 566);
    link_stats s;
    link_get_stats(h, &s);
    assert_int_equal(s.tx_bytes, 81 * 16);
    assert_int_equal(s.tx_msgs, 1);
    link_close(h);
    close(sv[1]);
}

/* A consecutive frame lost in the middle: the message is dropped (never half applied), counted,
 * and the next message arrives whole. */
static void test_can_lost_frame_drops_only_that_message(void **st) {
    (void)st;
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    char url[64];
    link_error e;
    snprintf(url, sizeof url, "can+fd://%d", sv[1]);
    link_t *r = link_open(url, LINK_ROLE_RIG, &e);
    assert_non_null(r);
    static sample g;
    make_sample(FWI_MSG_GAINS, 1, &g);
    static uint8_t pkt[FWI_PACKET_MAX];
    int np = fwi_packet_build(FWI_MSG_GAINS, g.buf, g.len, pkt, sizeof pkt);
    for (int round = 0; round < 2; ++round) {
        /* Host by hand: FF, wait for the rig's FC, then the CFs (skipping #40 in round 0). */
        struct can_frame f;
        memset(&f, 0, sizeof f);
        f.can_id = 0x300;
        f.can_dlc = 8;
        f.data[0] = (uint8_t)(0x10 | (np >> 8));
        f.data[1] = (uint8_t)np;
        memcpy(f.data + 2, pkt, 6);
        assert_int_equal(send(sv[0], &f, sizeof f, 0), (ssize_t)sizeof f);
        link_msg m;
        assert_int_equal(link_recv(r, &m, 20), 0);
        struct can_frame fc;
        assert_int_equal(read_frame(sv[0], &fc), 0);
        assert_int_equal(fc.can_id, 0x380);
        assert_int_equal(fc.data[0], 0x30);
        size_t off = 6;
        for (int sn = 1; off < (size_t)np; ++sn) {
            memset(f.data, 0xCC, 8);
            f.data[0] = (uint8_t)(0x20 | (sn & 0xF));
            size_t k = (size_t)np - off < 7 ? (size_t)np - off : 7;
            memcpy(f.data + 1, pkt + off, k);
            off += k;
            if (round == 0 && sn == 40) continue;
            assert_int_equal(send(sv[0], &f, sizeof f, 0), (ssize_t)sizeof f);
        }
        if (round == 0) {
            assert_int_equal(link_recv(r, &m, 100), 0);
            link_stats s;
            link_get_stats(r, &s);
            assert_true(s.rx_bad >= 1);
            assert_int_equal(s.rx_msgs, 0);
        } else {
            expect_msg(r, &g, 1000);
        }
    }
    link_close(r);
    close(sv[0]);
}

/* A record that is not a 16-byte can_frame, and frames on other rigs' ids, are not ours:
 * counted or ignored, never delivered; a good single-frame message after them arrives. */
static void test_can_short_records_and_foreign_ids_are_not_delivered(void **st) {
    (void)st;
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    char url[64];
    link_error e;
    snprintf(url, sizeof url, "can+fd://%d?rig=1", sv[0]);
    link_t *h = link_open(url, LINK_ROLE_HOST, &e);
    assert_non_null(h);
    uint8_t junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    assert_int_equal(send(sv[1], junk, sizeof junk, 0), 8);
    /* an ack packet is 46 bytes: multi-frame; a single frame needs <= 7 bytes, so hand-build
     * an SF carrying a 5-byte packet on another rig's id (0x382) and then on ours (0x381) */
    static uint8_t pkt[16];
    uint8_t one = 0x42;
    int np = fwi_packet_build(FWI_MSG_ACK, &one, 1, pkt, sizeof pkt);
    assert_int_equal(np, 6);
    struct can_frame f;
    memset(&f, 0xCC, sizeof f);
    f.can_dlc = 8;
    f.data[0] = (uint8_t)np;
    memcpy(f.data + 1, pkt, (size_t)np);
    f.can_id = 0x382;
    assert_int_equal(send(sv[1], &f, sizeof f, 0), (ssize_t)sizeof f);
    f.can_id = 0x381;
    assert_int_equal(send(sv[1], &f, sizeof f, 0), (ssize_t)sizeof f);
    link_msg m;
    assert_int_equal(link_recv(h, &m, 1000), 1);
    assert_int_equal(m.type, FWI_MSG_ACK);
    assert_int_equal(m.len, 1);
    assert_int_equal(m.payload[0], 0x42);
    assert_int_equal(link_recv(h, &m, 20), 0);
    link_stats s;
    link_get_stats(h, &s);
    assert_int_equal(s.rx_bad, 1);   /* the 8-byte record */
    assert_int_equal(s.rx_msgs, 1);  /* the 0x382 frame was another rig's */
    link_close(h);
    close(sv[1]);
}

static void test_can_peer_gone_is_a_clear_error(void **st) {
    (void)st;
    link_t *h, *r;
    can_pair(&h, &r, "");
    char url[64];
    snprintf(url, sizeof url, "%s", link_url(h));
    link_close(r);
    link_msg m;
    assert_int_equal(link_recv(h, &m, 1000), -1);
    assert_non_null(strstr(link_last_error(h), url));
    assert_non_null(strstr(link_last_error(h), "peer closed"));
    sample s;
    make_sample(FWI_MSG_GAINS, 0, &s);
    assert_int_equal(link_send(h, FWI_MSG_GAINS, s.buf, s.len), GT_E_STATE);
    link_close(h);
}

/* Sending to a CAN peer that has gone is a clear error, never a SIGPIPE that kills the daemon
 * (the link sends with MSG_NOSIGNAL; SIGPIPE is left at its default here to prove it). */
static void test_can_send_to_a_gone_peer_is_a_clear_error_not_a_signal(void **st) {
    (void)st;
    signal(SIGPIPE, SIG_DFL);  /* LCM (earlier tests) may have set it to ignore */
    link_t *h, *r;
    can_pair(&h, &r, "");
    link_close(r);
    sample s;
    make_sample(FWI_MSG_HOST_HEARTBEAT, 0, &s);
    assert_int_equal(link_send(h, FWI_MSG_HOST_HEARTBEAT, s.buf, s.len), GT_E_IO);
    assert_non_null(strstr(link_last_error(h), link_url(h)));
    assert_non_null(strstr(link_last_error(h), "Broken pipe"));
    assert_true(link_failed(h));
    link_close(h);
}

/* can+unix:// between a listening rig and connecting hosts: the rig outlives its host. */
static void test_can_unix_listener_takes_a_new_host_after_the_old_one_left(void **st) {
    (void)st;
    char path[64], url[128], curl[128];
    snprintf(path, sizeof path, "/tmp/gt-link-can-%d.sock", (int)getpid());
    snprintf(url, sizeof url, "can+unix://%s?listen&rig=2", path);
    snprintf(curl, sizeof curl, "can+unix://%s?rig=2&wait_ms=2000", path);
    link_error e;
    link_t *rig = link_open(url, LINK_ROLE_RIG, &e);
    if (!rig) fail_msg("%s", e.text);
    int fd0 = link_fd(rig);
    for (int round = 0; round < 2; ++round) {
        link_t *host = link_open(curl, LINK_ROLE_HOST, &e);
        if (!host) fail_msg("%s", e.text);
        roundtrip_all(host, rig, round);
        link_close(host);
        link_msg m;
        if (round == 0) {
            /* the rig's send sees the host gone before its receive does: the message is lost,
             * the rig waits for the next host */
            sample s;
            make_sample(FWI_MSG_RIG_STATUS, 0, &s);
            link_stats before, after;
            link_get_stats(rig, &before);
            for (int k = 0; k < 3; ++k)
                assert_int_equal(link_send(rig, FWI_MSG_RIG_STATUS, s.buf, s.len), GT_OK);
            link_get_stats(rig, &after);
            assert_false(link_failed(rig));
            assert_true(after.tx_dropped > before.tx_dropped);
        }
        if (round == 0) {
            /* the rig's send sees the host gone before its receive does: the message is lost,
             * the rig waits for the next host */
            sample s;
            make_sample(FWI_MSG_RIG_STATUS, 0, &s);
            link_stats before, after;
            link_get_stats(rig, &before);
            for (int k = 0; k < 3; ++k)
                assert_int_equal(link_send(rig, FWI_MSG_RIG_STATUS, s.buf, s.len), GT_OK);
            link_get_stats(rig, &after);
            assert_false(link_failed(rig));
            assert_true(after.tx_dropped > before.tx_dropped);
        }
        assert_int_equal(link_recv(rig, &m, 50), 0);
        assert_int_equal(link_fd(rig), fd0);  /* stable for the caller's poll set */
    }
    link_close(rig);
    assert_int_equal(access(path, F_OK), -1);
}

static void test_can_probes_af_can_and_names_the_missing_family(void **st) {
    (void)st;
    link_error e;
    link_t *l = link_open("can://vcan0", LINK_ROLE_HOST, &e);
    int s = socket(AF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0) {
        assert_null(l);
        assert_non_null(strstr(e.text, "can://vcan0: socket(AF_CAN)"));
        /* Checked: the refusal names the URL and the family. Not exercised: a real bus. */
        print_message("# AF_CAN absent on this kernel: real SocketCAN/vcan not exercised (%s)\n", e.text);
        return;
    }
    close(s);
    if (!l) {
        assert_non_null(strstr(e.text, "interface vcan0"));
        print_message("# AF_CAN present but no vcan0 (modprobe vcan; ip link add vcan0 type vcan): %s\n", e.text);
        return;
    }
    /* A real vcan: two sockets on one bus, host and rig. */
    link_t *r = link_open("can://vcan0", LINK_ROLE_RIG, &e);
    assert_non_null(r);
    roundtrip_all(l, r, 9);
    link_close(l);
    link_close(r);
}

/* More messages arrive than the receive queue holds before anyone reads: none is lost, the
 * link reads on as the queue drains (serial keeps undecoded bytes, loop leaves records in the
 * socket). */
static void burst_then_drain(link_t *h, link_t *r, int n_msgs) {
    sample s[64];
    for (int i = 0; i < n_msgs; ++i) {
        make_sample(FWI_MSG_RIG_STATUS, i, &s[i]);
        assert_int_equal(link_send(r, FWI_MSG_RIG_STATUS, s[i].buf, s[i].len), GT_OK);
    }
    usleep(50000);
    for (int i = 0; i < n_msgs; ++i) expect_msg(h, &s[i], 1000);
    link_msg m;
    assert_int_equal(link_recv(h, &m, 20), 0);
    link_stats st;
    link_get_stats(h, &st);
    assert_int_equal(st.rx_overflow, 0);
    assert_int_equal(st.rx_msgs, n_msgs);
}

static void test_a_burst_larger_than_the_queue_loses_nothing(void **st) {
    (void)st;
    link_error e;
    link_t *h = link_open("loop://burst", LINK_ROLE_HOST, &e), *r = link_open("loop://burst", LINK_ROLE_RIG, &e);
    burst_then_drain(h, r, 3 * LINK_QUEUE_DEPTH);
    link_close(h);
    link_close(r);
    char path[64], url[128];
    snprintf(path, sizeof path, "/tmp/gt-link-burst-%d.tty", (int)getpid());
    snprintf(url, sizeof url, "pty://%s", path);
    r = link_open(url, LINK_ROLE_RIG, &e);
    snprintf(url, sizeof url, "serial://%s", path);
    h = link_open(url, LINK_ROLE_HOST, &e);
    assert_non_null(h);
    burst_then_drain(h, r, 3 * LINK_QUEUE_DEPTH);
    link_close(h);
    link_close(r);
}

/* After open, send and receive allocate nothing (loop, serial/pty and CAN links). */
static void count_allocs_over(link_t *h, link_t *r, long *allocs) {
    static sample s;
    make_sample(FWI_MSG_GAINS, 0, &s);
    static link_msg m;
    long before = n_allocs;
    for (int i = 0; i < 50; ++i) {
        /* 2 bytes: a single CAN frame, so no flow control needs a second thread */
        assert_int_equal(link_send(r, FWI_MSG_RIG_STATE, s.buf, 2), GT_OK);
        assert_int_equal(link_recv(h, &m, 1000), 1);
    }
    *allocs = n_allocs - before;
}

static void test_send_and_receive_never_allocate(void **st) {
    (void)st;
    link_error e;
    long n;
    link_t *h = link_open("loop://alloc", LINK_ROLE_HOST, &e), *r = link_open("loop://alloc", LINK_ROLE_RIG, &e);
    count_allocs_over(h, r, &n);
    assert_int_equal(n, 0);
    link_close(h);
    link_close(r);
    can_pair(&h, &r, "");
    count_allocs_over(h, r, &n);
    assert_int_equal(n, 0);
    link_close(h);
    link_close(r);
    char path[64], url[128];
    snprintf(path, sizeof path, "/tmp/gt-link-alloc-%d.tty", (int)getpid());
    snprintf(url, sizeof url, "pty://%s", path);
    r = link_open(url, LINK_ROLE_RIG, &e);
    snprintf(url, sizeof url, "serial://%s", path);
    h = link_open(url, LINK_ROLE_HOST, &e);
    assert_non_null(h);
    count_allocs_over(h, r, &n);
    assert_int_equal(n, 0);
    link_close(h);
    link_close(r);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_serial_over_a_pty_pair_carries_every_type),
        cmocka_unit_test(test_serial_reassembles_frames_from_partial_reads_and_skips_a_corrupt_one),
        cmocka_unit_test(test_pty_once_reports_eio_when_the_peer_closes),
        cmocka_unit_test(test_pty_device_survives_a_host_reconnect),
        cmocka_unit_test(test_can_probes_af_can_and_names_the_missing_family),
        cmocka_unit_test(test_can_socketpair_carries_every_type_with_isotp),
        cmocka_unit_test(test_can_gains_are_81_frames_on_the_rigs_ids),
        cmocka_unit_test(test_can_lost_frame_drops_only_that_message),
        cmocka_unit_test(test_can_short_records_and_foreign_ids_are_not_delivered),
        cmocka_unit_test(test_can_peer_gone_is_a_clear_error),
        cmocka_unit_test(test_can_send_to_a_gone_peer_is_a_clear_error_not_a_signal),
        cmocka_unit_test(test_can_unix_listener_takes_a_new_host_after_the_old_one_left),
        cmocka_unit_test(test_a_burst_larger_than_the_queue_loses_nothing),
        cmocka_unit_test(test_send_and_receive_never_allocate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
