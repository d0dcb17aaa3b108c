/* fwi_isotp: ISO-TP segmentation and reassembly of link packets; loss, duplication, reordering,
 * corruption, timeouts, flow control. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_isotp.h"

#define HOST_ID FWI_CAN_ID_HOST_TO_RIG(7)
#define RIG_ID FWI_CAN_ID_RIG_TO_HOST(7)
#define MAXF 700

/* A gains packet (566 bytes) as the host sends it. */
static int gains_packet(uint8_t *pkt, size_t cap, int64_t seq)
{
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = 7; g.seq = seq; g.n_x = 12; g.n_u = 4; g.horizon = 100;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 12; j++) g.K[i][j] = (i + 1) * 0.5 - j * 0.125;
    uint8_t pl[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, pl, sizeof pl);
    assert_int_equal(n, 561);
    n = fwi_packet_build(FWI_MSG_GAINS, pl, (size_t)n, pkt, cap);
    assert_int_equal(n, 566);
    return n;
}

/* Runs the sender to completion against a receiver that answers flow control; collects the
 * data frames (so tests can drop/duplicate/reorder them afterwards). bs/stmin from the rx. */
static int segment(const uint8_t *pkt, size_t n, fwi_can_frame *frames, uint8_t bs, uint8_t stmin)
{
    fwi_isotp_tx tx;
    fwi_isotp_tx_init(&tx);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, n, 0), FWI_OK);
    int nf = 0, since_fc = 0;
    uint64_t t = 0;
    for (;;) {
        fwi_can_frame f;
        int s = fwi_isotp_tx_next(&tx, t, &f);
        if (s == FWI_ISOTP_TX_DONE) break;
        if (s == FWI_ISOTP_TX_WAIT) {
            if (tx.state == 2) { /* waiting for FC: the receiver answers CTS */
                fwi_can_frame fc = {RIG_ID, 8, {0x30, bs, stmin, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC}};
                assert_int_equal(fwi_isotp_tx_on_fc(&tx, &fc, t), FWI_OK);
                since_fc = 0;
            } else {
                t += 100;
            }
            continue;
        }
        assert_int_equal(s, FWI_ISOTP_TX_FRAME);
        assert_int_equal(f.id, HOST_ID);
        assert_int_equal(f.dlc, 8);
        assert_true(nf < MAXF);
        frames[nf++] = f;
        if ((f.data[0] >> 4) == 2 && bs) assert_true(++since_fc <= bs);
    }
    assert_false(fwi_isotp_tx_busy(&tx));
    return nf;
}

typedef struct outcome {
    int n_ok, n_err, n_fc, last_err;
    uint8_t type;
    size_t len;
    uint8_t payload[FWI_RIG_PAYLOAD_MAX];
} outcome;

static void deliver(fwi_isotp_rx *rx, const fwi_can_frame *f, uint64_t t, outcome *o)
{
    fwi_can_frame fc;
    fwi_isotp_rx_result r = fwi_isotp_rx_frame(rx, f, t, &fc);
    if (r.send_fc) {
        o->n_fc++;
        assert_int_equal(fc.id, RIG_ID);
        assert_true(fwi_isotp_is_fc(&fc));
    }
    if (r.status == FWI_OK) {
        o->n_ok++;
        o->type = r.type;
        o->len = r.len;
        memcpy(o->payload, r.payload, r.len);
    } else if (r.status < 0) {
        o->n_err++;
        o->last_err = r.status;
    }
}

static void test_gains_packet_round_trips_in_81_frames(void **st)
{
    (void)st;
    uint8_t pkt[FWI_RIG_PACKET_MAX], rbuf[FWI_RIG_PACKET_MAX];
    static fwi_can_frame frames[MAXF];
    int n = gains_packet(pkt, sizeof pkt, 3);
    int nf = segment(pkt, (size_t)n, frames, 0, 0);
    assert_int_equal(n, 566);
    assert_int_equal(nf, 1 + (n - 6 + 6) / 7); /* FF + ceil((566-6)/7) = 81 */
    assert_int_equal(nf, 81);
    /* FF byte-exact: 0x10 | len>>8, len & 0xFF, first 6 packet bytes */
    assert_int_equal(frames[0].data[0], 0x12);
    assert_int_equal(frames[0].data[1], 0x36);
    assert_memory_equal(frames[0].data + 2, pkt, 6);
    assert_int_equal(frames[1].data[0], 0x21);
    assert_int_equal(frames[15].data[0], 0x2F);
    assert_int_equal(frames[16].data[0], 0x20); /* SN wraps to 0 */
    /* last CF: 566 - 6 - 79*7 = 7 data bytes, no padding */
    assert_int_equal(frames[nf - 1].data[7], pkt[n - 1]);
    fwi_isotp_rx rx;
    assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 0, 0), FWI_OK);
    outcome o = {0};
    for (int i = 0; i < nf; i++) deliver(&rx, &frames[i], (uint64_t)i * 100, &o);
    assert_int_equal(o.n_ok, 1);
    assert_int_equal(o.n_err, 0);
    assert_int_equal(o.n_fc, 1);
    assert_int_equal(o.type, FWI_MSG_GAINS);
    assert_memory_equal(o.payload, pkt + 1, (size_t)n - 5);
    gtmsg_gains_t g;
    assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, o.payload, o.len, &g), FWI_OK);
    assert_true(g.seq == 3 && g.K[3][11] == 2.0 - 11 * 0.125);
}

static void test_block_size_and_stmin_are_honoured_by_the_sender(void **st)
{
    (void)st;
    uint8_t pkt[FWI_RIG_PACKET_MAX], rbuf[FWI_RIG_PACKET_MAX];
    int n = gains_packet(pkt, sizeof pkt, 4);
    fwi_isotp_tx tx;
    fwi_isotp_rx rx;
    fwi_isotp_tx_init(&tx);
    assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 8, 0xF5), FWI_OK);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, (size_t)n, 0), FWI_OK);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, (size_t)n, 0), FWI_E_STATE);
    outcome o = {0};
    uint64_t t = 0, last_cf = 0;
    int n_cf = 0, n_wait = 0;
    for (int guard = 0; guard < 100000; guard++) {
        fwi_can_frame f, fc;
        int s = fwi_isotp_tx_next(&tx, t, &f);
        if (s == FWI_ISOTP_TX_DONE) break;
        if (s == FWI_ISOTP_TX_WAIT) { n_wait++; t += 50; continue; }
        if ((f.data[0] >> 4) == 2) {
            if (n_cf % 8) assert_true(t - last_cf >= 500); /* STmin 0xF5 = 500 us */
            last_cf = t;
            n_cf++;
        }
        fwi_isotp_rx_result r = fwi_isotp_rx_frame(&rx, &f, t, &fc);
        if (r.send_fc) {
            o.n_fc++;
            assert_int_equal(fc.data[1], 8);
            assert_int_equal(fc.data[2], 0xF5);
            assert_int_equal(fwi_isotp_tx_on_fc(&tx, &fc, t), FWI_OK);
        }
        if (r.status == FWI_OK) { o.n_ok++; memcpy(o.payload, r.payload, r.len); }
        assert_true(r.status >= 0);
    }
    assert_int_equal(o.n_ok, 1);
    assert_int_equal(n_cf, 80);
    assert_int_equal(o.n_fc, 1 + (80 - 1) / 8); /* after the FF and after every full block but the last */
    assert_true(n_wait > 0);
    assert_memory_equal(o.payload, pkt + 1, (size_t)n - 5);
}

static void run_with(const fwi_can_frame *frames, const int *order, int n_order, outcome *o,
                     fwi_isotp_rx *rx)
{
    for (int i = 0; i < n_order; i++) deliver(rx, &frames[order[i]], (uint64_t)i * 100, o);
}

static void test_lost_duplicated_and_reordered_frames_are_refused_then_recovered(void **st)
{
    (void)st;
    uint8_t pkt[FWI_RIG_PACKET_MAX], rbuf[FWI_RIG_PACKET_MAX];
    static fwi_can_frame frames[MAXF];
    static int order[MAXF + 8];
    int n = gains_packet(pkt, sizeof pkt, 9);
    int nf = segment(pkt, (size_t)n, frames, 0, 0);
    for (int variant = 0; variant < 3; variant++) {
        for (int at = 1; at < nf; at++) {
            int k = 0;
            for (int i = 0; i < nf; i++) {
                if (variant == 0 && i == at) continue;                     /* lost */
                order[k++] = i;
                if (variant == 1 && i == at) order[k++] = i;              /* duplicated */
            }
            if (variant == 2) {                                            /* swapped */
                if (at == nf - 1) continue;
                int tmp = order[at]; order[at] = order[at + 1]; order[at + 1] = tmp;
            }
            fwi_isotp_rx rx;
            assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 0, 0), FWI_OK);
            outcome o = {0};
            run_with(frames, order, k, &o, &rx);
            if (variant == 1 && at == nf - 1) {
                /* a duplicate of the last CF arrives after completion: harmless */
                assert_int_equal(o.n_ok, 1);
                continue;
            }
            assert_int_equal(o.n_ok, 0);
            if (variant == 0 && at == nf - 1) {
                /* the last CF lost: nothing to compare a sequence against, N_Cr ends it */
                assert_int_equal(o.n_err, 0);
                assert_int_equal(fwi_isotp_rx_poll(&rx, (uint64_t)k * 100 + 500000), FWI_OK);
                assert_int_equal(fwi_isotp_rx_poll(&rx, (uint64_t)k * 100 + 1000101),
                                 FWI_E_TIMEOUT);
            } else {
                assert_true(o.n_err >= 1);
                assert_int_equal(o.last_err == FWI_E_SEQUENCE || o.last_err == FWI_E_STATE, 1);
            }
            /* the next complete message goes through */
            for (int i = 0; i < nf; i++) deliver(&rx, &frames[i], 2000000 + (uint64_t)i, &o);
            assert_int_equal(o.n_ok, 1);
            assert_memory_equal(o.payload, pkt + 1, (size_t)n - 5);
        }
    }
}

static void test_sixteen_lost_frames_or_a_corrupted_byte_fail_the_crc_or_never_complete(void **st)
{
    (void)st;
    uint8_t pkt[FWI_RIG_PACKET_MAX], rbuf[FWI_RIG_PACKET_MAX];
    static fwi_can_frame frames[MAXF];
    static int order[MAXF];
    int n = gains_packet(pkt, sizeof pkt, 9);
    int nf = segment(pkt, (size_t)n, frames, 0, 0);
    /* SN is 4 bits: losing 16 in a row keeps the sequence; the message stays short */
    int k = 0;
    for (int i = 0; i < nf; i++) if (i < 10 || i >= 26) order[k++] = i;
    fwi_isotp_rx rx;
    assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 0, 0), FWI_OK);
    outcome o = {0};
    run_with(frames, order, k, &o, &rx);
    assert_int_equal(o.n_ok, 0);
    assert_int_equal(o.n_err, 0);
    /* 16 more CFs with the expected numbers (from elsewhere in the message) complete it
     * with the wrong bytes in the middle: only the CRC can tell, and it does */
    const int from = 16 + nf % 16; /* the CF numbered as the next one expected */
    for (int i = 0; i < 16; i++) deliver(&rx, &frames[from + i], 10000 + (uint64_t)i, &o);
    assert_int_equal(o.n_ok, 0);
    assert_int_equal(o.n_err, 1);
    assert_int_equal(o.last_err, FWI_E_CRC);
    /* one corrupted data byte anywhere: complete, but refused by the CRC */
    for (int i = 0; i < nf; i++) {
        fwi_can_frame bad[MAXF];
        memcpy(bad, frames, sizeof(fwi_can_frame) * (size_t)nf);
        bad[i].data[i == 0 ? 7 : 3] ^= 0x40;
        assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 0, 0), FWI_OK);
        outcome ob = {0};
        for (int j = 0; j < nf; j++) deliver(&rx, &bad[j], (uint64_t)j, &ob);
        assert_int_equal(ob.n_ok, 0);
        assert_int_equal(ob.last_err, FWI_E_CRC);
    }
}

static void test_oversize_message_gets_overflow_and_the_sender_stops(void **st)
{
    (void)st;
    uint8_t pkt[FWI_RIG_PACKET_MAX], rbuf[100];
    int n = gains_packet(pkt, sizeof pkt, 1);
    fwi_isotp_tx tx;
    fwi_isotp_rx rx;
    fwi_isotp_tx_init(&tx);
    assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 0, 0), FWI_OK);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, (size_t)n, 0), FWI_OK);
    fwi_can_frame f, fc;
    assert_int_equal(fwi_isotp_tx_next(&tx, 0, &f), FWI_ISOTP_TX_FRAME);
    fwi_isotp_rx_result r = fwi_isotp_rx_frame(&rx, &f, 0, &fc);
    assert_int_equal(r.status, FWI_E_OVERSIZE);
    assert_true(r.send_fc);
    assert_int_equal(fc.data[0], 0x32);
    assert_int_equal(fwi_isotp_tx_on_fc(&tx, &fc, 1), FWI_E_OVERSIZE);
    assert_false(fwi_isotp_tx_busy(&tx));
    assert_int_equal(fwi_isotp_tx_next(&tx, 2, &f), FWI_ISOTP_TX_DONE);
}

static void test_sender_times_out_without_flow_control_and_limits_waits(void **st)
{
    (void)st;
    uint8_t pkt[FWI_RIG_PACKET_MAX];
    int n = gains_packet(pkt, sizeof pkt, 1);
    fwi_isotp_tx tx;
    fwi_can_frame f;
    fwi_isotp_tx_init(&tx);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, (size_t)n, 0), FWI_OK);
    assert_int_equal(fwi_isotp_tx_next(&tx, 0, &f), FWI_ISOTP_TX_FRAME);
    assert_int_equal(fwi_isotp_tx_next(&tx, FWI_ISOTP_N_BS_US, &f), FWI_ISOTP_TX_WAIT);
    assert_int_equal(fwi_isotp_tx_next(&tx, FWI_ISOTP_N_BS_US + 1, &f), FWI_E_TIMEOUT);
    assert_false(fwi_isotp_tx_busy(&tx));
    /* WAIT frames restart the timer, up to FWI_ISOTP_MAX_WAIT of them */
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, (size_t)n, 0), FWI_OK);
    assert_int_equal(fwi_isotp_tx_next(&tx, 0, &f), FWI_ISOTP_TX_FRAME);
    fwi_can_frame wait = {RIG_ID, 3, {0x31, 0, 0}};
    uint64_t t = 0;
    for (unsigned i = 0; i < FWI_ISOTP_MAX_WAIT; i++) {
        t += 900000;
        assert_int_equal(fwi_isotp_tx_next(&tx, t, &f), FWI_ISOTP_TX_WAIT);
        assert_int_equal(fwi_isotp_tx_on_fc(&tx, &wait, t), FWI_OK);
    }
    assert_int_equal(fwi_isotp_tx_on_fc(&tx, &wait, t), FWI_E_TIMEOUT);
    assert_false(fwi_isotp_tx_busy(&tx));
    /* an FC when not waiting, and a non-FC frame */
    assert_int_equal(fwi_isotp_tx_on_fc(&tx, &wait, t), FWI_E_STATE);
    fwi_can_frame cf = {RIG_ID, 8, {0x21}};
    assert_int_equal(fwi_isotp_tx_on_fc(&tx, &cf, t), FWI_E_FRAMING);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, 0, 0), FWI_E_ARG);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, 4096, 0), FWI_E_ARG);
}

static void test_new_first_frame_abandons_a_stale_reassembly(void **st)
{
    (void)st;
    uint8_t pkt[FWI_RIG_PACKET_MAX], pkt2[FWI_RIG_PACKET_MAX], rbuf[FWI_RIG_PACKET_MAX];
    static fwi_can_frame a[MAXF], b[MAXF];
    int n = gains_packet(pkt, sizeof pkt, 1), n2 = gains_packet(pkt2, sizeof pkt2, 2);
    int na = segment(pkt, (size_t)n, a, 0, 0), nb = segment(pkt2, (size_t)n2, b, 0, 0);
    fwi_isotp_rx rx;
    assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 0, 0), FWI_OK);
    outcome o = {0};
    for (int i = 0; i < na / 2; i++) deliver(&rx, &a[i], (uint64_t)i, &o);
    for (int i = 0; i < nb; i++) deliver(&rx, &b[i], 1000 + (uint64_t)i, &o);
    assert_int_equal(o.n_ok, 1);
    assert_int_equal(o.n_err, 0);
    assert_memory_equal(o.payload, pkt2 + 1, (size_t)n2 - 5);
    /* a CF after a gap longer than N_Cr is refused */
    for (int i = 0; i < 5; i++) deliver(&rx, &a[i], 5000 + (uint64_t)i, &o);
    deliver(&rx, &a[5], 5000 + FWI_ISOTP_N_CR_US + 10, &o);
    assert_int_equal(o.last_err, FWI_E_TIMEOUT);
}

static void test_single_frame_packets_and_malformed_pci(void **st)
{
    (void)st;
    uint8_t pkt[8], rbuf[64];
    int n = fwi_packet_build(0x06, (const uint8_t *)"\x01\x02", 2, pkt, sizeof pkt);
    assert_int_equal(n, 7);
    fwi_isotp_tx tx;
    fwi_can_frame f, fc;
    fwi_isotp_tx_init(&tx);
    assert_int_equal(fwi_isotp_tx_start(&tx, HOST_ID, pkt, (size_t)n, 0), FWI_OK);
    assert_int_equal(fwi_isotp_tx_next(&tx, 0, &f), FWI_ISOTP_TX_FRAME);
    assert_int_equal(f.data[0], 0x07);
    assert_memory_equal(f.data + 1, pkt, 7);
    assert_int_equal(fwi_isotp_tx_next(&tx, 0, &f), FWI_ISOTP_TX_DONE);
    fwi_isotp_rx rx;
    assert_int_equal(fwi_isotp_rx_init(&rx, rbuf, sizeof rbuf, RIG_ID, 0, 0), FWI_OK);
    fwi_isotp_rx_result r = fwi_isotp_rx_frame(&rx, &f, 0, &fc);
    assert_int_equal(r.status, FWI_OK);
    assert_int_equal(r.type, 0x06);
    assert_int_equal(r.len, 2);
    f.data[3] ^= 1;
    assert_int_equal(fwi_isotp_rx_frame(&rx, &f, 0, &fc).status, FWI_E_CRC);
    fwi_can_frame sf0 = {HOST_ID, 8, {0x00}}, sf_short = {HOST_ID, 3, {0x05, 1, 2}},
                  ff_short = {HOST_ID, 8, {0x10, 0x05}}, ff_dlc = {HOST_ID, 7, {0x10, 0x40}},
                  bad = {HOST_ID, 8, {0x40}}, cf = {HOST_ID, 8, {0x21}}, fcf = {HOST_ID, 3, {0x30}},
                  dlc9 = {HOST_ID, 9, {0x01}};
    assert_int_equal(fwi_isotp_rx_frame(&rx, &sf0, 0, &fc).status, FWI_E_FRAMING);
    assert_int_equal(fwi_isotp_rx_frame(&rx, &sf_short, 0, &fc).status, FWI_E_FRAMING);
    assert_int_equal(fwi_isotp_rx_frame(&rx, &ff_short, 0, &fc).status, FWI_E_FRAMING);
    assert_int_equal(fwi_isotp_rx_frame(&rx, &ff_dlc, 0, &fc).status, FWI_E_FRAMING);
    assert_int_equal(fwi_isotp_rx_frame(&rx, &bad, 0, &fc).status, FWI_E_FRAMING);
    assert_int_equal(fwi_isotp_rx_frame(&rx, &cf, 0, &fc).status, FWI_E_STATE);
    assert_int_equal(fwi_isotp_rx_frame(&rx, &fcf, 0, &fc).status, FWI_E_STATE);
    assert_int_equal(fwi_isotp_rx_frame(&rx, &dlc9, 0, &fc).status, FWI_E_FRAMING);
    assert_int_equal(fwi_isotp_rx_init(&rx, NULL, 64, RIG_ID, 0, 0), FWI_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gains_packet_round_trips_in_81_frames),
        cmocka_unit_test(test_block_size_and_stmin_are_honoured_by_the_sender),
        cmocka_unit_test(test_lost_duplicated_and_reordered_frames_are_refused_then_recovered),
        cmocka_unit_test(test_sixteen_lost_frames_or_a_corrupted_byte_fail_the_crc_or_never_complete),
        cmocka_unit_test(test_oversize_message_gets_overflow_and_the_sender_stops),
        cmocka_unit_test(test_sender_times_out_without_flow_control_and_limits_waits),
        cmocka_unit_test(test_new_first_frame_abandons_a_stale_reassembly),
        cmocka_unit_test(test_single_frame_packets_and_malformed_pci),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
