/* fwi_ctrl, the rules PROTOCOL.md states for an outside implementer: the order of the gains
 * checks and their reason codes, unused entries bitwise +0.0, boolean bytes, the counters by
 * cause in rig_status, and the report repeat until a heartbeat acknowledges it. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_ctrl.h"
#include "fwi_ctrl_rig.h"

typedef struct sink {
    gtmsg_ack_t acks[64];
    int n_acks;
    gtmsg_report_t reports[32];
    int n_reports;
} sink;

static int sink_send(void *user, uint8_t type, const uint8_t *p, size_t len)
{
    sink *s = (sink *)user;
    if (type == FWI_MSG_ACK) {
        assert_true(s->n_acks < 64);
        assert_int_equal(fwi_msg_decode(type, p, len, &s->acks[s->n_acks++]), FWI_OK);
    } else if (type == FWI_MSG_REPORT) {
        assert_true(s->n_reports < 32);
        assert_int_equal(fwi_msg_decode(type, p, len, &s->reports[s->n_reports++]), FWI_OK);
    }
    return 0;
}

static int sink_reset(void *user, const double *x0, int n_x)
{
    (void)user; (void)x0; (void)n_x;
    return 0;
}

static void start(fwi_ctrl *c, const fwi_ctrl_config *cfg, sink *s, int with_reset)
{
    memset(s, 0, sizeof *s);
    fwi_ctrl_io io = {sink_send, with_reset ? sink_reset : NULL, s};
    assert_int_equal(fwi_ctrl_init(c, cfg, &io, 0), FWI_OK);
}

static void expect_reject(fwi_ctrl *c, sink *s, gtmsg_gains_t *g, int reason)
{
    int n = s->n_acks;
    assert_int_equal(rig_deliver(c, FWI_MSG_GAINS, g, 0), reason);
    assert_int_equal(s->n_acks, n + 1);
    assert_false(s->acks[n].accepted);
    assert_int_equal(s->acks[n].reason, reason);
    assert_true(s->acks[n].seq == g->seq);
    assert_int_equal(fwi_ctrl_mode(c), FWI_MODE_IDLE);
}

/* PROTOCOL.md §6.4: the first failing step decides; unused entries must be +0.0 bitwise. */
static void test_validation_order_and_unused_entries_follow_the_documented_rules(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 0);
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g;
    int64_t seq = 1;
    rig_gains(&g, seq++, 1.0, 0.5, 10); g.K[0][5] = -0.0;
    expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.5, 10); g.x0[11] = -0.0;
    expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, 1.0, 0.5, 10); g.K[3][0] = NAN; /* NaN unused: DIMENSION, not NOT_FINITE */
    expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, NAN, 0.5, 10); g.K[1][0] = 1.0; /* both faults: the lower code wins */
    expect_reject(&c, &s, &g, FWI_REASON_DIMENSION);
    rig_gains(&g, seq++, NAN, 2000.0, 0); /* NOT_FINITE before GAIN_BOUND before HORIZON */
    expect_reject(&c, &s, &g, FWI_REASON_NOT_FINITE);
    rig_gains(&g, seq++, 1.0, 2000.0, 0);
    expect_reject(&c, &s, &g, FWI_REASON_GAIN_BOUND);
    rig_gains(&g, seq++, 1.0, 0.5, 0); g.x0[0] = 99.0;
    expect_reject(&c, &s, &g, FWI_REASON_X0_LIMIT);
    rig_gains(&g, seq++, 1.0, 0.5, 0);
    expect_reject(&c, &s, &g, FWI_REASON_HORIZON);
    /* +0.0 in every unused entry is fine */
    rig_gains(&g, seq++, 1.0, 0.5, 3);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    /* BUSY comes before every content check */
    rig_gains(&g, seq++, NAN, 0.5, 0); g.n_x = 3;
    int n = s.n_acks;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), FWI_REASON_BUSY);
    assert_int_equal(s.acks[n].reason, FWI_REASON_BUSY);
    /* a boolean byte other than 0/1 is undecodable: no ack, counted as bad fingerprint */
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    rig_gains(&g, seq++, 1.0, 0.5, 3);
    int len = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    buf[528] = 0x02; /* auth (PROTOCOL.md §2: payload byte 528) */
    n = s.n_acks;
    assert_int_equal(fwi_ctrl_on_message(&c, FWI_MSG_GAINS, buf, (size_t)len, 0), FWI_E_DECODE);
    assert_int_equal(s.n_acks, n);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_fingerprint, 1);
}

static void test_link_errors_and_rejections_are_counted_by_cause_in_the_status(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 0);
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    const int link[] = {FWI_E_CRC, FWI_E_CRC, FWI_E_FRAMING, FWI_E_TRUNCATED, FWI_E_SEQUENCE,
                        FWI_E_TIMEOUT, FWI_E_STATE, FWI_E_OVERSIZE};
    for (size_t i = 0; i < sizeof link / sizeof link[0]; i++)
        assert_int_equal(fwi_ctrl_link_error(&c, link[i]), FWI_OK);
    assert_int_equal(fwi_ctrl_link_error(&c, FWI_E_ARG), FWI_E_ARG);
    gtmsg_gains_t g; rig_gains(&g, 5, 1.0, 0.5, 3);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    rig_gains(&g, 4, 1.0, 0.5, 3);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), FWI_REASON_STALE_SEQ);
    g.rig_id = 9;
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), FWI_E_NOT_MINE);
    gtmsg_rig_status_t rs;
    fwi_ctrl_fill_status(&c, 0, &rs);
    assert_int_equal(rs.n_crc_errors, 2);
    assert_int_equal(rs.n_framing_errors, 5);
    assert_int_equal(rs.n_oversize, 1);
    assert_int_equal(rs.n_stale_seq, 1);
    assert_int_equal(rs.n_foreign_rig, 1);
    assert_int_equal(rs.n_auth_failures + rs.n_bad_fingerprint, 0);
    assert_int_equal(rs.n_bad_messages, 10);
    assert_int_equal(fwi_ctrl_link_error(NULL, FWI_E_CRC), FWI_E_ARG);
}

/* PROTOCOL.md §6.4: a report is repeated until a heartbeat (or newer gains) acknowledges it. */
static void test_report_repeats_until_a_heartbeat_acknowledges_it(void **st)
{
    (void)st;
    fwi_ctrl_config cfg; rig_config(&cfg, 0);
    cfg.report_repeat_us = 10000;
    fwi_ctrl c; sink s; start(&c, &cfg, &s, 1);
    gtmsg_gains_t g; rig_gains(&g, 3, 0.5, 0.5, 2);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, 0), 0);
    double x[2] = {0, 0}, u[1];
    uint64_t t = 0;
    for (int k = 0; k < 3; k++, t += 1000) fwi_ctrl_step(&c, x, t, u);
    assert_int_equal(s.n_reports, 1);
    assert_int_equal(s.reports[0].repeat, 0);
    for (int k = 0; k < 35; k++, t += 1000) fwi_ctrl_step(&c, x, t, u); /* 35 ms: 3 repeats */
    assert_int_equal(s.n_reports, 4);
    assert_int_equal(s.reports[3].repeat, 3);
    assert_true(s.reports[3].seq == 3 && s.reports[3].cost == s.reports[0].cost);
    /* a heartbeat acknowledging an older report does not stop it; one with seq 3 does */
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = 7; hb.seq = 1; hb.report_ack_seq = 2;
    assert_int_equal(rig_deliver(&c, FWI_MSG_HOST_HEARTBEAT, &hb, t), 0);
    for (int k = 0; k < 10; k++, t += 1000) fwi_ctrl_step(&c, x, t, u);
    assert_int_equal(s.n_reports, 5);
    hb.seq = 2; hb.report_ack_seq = 3;
    assert_int_equal(rig_deliver(&c, FWI_MSG_HOST_HEARTBEAT, &hb, t), 0);
    for (int k = 0; k < 50; k++, t += 1000) fwi_ctrl_step(&c, x, t, u);
    assert_int_equal(s.n_reports, 5);
    assert_int_equal(fwi_ctrl_get_stats(&c)->n_report_repeats, 4);
    /* newer gains acknowledge the previous report implicitly */
    rig_gains(&g, 4, 0.5, 0.5, 2);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, t), 0);
    for (int k = 0; k < 3; k++, t += 1000) fwi_ctrl_step(&c, x, t, u);
    assert_int_equal(s.n_reports, 6);
    rig_gains(&g, 5, 0.5, 0.5, 2);
    assert_int_equal(rig_deliver(&c, FWI_MSG_GAINS, &g, t), 0);
    for (int k = 0; k < 2; k++, t += 1000) fwi_ctrl_step(&c, x, t, u);
    for (int k = 0; k < 30; k++, t += 1000) fwi_ctrl_step(&c, x, t, u);
    assert_true(s.reports[s.n_reports - 1].seq == 5); /* seq 4's report was not repeated */
    for (int i = 0; i < s.n_reports; i++)
        if (s.reports[i].seq == 4) assert_int_equal(s.reports[i].repeat, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_validation_order_and_unused_entries_follow_the_documented_rules),
        cmocka_unit_test(test_link_errors_and_rejections_are_counted_by_cause_in_the_status),
        cmocka_unit_test(test_report_repeats_until_a_heartbeat_acknowledges_it),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
