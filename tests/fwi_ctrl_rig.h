/* The small test rig the fwi_ctrl tests share: rig 7, 2 states, 1 input, Q = diag(2, 3),
 * R = 0.5, |u| <= 1, |x_i| <= 5, |K| <= 50, no periodic status; messages delivered as the
 * link delivers them (type byte + encoded payload). Each test keeps its own sink. */
#ifndef GT_TESTS_FWI_CTRL_RIG_H
#define GT_TESTS_FWI_CTRL_RIG_H

#include <stdint.h>
#include <string.h>

#include "fwi_ctrl.h"

/* watchdog_us: the heartbeat timeout (0 = none). */
static inline void rig_config(fwi_ctrl_config *c, uint64_t watchdog_us)
{
    fwi_ctrl_config_default(c);
    c->rig_id = 7;
    c->n_x = 2;
    c->n_u = 1;
    memset(c->Q, 0, sizeof c->Q);
    c->Q[0] = 2.0; c->Q[3] = 3.0;
    c->R[0] = 0.5;
    c->u_min[0] = -1.0; c->u_max[0] = 1.0;
    c->x_min[0] = c->x_min[1] = -5.0;
    c->x_max[0] = c->x_max[1] = 5.0;
    c->heartbeat_timeout_us = watchdog_us;
    c->status_period_us = 0;
    c->k_abs_max = 50.0;
}

/* What fwi_ctrl_on_message returns for msg of type. */
static inline int rig_deliver(fwi_ctrl *c, int type, const void *msg, uint64_t now)
{
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, msg, buf, sizeof buf);
    assert_true(n > 0);
    return fwi_ctrl_on_message(c, (uint8_t)type, buf, (size_t)n, now);
}

/* An unsigned host heartbeat at now; the controller must take it. */
static inline void rig_heartbeat(fwi_ctrl *c, uint64_t now)
{
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = 7; hb.seq = 1; hb.host_time_us = (int64_t)now;
    assert_int_equal(rig_deliver(c, FWI_MSG_HOST_HEARTBEAT, &hb, now), 0);
}

/* Gains K = [k0 k1] for episode seq (id 100 + seq) from x0 = (1, -0.5). */
static inline void rig_gains(gtmsg_gains_t *g, int64_t seq, double k0, double k1, int32_t horizon)
{
    memset(g, 0, sizeof *g);
    g->rig_id = 7; g->seq = seq; g->episode_id = 100 + seq;
    g->n_x = 2; g->n_u = 1;
    g->K[0][0] = k0; g->K[0][1] = k1;
    g->x0[0] = 1.0; g->x0[1] = -0.5;
    g->horizon = horizon;
}

#endif
