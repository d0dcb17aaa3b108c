/* fwi_proto: message round trips, sizes, CRC-32 check value, packets, channels. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_proto.h"

/* Deterministic non-trivial field values (different per field). */
static double dv(int *k) { (*k)++; return (*k % 2 ? -1.0 : 1.0) * (*k) * 0.3141592653589793; }
static int64_t iv(int *k) { (*k)++; return (int64_t)(*k) * 0x0123456789LL * ((*k % 3) ? 1 : -1); }

static void fill_gains(gtmsg_gains_t *g, int k)
{
    memset(g, 0, sizeof *g);
    g->rig_id = (int32_t)iv(&k); g->seq = iv(&k); g->episode_id = iv(&k);
    g->n_x = 12; g->n_u = 4;
    for (int i = 0; i < 4; i++) for (int j = 0; j < 12; j++) g->K[i][j] = dv(&k);
    for (int j = 0; j < 12; j++) g->x0[j] = dv(&k);
    g->horizon = (int32_t)iv(&k); g->auth = 1;
    for (int j = 0; j < 32; j++) g->tag[j] = (uint8_t)(j * 37 + k);
}

static void test_every_message_type_round_trips_field_by_field(void **st)
{
    (void)st;
    uint8_t buf[FWI_PAYLOAD_MAX];
    int k = 0;
    {
        gtmsg_gains_t a, b; fill_gains(&a, 7);
        int n = fwi_msg_encode(FWI_MSG_GAINS, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_GAINS));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, buf, (size_t)n, &b), FWI_OK);
        assert_int_equal(a.rig_id, b.rig_id); assert_true(a.seq == b.seq);
        assert_true(a.episode_id == b.episode_id); assert_int_equal(a.n_x, b.n_x);
        assert_int_equal(a.n_u, b.n_u); assert_int_equal(a.horizon, b.horizon);
        assert_int_equal(a.auth, b.auth);
        assert_memory_equal(a.K, b.K, sizeof a.K); assert_memory_equal(a.x0, b.x0, sizeof a.x0);
        assert_memory_equal(a.tag, b.tag, sizeof a.tag);
    }
    {
        gtmsg_ack_t a = {0}, b; a.rig_id = 3; a.seq = iv(&k); a.episode_id = iv(&k);
        a.accepted = 1; a.reason = 11; a.tick = iv(&k);
        int n = fwi_msg_encode(FWI_MSG_ACK, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_ACK));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_ACK, buf, (size_t)n, &b), FWI_OK);
        assert_int_equal(a.rig_id, b.rig_id); assert_true(a.seq == b.seq);
        assert_true(a.episode_id == b.episode_id); assert_int_equal(a.accepted, b.accepted);
        assert_int_equal(a.reason, b.reason); assert_true(a.tick == b.tick);
    }
    {
        gtmsg_report_t a = {0}, b; a.rig_id = 9; a.seq = iv(&k); a.episode_id = iv(&k);
        a.cost = 1234.5678e-3; a.steps = 2500; a.abort_reason = 13; a.n_x = 12;
        for (int j = 0; j < 12; j++) a.x_final[j] = dv(&k);
        a.tick_start = iv(&k); a.tick_end = iv(&k); a.homing_ticks = 77;
        int n = fwi_msg_encode(FWI_MSG_REPORT, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_REPORT));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_REPORT, buf, (size_t)n, &b), FWI_OK);
        assert_true(a.seq == b.seq && a.episode_id == b.episode_id);
        assert_true(a.cost == b.cost); assert_int_equal(a.steps, b.steps);
        assert_int_equal(a.abort_reason, b.abort_reason);
        assert_memory_equal(a.x_final, b.x_final, sizeof a.x_final);
        assert_true(a.tick_start == b.tick_start && a.tick_end == b.tick_end);
        assert_int_equal(a.homing_ticks, b.homing_ticks); assert_int_equal(a.rig_id, b.rig_id);
    }
    {
        gtmsg_rig_state_t a = {0}, b; a.rig_id = 2; a.tick = iv(&k); a.t_us = iv(&k);
        a.mode = 2; a.active_seq = iv(&k); a.n_x = 4; a.n_u = 1;
        for (int j = 0; j < 12; j++) a.x[j] = dv(&k);
        for (int j = 0; j < 4; j++) a.u[j] = dv(&k);
        int n = fwi_msg_encode(FWI_MSG_RIG_STATE, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_RIG_STATE));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_RIG_STATE, buf, (size_t)n, &b), FWI_OK);
        assert_true(a.tick == b.tick && a.t_us == b.t_us && a.active_seq == b.active_seq);
        assert_int_equal(a.mode, b.mode); assert_int_equal(a.n_x, b.n_x);
        assert_int_equal(a.n_u, b.n_u); assert_int_equal(a.rig_id, b.rig_id);
        assert_memory_equal(a.x, b.x, sizeof a.x); assert_memory_equal(a.u, b.u, sizeof a.u);
    }
    {
        gtmsg_rig_status_t a = {0}, b; a.rig_id = 5; a.seq = iv(&k); a.tick = iv(&k);
        a.t_us = iv(&k); a.mode = 3; a.active_seq = iv(&k); a.last_seq = iv(&k);
        a.last_report_seq = iv(&k); a.last_reason = 14; a.heartbeat_age_us = -1;
        a.n_accepted = 1; a.n_rejected = 2; a.n_aborted = 3; a.n_bad_messages = 4;
        int n = fwi_msg_encode(FWI_MSG_RIG_STATUS, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_RIG_STATUS));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_RIG_STATUS, buf, (size_t)n, &b), FWI_OK);
        assert_true(a.seq == b.seq && a.tick == b.tick && a.t_us == b.t_us);
        assert_true(a.active_seq == b.active_seq && a.last_seq == b.last_seq);
        assert_true(a.last_report_seq == b.last_report_seq);
        assert_true(a.heartbeat_age_us == b.heartbeat_age_us);
        assert_int_equal(a.mode, b.mode); assert_int_equal(a.last_reason, b.last_reason);
        assert_int_equal(a.n_accepted, b.n_accepted); assert_int_equal(a.n_rejected, b.n_rejected);
        assert_int_equal(a.n_aborted, b.n_aborted);
        assert_int_equal(a.n_bad_messages, b.n_bad_messages); assert_int_equal(a.rig_id, b.rig_id);
    }
    {
        gtmsg_host_heartbeat_t a = {0}, b; a.rig_id = -1; a.seq = iv(&k); a.host_time_us = iv(&k);
        int n = fwi_msg_encode(FWI_MSG_HOST_HEARTBEAT, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_HOST_HEARTBEAT));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_HOST_HEARTBEAT, buf, (size_t)n, &b), FWI_OK);
        assert_int_equal(a.rig_id, b.rig_id);
        assert_true(a.seq == b.seq && a.host_time_us == b.host_time_us);
    }
    {
        gtmsg_tuner_status_t a, b; memset(&a, 0, sizeof a);
        a.rig_id = 1; a.seq = iv(&k); a.iteration = 17; a.max_iterations = 30; a.state = 3;
        a.last_cost = dv(&k); a.best_cost = dv(&k); a.j_nominal = dv(&k); a.eta = dv(&k);
        a.n_x = 4; a.n_u = 1;
        for (int i = 0; i < 4; i++) for (int j = 0; j < 12; j++) a.best_K[i][j] = dv(&k);
        a.dim = 64;
        for (int j = 0; j < 64; j++) { a.box_lo[j] = dv(&k); a.box_hi[j] = dv(&k); }
        a.dda_events = 5; a.n_rejected = 2;
        int n = fwi_msg_encode(FWI_MSG_TUNER_STATUS, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_TUNER_STATUS));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_TUNER_STATUS, buf, (size_t)n, &b), FWI_OK);
        assert_true(a.seq == b.seq); assert_int_equal(a.iteration, b.iteration);
        assert_int_equal(a.max_iterations, b.max_iterations); assert_int_equal(a.state, b.state);
        assert_true(a.last_cost == b.last_cost && a.best_cost == b.best_cost);
        assert_true(a.j_nominal == b.j_nominal && a.eta == b.eta);
        assert_memory_equal(a.best_K, b.best_K, sizeof a.best_K);
        assert_int_equal(a.dim, b.dim);
        assert_memory_equal(a.box_lo, b.box_lo, sizeof a.box_lo);
        assert_memory_equal(a.box_hi, b.box_hi, sizeof a.box_hi);
        assert_int_equal(a.dda_events, b.dda_events); assert_int_equal(a.n_rejected, b.n_rejected);
        assert_int_equal(a.n_x, b.n_x); assert_int_equal(a.n_u, b.n_u);
    }
    {
        gtmsg_excite_t a, b; memset(&a, 0, sizeof a);
        a.rig_id = 2; a.seq = iv(&k); a.experiment_id = iv(&k); a.n_x = 4; a.n_u = 1;
        a.signal = 3; a.amplitude[0] = dv(&k); a.seed = iv(&k); a.hold_ticks = 2; a.n_sines = 5;
        a.f_min_hz = dv(&k); a.f_max_hz = dv(&k); a.duration = 1234;
        for (int j = 0; j < 12; j++) { a.x0[j] = dv(&k); a.x_limit[j] = dv(&k); }
        a.has_gain = 1;
        for (int i = 0; i < 4; i++) for (int j = 0; j < 12; j++) a.K[i][j] = dv(&k);
        a.auth = 1; a.tag[0] = 0x5A; a.tag[31] = 0xA5;
        int n = fwi_msg_encode(FWI_MSG_EXCITE, &a, buf, sizeof buf);
        assert_int_equal(n, fwi_msg_size(FWI_MSG_EXCITE));
        memset(&b, 0xA5, sizeof b);
        assert_int_equal(fwi_msg_decode(FWI_MSG_EXCITE, buf, (size_t)n, &b), FWI_OK);
        assert_true(a.seq == b.seq && a.experiment_id == b.experiment_id && a.seed == b.seed);
        assert_int_equal(a.signal, b.signal); assert_int_equal(a.duration, b.duration);
        assert_int_equal(a.hold_ticks, b.hold_ticks); assert_int_equal(a.n_sines, b.n_sines);
        assert_true(a.f_min_hz == b.f_min_hz && a.f_max_hz == b.f_max_hz);
        assert_memory_equal(a.amplitude, b.amplitude, sizeof a.amplitude);
        assert_memory_equal(a.x0, b.x0, sizeof a.x0);
        assert_memory_equal(a.x_limit, b.x_limit, sizeof a.x_limit);
        assert_memory_equal(a.K, b.K, sizeof a.K);
        assert_int_equal(a.has_gain, b.has_gain); assert_int_equal(a.auth, b.auth);
        assert_memory_equal(a.tag, b.tag, sizeof a.tag);
        assert_int_equal(buf[n - 32], 0x5A); /* tag last, as for gains */
    }
}

static void test_declared_maxima_match_the_generated_sizes(void **st)
{
    (void)st;
    int max = 0, rig_max = 0;
    for (int t = FWI_MSG_TYPE_MIN; t <= FWI_MSG_TYPE_MAX; t++) {
        int n = fwi_msg_size(t);
        assert_true(n > 8);
        if (n > max) max = n;
        if (t != FWI_MSG_TUNER_STATUS && n > rig_max) rig_max = n;
    }
    assert_int_equal(max, FWI_PAYLOAD_MAX);
    /* the size table agrees with what lcm-gen generated */
    static const gtmsg_gains_t g0; static const gtmsg_ack_t a0; static const gtmsg_report_t r0;
    static const gtmsg_rig_state_t s0; static const gtmsg_rig_status_t st0;
    static const gtmsg_host_heartbeat_t h0; static const gtmsg_tuner_status_t t0;
    assert_int_equal(fwi_msg_size(FWI_MSG_GAINS), gtmsg_gains_t_encoded_size(&g0));
    assert_int_equal(fwi_msg_size(FWI_MSG_ACK), gtmsg_ack_t_encoded_size(&a0));
    assert_int_equal(fwi_msg_size(FWI_MSG_REPORT), gtmsg_report_t_encoded_size(&r0));
    assert_int_equal(fwi_msg_size(FWI_MSG_RIG_STATE), gtmsg_rig_state_t_encoded_size(&s0));
    assert_int_equal(fwi_msg_size(FWI_MSG_RIG_STATUS), gtmsg_rig_status_t_encoded_size(&st0));
    assert_int_equal(fwi_msg_size(FWI_MSG_HOST_HEARTBEAT),
                     gtmsg_host_heartbeat_t_encoded_size(&h0));
    assert_int_equal(fwi_msg_size(FWI_MSG_TUNER_STATUS), gtmsg_tuner_status_t_encoded_size(&t0));
    assert_int_equal(rig_max, FWI_RIG_PAYLOAD_MAX);
    gtmsg_gains_t g;
    assert_int_equal(sizeof g.K / sizeof g.K[0][0], FWI_MAX_NU * FWI_MAX_NX);
    assert_int_equal(sizeof g.K[0] / sizeof g.K[0][0], FWI_MAX_NX);
    assert_int_equal(sizeof g.tag, FWI_TAG_LEN);
    gtmsg_tuner_status_t ts;
    assert_int_equal(sizeof ts.box_lo / sizeof ts.box_lo[0], FWI_MAX_DIM);
    assert_int_equal(fwi_msg_size(0), FWI_E_TYPE);
    assert_int_equal(fwi_msg_size(9), FWI_E_TYPE);
    static const gtmsg_excite_t e0;
    assert_int_equal(fwi_msg_size(FWI_MSG_EXCITE), gtmsg_excite_t_encoded_size(&e0));
    assert_int_equal(fwi_msg_size(FWI_MSG_EXCITE), 718);
    assert_int_equal(fwi_msg_size(FWI_MSG_RIG_STATE), 212);
    /* the largest message a rig sends fits the controller's tx buffer */
    int tx_max = 0;
    const int sent[] = {FWI_MSG_ACK, FWI_MSG_REPORT, FWI_MSG_RIG_STATE, FWI_MSG_RIG_STATUS};
    for (int i = 0; i < 4; i++) if (fwi_msg_size(sent[i]) > tx_max) tx_max = fwi_msg_size(sent[i]);
    assert_int_equal(tx_max, FWI_RIG_TX_PAYLOAD_MAX);
    gtmsg_rig_state_t rs;
    assert_int_equal(sizeof rs.enc / sizeof rs.enc[0], FWI_MAX_ENC);
    gtmsg_excite_t ex;
    assert_int_equal(sizeof ex.K[0] / sizeof ex.K[0][0], FWI_MAX_NX);
    assert_int_equal(sizeof ex.amplitude / sizeof ex.amplitude[0], FWI_MAX_NU);
    assert_int_equal(sizeof ex.tag, FWI_TAG_LEN);
}

static void test_gains_payload_is_big_endian_with_fingerprint_first(void **st)
{
    (void)st;
    gtmsg_gains_t g; memset(&g, 0, sizeof g);
    g.rig_id = 0x01020304; g.seq = 0x1122334455667788LL; g.K[0][0] = 1.0;
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    assert_int_equal(n, 561);
    uint64_t fp = 0;
    for (int i = 0; i < 8; i++) fp = (fp << 8) | buf[i];
    assert_true(fp == (uint64_t)__gtmsg_gains_t_get_hash());
    const uint8_t rig[4] = {1, 2, 3, 4}, seq[8] = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
    assert_memory_equal(buf + 8, rig, 4);
    assert_memory_equal(buf + 12, seq, 8);
    /* K[0][0] = 1.0 = 0x3FF0000000000000 after rig(4) seq(8) episode(8) n_x(4) n_u(4). */
    const uint8_t one[8] = {0x3F, 0xF0, 0, 0, 0, 0, 0, 0};
    assert_memory_equal(buf + 8 + 28, one, 8);
    /* tag is the last field: the last 32 bytes. */
    g.tag[0] = 0xAB; g.tag[31] = 0xCD;
    n = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    assert_int_equal(buf[n - 32], 0xAB); assert_int_equal(buf[n - 1], 0xCD);
}

/* PROTOCOL.md §2 states where the raw readings and the experiment id sit in rig_state_t. */
static void test_rig_state_raw_fields_sit_at_the_documented_offsets(void **st)
{
    (void)st;
    gtmsg_rig_state_t s; memset(&s, 0, sizeof s);
    s.n_x = 4; s.x[0] = 1.0; s.u[0] = 1.0;
    s.n_enc = 2; s.enc[0] = -2; s.enc[1] = 0x01020304;
    s.tach = 0x809C40; s.sensor_status = 5;
    s.experiment_id = 0x1122334455667788LL;
    uint8_t buf[FWI_RIG_TX_PAYLOAD_MAX];
    assert_int_equal(fwi_msg_encode(FWI_MSG_RIG_STATE, &s, buf, sizeof buf), 212);
    const uint8_t one[8] = {0x3F, 0xF0, 0, 0, 0, 0, 0, 0};
    assert_memory_equal(buf + 48, one, 8);   /* x[0] */
    assert_memory_equal(buf + 144, one, 8);  /* u[0] */
    const uint8_t tail[36] = {0, 0, 0, 2, 0xFF, 0xFF, 0xFF, 0xFE, 1, 2, 3, 4, 0, 0, 0, 0, 0, 0, 0, 0,
                              0, 0x80, 0x9C, 0x40, 0, 0, 0, 5,
                              0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
    assert_memory_equal(buf + 176, tail, sizeof tail);
}

static void test_decode_refuses_wrong_length_and_wrong_fingerprint(void **st)
{
    (void)st;
    gtmsg_gains_t g; fill_gains(&g, 3);
    uint8_t buf[FWI_RIG_PAYLOAD_MAX + 4];
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, buf, (size_t)n - 1, &g), FWI_E_DECODE);
    assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, buf, (size_t)n + 1, &g), FWI_E_DECODE);
    buf[3] ^= 0x10;
    assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, buf, (size_t)n, &g), FWI_E_DECODE);
    buf[3] ^= 0x10;
    assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, buf, (size_t)n, &g), FWI_OK);
    /* a valid ack payload is not a heartbeat even when cut to the heartbeat's length */
    gtmsg_ack_t a = {0};
    n = fwi_msg_encode(FWI_MSG_ACK, &a, buf, sizeof buf);
    gtmsg_host_heartbeat_t hb;
    assert_int_equal(fwi_msg_decode(FWI_MSG_HOST_HEARTBEAT, buf,
                                    (size_t)fwi_msg_size(FWI_MSG_HOST_HEARTBEAT), &hb),
                     FWI_E_DECODE);
    assert_int_equal(fwi_msg_encode(FWI_MSG_GAINS, &g, buf, 552), FWI_E_CAPACITY);
    assert_int_equal(fwi_msg_encode(9, &g, buf, sizeof buf), FWI_E_TYPE);
}

static void test_crc32_ieee_check_value_and_incremental_use(void **st)
{
    (void)st;
    assert_int_equal(fwi_crc32(0, "123456789", 9), 0xCBF43926u);
    uint32_t c = fwi_crc32(0, "1234", 4);
    assert_int_equal(fwi_crc32(c, "56789", 5), 0xCBF43926u);
    assert_int_equal(fwi_crc32(0, "", 0), 0u);
}

static void test_packet_build_and_check_detect_corruption(void **st)
{
    (void)st;
    const uint8_t pl[3] = {0x10, 0x00, 0xFF};
    uint8_t pkt[16];
    int n = fwi_packet_build(FWI_MSG_ACK, pl, 3, pkt, sizeof pkt);
    assert_int_equal(n, 8);
    assert_int_equal(pkt[0], FWI_MSG_ACK);
    uint32_t c = fwi_crc32(0, pkt, 4);
    assert_int_equal(pkt[4], (uint8_t)(c >> 24)); assert_int_equal(pkt[7], (uint8_t)c);
    uint8_t type = 0; const uint8_t *p = NULL; size_t len = 0;
    assert_int_equal(fwi_packet_check(pkt, 8, &type, &p, &len), FWI_OK);
    assert_int_equal(type, FWI_MSG_ACK); assert_int_equal(len, 3); assert_ptr_equal(p, pkt + 1);
    for (int bit = 0; bit < 64; bit++) {
        pkt[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        assert_int_equal(fwi_packet_check(pkt, 8, &type, &p, &len), FWI_E_CRC);
        pkt[bit / 8] ^= (uint8_t)(1u << (bit % 8));
    }
    assert_int_equal(fwi_packet_check(pkt, 4, &type, &p, &len), FWI_E_TRUNCATED);
    assert_int_equal(fwi_packet_build(1, pl, 3, pkt, 7), FWI_E_CAPACITY);
}

static void test_channels_map_both_ways_and_names_are_stable(void **st)
{
    (void)st;
    const char *want[] = {"GT_GAINS", "GT_ACK", "GT_REPORT", "GT_RIG_STATE", "GT_RIG_STATUS",
                          "GT_HOST_HEARTBEAT", "GT_TUNER_STATUS", "GT_EXCITE"};
    for (int t = 1; t <= 8; t++) {
        assert_string_equal(fwi_channel(t), want[t - 1]);
        assert_int_equal(fwi_type_of_channel(want[t - 1]), t);
    }
    assert_null(fwi_channel(0));
    assert_null(fwi_channel(9));
    assert_string_equal(fwi_type_name(FWI_MSG_EXCITE), "excite");
    assert_string_equal(fwi_mode_str(FWI_MODE_EXCITING), "exciting");
    assert_int_equal(fwi_type_of_channel("LCM_SELF_TEST"), FWI_E_TYPE);
    assert_int_equal(fwi_type_of_channel(NULL), FWI_E_TYPE);
    for (int r = 0; r < FWI_REASON_COUNT; r++)
        assert_string_not_equal(fwi_reason_str(r), "unknown reason");
    assert_string_equal(fwi_reason_str(FWI_REASON_COUNT), "unknown reason");
    for (int s = 0; s >= FWI_E_MODULE; s--)
        assert_string_not_equal(fwi_strerror(s), "unknown fwi status");
    assert_string_equal(fwi_mode_str(FWI_MODE_SAFE), "safe");
}

/* PROTOCOL.md §1: a boolean byte is 0x00 or 0x01; anything else is not decodable. */
static void test_boolean_bytes_other_than_0_and_1_are_not_decodable(void **st)
{
    (void)st;
    const int types[] = {FWI_MSG_GAINS, FWI_MSG_ACK, FWI_MSG_REPORT, FWI_MSG_RIG_STATUS,
                         FWI_MSG_HOST_HEARTBEAT};
    static union { gtmsg_gains_t g; gtmsg_ack_t a; gtmsg_report_t r; gtmsg_rig_status_t s;
                   gtmsg_host_heartbeat_t h; } m, out;
    for (size_t t = 0; t < sizeof types / sizeof types[0]; t++) {
        memset(&m, 0, sizeof m);
        uint8_t e[FWI_PAYLOAD_MAX];
        int n = fwi_msg_encode(types[t], &m, e, sizeof e);
        assert_true(n > 33);
        /* the auth flag sits 33 bytes before the end of every signed type */
        for (int v = 0; v < 256; v++) {
            e[n - 33] = (uint8_t)v;
            assert_int_equal(fwi_msg_decode(types[t], e, (size_t)n, &out),
                             v <= 1 ? FWI_OK : FWI_E_DECODE);
        }
    }
    gtmsg_ack_t a;
    memset(&a, 0, sizeof a);
    uint8_t e[128];
    int n = fwi_msg_encode(FWI_MSG_ACK, &a, e, sizeof e);
    e[28] = 0x02; /* ack.accepted: fingerprint 8 + rig_id 4 + seq 8 + episode_id 8 */
    assert_int_equal(fwi_msg_decode(FWI_MSG_ACK, e, (size_t)n, &a), FWI_E_DECODE);
    e[28] = 0x01;
    assert_int_equal(fwi_msg_decode(FWI_MSG_ACK, e, (size_t)n, &a), FWI_OK);
    assert_int_equal(a.accepted, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_message_type_round_trips_field_by_field),
        cmocka_unit_test(test_declared_maxima_match_the_generated_sizes),
        cmocka_unit_test(test_gains_payload_is_big_endian_with_fingerprint_first),
        cmocka_unit_test(test_decode_refuses_wrong_length_and_wrong_fingerprint),
        cmocka_unit_test(test_crc32_ieee_check_value_and_incremental_use),
        cmocka_unit_test(test_packet_build_and_check_detect_corruption),
        cmocka_unit_test(test_channels_map_both_ways_and_names_are_stable),
        cmocka_unit_test(test_boolean_bytes_other_than_0_and_1_are_not_decodable),
        cmocka_unit_test(test_rig_state_raw_fields_sit_at_the_documented_offsets),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
