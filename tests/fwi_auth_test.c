/* fwi_auth: the MAC'd byte string, the session handshake between fwi_auth_host and a rig's
 * fwi_ctrl, and the probe: forged, bit-flipped and replayed gains, heartbeats, acks, reports and
 * statuses are never taken, and each is counted under its cause. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_auth.h"
#include "fwi_ctrl.h"

static const uint8_t KEY[] = "gaintune rig 7 pre-shared key";
#define KEYLEN (sizeof KEY - 1)
static const uint8_t SEED_A[FWI_NONCE_LEN] = {0xA1, 2, 3};
static const uint8_t SEED_B[FWI_NONCE_LEN] = {0xB2, 2, 3};
static const uint8_t NH1[FWI_NONCE_LEN] = {0x11, 0x11};
static const uint8_t NH2[FWI_NONCE_LEN] = {0x22, 0x22};
static const uint8_t NH3[FWI_NONCE_LEN] = {0x33, 0x33};

/* Raw messages as they crossed the wire (type byte + encoded payload). */
#define WIRE_MAX 512
typedef struct wire {
    int dropped;               /* messages beyond WIRE_MAX (bulk probes), counted only */
    uint8_t type[WIRE_MAX];
    uint8_t buf[WIRE_MAX][FWI_RIG_PAYLOAD_MAX];
    size_t len[WIRE_MAX];
    int n;
} wire;
static wire to_host, to_rig;

static void wire_put(wire *w, uint8_t type, const uint8_t *p, size_t len)
{
    assert_true(len <= FWI_RIG_PAYLOAD_MAX);
    if (w->n >= WIRE_MAX) {
        w->dropped++;
        return;
    }
    w->type[w->n] = type;
    memcpy(w->buf[w->n], p, len);
    w->len[w->n++] = len;
}

static int rig_send(void *user, uint8_t type, const uint8_t *p, size_t len)
{
    (void)user;
    wire_put(&to_host, type, p, len);
    return 0;
}

static int rig_reset(void *user, const double *x0, int n_x)
{
    (void)user; (void)x0; (void)n_x;
    return 0;
}

static void rig_start(fwi_ctrl *c, const uint8_t *seed)
{
    fwi_ctrl_config cfg;
    fwi_ctrl_config_default(&cfg);
    cfg.rig_id = 7; cfg.n_x = 2; cfg.n_u = 1;
    cfg.heartbeat_timeout_us = 100000;
    cfg.status_period_us = 0;
    cfg.state_decimation = 0;
    cfg.auth_required = 1;
    memcpy(cfg.key, KEY, KEYLEN);
    cfg.key_len = KEYLEN;
    memcpy(cfg.nonce_seed, seed, FWI_NONCE_LEN);
    fwi_ctrl_io io = {rig_send, rig_reset, NULL};
    assert_int_equal(fwi_ctrl_init(c, &cfg, &io, 0), FWI_OK);
}

/* Host → rig: encode, sign with the host's session (unless sign == 0), record, deliver. */
static int host_send(fwi_ctrl *c, fwi_auth_host *h, uint8_t type, const void *msg, int sign,
                     uint64_t now)
{
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, msg, buf, sizeof buf);
    assert_true(n > 0);
    if (sign) assert_int_equal(fwi_auth_host_seal(h, type, buf, (size_t)n), FWI_OK);
    wire_put(&to_rig, type, buf, (size_t)n);
    return fwi_ctrl_on_message(c, type, buf, (size_t)n, now);
}

static int deliver_raw(fwi_ctrl *c, uint8_t type, const uint8_t *p, size_t len, uint64_t now)
{
    return fwi_ctrl_on_message(c, type, p, len, now);
}

static int heartbeat(fwi_ctrl *c, fwi_auth_host *h, int64_t seq, uint64_t now)
{
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = 7; hb.seq = seq; hb.host_time_us = (int64_t)now;
    return host_send(c, h, FWI_MSG_HOST_HEARTBEAT, &hb, 1, now);
}

static void gains(gtmsg_gains_t *g, int64_t seq)
{
    memset(g, 0, sizeof *g);
    g->rig_id = 7; g->seq = seq; g->episode_id = 100 + seq;
    g->n_x = 2; g->n_u = 1;
    g->K[0][0] = 0.5; g->K[0][1] = 0.25;
    g->horizon = 2;
}

/* The host takes every rig → host message since index `from`; returns how many verified. */
static int host_take(fwi_auth_host *h, int from)
{
    int ok = 0;
    for (int i = from; i < to_host.n; i++)
        if (fwi_auth_host_check(h, to_host.type[i], to_host.buf[i], to_host.len[i]) == FWI_OK)
            ok++;
    return ok;
}

/* hello → status → heartbeat: the rig leaves SAFE, the host is established. */
static void open_session(fwi_ctrl *c, fwi_auth_host *h, int64_t *hb_seq, uint64_t now)
{
    int from = to_host.n;
    const int mode = fwi_ctrl_mode(c);
    const uint32_t taken = fwi_ctrl_get_stats(c)->n_heartbeats;
    assert_int_equal(heartbeat(c, h, ++*hb_seq, now), 0); /* hello: answered, no watchdog */
    assert_int_equal(fwi_ctrl_mode(c), mode);
    assert_int_equal(fwi_ctrl_get_stats(c)->n_heartbeats, taken);
    assert_int_equal(to_host.n, from + 1);
    assert_int_equal(to_host.type[from], FWI_MSG_RIG_STATUS);
    assert_int_equal(host_take(h, from), 1);
    assert_true(h->established);
    assert_int_equal(heartbeat(c, h, ++*hb_seq, now), 0);
    double x[2] = {0, 0}, u[1];
    fwi_ctrl_step(c, x, now, u);
    assert_int_equal(fwi_ctrl_mode(c), FWI_MODE_IDLE);
}

/* One signed episode (horizon 2): accepted, ack + report verify at the host. */
static void run_episode(fwi_ctrl *c, fwi_auth_host *h, int64_t seq, int64_t *hb_seq,
                        uint64_t *now)
{
    gtmsg_gains_t g;
    gains(&g, seq);
    assert_int_equal(fwi_auth_sign_gains(&g, KEY, KEYLEN, h->nh, h->nr), FWI_OK);
    int from = to_host.n;
    assert_int_equal(host_send(c, h, FWI_MSG_GAINS, &g, 0, *now), 0);
    double x[2] = {0, 0}, u[1];
    for (int k = 0; k < 4; k++) {
        *now += 1000;
        assert_int_equal(heartbeat(c, h, ++*hb_seq, *now), 0);
        fwi_ctrl_step(c, x, *now, u);
    }
    assert_int_equal(host_take(h, from), 2); /* ack and report */
}

static uint32_t causes(const fwi_ctrl_stats *s)
{
    return s->n_crc + s->n_framing + s->n_oversize + s->n_fingerprint + s->n_foreign + s->n_auth +
           s->n_stale;
}

static void test_tag_is_hmac_of_label_type_nonces_and_encoding_without_the_tag(void **st)
{
    (void)st;
    gtmsg_ack_t a;
    memset(&a, 0, sizeof a);
    a.rig_id = 7; a.seq = 3; a.episode_id = 103; a.accepted = 1; a.tick = 9;
    uint8_t e[128];
    int n = fwi_msg_encode(FWI_MSG_ACK, &a, e, sizeof e);
    assert_int_equal(n, fwi_msg_size(FWI_MSG_ACK));
    assert_int_equal(fwi_auth_seal(FWI_MSG_ACK, e, (size_t)n, KEY, KEYLEN, NH1, NH2), FWI_OK);
    uint8_t m[4 + 1 + 32 + 128], tag[32];
    memcpy(m, "GTA1", 4);
    m[4] = FWI_MSG_ACK;
    memcpy(m + 5, NH1, 16);
    memcpy(m + 21, NH2, 16);
    memcpy(m + 37, e, (size_t)n - 32);
    fwi_hmac_sha256(KEY, KEYLEN, m, 37 + (size_t)n - 32, tag);
    assert_memory_equal(tag, e + n - 32, 32);
    assert_int_equal(e[n - 33], 1);
    gtmsg_ack_t b;
    assert_int_equal(fwi_msg_decode(FWI_MSG_ACK, e, (size_t)n, &b), FWI_OK);
    assert_int_equal(b.auth, 1);
    assert_memory_equal(b.tag, tag, 32);
    assert_int_equal(fwi_auth_check(FWI_MSG_ACK, e, (size_t)n, KEY, KEYLEN, NH1, NH2), FWI_OK);
    /* the same bytes under another session, key or type do not verify */
    assert_int_equal(fwi_auth_check(FWI_MSG_ACK, e, (size_t)n, KEY, KEYLEN, NH2, NH1), FWI_E_AUTH);
    assert_int_equal(fwi_auth_check(FWI_MSG_ACK, e, (size_t)n, KEY, KEYLEN - 1, NH1, NH2),
                     FWI_E_AUTH);
    assert_int_equal(fwi_auth_check(FWI_MSG_RIG_STATE, e, (size_t)n, KEY, KEYLEN, NH1, NH2),
                     FWI_E_TYPE);
    assert_int_equal(fwi_auth_check(FWI_MSG_ACK, e, (size_t)n - 1, KEY, KEYLEN, NH1, NH2),
                     FWI_E_DECODE);
    assert_int_equal(fwi_auth_seal(FWI_MSG_ACK, e, (size_t)n, KEY, 0, NH1, NH2), FWI_E_ARG);
}

static void test_every_bit_flip_of_every_signed_type_fails_the_check(void **st)
{
    (void)st;
    const int types[] = {FWI_MSG_GAINS, FWI_MSG_ACK, FWI_MSG_REPORT, FWI_MSG_RIG_STATUS,
                         FWI_MSG_HOST_HEARTBEAT};
    union { gtmsg_gains_t g; gtmsg_ack_t a; gtmsg_report_t r; gtmsg_rig_status_t s;
            gtmsg_host_heartbeat_t h; } m;
    for (size_t t = 0; t < sizeof types / sizeof types[0]; t++) {
        memset(&m, 0, sizeof m);
        uint8_t e[FWI_RIG_PAYLOAD_MAX];
        int n = fwi_msg_encode(types[t], &m, e, sizeof e);
        assert_true(n > 0);
        assert_int_equal(fwi_auth_kind(types[t]) > 0, 1);
        assert_int_equal(fwi_auth_seal((uint8_t)types[t], e, (size_t)n, KEY, KEYLEN, NH1, NH2),
                         FWI_OK);
        for (int bit = 0; bit < n * 8; bit++) {
            e[bit / 8] ^= (uint8_t)(1u << (bit % 8));
            assert_int_not_equal(
                fwi_auth_check((uint8_t)types[t], e, (size_t)n, KEY, KEYLEN, NH1, NH2), FWI_OK);
            e[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        }
        assert_int_equal(fwi_auth_check((uint8_t)types[t], e, (size_t)n, KEY, KEYLEN, NH1, NH2),
                         FWI_OK);
    }
    assert_int_equal(fwi_auth_kind(FWI_MSG_RIG_STATE), 0);
}

static void test_a_session_runs_signed_episodes_and_refuses_unsigned_input(void **st)
{
    (void)st;
    static fwi_ctrl c;
    fwi_auth_host h;
    memset(&to_host, 0, sizeof to_host);
    memset(&to_rig, 0, sizeof to_rig);
    rig_start(&c, SEED_A);
    assert_int_equal(fwi_auth_host_init(&h, 7, KEY, KEYLEN, NH1), FWI_OK);
    /* gains before a session cannot even be signed by the host, and unsigned ones are refused */
    gtmsg_gains_t g;
    gains(&g, 1);
    uint8_t e[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, e, sizeof e);
    assert_int_equal(fwi_auth_host_seal(&h, FWI_MSG_GAINS, e, (size_t)n), FWI_E_STATE);
    assert_int_equal(deliver_raw(&c, FWI_MSG_GAINS, e, (size_t)n, 0), FWI_REASON_AUTH_MISSING);
    /* an unsigned heartbeat does not feed the watchdog */
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = 7; hb.seq = 1;
    assert_int_equal(host_send(&c, &h, FWI_MSG_HOST_HEARTBEAT, &hb, 0, 0), FWI_E_AUTH);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_SAFE);
    /* the ack of the unsigned gains went out unsigned (no session yet): the host refuses it */
    assert_int_equal(to_host.n, 1);
    assert_int_equal(fwi_auth_host_check(&h, to_host.type[0], to_host.buf[0], to_host.len[0]),
                     FWI_E_AUTH);
    int64_t hb_seq = 1;
    uint64_t now = 0;
    open_session(&c, &h, &hb_seq, now);
    run_episode(&c, &h, 1, &hb_seq, &now);
    run_episode(&c, &h, 2, &hb_seq, &now);
    const fwi_ctrl_stats *s = fwi_ctrl_get_stats(&c);
    assert_int_equal(s->n_accepted, 2);
    assert_int_equal(s->n_completed, 2);
    assert_int_equal(s->n_auth, 2);
    assert_int_equal(causes(s), s->n_bad_messages);
    gtmsg_rig_status_t rs;
    fwi_ctrl_fill_status(&c, now, &rs);
    assert_int_equal(rs.n_auth_failures, 2);
    assert_int_equal(rs.n_bad_messages, 2);
}

/* Rig-side probe inside a live session. */
static void test_forged_flipped_and_replayed_gains_and_heartbeats_are_never_taken(void **st)
{
    (void)st;
    static fwi_ctrl c;
    fwi_auth_host h;
    memset(&to_host, 0, sizeof to_host);
    memset(&to_rig, 0, sizeof to_rig);
    rig_start(&c, SEED_A);
    assert_int_equal(fwi_auth_host_init(&h, 7, KEY, KEYLEN, NH1), FWI_OK);
    int64_t hb_seq = 0;
    uint64_t now = 0;
    open_session(&c, &h, &hb_seq, now);
    run_episode(&c, &h, 1, &hb_seq, &now);
    const fwi_ctrl_stats *s = fwi_ctrl_get_stats(&c);
    const uint32_t acc0 = s->n_accepted, hb0 = s->n_heartbeats, bad0 = s->n_bad_messages;

    /* forged gains: wrong key, and the right key under another session */
    gtmsg_gains_t g;
    gains(&g, 2);
    assert_int_equal(fwi_auth_sign_gains(&g, (const uint8_t *)"wrong", 5, h.nh, h.nr), FWI_OK);
    assert_int_equal(host_send(&c, &h, FWI_MSG_GAINS, &g, 0, now), FWI_REASON_AUTH_BAD);
    assert_int_equal(fwi_auth_sign_gains(&g, KEY, KEYLEN, NH2, h.nr), FWI_OK);
    assert_int_equal(host_send(&c, &h, FWI_MSG_GAINS, &g, 0, now), FWI_REASON_AUTH_BAD);
    assert_int_equal(s->n_auth, 2);
    /* their acks are unsigned: the host cannot mistake them for answers to its own gains */
    assert_int_equal(to_host.type[to_host.n - 1], FWI_MSG_ACK);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_ACK, to_host.buf[to_host.n - 1],
                                         to_host.len[to_host.n - 1]),
                     FWI_E_AUTH);
    assert_int_equal(to_host.buf[to_host.n - 1][to_host.len[to_host.n - 1] - 33], 0);
    /* every single-bit flip of genuine gains: refused, counted under a cause */
    assert_int_equal(fwi_auth_sign_gains(&g, KEY, KEYLEN, h.nh, h.nr), FWI_OK);
    uint8_t e[FWI_RIG_PAYLOAD_MAX];
    const int n = fwi_msg_encode(FWI_MSG_GAINS, &g, e, sizeof e);
    const uint32_t before = s->n_bad_messages;
    for (int bit = 0; bit < n * 8; bit++) {
        e[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        assert_int_not_equal(deliver_raw(&c, FWI_MSG_GAINS, e, (size_t)n, now), 0);
        e[bit / 8] ^= (uint8_t)(1u << (bit % 8));
    }
    assert_int_equal(s->n_bad_messages - before, (uint32_t)n * 8);
    assert_true(s->n_fingerprint > 0 && s->n_foreign > 0);
    /* the flips burned no sequence number: the genuine message is accepted afterwards */
    assert_int_equal(deliver_raw(&c, FWI_MSG_GAINS, e, (size_t)n, now), 0);
    double x[2] = {0, 0}, u[1];
    for (int k = 0; k < 4; k++) {
        now += 1000;
        assert_int_equal(heartbeat(&c, &h, ++hb_seq, now), 0);
        fwi_ctrl_step(&c, x, now, u);
    }
    /* replayed gains (seq 1 and 2, correctly signed in this session) are stale */
    const uint32_t stale0 = s->n_stale;
    for (int i = 0; i < to_rig.n; i++)
        if (to_rig.type[i] == FWI_MSG_GAINS &&
            fwi_auth_rig_request(&c.auth, FWI_MSG_GAINS, to_rig.buf[i], to_rig.len[i]) == FWI_OK)
            assert_int_equal(deliver_raw(&c, FWI_MSG_GAINS, to_rig.buf[i], to_rig.len[i], now),
                             FWI_REASON_STALE_SEQ);
    assert_int_equal(s->n_stale - stale0, 1); /* seq 1, the only genuine gains recorded */
    /* heartbeats: every bit flip, and every replay of this session's, is refused */
    const uint32_t hb1 = s->n_heartbeats;
    uint8_t hbe[FWI_RIG_PAYLOAD_MAX];
    int hn = 0;
    for (int i = to_rig.n - 1; i >= 0 && !hn; i--)
        if (to_rig.type[i] == FWI_MSG_HOST_HEARTBEAT) {
            hn = (int)to_rig.len[i];
            memcpy(hbe, to_rig.buf[i], to_rig.len[i]);
        }
    const uint32_t b1 = s->n_bad_messages;
    for (int bit = 0; bit < hn * 8; bit++) {
        hbe[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        assert_true(deliver_raw(&c, FWI_MSG_HOST_HEARTBEAT, hbe, (size_t)hn, now) < 0);
        hbe[bit / 8] ^= (uint8_t)(1u << (bit % 8));
    }
    assert_int_equal(s->n_bad_messages - b1, (uint32_t)hn * 8);
    const uint32_t st1 = s->n_stale, au1 = s->n_auth;
    int replayed = 0;
    for (int i = 0; i < to_rig.n; i++)
        if (to_rig.type[i] == FWI_MSG_HOST_HEARTBEAT) {
            assert_true(deliver_raw(&c, to_rig.type[i], to_rig.buf[i], to_rig.len[i], now) < 0);
            replayed++;
        }
    assert_int_equal(s->n_stale - st1, (uint32_t)replayed); /* incl. the hello of this session */
    assert_int_equal(s->n_auth, au1);
    assert_int_equal(s->n_heartbeats, hb1);
    assert_int_equal(s->n_accepted, acc0 + 1);
    assert_true(s->n_heartbeats >= hb0);
    assert_int_equal(causes(s), s->n_bad_messages);
    assert_true(s->n_bad_messages > bad0);
}

/* Host-side probe: flipped, forged and replayed acks, reports and statuses. */
static void test_flipped_forged_and_replayed_rig_messages_never_verify_at_the_host(void **st)
{
    (void)st;
    static fwi_ctrl c;
    fwi_auth_host h;
    memset(&to_host, 0, sizeof to_host);
    memset(&to_rig, 0, sizeof to_rig);
    rig_start(&c, SEED_A);
    assert_int_equal(fwi_auth_host_init(&h, 7, KEY, KEYLEN, NH1), FWI_OK);
    int64_t hb_seq = 0;
    uint64_t now = 0;
    open_session(&c, &h, &hb_seq, now);
    run_episode(&c, &h, 1, &hb_seq, &now);
    run_episode(&c, &h, 2, &hb_seq, &now);
    const int recorded = to_host.n;
    /* every bit flip of every recorded message */
    for (int i = 0; i < recorded; i++) {
        uint8_t *e = to_host.buf[i];
        for (size_t bit = 0; bit < to_host.len[i] * 8; bit++) {
            e[bit / 8] ^= (uint8_t)(1u << (bit % 8));
            assert_int_not_equal(fwi_auth_host_check(&h, to_host.type[i], e, to_host.len[i]),
                                 FWI_OK);
            e[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        }
    }
    /* replayed status: stale; forged ack (wrong key): auth */
    assert_int_equal(fwi_auth_host_check(&h, to_host.type[0], to_host.buf[0], to_host.len[0]),
                     FWI_E_STALE);
    gtmsg_ack_t a;
    memset(&a, 0, sizeof a);
    a.rig_id = 7; a.seq = 3; a.accepted = 1;
    uint8_t e[128];
    int n = fwi_msg_encode(FWI_MSG_ACK, &a, e, sizeof e);
    assert_int_equal(fwi_auth_seal(FWI_MSG_ACK, e, (size_t)n, (const uint8_t *)"x", 1, h.nh, h.nr),
                     FWI_OK);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_ACK, e, (size_t)n), FWI_E_AUTH);
    /* another rig's genuine-looking ack */
    a.rig_id = 8;
    n = fwi_msg_encode(FWI_MSG_ACK, &a, e, sizeof e);
    assert_int_equal(fwi_auth_seal(FWI_MSG_ACK, e, (size_t)n, KEY, KEYLEN, h.nh, h.nr), FWI_OK);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_ACK, e, (size_t)n), FWI_E_NOT_MINE);
    /* a new host session: nothing recorded in the old one verifies (acks, reports: wrong tag;
     * statuses: another host nonce) */
    fwi_auth_host_restart(&h, NH2);
    int from = to_host.n;
    open_session(&c, &h, &hb_seq, now);
    assert_int_equal(host_take(&h, from), 0); /* the hello reply was taken inside open_session */
    for (int i = 0; i < recorded; i++) {
        int r = fwi_auth_host_check(&h, to_host.type[i], to_host.buf[i], to_host.len[i]);
        assert_int_equal(r, to_host.type[i] == FWI_MSG_RIG_STATUS ? FWI_E_SESSION : FWI_E_AUTH);
    }
    /* and the new session works */
    run_episode(&c, &h, 3, &hb_seq, &now);
}

/* A recorded session replayed into a rig after its reboot, and the host's recovery. */
static void test_a_recorded_session_replayed_after_a_reboot_gets_nothing_taken(void **st)
{
    (void)st;
    static fwi_ctrl c;
    fwi_auth_host h;
    memset(&to_host, 0, sizeof to_host);
    memset(&to_rig, 0, sizeof to_rig);
    rig_start(&c, SEED_A);
    assert_int_equal(fwi_auth_host_init(&h, 7, KEY, KEYLEN, NH1), FWI_OK);
    int64_t hb_seq = 0;
    uint64_t now = 0;
    open_session(&c, &h, &hb_seq, now);
    for (int64_t k = 1; k <= 3; k++) run_episode(&c, &h, k, &hb_seq, &now);
    static wire rec;
    rec = to_rig;
    /* reboot: a new boot seed, the sequence floor not persisted (worst case) */
    rig_start(&c, SEED_B);
    const fwi_ctrl_stats *s = fwi_ctrl_get_stats(&c);
    int hellos = 0;
    for (int i = 0; i < rec.n; i++) {
        int r = deliver_raw(&c, rec.type[i], rec.buf[i], rec.len[i], now);
        if (rec.type[i] == FWI_MSG_GAINS) assert_int_equal(r, FWI_REASON_AUTH_BAD);
        else if (r == 0) hellos++;
        else assert_int_equal(r, FWI_E_SESSION);
    }
    assert_int_equal(hellos, 1); /* the old hello opens a pending session nobody can confirm */
    assert_int_equal(s->n_accepted, 0);
    assert_int_equal(s->n_heartbeats, 0);
    assert_int_equal(fwi_ctrl_mode(&c), FWI_MODE_SAFE);
    assert_int_equal(s->n_auth, (uint32_t)rec.n - 1);
    assert_int_equal(causes(s), s->n_bad_messages);
    /* the live host's heartbeats are of the lost session; it starts a new one and goes on */
    assert_int_equal(heartbeat(&c, &h, ++hb_seq, now), FWI_E_SESSION);
    fwi_auth_host_restart(&h, NH3);
    open_session(&c, &h, &hb_seq, now);
    run_episode(&c, &h, 4, &hb_seq, &now);
    assert_int_equal(s->n_accepted, 1);
}

static void test_a_verified_status_with_a_new_rig_nonce_asks_the_host_to_restart(void **st)
{
    (void)st;
    static fwi_ctrl c;
    fwi_auth_host h;
    memset(&to_host, 0, sizeof to_host);
    memset(&to_rig, 0, sizeof to_rig);
    rig_start(&c, SEED_A);
    assert_int_equal(fwi_auth_host_init(&h, 7, KEY, KEYLEN, NH1), FWI_OK);
    int64_t hb_seq = 0;
    open_session(&c, &h, &hb_seq, 0);
    /* the rig reboots and receives the host's hello again (e.g. its first one was replayed) */
    rig_start(&c, SEED_B);
    int from = to_host.n;
    assert_int_equal(deliver_raw(&c, to_rig.type[0], to_rig.buf[0], to_rig.len[0], 0), 0);
    assert_int_equal(fwi_auth_host_check(&h, to_host.type[from], to_host.buf[from],
                                         to_host.len[from]),
                     FWI_AUTH_RESTART);
}

static void test_key_block_round_trips_and_refuses_erased_or_corrupt_flash(void **st)
{
    (void)st;
    uint8_t b[FWI_KEY_BLOCK_LEN], key[FWI_HMAC_KEY_MAX];
    int32_t rig;
    size_t kl;
    assert_int_equal(fwi_key_block_write(7, KEY, KEYLEN, b), FWI_OK);
    assert_memory_equal(b, "GTK1\0\0\0\x07\0\0\0\x1d", 12); /* magic, rig 7, key_len 29 BE */
    assert_int_equal(fwi_key_block_read(b, sizeof b, &rig, key, &kl), FWI_OK);
    assert_int_equal(rig, 7);
    assert_int_equal((int)kl, (int)KEYLEN);
    assert_memory_equal(key, KEY, KEYLEN);
    for (size_t i = 0; i < sizeof b; i++) { /* any flipped byte: refused */
        b[i] ^= 0x20;
        assert_int_not_equal(fwi_key_block_read(b, sizeof b, &rig, key, &kl), FWI_OK);
        b[i] ^= 0x20;
    }
    assert_int_equal(fwi_key_block_read(b, sizeof b - 1, &rig, key, &kl), FWI_E_TRUNCATED);
    memset(b, 0xFF, sizeof b); /* erased flash */
    assert_int_equal(fwi_key_block_read(b, sizeof b, &rig, key, &kl), FWI_E_DECODE);
    assert_int_equal(fwi_key_block_write(7, KEY, 65, b), FWI_E_ARG);
    assert_int_equal(fwi_key_block_write(3, NULL, 0, b), FWI_OK); /* a rig without a key */
    assert_int_equal(fwi_key_block_read(b, sizeof b, &rig, key, &kl), FWI_OK);
    assert_int_equal((int)kl, 0);
}

static void test_key_files_hold_1_to_64_bytes_of_hex(void **st)
{
    (void)st;
    uint8_t k[FWI_HMAC_KEY_MAX];
    size_t n = 0;
    const char *good = " 00ff A1\n7e\r\n";
    assert_int_equal(fwi_key_parse_hex(good, strlen(good), k, &n), FWI_OK);
    assert_int_equal((int)n, 4);
    assert_memory_equal(k, "\x00\xff\xa1\x7e", 4);
    assert_int_equal(fwi_key_parse_hex("abc", 3, k, &n), FWI_E_DECODE);
    assert_int_equal(fwi_key_parse_hex("zz", 2, k, &n), FWI_E_DECODE);
    assert_int_equal(fwi_key_parse_hex(" \n", 2, k, &n), FWI_E_ARG);
    char big[2 * 65 + 1];
    memset(big, 'a', sizeof big - 1);
    big[sizeof big - 1] = 0;
    assert_int_equal(fwi_key_parse_hex(big, 128, k, &n), FWI_OK);
    assert_int_equal((int)n, 64);
    assert_int_equal(fwi_key_parse_hex(big, 130, k, &n), FWI_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tag_is_hmac_of_label_type_nonces_and_encoding_without_the_tag),
        cmocka_unit_test(test_every_bit_flip_of_every_signed_type_fails_the_check),
        cmocka_unit_test(test_a_session_runs_signed_episodes_and_refuses_unsigned_input),
        cmocka_unit_test(test_forged_flipped_and_replayed_gains_and_heartbeats_are_never_taken),
        cmocka_unit_test(test_flipped_forged_and_replayed_rig_messages_never_verify_at_the_host),
        cmocka_unit_test(test_a_recorded_session_replayed_after_a_reboot_gets_nothing_taken),
        cmocka_unit_test(test_a_verified_status_with_a_new_rig_nonce_asks_the_host_to_restart),
        cmocka_unit_test(test_key_block_round_trips_and_refuses_erased_or_corrupt_flash),
        cmocka_unit_test(test_key_files_hold_1_to_64_bytes_of_hex),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
