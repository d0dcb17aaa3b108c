/* Links with real parts, above the wire: URLs and settings, in-process loop pairs, LCM udpm on
 * loopback (every type between two instances, the publish role, channel names at the LCM edge)
 * and republishing a serial link's traffic on LCM. The byte and frame transports (serial, pty,
 * CAN) are tests/link_wire_test.c. */
#define _DEFAULT_SOURCE
#define _XOPEN_SOURCE 700
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <lcm/lcm.h>
#include <valgrind/valgrind.h>

#include "fwi_proto.h"
#include "link/link.h"
#include "link/link_internal.h"
#include "link_samples.h"

/* LCM 1.3.1 allocates a glib mutex in lcm_handle that lcm_destroy never frees ("definitely
 * lost" under memcheck): not ours, so under memcheck the LCM tests step aside and the rest of
 * the links run clean. */
#define SKIP_LCM_UNDER_MEMCHECK()                                                       \
    do {                                                                                \
        if (RUNNING_ON_VALGRIND) {                                                      \
            print_message("# LCM part not run under valgrind (LCM 1.3.1 leaks a glib mutex)\n"); \
            return;                                                                     \
        }                                                                               \
    } while (0)

/* The project's multicast group on loopback, on a port of this test's own so that other test
 * processes on 7667 (a simulated rig, a daemon) neither hear us nor disturb us. */
static char UDPM[64];
static void set_udpm(void) {
    snprintf(UDPM, sizeof UDPM, "udpm://239.255.76.67:%d?ttl=0", 20000 + (int)(getpid() % 20000));
}

/* ---- URLs and errors ---- */
static void test_bad_urls_are_refused_with_the_url_and_the_cause(void **st) {
    (void)st;
    link_error e;
    assert_null(link_open("tcp://x", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "tcp://x"));
    assert_non_null(strstr(e.text, "unknown scheme"));
    assert_non_null(strstr(e.text, "can+fd, can+unix, loop"));  /* the provider table's schemes */
    assert_null(link_open("/dev/ttyACM0", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "not a link URL"));
    assert_null(link_open("serial:///dev/null?baud=115201", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "baud '115201'"));
    assert_null(link_open("serial:///nonexistent/tty?baud=9600", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "serial:///nonexistent/tty?baud=9600: open /nonexistent/tty: No such file"));
    assert_null(link_open("serial:///dev/null", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "not a terminal"));
    assert_null(link_open("serial:///dev/null?speed=9600", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "unknown option 'speed'"));
    assert_null(link_open("can+fd://notanumber", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "not a descriptor"));
    assert_null(link_open("can+fd://0?rig=128", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "rig '128'"));
    assert_null(link_open("can+unix:///tmp/gt-link-test-none.sock?wait_ms=50", LINK_ROLE_HOST, &e));
    assert_non_null(strstr(e.text, "waited 50 ms"));
    link_settings s;
    link_settings_default(&s);
    s.role = (link_role)7;
    assert_int_equal(link_settings_validate(&s, &e), GT_E_INVALID_ARG);
    assert_null(link_open_with("loop://x", &s, &e));
    assert_non_null(strstr(e.text, "role 7"));
}

/* ---- loop ---- */
static void test_loop_carries_every_type_and_a_third_open_fails(void **st) {
    (void)st;
    link_error e;
    link_t *h = link_open("loop://a", LINK_ROLE_HOST, &e);
    link_t *r = link_open("loop://a", LINK_ROLE_RIG, &e);
    assert_non_null(h);
    assert_non_null(r);
    assert_null(link_open("loop://a", LINK_ROLE_RIG, &e));
    assert_non_null(strstr(e.text, "already open"));
    roundtrip_all(h, r, 1);
    link_msg m;
    assert_int_equal(link_recv(h, &m, 0), 0);  /* nothing else queued */
    link_close(r);
    assert_int_equal(link_recv(h, &m, 1000), -1);
    assert_non_null(strstr(link_last_error(h), "loop://a: peer closed"));
    link_close(h);
    /* The name is free again once both ends closed. */
    h = link_open("loop://a", LINK_ROLE_HOST, &e);
    assert_non_null(h);
    link_close(h);
}

static void test_roles_drop_types_flowing_the_other_way(void **st) {
    (void)st;
    link_error e;
    link_t *h = link_open("loop://roles", LINK_ROLE_HOST, &e);
    link_t *r = link_open("loop://roles", LINK_ROLE_RIG, &e);
    sample g;
    make_sample(FWI_MSG_GAINS, 0, &g);
    /* A rig never sees a report, a host never sees gains. */
    assert_int_equal(link_send(h, FWI_MSG_REPORT, g.buf, 10), GT_OK);
    assert_int_equal(link_send(r, FWI_MSG_GAINS, g.buf, g.len), GT_OK);
    assert_int_equal(link_send(h, FWI_MSG_GAINS, g.buf, g.len), GT_OK);
    link_msg m;
    assert_int_equal(link_recv(r, &m, 1000), 1);
    assert_int_equal(m.type, FWI_MSG_GAINS);
    assert_int_equal(link_recv(r, &m, 50), 0);
    assert_int_equal(link_recv(h, &m, 50), 0);
    link_stats s;
    link_get_stats(r, &s);
    assert_int_equal(s.rx_ignored, 1);
    link_get_stats(h, &s);
    assert_int_equal(s.rx_ignored, 1);
    link_close(h);
    link_close(r);
}

static void test_oversize_payload_is_refused_before_any_io(void **st) {
    (void)st;
    link_error e;
    link_t *h = link_open("loop://big", LINK_ROLE_HOST, &e);
    static uint8_t big[LINK_PAYLOAD_MAX + 1];
    assert_int_equal(link_send(h, FWI_MSG_GAINS, big, sizeof big), GT_E_CAPACITY);
    assert_non_null(strstr(link_last_error(h), "exceed LINK_PAYLOAD_MAX"));
    assert_int_equal(link_send(h, 0, big, 1), GT_E_INVALID_ARG);
    assert_int_equal(link_send(h, FWI_MSG_TYPE_MAX + 1, big, 1), GT_E_INVALID_ARG);
    assert_non_null(strstr(link_last_error(h), "is not a message type"));
    link_stats s;
    link_get_stats(h, &s);
    assert_int_equal(s.tx_msgs, 0);
    link_close(h);
}

/* ---- LCM on loopback (real multicast) ---- */
static void test_lcm_udpm_carries_every_type_between_two_lcm_instances(void **st) {
    (void)st;
    SKIP_LCM_UNDER_MEMCHECK();
    link_error e;
    char p[LINK_URL_MAX], url[128];
    assert_true(link_lcm_provider("lcm://", p, sizeof p));
    assert_string_equal(p, "udpm://239.255.76.67:7667?ttl=0");  /* the documented default */
    assert_true(link_lcm_provider("lcm://memq", p, sizeof p));
    assert_string_equal(p, "memq://");
    snprintf(url, sizeof url, "lcm://%s", UDPM);
    link_t *h = link_open(url, LINK_ROLE_HOST, &e);
    if (!h) fail_msg("%s", e.text);
    link_t *r = link_open(UDPM, LINK_ROLE_RIG, &e);  /* a bare udpm:// URL works too */
    if (!r) fail_msg("%s", e.text);
    roundtrip_all(h, r, 2);
    /* Every udpm instance hears its own publications too: the roles dropped them. */
    link_msg m;
    assert_int_equal(link_recv(h, &m, 100), 0);
    assert_int_equal(link_recv(r, &m, 100), 0);
    link_stats s;
    link_get_stats(h, &s);
    assert_true(s.rx_ignored >= 2);  /* its own GT_GAINS and GT_HOST_HEARTBEAT */
    link_close(h);
    link_close(r);
}

/* A rig polls once per tick with timeout 0. Its own rig-state stream echoes back to it on udpm
 * (ignored by its role); one poll must still reach a gains message queued behind 40 of them,
 * or a 250 Hz rig falls behind by a message a tick and acks arrive seconds late. */
static void test_lcm_one_zero_timeout_poll_drains_ignored_traffic_to_the_next_message(void **st) {
    (void)st;
    SKIP_LCM_UNDER_MEMCHECK();
    link_error e;
    link_t *r = link_open(UDPM, LINK_ROLE_RIG, &e);
    if (!r) fail_msg("%s", e.text);
    link_t *h = link_open(UDPM, LINK_ROLE_HOST, &e);
    if (!h) fail_msg("%s", e.text);
    sample state, gains;
    make_sample(FWI_MSG_RIG_STATE, 0, &state);
    make_sample(FWI_MSG_GAINS, 0, &gains);
    for (int i = 0; i < 40; ++i)
        assert_int_equal(link_send(r, FWI_MSG_RIG_STATE, state.buf, state.len), GT_OK);
    assert_int_equal(link_send(h, FWI_MSG_GAINS, gains.buf, gains.len), GT_OK);
    usleep(50 * 1000); /* every datagram is in the rig's socket buffer */
    link_msg m;
    assert_int_equal(link_recv(r, &m, 0), 1);
    assert_int_equal(m.type, FWI_MSG_GAINS);
    assert_int_equal(m.len, gains.len);
    assert_memory_equal(m.payload, gains.buf, gains.len);
    link_close(h);
    link_close(r);
}

/* An LCM message larger than a link payload is counted as oversize (the rig passes rx_oversize
 * on to its n_oversize), not dropped uncounted. */
static void test_lcm_message_larger_than_a_payload_counts_as_oversize(void **st) {
    (void)st;
    SKIP_LCM_UNDER_MEMCHECK();
    link_error e;
    link_t *r = link_open(UDPM, LINK_ROLE_RIG, &e);
    if (!r) fail_msg("%s", e.text);
    lcm_t *pub = lcm_create(UDPM);
    assert_non_null(pub);
    static uint8_t big[LINK_PAYLOAD_MAX + 1];
    assert_int_equal(lcm_publish(pub, "GT_GAINS", big, sizeof big), 0);
    usleep(50 * 1000);
    link_msg m;
    assert_int_equal(link_recv(r, &m, 100), 0);
    link_stats s;
    link_get_stats(r, &s);
    assert_int_equal(s.rx_oversize, 1);
    assert_int_equal(s.rx_bad, 1);
    assert_int_equal(s.rx_msgs, 0);
    lcm_destroy(pub);
    link_close(r);
}

static void test_lcm_memq_monitor_hears_tuner_status(void **st) {
    (void)st;
    SKIP_LCM_UNDER_MEMCHECK();
    link_error e;
    link_t *mon = link_open("lcm://memq", LINK_ROLE_MONITOR, &e);
    assert_non_null(mon);
    sample s;
    make_sample(FWI_MSG_TUNER_STATUS, 0, &s);
    assert_int_equal(link_send(mon, FWI_MSG_TUNER_STATUS, s.buf, s.len), GT_OK);
    expect_msg(mon, &s, 1000);
    link_close(mon);
}
/* ---- the publish role, and channel names only at the LCM edge ---- */
typedef struct spied { int n; char ch[8][LINK_CHANNEL_MAX]; } spied;

static void on_spied(const lcm_recv_buf_t *rb, const char *ch, void *u) {
    (void)rb;
    spied *s = u;
    if (s->n < 8 && strcmp(ch, "LCM_SELF_TEST")) snprintf(s->ch[s->n++], LINK_CHANNEL_MAX, "%s", ch);
}

/* The daemon's status link: the tuner status goes out under the configured channel name; a
 * monitor with the same name hears it as its type, one with the default names as a foreign
 * channel; the publish link itself receives nothing and is not failed by being asked. */
static void test_publish_link_sends_under_the_configured_channel_and_receives_nothing(void **st) {
    (void)st;
    SKIP_LCM_UNDER_MEMCHECK();
    static const char *name = "GT_TUNER_STATUS_rig7";
    link_error e;
    link_settings ps, ms;
    link_settings_default(&ps);
    ps.role = LINK_ROLE_PUBLISH;
    ps.lcm_channel[FWI_MSG_TUNER_STATUS] = name;
    ms = ps;
    ms.role = LINK_ROLE_MONITOR;
    link_t *pub = link_open_with(UDPM, &ps, &e);
    if (!pub) fail_msg("%s", e.text);
    link_t *mon = link_open_with(UDPM, &ms, &e);
    if (!mon) fail_msg("%s", e.text);
    link_t *plain = link_open(UDPM, LINK_ROLE_MONITOR, &e);
    if (!plain) fail_msg("%s", e.text);
    lcm_t *spy = lcm_create(UDPM);
    assert_non_null(spy);
    static spied sp;
    memset(&sp, 0, sizeof sp);
    lcm_subscribe(spy, ".*", on_spied, &sp);
    assert_int_equal(link_fd(pub), -1);
    sample ts;
    make_sample(FWI_MSG_TUNER_STATUS, 0, &ts);
    assert_int_equal(link_send(pub, FWI_MSG_TUNER_STATUS, ts.buf, ts.len), GT_OK);
    expect_msg(mon, &ts, 1000);
    link_msg m;
    assert_int_equal(link_recv(plain, &m, 200), 0);
    link_stats s;
    link_get_stats(plain, &s);
    assert_true(s.rx_foreign >= 1);
    assert_int_equal(s.rx_msgs, 0);
    for (int i = 0; i < 50 && sp.n < 1; ++i) lcm_handle_timeout(spy, 20);
    assert_int_equal(sp.n, 1);
    assert_string_equal(sp.ch[0], name);
    assert_int_equal(link_recv(pub, &m, 0), -1);
    assert_non_null(strstr(link_last_error(pub), "a publish link receives nothing"));
    assert_false(link_failed(pub));
    link_get_stats(pub, &s);
    assert_int_equal(s.tx_msgs, 1);
    lcm_destroy(spy);
    link_close(plain);
    link_close(mon);
    link_close(pub);
}

static void test_publish_role_needs_an_lcm_url_and_leaves_nothing_open(void **st) {
    (void)st;
    link_error e;
    assert_null(link_open("loop://pub", LINK_ROLE_PUBLISH, &e));
    assert_non_null(strstr(e.text, "loop://pub: the publish role needs an LCM URL"));
    link_t *h = link_open("loop://pub", LINK_ROLE_HOST, &e);  /* the host end is free again */
    assert_non_null(h);
    link_close(h);
}

static void test_lcm_channel_names_are_checked_before_opening(void **st) {
    (void)st;
    link_error e;
    link_settings s;
    link_settings_default(&s);
    s.lcm_channel[0] = "X";
    assert_int_equal(link_settings_validate(&s, &e), GT_E_INVALID_ARG);
    assert_non_null(strstr(e.text, "lcm_channel[0] 'X': not a message type"));
    s.lcm_channel[0] = NULL;
    s.lcm_channel[FWI_MSG_GAINS] = "";
    assert_null(link_open_with("lcm://memq", &s, &e));
    assert_non_null(strstr(e.text, "empty or too long"));
    static char long_name[LINK_CHANNEL_MAX + 1];
    memset(long_name, 'c', LINK_CHANNEL_MAX);
    s.lcm_channel[FWI_MSG_GAINS] = long_name;
    assert_int_equal(link_settings_validate(&s, &e), GT_E_INVALID_ARG);
}

/* Message-level transports have no raw access; asking says so without failing the link. */
static void test_loop_and_lcm_have_no_raw_access(void **st) {
    (void)st;
    link_error e;
    link_t *h = link_open("loop://raw", LINK_ROLE_HOST, &e);
    assert_non_null(h);
    assert_int_equal(link_raw_unit_of(h), LINK_RAW_NONE);
    assert_string_equal(link_kind(h), "loop");
    uint8_t b[16] = {0};
    assert_int_equal(link_raw_read(h, b, sizeof b, 0), -1);
    assert_non_null(strstr(link_last_error(h), "loop links have no raw access"));
    assert_int_equal(link_raw_write(h, b, sizeof b), GT_E_INVALID_ARG);
    assert_false(link_failed(h));
    link_close(h);
}
/* A serial link republishes both directions on real LCM, byte-exact, under the prefix. */
typedef struct heard { int n; char ch[4][LINK_CHANNEL_MAX]; size_t len[4]; uint8_t data[4][FWI_PAYLOAD_MAX]; } heard;

static void on_heard(const lcm_recv_buf_t *rb, const char *ch, void *u) {
    heard *h = u;
    if (h->n >= 4 || strncmp(ch, "rig3/", 5)) return;
    snprintf(h->ch[h->n], LINK_CHANNEL_MAX, "%s", ch);
    h->len[h->n] = rb->data_size;
    memcpy(h->data[h->n], rb->data, rb->data_size);
    h->n++;
}

static void test_serial_traffic_is_republished_on_lcm_and_tuner_status_stays_off_the_wire(void **st) {
    (void)st;
    SKIP_LCM_UNDER_MEMCHECK();
    lcm_t *spy = lcm_create(UDPM);
    assert_non_null(spy);
    static heard hd;
    memset(&hd, 0, sizeof hd);
    lcm_subscribe(spy, ".*", on_heard, &hd);
    char path[64], url[128], surl[128];
    snprintf(path, sizeof path, "/tmp/gt-link-rep-%d.tty", (int)getpid());
    snprintf(url, sizeof url, "pty://%s", path);
    snprintf(surl, sizeof surl, "serial://%s", path);
    link_error e;
    link_t *rig = link_open(url, LINK_ROLE_RIG, &e);
    link_settings set;
    link_settings_default(&set);
    set.republish_url = UDPM;
    set.republish_prefix = "rig3/";
    link_t *host = link_open_with(surl, &set, &e);
    if (!host) fail_msg("%s", e.text);
    sample g, a;
    make_sample(FWI_MSG_GAINS, 0, &g);
    make_sample(FWI_MSG_ACK, 0, &a);
    assert_int_equal(link_send(host, FWI_MSG_GAINS, g.buf, g.len), GT_OK);
    expect_msg(rig, &g, 1000);
    assert_int_equal(link_send(rig, FWI_MSG_ACK, a.buf, a.len), GT_OK);
    expect_msg(host, &a, 1000);
    for (int i = 0; i < 50 && hd.n < 2; ++i) lcm_handle_timeout(spy, 20);
    assert_int_equal(hd.n, 2);
    assert_string_equal(hd.ch[0], "rig3/GT_GAINS");
    assert_int_equal(hd.len[0], g.len);
    assert_memory_equal(hd.data[0], g.buf, g.len);
    assert_string_equal(hd.ch[1], "rig3/GT_ACK");
    assert_memory_equal(hd.data[1], a.buf, a.len);
    link_stats s;
    link_get_stats(host, &s);
    assert_int_equal(s.republished, 2);
    /* Tuner status is for monitors: republished, never on the serial wire. */
    uint64_t wire = s.tx_bytes;
    sample ts;
    make_sample(FWI_MSG_TUNER_STATUS, 0, &ts);
    assert_int_equal(link_send(host, FWI_MSG_TUNER_STATUS, ts.buf, ts.len), GT_OK);
    for (int i = 0; i < 50 && hd.n < 3; ++i) lcm_handle_timeout(spy, 20);
    assert_int_equal(hd.n, 3);
    assert_string_equal(hd.ch[2], "rig3/GT_TUNER_STATUS");
    assert_memory_equal(hd.data[2], ts.buf, ts.len);
    link_get_stats(host, &s);
    assert_int_equal(s.tx_bytes, wire);
    link_msg m;
    link_t *mon = rig;  /* the rig end sees nothing arrive */
    assert_int_equal(link_recv(mon, &m, 100), 0);
    link_get_stats(rig, &s);
    assert_int_equal(s.rx_ignored + s.rx_bad, 0);
    link_close(host);
    link_close(rig);
    lcm_destroy(spy);
}

int main(void) {
    set_udpm();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_urls_are_refused_with_the_url_and_the_cause),
        cmocka_unit_test(test_loop_carries_every_type_and_a_third_open_fails),
        cmocka_unit_test(test_roles_drop_types_flowing_the_other_way),
        cmocka_unit_test(test_oversize_payload_is_refused_before_any_io),
        cmocka_unit_test(test_lcm_udpm_carries_every_type_between_two_lcm_instances),
        cmocka_unit_test(test_lcm_one_zero_timeout_poll_drains_ignored_traffic_to_the_next_message),
        cmocka_unit_test(test_lcm_message_larger_than_a_payload_counts_as_oversize),
        cmocka_unit_test(test_lcm_memq_monitor_hears_tuner_status),
        cmocka_unit_test(test_publish_link_sends_under_the_configured_channel_and_receives_nothing),
        cmocka_unit_test(test_publish_role_needs_an_lcm_url_and_leaves_nothing_open),
        cmocka_unit_test(test_lcm_channel_names_are_checked_before_opening),
        cmocka_unit_test(test_loop_and_lcm_have_no_raw_access),
        cmocka_unit_test(test_serial_traffic_is_republished_on_lcm_and_tuner_status_stays_off_the_wire),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
