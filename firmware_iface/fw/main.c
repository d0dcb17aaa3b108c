/* The firmware-check image: what a Qube rig's controller runs, with the peripherals reduced to
 * memory-mapped registers (addresses of a generic MCU, never executed here). It links every
 * firmware_iface module the way a real rig uses them: serial frames in and out, ISO-TP on CAN,
 * the controller with HMAC authentication (gains and excitation experiments), the Qube SPI codec
 * and the estimator (counts and tachometer → state, raw counts streamed), so that the sizes and
 * the symbol check cover the real call graph. All state is static: nothing is allocated.
 * The rig id and key come from the key block (fwi_auth.h) in the last flash page, written per
 * rig with `fwi-tool keyblock` and flashed separately: the image itself holds no key. */
#include <stdint.h>
#include <string.h>

#include "fwi.h"

#define REG(addr) (*(volatile uint32_t *)(addr))
#define UART_DR REG(0x40004404u)
#define UART_SR REG(0x40004400u)
#define SPI_DR REG(0x4001300Cu)
#define CAN_TX REG(0x40006580u)
#define CAN_RX REG(0x400065B0u)
#define CAN_RX_ID REG(0x400065B4u)
#define RNG_DR REG(0x50060808u)   /* hardware random number generator: the boot's nonce seed */

/* The key block's flash page (cortex_m4.ld: a NOLOAD region the image never writes). */
extern const uint8_t fwi_key_block[FWI_KEY_BLOCK_LEN];

static fwi_ctrl ctrl;
static fwi_frame_decoder uart_dec;
static uint8_t uart_rx[FWI_RIG_PACKET_MAX];
static uint8_t uart_tx[FWI_RIG_FRAME_MAX];
static fwi_isotp_rx can_rx;
static fwi_isotp_tx can_tx;
static uint8_t can_rx_buf[FWI_RIG_PACKET_MAX];
static uint8_t can_tx_buf[FWI_RIG_PACKET_MAX];
static volatile uint64_t now_us;
static volatile int use_can;
static fwi_est est;
static double x_meas[4];

static void can_put(const fwi_can_frame *f)
{
    CAN_TX = f->id;
    for (int i = 0; i < 8; i++) CAN_TX = f->data[i];
}

static int link_send(void *user, uint8_t type, const uint8_t *payload, size_t len)
{
    (void)user;
    if (use_can) {
        if (fwi_isotp_tx_busy(&can_tx)) return -1; /* one message in flight; status retries */
        int n = fwi_packet_build(type, payload, len, can_tx_buf, sizeof can_tx_buf);
        if (n < 0) return n;
        return fwi_isotp_tx_start(&can_tx, FWI_CAN_ID_RIG_TO_HOST(ctrl.cfg.rig_id), can_tx_buf,
                                  (size_t)n, now_us);
    }
    int n = fwi_frame_encode(type, payload, len, uart_tx, sizeof uart_tx);
    if (n < 0) return n;
    for (int i = 0; i < n; i++) {
        while (!(UART_SR & 0x80u)) {}
        UART_DR = uart_tx[i];
    }
    return 0;
}

static void poll_links(void)
{
    while (UART_SR & 0x20u) {
        uint8_t b = (uint8_t)UART_DR;
        fwi_frame_result r = fwi_frame_decode(&uart_dec, &b, 1);
        if (r.status == FWI_OK) (void)fwi_ctrl_on_message(&ctrl, r.type, r.payload, r.len, now_us);
        else if (r.status < 0) (void)fwi_ctrl_link_error(&ctrl, r.status);
    }
    if (CAN_RX_ID == FWI_CAN_ID_HOST_TO_RIG(ctrl.cfg.rig_id)) {
        fwi_can_frame f, fc;
        f.id = CAN_RX_ID;
        f.dlc = 8;
        for (int i = 0; i < 8; i++) f.data[i] = (uint8_t)CAN_RX;
        if (fwi_isotp_is_fc(&f)) {
            (void)fwi_isotp_tx_on_fc(&can_tx, &f, now_us);
        } else {
            fwi_isotp_rx_result r = fwi_isotp_rx_frame(&can_rx, &f, now_us, &fc);
            if (r.send_fc) can_put(&fc);
            if (r.status == FWI_OK)
                (void)fwi_ctrl_on_message(&ctrl, r.type, r.payload, r.len, now_us);
            else if (r.status < 0)
                (void)fwi_ctrl_link_error(&ctrl, r.status);
        }
    }
    fwi_can_frame out;
    while (fwi_isotp_tx_next(&can_tx, now_us, &out) == FWI_ISOTP_TX_FRAME) can_put(&out);
    if (fwi_isotp_rx_poll(&can_rx, now_us) != FWI_OK)
        (void)fwi_ctrl_link_error(&ctrl, FWI_E_TIMEOUT);
}

/* 1 kHz control tick: read the Qube, step the controller, write the motor command. */
void fwi_systick_handler(void)
{
    uint8_t tx[FWI_QUBE_FRAME_LEN], rx[FWI_QUBE_FRAME_LEN];
    double u[FWI_MAX_NU];
    for (int i = 0; i < FWI_QUBE_FRAME_LEN; i++) rx[i] = (uint8_t)SPI_DR;
    fwi_qube_status st;
    fwi_ctrl_raw raw;
    memset(&raw, 0, sizeof raw);
    if (fwi_qube_unpack(rx, sizeof rx, &st) == FWI_OK) {
        fwi_est_update(&est, st.enc, fwi_qube_tach_counts_per_s(st.tach), x_meas);
        raw.n_enc = 2;
        raw.enc[0] = st.enc[0];
        raw.enc[1] = st.enc[1];
        raw.tach = st.tach;
        raw.status = st.status;
    }
    now_us += 1000;
    (void)fwi_ctrl_step_raw(&ctrl, x_meas, &raw, now_us, u);
    fwi_qube_cmd c;
    memset(&c, 0, sizeof c);
    c.mode = 1;
    c.write_mask = FWI_QUBE_W_MOTOR | FWI_QUBE_W_ENABLE;
    c.amp_enable = 1;
    c.duty = fwi_qube_volts_to_duty(u[0], 24.0);
    if (fwi_qube_pack(&c, tx, sizeof tx) == FWI_QUBE_FRAME_LEN)
        for (int i = 0; i < FWI_QUBE_FRAME_LEN; i++) SPI_DR = tx[i];
}

/* Rig id and key from the key block (erased or corrupt → refuse to run); a fresh nonce seed
 * from the RNG at every boot. key_len 0 in a valid block runs without authentication. */
static int load_key_block(fwi_ctrl_config *cfg)
{
    int32_t rig_id;
    size_t key_len;
    int st = fwi_key_block_read(fwi_key_block, FWI_KEY_BLOCK_LEN, &rig_id, cfg->key, &key_len);
    if (st != FWI_OK) return st;
    if (rig_id < 0 || rig_id > FWI_CAN_RIG_ID_MAX) return FWI_E_ARG;
    cfg->rig_id = rig_id;
    cfg->key_len = key_len;
    cfg->auth_required = key_len > 0;
    for (int i = 0; i < FWI_NONCE_LEN; i += 4) {
        uint32_t r = RNG_DR;
        memcpy(cfg->nonce_seed + i, &r, 4);
    }
    return FWI_OK;
}

int main(void)
{
    static fwi_ctrl_config cfg;
    fwi_ctrl_config_default(&cfg);
    cfg.dt = 0.001;
    if (load_key_block(&cfg) != FWI_OK) return 1; /* no valid block: never leave reset */
    cfg.x_min[0] = -1.8; cfg.x_max[0] = 1.8; /* arm travel */
    cfg.has_safe = 1;
    cfg.K_safe[0] = -2.0; cfg.K_safe[1] = 35.0; cfg.K_safe[2] = -1.5; cfg.K_safe[3] = 3.0;
    cfg.home.kind = FWI_HOME_SWINGUP; /* the pendulum hangs at power-up and after every fall */
    cfg.home.hold = 1;
    cfg.home.ramp_rate[0] = 1.0;      /* rad/s: the arm from where it was caught to x0 */
    cfg.homing_tol[0] = cfg.homing_tol[1] = 0.035;
    cfg.homing_tol[2] = cfg.homing_tol[3] = 0.5;
    cfg.homing_settle_ticks = 100;
    cfg.homing_timeout_us = 20000000u;
    fwi_est_settings es;
    fwi_est_settings_qube(&es, 2, cfg.dt); /* Furuta: arm + pendulum encoders */
    es.ch[0].vel = FWI_EST_VEL_TACH;       /* arm rate from the tachometer */
    es.tach_filter_hz = 100.0;
    if (fwi_est_init(&est, &es) != FWI_OK) return 1;
    const fwi_ctrl_io io = {link_send, NULL, NULL};
    if (fwi_ctrl_init(&ctrl, &cfg, &io, 0) != FWI_OK) return 1;
    if (fwi_frame_decoder_init(&uart_dec, uart_rx, sizeof uart_rx) != FWI_OK) return 1;
    if (fwi_isotp_rx_init(&can_rx, can_rx_buf, sizeof can_rx_buf,
                          FWI_CAN_ID_RIG_TO_HOST(ctrl.cfg.rig_id), 0, 0) != FWI_OK)
        return 1;
    fwi_isotp_tx_init(&can_tx);
    for (;;) poll_links();
}
