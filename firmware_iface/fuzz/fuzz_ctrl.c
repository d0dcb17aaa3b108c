/* libFuzzer harness: message decode + fwi_ctrl_on_message + fwi_ctrl_step under arbitrary
 * input. The input is a script of records: op byte then arguments. Ops: raw message bytes to
 * on_message; a structured gains or excite message built from fuzz bytes (valid fingerprint,
 * so the validation paths are reached) optionally signed; a heartbeat; a step with fuzz state
 * (and fuzz raw counts); time jumps. Invariants checked on every step: u finite and inside
 * [u_min, u_max]; mode one of the five; every report answers an accepted seq; no seq is reported twice except as the stored
 * duplicate (identical bytes); acks answer the message just delivered; IDLE outputs 0 unless
 * the configuration holds. The first byte picks the configuration: bit 0 authentication, bit 1
 * the teleport hook, bit 3 homing without actuation, else bit 2 position homing along a ramp
 * with a hold between episodes. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fwi_ctrl.h"

typedef struct watch {
    int64_t accepted[64];
    int n_accepted;
    int64_t reported[64];
    uint8_t reports[64][201]; /* encoded: structs have padding, bytes do not */
    int n_reported;
    int n_acks;
} watch;

static watch W;

static int sink(void *user, uint8_t type, const uint8_t *p, size_t len)
{
    (void)user;
    if (fwi_msg_size(type) != (int)len) abort();
    if (type == FWI_MSG_ACK) {
        gtmsg_ack_t a;
        if (fwi_msg_decode(type, p, len, &a) != FWI_OK) abort();
        if (a.accepted && a.reason != 0) abort();
        if (a.accepted && W.n_accepted < 64) {
            int seen = 0;
            for (int i = 0; i < W.n_accepted; i++) seen |= W.accepted[i] == a.seq;
            if (!seen) W.accepted[W.n_accepted++] = a.seq;
        }
        W.n_acks++;
    } else if (type == FWI_MSG_REPORT) {
        gtmsg_report_t r;
        if (fwi_msg_decode(type, p, len, &r) != FWI_OK) abort();
        int ok = 0;
        for (int i = 0; i < W.n_accepted; i++) ok |= W.accepted[i] == r.seq;
        if (!ok && W.n_accepted < 64) abort(); /* a report for gains never accepted */
        for (int i = 0; i < W.n_reported; i++)
            if (W.reported[i] == r.seq &&
                memcmp(W.reports[i], p, len - FWI_AUTH_OFF_FLAG - 4) != 0) /* repeat, tag differ */
                abort();
        if (W.n_reported < 64 && len == sizeof W.reports[0]) {
            W.reported[W.n_reported] = r.seq;
            memcpy(W.reports[W.n_reported++], p, len);
        }
        if (r.abort_reason < 0 || r.abort_reason >= FWI_REASON_COUNT) abort();
    } else if (type != FWI_MSG_RIG_STATE && type != FWI_MSG_RIG_STATUS) {
        abort();
    }
    return 0;
}

static int reset(void *user, const double *x0, int n_x)
{
    (void)user;
    (void)x0;
    return n_x == 2 ? 0 : -1;
}

static double take_double(const uint8_t **p, size_t *n)
{
    int64_t v = 0;
    for (int i = 0; i < 2 && *n; i++, (*p)++, (*n)--) v = (v << 8) | **p;
    if (v == 0xFFFF) return NAN;
    if (v == 0xFFFE) return INFINITY;
    return ((double)v - 32768.0) / 1024.0; /* -32 .. 32 */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint8_t key[] = "fuzz-key";
    memset(&W, 0, sizeof W);
    fwi_ctrl_config cfg;
    fwi_ctrl_config_default(&cfg);
    cfg.rig_id = 3;
    cfg.n_x = 2;
    cfg.n_u = 1;
    memset(cfg.Q, 0, sizeof cfg.Q);
    cfg.Q[0] = 1.0; cfg.Q[3] = 1.0; cfg.R[0] = 0.1;
    cfg.u_min[0] = -2.0; cfg.u_max[0] = 3.0;
    cfg.x_min[0] = -10; cfg.x_max[0] = 10; cfg.x_min[1] = -10; cfg.x_max[1] = 10;
    cfg.k_abs_max = 20.0;
    cfg.horizon_max = 50;
    cfg.heartbeat_timeout_us = 5000;
    cfg.has_safe = 1; cfg.K_safe[0] = 1.0; cfg.K_safe[1] = 0.5;
    cfg.homing_timeout_us = 20000;
    cfg.homing_settle_ticks = 2;
    cfg.homing_tol[0] = cfg.homing_tol[1] = 1.0;
    cfg.status_period_us = 3000;
    if (size && (data[0] & 1)) {
        cfg.auth_required = 1;
        memcpy(cfg.key, key, sizeof key - 1);
        cfg.key_len = sizeof key - 1;
    }
    if (size && (data[0] & 8)) {        /* physical homing without actuation */
        cfg.home.kind = FWI_HOME_NONE;
    } else if (size && (data[0] & 4)) { /* position homing along a ramp, hold in IDLE */
        cfg.home.hold = 1;
        cfg.home.ramp_rate[0] = 2.0;
    }
    fwi_ctrl c;
    fwi_ctrl_io io = {sink, (size && (data[0] & 2)) ? reset : NULL, NULL};
    if (fwi_ctrl_init(&c, &cfg, &io, 0) != FWI_OK) abort();
    uint64_t now = 0;
    int64_t hb_seq = 0;
    const uint8_t *p = size ? data + 1 : data;
    size_t n = size ? size - 1 : 0;
    static uint8_t msg[FWI_RIG_PAYLOAD_MAX];
    while (n) {
        uint8_t op = *p++;
        n--;
        switch (op % 7) {
        case 0: { /* raw bytes as a message: a type byte, then a payload */
            size_t len = n ? (size_t)(*p++ % 80) : 0;
            if (n) n--;
            if (len > n) len = n;
            const uint8_t type = len ? p[0] : 0;
            (void)fwi_ctrl_on_message(&c, type, len ? p + 1 : NULL, len ? len - 1 : 0, now);
            p += len; n -= len;
            break;
        }
        case 1: { /* structured gains */
            gtmsg_gains_t g;
            memset(&g, 0, sizeof g);
            g.rig_id = (n && (*p & 0x80)) ? 4 : 3;
            g.seq = n ? (*p & 0x1F) : 1;
            if (n) { p++; n--; }
            g.episode_id = 7;
            g.n_x = 2; g.n_u = 1;
            if (n && (*p & 0x40)) g.n_x = (*p & 0x0F);
            if (n) { p++; n--; }
            g.K[0][0] = take_double(&p, &n);
            g.K[0][1] = take_double(&p, &n);
            g.x0[0] = take_double(&p, &n);
            g.x0[1] = take_double(&p, &n);
            g.horizon = n ? (int32_t)(*p % 64) - 2 : 5;
            if (n) { p++; n--; }
            g.cost_budget = take_double(&p, &n);
            if (cfg.auth_required && n && (*p & 1))
                if (fwi_auth_sign_gains(&g, key, sizeof key - 1, c.auth.active.nh, c.auth.active.nr))
                    abort();
            int flip = n && (*p & 2);
            if (n) { p++; n--; }
            const int len = fwi_msg_encode(FWI_MSG_GAINS, &g, msg, sizeof msg);
            if (len != fwi_msg_size(FWI_MSG_GAINS)) abort();
            if (flip && n) { msg[*p % len] ^= 0x10; p++; n--; }
            int acks = W.n_acks;
            int r = fwi_ctrl_on_message(&c, FWI_MSG_GAINS, msg, (size_t)len, now);
            if (r >= 0 && W.n_acks == acks) abort(); /* an answer was promised */
            break;
        }
        case 6: { /* structured excite */
            gtmsg_excite_t e;
            fwi_excite_fill(&e, &cfg);
            e.rig_id = (n && (*p & 0x80)) ? 4 : 3;
            e.seq = n ? (*p & 0x1F) : 1;
            if (n) { p++; n--; }
            e.experiment_id = 9;
            if (n && (*p & 0x40)) e.n_u = (*p & 0x07);
            e.signal = n ? (*p >> 3) % 5 : 1;
            e.has_gain = n && (*p & 0x80);
            if (n) { p++; n--; }
            e.amplitude[0] = take_double(&p, &n);
            if (e.has_gain) { e.K[0][0] = take_double(&p, &n); e.K[0][1] = take_double(&p, &n); }
            e.x0[1] = take_double(&p, &n);
            e.x_limit[1] = take_double(&p, &n);
            e.f_max_hz = take_double(&p, &n);
            e.n_sines = n ? (*p % 20) : 4;
            e.hold_ticks = n ? (*p % 4) : 1;
            e.duration = n ? (int32_t)(*p % 64) - 2 : 5;
            e.seed = n ? *p : 0;
            if (n) { p++; n--; }
            if (cfg.auth_required && n && (*p & 1) &&
                fwi_auth_sign_excite(&e, key, sizeof key - 1, c.auth.active.nh, c.auth.active.nr))
                abort();
            int flip = n && (*p & 2);
            if (n) { p++; n--; }
            const int len = fwi_msg_encode(FWI_MSG_EXCITE, &e, msg, sizeof msg);
            if (len != fwi_msg_size(FWI_MSG_EXCITE)) abort();
            if (flip && n) { msg[*p % len] ^= 0x10; p++; n--; }
            int acks = W.n_acks;
            int r = fwi_ctrl_on_message(&c, FWI_MSG_EXCITE, msg, (size_t)len, now);
            if (r >= 0 && W.n_acks == acks) abort();
            break;
        }
        case 2: { /* heartbeat */
            gtmsg_host_heartbeat_t hb;
            memset(&hb, 0, sizeof hb);
            hb.rig_id = 3;
            hb.seq = ++hb_seq;
            int hn = fwi_msg_encode(FWI_MSG_HOST_HEARTBEAT, &hb, msg, sizeof msg);
            if (hn < 0) abort();
            if (cfg.auth_required) { /* a host in the rig's session, or its hello */
                static const uint8_t nh[FWI_NONCE_LEN] = {9}, zero[FWI_NONCE_LEN] = {0};
                const fwi_auth_session *s = c.auth.active.valid    ? &c.auth.active
                                            : c.auth.pending.valid ? &c.auth.pending
                                                                   : NULL;
                if (fwi_auth_seal(FWI_MSG_HOST_HEARTBEAT, msg, (size_t)hn, key,
                                  sizeof key - 1, s ? s->nh : nh, s ? s->nr : zero) != FWI_OK)
                    abort();
            }
            if (fwi_ctrl_on_message(&c, FWI_MSG_HOST_HEARTBEAT, msg, (size_t)hn, now) != 0) abort();
            break;
        }
        case 3:
        case 4: { /* steps */
            int k = 1 + (op >> 4);
            double x[2];
            x[0] = take_double(&p, &n);
            x[1] = take_double(&p, &n);
            for (int i = 0; i < k; i++) {
                double u[1] = {NAN};
                now += 1000;
                fwi_ctrl_raw raw = {(int32_t)(op & 3), {(int32_t)op, -1, 0, 0}, op, 0};
                int m = fwi_ctrl_step_raw(&c, x, &raw, now, u);
                if (m < FWI_MODE_IDLE || m > FWI_MODE_EXCITING) abort();
                if (!isfinite(u[0]) || u[0] < cfg.u_min[0] || u[0] > cfg.u_max[0]) abort();
                if (m == FWI_MODE_IDLE && c.mode == FWI_MODE_IDLE && u[0] != 0.0 &&
                    !cfg.home.hold) {
                    /* idle after the tick: either an idle tick (0) or the report tick (0) */
                    abort();
                }
            }
            break;
        }
        case 5: /* time jump */
            now += (uint64_t)(n ? *p : 0) * 100;
            if (n) { p++; n--; }
            break;
        }
    }
    return 0;
}
