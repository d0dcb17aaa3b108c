/* Sample messages and a rig peer for the link tests (tests/link_test.c, link_wire_test.c):
 * make_sample builds one message of every type with every field non-trivial; roundtrip_all
 * sends the host->rig types from this thread and answers with the rig->host types from a rig
 * thread, checking every message byte for byte. Include once per test executable, after
 * cmocka.h. */
#ifndef GT_TESTS_LINK_SAMPLES_H
#define GT_TESTS_LINK_SAMPLES_H
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "fwi_proto.h"
#include "link/link.h"

/* ---- sample messages: every type, every field non-trivial ---- */
typedef struct sample {
    int type;
    size_t len;
    uint8_t buf[FWI_PAYLOAD_MAX];
} sample;

static void make_sample(int type, int salt, sample *s) {
    union {
        gtmsg_gains_t g; gtmsg_ack_t a; gtmsg_report_t r; gtmsg_rig_state_t st;
        gtmsg_rig_status_t ss; gtmsg_host_heartbeat_t hb; gtmsg_tuner_status_t ts;
    } m;
    memset(&m, 0, sizeof m);
    switch (type) {
    case FWI_MSG_GAINS:
        m.g.rig_id = 3; m.g.seq = 1000 + salt; m.g.episode_id = 7; m.g.n_x = 12; m.g.n_u = 4;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 12; ++j) m.g.K[i][j] = (i * 12 + j + 0.25) * (salt + 1) * 1e-3;
        for (int j = 0; j < 12; ++j) m.g.x0[j] = -0.1 * j;
        m.g.horizon = 2500; m.g.auth = 1;
        for (int j = 0; j < 32; ++j) m.g.tag[j] = (uint8_t)(j * 7 + salt); /* 0x00 and 0x0A inside */
        break;
    case FWI_MSG_ACK: m.a.rig_id = 3; m.a.seq = 1000 + salt; m.a.episode_id = 7; m.a.accepted = 1; m.a.tick = 10; break;
    case FWI_MSG_REPORT:
        m.r.rig_id = 3; m.r.seq = 1000 + salt; m.r.episode_id = 7; m.r.cost = 12.5 + salt;
        m.r.steps = 2500; m.r.n_x = 4; m.r.x_final[1] = 1e-3; m.r.tick_end = 99; break;
    case FWI_MSG_RIG_STATE:
        m.st.rig_id = 3; m.st.tick = 42 + salt; m.st.n_x = 4; m.st.n_u = 1;
        m.st.x[0] = 0.785; m.st.u[0] = -2.5; break;
    case FWI_MSG_RIG_STATUS: m.ss.rig_id = 3; m.ss.seq = 5 + salt; m.ss.mode = 2; m.ss.heartbeat_age_us = -1; break;
    case FWI_MSG_HOST_HEARTBEAT: m.hb.rig_id = -1; m.hb.seq = 77 + salt; m.hb.host_time_us = 123456789; break;
    case FWI_MSG_TUNER_STATUS:
        m.ts.rig_id = 3; m.ts.iteration = 4 + salt; m.ts.dim = 64;
        for (int j = 0; j < 64; ++j) { m.ts.box_lo[j] = -j; m.ts.box_hi[j] = j; }
        break;
    }
    s->type = type;
    int n = fwi_msg_encode(type, &m, s->buf, sizeof s->buf);
    assert_true(n > 0);
    s->len = (size_t)n;
}

static void expect_msg(link_t *l, const sample *s, int timeout_ms) {
    static link_msg m;  /* 4 KiB: keep it off small thread stacks */
    int r = link_recv(l, &m, timeout_ms);
    if (r != 1) fail_msg("recv %s: got %d (%s)", fwi_type_name(s->type), r, link_last_error(l));
    assert_int_equal(m.type, s->type);
    assert_int_equal(m.len, s->len);
    assert_memory_equal(m.payload, s->buf, s->len);
}

/* ---- a rig peer on its own thread: receives the host->rig types, answers with rig->host ---- */
static const int to_rig[] = {FWI_MSG_GAINS, FWI_MSG_HOST_HEARTBEAT};
static const int to_host[] = {FWI_MSG_ACK, FWI_MSG_REPORT, FWI_MSG_RIG_STATE, FWI_MSG_RIG_STATUS};

typedef struct rig_peer {
    link_t *l;
    int salt;
    int ok;               /* 1 when every expected message arrived byte-exact */
    char why[LINK_ERROR_MAX + 64];
    link_msg m;
} rig_peer;

static void *rig_thread(void *arg) {
    rig_peer *p = arg;
    for (size_t i = 0; i < 2; ++i) {
        sample s;
        make_sample(to_rig[i], p->salt, &s);
        int r = link_recv(p->l, &p->m, 5000);
        if (r != 1 || p->m.type != s.type || p->m.len != s.len ||
            memcmp(p->m.payload, s.buf, s.len)) {
            snprintf(p->why, sizeof p->why, "rig: message %zu: r=%d type=%d (%s)", i, r,
                     r == 1 ? p->m.type : -1, link_last_error(p->l));
            return NULL;
        }
    }
    for (size_t i = 0; i < 4; ++i) {
        sample s;
        make_sample(to_host[i], p->salt, &s);
        if (link_send(p->l, s.type, s.buf, s.len) != GT_OK) {
            snprintf(p->why, sizeof p->why, "rig send: %s", link_last_error(p->l));
            return NULL;
        }
    }
    p->ok = 1;
    return NULL;
}

/* Host on this thread, rig on another: all six protocol types cross, byte-exact. */
static void roundtrip_all(link_t *host, link_t *rig, int salt) {
    static rig_peer p;
    memset(&p, 0, sizeof p);
    p.l = rig;
    p.salt = salt;
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, rig_thread, &p), 0);
    for (size_t i = 0; i < 2; ++i) {
        sample s;
        make_sample(to_rig[i], salt, &s);
        if (link_send(host, s.type, s.buf, s.len) != GT_OK)
            fail_msg("host send: %s", link_last_error(host));
    }
    for (size_t i = 0; i < 4; ++i) {
        sample s;
        make_sample(to_host[i], salt, &s);
        expect_msg(host, &s, 5000);
    }
    pthread_join(t, NULL);
    if (!p.ok) fail_msg("%s", p.why);
}
#endif
