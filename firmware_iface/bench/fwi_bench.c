/* make bench (bench-fwi): host-side timings of the firmware_iface hot paths. Prints one line per
 * measurement: name, per-operation time, operations. Host x86-64 numbers only: the Cortex-M4F
 * target (soft-float double) is not measured here. */
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "fwi.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static volatile size_t sink_bytes;
static int sink(void *user, uint8_t type, const uint8_t *p, size_t len)
{
    (void)user; (void)type; (void)p;
    sink_bytes += len;
    return 0;
}
static int reset(void *user, const double *x0, int n_x) { (void)user; (void)x0; (void)n_x; return 0; }

static void bench_step(int nx, int nu, int decimation)
{
    static fwi_ctrl c;
    fwi_ctrl_config cfg;
    fwi_ctrl_config_default(&cfg);
    cfg.n_x = nx; cfg.n_u = nu;
    memset(cfg.Q, 0, sizeof cfg.Q); memset(cfg.R, 0, sizeof cfg.R);
    for (int i = 0; i < nx; i++) cfg.Q[i * nx + i] = 1.0;
    for (int i = 0; i < nu; i++) cfg.R[i * nu + i] = 0.1;
    cfg.heartbeat_timeout_us = 0;
    cfg.horizon_max = 100000000;
    cfg.state_decimation = (uint32_t)decimation;
    fwi_ctrl_io io = {sink, reset, NULL};
    if (fwi_ctrl_init(&c, &cfg, &io, 0) != FWI_OK) { puts("init failed"); return; }
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = 1; g.seq = 1; g.n_x = nx; g.n_u = nu; g.horizon = 100000000;
    for (int i = 0; i < nu; i++) for (int j = 0; j < nx; j++) g.K[i][j] = 0.01 * (i + j);
    uint8_t msg[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, msg, sizeof msg);
    if (n < 0 || fwi_ctrl_on_message(&c, FWI_MSG_GAINS, msg, (size_t)n, 0) != 0) { puts("gains refused"); return; }
    double x[FWI_MAX_NX] = {0}, u[FWI_MAX_NU];
    const int N = 2000000;
    double t0 = now_s();
    for (int k = 0; k < N; k++) {
        x[k % nx] = 1e-3 * (k & 1023);
        (void)fwi_ctrl_step(&c, x, (uint64_t)k * 1000, u);
    }
    double dt = now_s() - t0;
    printf("fwi_ctrl_step n_x=%d n_u=%d rig_state %s: %.1f ns/tick (%d ticks)\n", nx, nu,
           decimation ? "every tick" : "off", 1e9 * dt / N, N);
}

static void bench_frame(void)
{
    uint8_t pl[FWI_RIG_PAYLOAD_MAX], frame[FWI_RIG_FRAME_MAX], buf[FWI_RIG_PACKET_MAX];
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.n_x = 12; g.n_u = 4;
    for (int i = 0; i < 4; i++) for (int j = 0; j < 12; j++) g.K[i][j] = 0.5 + i - j;
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, pl, sizeof pl);
    fwi_frame_decoder d;
    if (fwi_frame_decoder_init(&d, buf, sizeof buf) != FWI_OK) return;
    const int N = 200000;
    double t0 = now_s();
    size_t bytes = 0;
    for (int k = 0; k < N; k++) {
        pl[20] = (uint8_t)k;
        int fn = fwi_frame_encode(FWI_MSG_GAINS, pl, (size_t)n, frame, sizeof frame);
        fwi_frame_result r = fwi_frame_decode(&d, frame, (size_t)fn);
        if (r.status != FWI_OK) { puts("frame failed"); return; }
        bytes += (size_t)fn;
    }
    double dt = now_s() - t0;
    printf("serial frame encode+decode of gains (%d B payload): %.2f us/frame, %.0f MB/s (%d frames)\n",
           n, 1e6 * dt / N, bytes / dt / 1e6, N);
}

static void bench_isotp_and_hmac(void)
{
    uint8_t pl[FWI_RIG_PAYLOAD_MAX], pkt[FWI_RIG_PACKET_MAX], rb[FWI_RIG_PACKET_MAX];
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.n_x = 12; g.n_u = 4;
    const uint8_t key[32] = {1, 2, 3};
    const uint8_t nh[FWI_NONCE_LEN] = {4}, nr[FWI_NONCE_LEN] = {5};
    if (fwi_auth_sign_gains(&g, key, sizeof key, nh, nr) != FWI_OK) return;
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, pl, sizeof pl);
    int pn = fwi_packet_build(FWI_MSG_GAINS, pl, (size_t)n, pkt, sizeof pkt);
    const int N = 100000;
    double t0 = now_s();
    for (int k = 0; k < N; k++) {
        fwi_isotp_tx tx;
        fwi_isotp_rx rx;
        fwi_isotp_tx_init(&tx);
        if (fwi_isotp_rx_init(&rx, rb, sizeof rb, 0x381, 0, 0) != FWI_OK) return;
        if (fwi_isotp_tx_start(&tx, 0x301, pkt, (size_t)pn, 0) != FWI_OK) return;
        fwi_can_frame f, fc;
        int done = 0;
        while (!done) {
            int s = fwi_isotp_tx_next(&tx, 0, &f);
            if (s != FWI_ISOTP_TX_FRAME) { puts("isotp stalled"); return; }
            fwi_isotp_rx_result r = fwi_isotp_rx_frame(&rx, &f, 0, &fc);
            if (r.send_fc) (void)fwi_isotp_tx_on_fc(&tx, &fc, 0);
            if (r.status == FWI_OK) done = 1;
        }
    }
    double dt = now_s() - t0;
    printf("ISO-TP segment+reassemble of gains (%d B packet, 81 frames): %.2f us/message (%d)\n", pn,
           1e6 * dt / N, N);
    t0 = now_s();
    int ok = 0;
    for (int k = 0; k < N; k++) ok += fwi_auth_check(FWI_MSG_GAINS, pl, (size_t)n, key, sizeof key, nh, nr) == FWI_OK;
    dt = now_s() - t0;
    printf("HMAC-SHA256 verify of gains: %.2f us/message (%d, %d verified)\n", 1e6 * dt / N, N, ok);
}

int main(void)
{
    bench_step(4, 1, 1);
    bench_step(12, 4, 1);
    bench_step(12, 4, 0);
    bench_frame();
    bench_isotp_and_hmac();
    return 0;
}
