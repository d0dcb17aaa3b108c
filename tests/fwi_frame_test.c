/* fwi_frame: COBS + CRC-32 serial framing, byte-exact vectors, corruption, chunking, resync. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_frame.h"

/* Reference COBS (non-incremental, written from the paper's description) for cross-checks. */
static size_t ref_cobs(const uint8_t *in, size_t n, uint8_t *out)
{
    size_t o = 0, code_pos = o++;
    uint8_t code = 1;
    for (size_t i = 0; i < n; i++) {
        if (in[i] == 0) {
            out[code_pos] = code; code_pos = o++; code = 1;
        } else {
            out[o++] = in[i];
            if (++code == 0xFF) { out[code_pos] = code; code_pos = o++; code = 1; }
        }
    }
    out[code_pos] = code;
    out[o++] = 0;
    return o;
}

static uint32_t lcg(uint32_t *s) { *s = *s * 1664525u + 1013904223u; return *s >> 8; }

/* Decodes everything in `in`, collecting OK frames (payload copies) and error counts. */
typedef struct got {
    int n_ok, n_err;
    uint8_t type[64];
    size_t len[64];
    uint8_t payload[64][FWI_PAYLOAD_MAX];
    int last_err;
} got;

static void feed(fwi_frame_decoder *d, const uint8_t *in, size_t n, got *g)
{
    while (n) {
        fwi_frame_result r = fwi_frame_decode(d, in, n);
        assert_true(r.consumed <= n);
        if (r.status == FWI_OK) {
            assert_true(g->n_ok < 64);
            g->type[g->n_ok] = r.type;
            g->len[g->n_ok] = r.len;
            memcpy(g->payload[g->n_ok], r.payload, r.len);
            g->n_ok++;
        } else if (r.status != FWI_FRAME_NEED_MORE) {
            g->n_err++;
            g->last_err = r.status;
        } else {
            assert_int_equal(r.consumed, n);
        }
        assert_true(r.consumed > 0);
        in += r.consumed;
        n -= r.consumed;
    }
}

static void test_encoding_matches_the_documented_byte_vector(void **st)
{
    (void)st;
    /* PROTOCOL.md §3 example: type 0x06, payload {0x00}: packet 06 00 17 83 B5 79. */
    const uint8_t payload[1] = {0x00};
    const uint8_t want[8] = {0x02, 0x06, 0x05, 0x17, 0x83, 0xB5, 0x79, 0x00};
    uint8_t buf[16];
    int n = fwi_frame_encode(0x06, payload, 1, buf, sizeof buf);
    assert_int_equal(n, 8);
    assert_memory_equal(buf, want, 8);
    uint8_t dbuf[32];
    fwi_frame_decoder d;
    assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
    fwi_frame_result r = fwi_frame_decode(&d, want, 8);
    assert_int_equal(r.status, FWI_OK);
    assert_int_equal(r.consumed, 8);
    assert_int_equal(r.type, 0x06);
    assert_int_equal(r.len, 1);
    assert_int_equal(r.payload[0], 0x00);
}

static void test_encoder_agrees_with_reference_cobs_and_worst_case_size(void **st)
{
    (void)st;
    static uint8_t payload[FWI_PAYLOAD_MAX], pkt[FWI_PACKET_MAX], want[FWI_FRAME_MAX],
        buf[FWI_FRAME_MAX];
    uint32_t seed = 1;
    const size_t lens[] = {0, 1, 2, 248, 249, 250, 253, 254, 255, 507, 508, 509, 561, 1000,
                           FWI_PAYLOAD_MAX};
    for (int pattern = 0; pattern < 3; pattern++) {
        for (size_t li = 0; li < sizeof lens / sizeof lens[0]; li++) {
            size_t n = lens[li];
            for (size_t i = 0; i < n; i++)
                payload[i] = pattern == 0 ? (uint8_t)(1 + i % 255)          /* no zeros */
                             : pattern == 1 ? 0                              /* all zeros */
                                            : (uint8_t)(lcg(&seed) % 4 == 0 ? 0 : lcg(&seed));
            int pn = fwi_packet_build(0x03, payload, n, pkt, sizeof pkt);
            assert_int_equal(pn, (int)n + 5);
            size_t wn = ref_cobs(pkt, (size_t)pn, want);
            int fn = fwi_frame_encode(0x03, payload, n, buf, sizeof buf);
            assert_int_equal(fn, (int)wn);
            assert_memory_equal(buf, want, wn);
            assert_true((size_t)fn <= FWI_FRAME_ENCODED_MAX(n));
            for (int i = 0; i < fn - 1; i++) assert_int_not_equal(buf[i], 0);
            assert_int_equal(buf[fn - 1], 0);
            /* the capacity bound is exact enough: one byte less than the worst case fails */
            assert_int_equal(fwi_frame_encode(0x03, payload, n, buf, FWI_FRAME_ENCODED_MAX(n) - 1),
                             FWI_E_CAPACITY);
        }
    }
    assert_int_equal(fwi_frame_encode(0x03, payload, FWI_PAYLOAD_MAX + 1, buf, sizeof buf),
                     FWI_E_ARG);
    /* the bounds PROTOCOL.md §3 states */
    assert_int_equal(FWI_RIG_FRAME_MAX, 727);   /* excite_t: 723-byte packet */
    assert_int_equal(FWI_FRAME_MAX, 1516);
    assert_int_equal(FWI_RIG_PACKET_MAX, 723);
    assert_int_equal(FWI_FRAME_ENCODED_MAX(fwi_msg_size(FWI_MSG_GAINS)), 570);
}

static int make_gains_frame(uint8_t *buf, size_t cap, int64_t seq, uint8_t *payload, int *plen)
{
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = 2; g.seq = seq; g.episode_id = 9; g.n_x = 4; g.n_u = 1;
    g.K[0][0] = -1.5; g.K[0][1] = 30.25; g.K[0][2] = -2.0; g.K[0][3] = 2.5;
    g.x0[0] = 0.785; g.horizon = 2500;
    *plen = fwi_msg_encode(FWI_MSG_GAINS, &g, payload, FWI_RIG_PAYLOAD_MAX);
    assert_int_equal(*plen, 561);
    int n = fwi_frame_encode(FWI_MSG_GAINS, payload, (size_t)*plen, buf, cap);
    assert_true(n > 561);
    return n;
}

static void test_gains_message_round_trips_through_a_frame(void **st)
{
    (void)st;
    uint8_t frame[FWI_RIG_FRAME_MAX], payload[FWI_RIG_PAYLOAD_MAX], dbuf[FWI_RIG_PACKET_MAX];
    int plen, n = make_gains_frame(frame, sizeof frame, 77, payload, &plen);
    fwi_frame_decoder d;
    assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
    fwi_frame_result r = fwi_frame_decode(&d, frame, (size_t)n);
    assert_int_equal(r.status, FWI_OK);
    assert_int_equal(r.type, FWI_MSG_GAINS);
    assert_int_equal(r.len, (size_t)plen);
    gtmsg_gains_t g;
    assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, r.payload, r.len, &g), FWI_OK);
    assert_true(g.seq == 77 && g.K[0][1] == 30.25 && g.horizon == 2500);
    assert_int_equal(d.n_frames, 1);
}

static void test_every_single_bit_flip_of_a_frame_is_detected(void **st)
{
    (void)st;
    uint8_t frame[FWI_RIG_FRAME_MAX], good[FWI_RIG_FRAME_MAX], payload[FWI_RIG_PAYLOAD_MAX];
    uint8_t gpayload[FWI_RIG_PAYLOAD_MAX], dbuf[FWI_RIG_PACKET_MAX];
    static uint8_t stream[2 * FWI_RIG_FRAME_MAX];
    static got g;
    int plen, gplen;
    int n = make_gains_frame(frame, sizeof frame, 5, payload, &plen);
    int gn = make_gains_frame(good, sizeof good, 6, gpayload, &gplen);
    long flips = 0;
    for (int bit = 0; bit < n * 8; bit++) {
        memcpy(stream, frame, (size_t)n);
        stream[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        memcpy(stream + n, good, (size_t)gn);
        fwi_frame_decoder d;
        assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
        memset(&g, 0, sizeof g);
        feed(&d, stream, (size_t)(n + gn), &g);
        /* the corrupted frame is never delivered; at most the following good frame is */
        assert_true(g.n_ok <= 1);
        if (g.n_ok == 1) {
            assert_int_equal(g.len[0], (size_t)gplen);
            assert_memory_equal(g.payload[0], gpayload, (size_t)gplen);
        }
        /* a flipped delimiter merges the two frames; otherwise the good one survives */
        if (bit / 8 != n - 1) assert_int_equal(g.n_ok, 1);
        assert_true(g.n_err >= 1);
        flips++;
    }
    assert_int_equal(flips, n * 8);
}

static void test_frames_split_at_every_byte_boundary_decode_once(void **st)
{
    (void)st;
    uint8_t frame[FWI_RIG_FRAME_MAX], payload[FWI_RIG_PAYLOAD_MAX], dbuf[FWI_RIG_PACKET_MAX];
    static got g;
    int plen, n = make_gains_frame(frame, sizeof frame, 5, payload, &plen);
    for (int k = 0; k <= n; k++) {
        fwi_frame_decoder d;
        assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
        memset(&g, 0, sizeof g);
        feed(&d, frame, (size_t)k, &g);
        assert_int_equal(g.n_ok, k == n ? 1 : 0);
        feed(&d, frame + k, (size_t)(n - k), &g);
        assert_int_equal(g.n_ok, 1);
        assert_int_equal(g.n_err, 0);
        assert_memory_equal(g.payload[0], payload, (size_t)plen);
    }
    /* one byte at a time, and zero-length calls in between */
    fwi_frame_decoder d;
    assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
    memset(&g, 0, sizeof g);
    for (int i = 0; i < n; i++) {
        fwi_frame_result r = fwi_frame_decode(&d, NULL, 0);
        assert_int_equal(r.status, FWI_FRAME_NEED_MORE);
        feed(&d, frame + i, 1, &g);
    }
    assert_int_equal(g.n_ok, 1);
}

static void test_random_chunking_of_a_long_stream_loses_nothing(void **st)
{
    (void)st;
    static uint8_t stream[40 * 200];
    static got g;
    uint8_t payloads[40][150];
    size_t lens[40], pos = 0;
    uint32_t seed = 42;
    for (int f = 0; f < 40; f++) {
        lens[f] = lcg(&seed) % 150;
        for (size_t i = 0; i < lens[f]; i++)
            payloads[f][i] = (uint8_t)(lcg(&seed) % 3 == 0 ? 0 : lcg(&seed));
        int n = fwi_frame_encode((uint8_t)(1 + f % 7), payloads[f], lens[f], stream + pos,
                                 sizeof stream - pos);
        assert_true(n > 0);
        pos += (size_t)n;
        if (f % 5 == 0) stream[pos++] = 0; /* extra flush delimiters are harmless */
    }
    for (int trial = 0; trial < 50; trial++) {
        uint8_t dbuf[200];
        fwi_frame_decoder d;
        assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
        memset(&g, 0, sizeof g);
        size_t at = 0;
        while (at < pos) {
            size_t c = 1 + lcg(&seed) % 97;
            if (c > pos - at) c = pos - at;
            feed(&d, stream + at, c, &g);
            at += c;
        }
        assert_int_equal(g.n_ok, 40);
        assert_int_equal(g.n_err, 0);
        for (int f = 0; f < 40; f++) {
            assert_int_equal(g.type[f], 1 + f % 7);
            assert_int_equal(g.len[f], lens[f]);
            assert_memory_equal(g.payload[f], payloads[f], lens[f]);
        }
    }
}

static void test_garbage_between_frames_is_rejected_and_decoding_resynchronises(void **st)
{
    (void)st;
    uint8_t frame[64], dbuf[64];
    static uint8_t stream[4096];
    static got g;
    const uint8_t pl[4] = {1, 0, 2, 0};
    int n = fwi_frame_encode(FWI_MSG_HOST_HEARTBEAT, pl, 4, frame, sizeof frame);
    uint32_t seed = 7;
    size_t pos = 0;
    int expected = 0;
    for (int round = 0; round < 30; round++) {
        size_t gl = lcg(&seed) % 100;
        for (size_t i = 0; i < gl; i++) stream[pos++] = (uint8_t)lcg(&seed);
        stream[pos++] = 0; /* the resync point a sender provides after garbage */
        memcpy(stream + pos, frame, (size_t)n);
        pos += (size_t)n;
        expected++;
    }
    fwi_frame_decoder d;
    assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
    memset(&g, 0, sizeof g);
    feed(&d, stream, pos, &g);
    assert_int_equal(g.n_ok, expected); /* every real frame got through */
    assert_true(g.n_err > 0);          /* and the garbage was reported, not delivered */
    for (int f = 0; f < g.n_ok; f++) {
        assert_int_equal(g.len[f], 4);
        assert_memory_equal(g.payload[f], pl, 4);
    }
}

static void test_oversized_and_truncated_frames_are_rejected(void **st)
{
    (void)st;
    uint8_t big[600], frame[FWI_FRAME_ENCODED_MAX(600)], small[32], dbuf[64];
    static got g;
    memset(big, 0x55, sizeof big);
    int n = fwi_frame_encode(0x01, big, sizeof big, frame, sizeof frame);
    int sn = fwi_frame_encode(0x06, big, 10, small, sizeof small);
    fwi_frame_decoder d;
    assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
    memset(&g, 0, sizeof g);
    fwi_frame_result r = fwi_frame_decode(&d, frame, (size_t)n);
    assert_int_equal(r.status, FWI_E_OVERSIZE);
    assert_true(r.consumed < (size_t)n); /* reported as soon as it overflows */
    feed(&d, frame + r.consumed, (size_t)n - r.consumed, &g);
    assert_int_equal(g.n_ok + g.n_err, 0); /* the rest of it is skipped silently */
    feed(&d, small, (size_t)sn, &g);
    assert_int_equal(g.n_ok, 1);
    /* fewer than 5 decoded bytes */
    const uint8_t tiny[] = {0x04, 0x01, 0x02, 0x03, 0x00};
    r = fwi_frame_decode(&d, tiny, sizeof tiny);
    assert_int_equal(r.status, FWI_E_TRUNCATED);
    /* a delimiter inside a COBS block */
    uint8_t cut[32];
    memcpy(cut, small, (size_t)sn);
    cut[sn - 3] = 0x00;
    r = fwi_frame_decode(&d, cut, (size_t)sn - 2);
    assert_int_equal(r.status, FWI_E_FRAMING);
    /* a frame with its last data byte lost */
    memcpy(cut, small, (size_t)sn);
    cut[sn - 2] = 0x00;
    r = fwi_frame_decode(&d, cut, (size_t)sn - 1);
    assert_true(r.status == FWI_E_FRAMING || r.status == FWI_E_CRC);
    /* the decoder still works */
    r = fwi_frame_decode(&d, small, (size_t)sn);
    assert_int_equal(r.status, FWI_OK);
    assert_int_equal(fwi_frame_decoder_init(&d, dbuf, 4), FWI_E_ARG);
    assert_int_equal(fwi_frame_decoder_init(&d, NULL, 64), FWI_E_ARG);
}

static void test_reset_drops_a_partial_frame(void **st)
{
    (void)st;
    uint8_t small[32], dbuf[64];
    const uint8_t pl[3] = {9, 8, 7};
    int sn = fwi_frame_encode(0x06, pl, 3, small, sizeof small);
    fwi_frame_decoder d;
    assert_int_equal(fwi_frame_decoder_init(&d, dbuf, sizeof dbuf), FWI_OK);
    fwi_frame_result r = fwi_frame_decode(&d, small, 4);
    assert_int_equal(r.status, FWI_FRAME_NEED_MORE);
    fwi_frame_decoder_reset(&d);
    r = fwi_frame_decode(&d, small, (size_t)sn);
    assert_int_equal(r.status, FWI_OK);
    assert_memory_equal(r.payload, pl, 3);
}

/* PROTOCOL.md §3: a packet ending right after 254 non-zero bytes is closed by a final 01 block;
 * a receiver also takes the form without it, to the same packet. */
static void test_final_block_after_a_255_block_is_emitted_and_both_forms_decode(void **st)
{
    (void)st;
    /* type 0x06 + 249 non-zero payload bytes + CRC = a packet of exactly 254 non-zero bytes
     * (pick a fill byte whose CRC has no zero byte) */
    uint8_t pl[249], frame[300];
    for (uint8_t fill = 1;; fill++) {
        memset(pl, fill, sizeof pl);
        uint32_t c = fwi_crc32(fwi_crc32(0, "\x06", 1), pl, sizeof pl);
        if ((c & 0xFF) && (c >> 8 & 0xFF) && (c >> 16 & 0xFF) && (c >> 24)) break;
    }
    int n = fwi_frame_encode(0x06, pl, sizeof pl, frame, sizeof frame);
    assert_int_equal(n, 1 + 254 + 1 + 1);
    assert_int_equal(frame[0], 0xFF);
    assert_int_equal(frame[255], 0x01);
    assert_int_equal(frame[256], 0x00);
    uint8_t rx[FWI_PACKET_MAX];
    fwi_frame_decoder d;
    assert_int_equal(fwi_frame_decoder_init(&d, rx, sizeof rx), FWI_OK);
    fwi_frame_result r = fwi_frame_decode(&d, frame, (size_t)n);
    assert_int_equal(r.status, FWI_OK);
    assert_int_equal((int)r.len, (int)sizeof pl);
    assert_memory_equal(r.payload, pl, sizeof pl);
    /* without the final 01 block */
    frame[255] = 0x00;
    r = fwi_frame_decode(&d, frame, 256);
    assert_int_equal(r.status, FWI_OK);
    assert_int_equal((int)r.len, (int)sizeof pl);
    assert_memory_equal(r.payload, pl, sizeof pl);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encoding_matches_the_documented_byte_vector),
        cmocka_unit_test(test_encoder_agrees_with_reference_cobs_and_worst_case_size),
        cmocka_unit_test(test_gains_message_round_trips_through_a_frame),
        cmocka_unit_test(test_every_single_bit_flip_of_a_frame_is_detected),
        cmocka_unit_test(test_frames_split_at_every_byte_boundary_decode_once),
        cmocka_unit_test(test_random_chunking_of_a_long_stream_loses_nothing),
        cmocka_unit_test(test_garbage_between_frames_is_rejected_and_decoding_resynchronises),
        cmocka_unit_test(test_oversized_and_truncated_frames_are_rejected),
        cmocka_unit_test(test_reset_drops_a_partial_frame),
        cmocka_unit_test(test_final_block_after_a_255_block_is_emitted_and_both_forms_decode),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
