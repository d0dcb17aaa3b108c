/* rig_loop: see rig_loop.h. */
#include "rig/rig_loop.h"

#include "rig/rig_tx.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct rig_loop {
    rig_loop_settings s;
    rig_dev *dev;
    link_t *link;
    rig_tx *tx;
    fwi_ctrl ctrl;
    fwi_est est;
    int use_est;
    int anchored;
    fwi_ctrl_raw raw;         /* this tick's raw readings (the reset hook refreshes them) */
    rig_dev_in in;
    uint64_t t0_ns, dt_ns;
    link_msg m;
    uint64_t crc, framing, oversize;
    rig_rt_stats timing;
    rig_loop_counters n;
    char err[RIG_DEV_ERR_CAP];
    int dev_failed;
    int last_mode;
    uint64_t homing_t0_ns;
    int64_t homing_seq;
    int homing_open;
    uint64_t tick_t0_ns;
    uint64_t woke_ns;          /* when this tick's sample was read */
};

static uint64_t now_us(const rig_loop *lp) { return (rig_rt_now_ns() - lp->t0_ns) / 1000u; }

static int is_busy(int mode)
{
    return mode == FWI_MODE_HOMING || mode == FWI_MODE_RUNNING || mode == FWI_MODE_EXCITING;
}

const char *rig_loop_fault_name(uint32_t status)
{
    if (status & RIG_DEV_S_AMP_FAULT) return "amplifier_fault";
    if (status & RIG_DEV_S_STALL_ERROR) return "stall_error";
    if (status & RIG_DEV_S_STALL_DETECTED) return "stall_detected";
    return "none";
}

static int on_send(void *user, uint8_t type, const uint8_t *payload, size_t len)
{
    rig_loop *lp = user;
    return rig_tx_put(lp->tx, type, payload, len);
}

static void take_raw(rig_loop *lp)
{
    lp->raw.n_enc = lp->dev->info.n_enc;
    for (int c = 0; c < lp->raw.n_enc; c++) lp->raw.enc[c] = lp->in.enc[c];
    lp->raw.tach = lp->in.tach_word;
    lp->raw.status = (int32_t)lp->in.status;
}

/* The controller's teleport hook: put the simulated plant to x0, re-read it and re-anchor
 * the estimator there (rates = x0's), as the in-process simulated rig does. */
static int on_teleport(void *user, const double *x0, int n_x)
{
    rig_loop *lp = user;
    if (lp->dev->ops->teleport(lp->dev, x0, n_x, fwi_ctrl_active_seq(&lp->ctrl), lp->err) != 0 ||
        lp->dev->ops->read(lp->dev, &lp->in, lp->err) != 0)
        return -1;
    if (lp->use_est) fwi_est_reset(&lp->est, lp->in.enc, x0 + lp->est.s.n_ch);
    take_raw(lp);
    lp->n.teleports++;
    return 0;
}

rig_loop *rig_loop_create(const rig_loop_settings *s, rig_dev *dev, link_t *l, char *err)
{
    rig_loop *lp = calloc(1, sizeof *lp);
    if (!lp) {
        rig_dev_err(err, "out of memory");
        return NULL;
    }
    lp->s = *s;
    lp->dev = dev;
    lp->link = l;
    if (s->teleport && !dev->ops->teleport) {
        rig_dev_err(err, "teleport: this device has no teleport (only sim: devices do); the "
                    "controller homes a real plant itself");
        free(lp);
        return NULL;
    }
    if (!(s->ctrl.dt > 0) || s->ctrl.dt > 1) {
        rig_dev_err(err, "control period dt = %g s: need 0 < dt <= 1", s->ctrl.dt);
        free(lp);
        return NULL;
    }
    lp->use_est = dev->info.n_enc > 0;
    if (lp->use_est) {
        const char *what = NULL;
        if (s->est.n_ch != dev->info.n_enc || fwi_est_init(&lp->est, &s->est) != FWI_OK) {
            if (s->est.n_ch == dev->info.n_enc && fwi_est_settings_validate(&s->est, &what) == FWI_OK)
                what = NULL;
            rig_dev_err(err, "estimator: %s (device has %d encoders, estimator %d channels)",
                        what ? what : "channel count", dev->info.n_enc, s->est.n_ch);
            free(lp);
            return NULL;
        }
        if (2 * s->est.n_ch != s->ctrl.n_x) {
            rig_dev_err(err, "estimator: %d encoder channels give %d states, the controller has "
                        "n_x = %d", s->est.n_ch, 2 * s->est.n_ch, s->ctrl.n_x);
            free(lp);
            return NULL;
        }
    } else if (dev->info.nx != s->ctrl.n_x) {
        rig_dev_err(err, "the device gives %d states, the controller has n_x = %d", dev->info.nx,
                    s->ctrl.n_x);
        free(lp);
        return NULL;
    }
    fwi_ctrl_io io;
    io.send = on_send;
    io.teleport = s->teleport ? on_teleport : NULL;
    io.user = lp;
    lp->t0_ns = rig_rt_now_ns();
    lp->dt_ns = (uint64_t)llround(s->ctrl.dt * 1e9);
    if (fwi_ctrl_init(&lp->ctrl, &s->ctrl, &io, 0) != FWI_OK) {
        const char *what = "io";
        if (fwi_ctrl_config_validate(&s->ctrl, &what) == FWI_OK) what = "io";
        rig_dev_err(err, "controller configuration: %s is invalid", what ? what : "?");
        free(lp);
        return NULL;
    }
    lp->last_mode = fwi_ctrl_mode(&lp->ctrl);
    rig_rt_stats_reset(&lp->timing);
    /* a paced loop hands its messages to a sender thread; a simulated device running faster
       than real time sends them itself, in step with the plant */
    lp->tx = rig_tx_create(l, !(dev->info.simulated && !s->realtime));
    if (!lp->tx) {
        rig_dev_err(err, "cannot start the sender thread");
        free(lp);
        return NULL;
    }
    return lp;
}

/* Decoder errors the link counted since the last poll, handed to the controller by cause. */
static void forward_link_errors(rig_loop *lp)
{
    link_stats st;
    link_get_stats(lp->link, &st);
    for (; lp->crc < st.rx_crc; ++lp->crc) (void)fwi_ctrl_link_error(&lp->ctrl, FWI_E_CRC);
    for (; lp->framing < st.rx_framing; ++lp->framing)
        (void)fwi_ctrl_link_error(&lp->ctrl, FWI_E_FRAMING);
    for (; lp->oversize < st.rx_oversize; ++lp->oversize)
        (void)fwi_ctrl_link_error(&lp->ctrl, FWI_E_OVERSIZE);
}

static int poll_locked(rig_loop *lp);

/* 0, or -1 when the link failed. */
static int poll_link(rig_loop *lp)
{
    if (!rig_tx_try_lock(lp->tx)) return 0;  /* the sender has the link: next tick */
    const int rc = poll_locked(lp);
    rig_tx_unlock(lp->tx);
    return rc;
}

static int poll_locked(rig_loop *lp)
{
    for (;;) {
        const int rc = link_recv(lp->link, &lp->m, 0);
        forward_link_errors(lp);
        if (rc < 0) return -1;
        if (rc == 0) return 0;
        /* rejections and foreign messages are answered and counted by the controller */
        (void)fwi_ctrl_on_message(&lp->ctrl, (uint8_t)lp->m.type, lp->m.payload, lp->m.len,
                                  now_us(lp));
    }
}

static void led_of(int mode, double *led)
{
    static const double k[5][3] = {
        [FWI_MODE_IDLE] = {0, 1, 0},     [FWI_MODE_HOMING] = {1, 1, 0},
        [FWI_MODE_RUNNING] = {0, 0, 1},  [FWI_MODE_SAFE] = {1, 0, 0},
        [FWI_MODE_EXCITING] = {1, 0, 1},
    };
    const int m = mode >= 0 && mode <= 4 ? mode : FWI_MODE_SAFE;
    memcpy(led, k[m], sizeof k[m]);
}

static void safe_out(rig_loop *lp)
{
    rig_dev_out o;
    memset(&o, 0, sizeof o);
    o.led[0] = 1;
    char err[RIG_DEV_ERR_CAP];
    (void)lp->dev->ops->write(lp->dev, &o, err);
    lp->dev->ops->stop(lp->dev);
}

/* One tick after the wait. 0, or a rig_exit > 0 (RIG_EXIT_SIGNAL is never returned here). */
static int tick(rig_loop *lp)
{
    lp->tick_t0_ns = rig_rt_now_ns();
    if (poll_link(lp) != 0)
        return link_peer_closed(lp->link) ? RIG_EXIT_HOST_CLOSED : RIG_EXIT_LINK;
    if (lp->dev->ops->read(lp->dev, &lp->in, lp->err) != 0) return RIG_EXIT_DEVICE;
    lp->woke_ns = rig_rt_now_ns();
    take_raw(lp);
    const int nx = lp->s.ctrl.n_x;
    double x[FWI_MAX_NX], u[FWI_MAX_NU] = {0};
    const uint32_t fault = lp->in.status & (RIG_DEV_S_AMP_FAULT | RIG_DEV_S_STALL_DETECTED |
                                            RIG_DEV_S_STALL_ERROR);
    if (lp->in.has_state) {
        memcpy(x, lp->in.x, sizeof(double) * (size_t)nx);
    } else if (!lp->anchored) {
        const double zero[FWI_EST_MAX_CH] = {0};
        fwi_est_reset(&lp->est, lp->in.enc, zero);
        for (int c = 0; c < lp->est.s.n_ch; c++) {
            x[c] = fwi_est_angle(&lp->est.s, c, lp->in.enc[c]);
            x[lp->est.s.n_ch + c] = 0;
        }
        lp->anchored = 1;
    } else {
        fwi_est_update(&lp->est, lp->in.enc, lp->in.tach_cps, x);
    }
    /* the status bits travel in raw.status: the controller aborts with the fault's reason */
    const int mode = fwi_ctrl_step_raw(&lp->ctrl, x, &lp->raw, now_us(lp), u);
    if (mode < 0) {
        rig_dev_err(lp->err, "controller step failed (%d)", mode);
        return RIG_EXIT_DEVICE;
    }
    rig_dev_out o;
    memset(&o, 0, sizeof o);
    /* the amplifier is on while the controller actuates: homing, running, exciting, and the
       hold between episodes or the safe controller (the controller's output is then non-zero) */
    int actuating = is_busy(mode);
    for (int i = 0; i < lp->s.ctrl.n_u; i++) actuating |= u[i] != 0.0;
    o.amp_enable = actuating && !fault;
    o.volts = o.amp_enable ? u[0] : 0.0;
    led_of(mode, o.led);
    if (lp->dev->ops->write(lp->dev, &o, lp->err) != 0) return RIG_EXIT_DEVICE;
    /* homing: from the tick that took the request to the first running/exciting tick */
    const int64_t seq = fwi_ctrl_active_seq(&lp->ctrl);
    const uint64_t t = rig_rt_now_ns();
    if (seq != 0 && seq != lp->homing_seq) {
        lp->homing_seq = seq;
        lp->homing_t0_ns = lp->tick_t0_ns;
        lp->homing_open = 1;
        lp->n.homings++;
    }
    if (lp->homing_open && mode != FWI_MODE_HOMING) {
        const double h = (double)(t - lp->homing_t0_ns) * 1e-9;
        lp->n.homing_s_total += h;
        if (h > lp->n.homing_s_max) lp->n.homing_s_max = h;
        lp->homing_open = 0;
    }
    lp->n.swingups = fwi_ctrl_home_stats(&lp->ctrl)->n_swingups;
    lp->last_mode = mode;
    lp->n.ticks++;
    if (fault) {
        lp->n.fault_status = fault;
        rig_dev_err(lp->err, "device fault: %s (status 0x%02x)", rig_loop_fault_name(fault),
                    (unsigned)lp->in.status);
        return RIG_EXIT_FAULT;
    }
    return 0;
}

rig_exit rig_loop_run(rig_loop *lp, volatile sig_atomic_t *stop)
{
    rig_exit ex = RIG_EXIT_SIGNAL;
    const int paced = lp->dev->info.paced;
    const int free_busy = lp->dev->info.simulated && !lp->s.realtime;
    const uint64_t end_ns = lp->s.duration_s > 0
                                ? rig_rt_now_ns() + (uint64_t)llround(lp->s.duration_s * 1e9)
                                : 0;
    uint64_t slot = rig_rt_now_ns(), first = 0;
    for (int64_t k = 0; !(stop && *stop); k++) {
        const int busy = is_busy(fwi_ctrl_mode(&lp->ctrl));
        uint64_t due = 0, woke = 0;
        int timed = !paced || k > 0;
        if (paced) {
            /* the device's read blocks until its next sample; tick k is due k periods after
               the first sample */
        } else if (free_busy && busy) {
            slot = rig_rt_now_ns();
            timed = 0;
        } else {
            slot += lp->dt_ns;
            const uint64_t now = rig_rt_now_ns();
            if (slot > now) rig_rt_sleep_until(slot);
            else if (now - slot > 100 * lp->dt_ns) slot = now;  /* fell behind: no burst */
            due = slot;
            woke = rig_rt_now_ns();
        }
        const int rc = tick(lp);
        if (rc) {
            ex = (rig_exit)rc;
            break;
        }
        if (paced) {
            if (k == 0) first = lp->woke_ns;
            due = first + (uint64_t)k * lp->dt_ns;
            woke = lp->woke_ns;
        }
        if (timed) {
            /* latency: woken (paced: the sample read) after it was due; overrun: the tick's
               work ended after the next tick was due */
            const uint64_t end = rig_rt_now_ns();
            rig_rt_record(&lp->timing, woke > due ? woke - due : 0, end > due + lp->dt_ns);
        }
        /* the next rig_status carries them */
        fwi_ctrl_loop_stats ls;
        ls.overruns = lp->timing.overruns > UINT32_MAX ? UINT32_MAX : (uint32_t)lp->timing.overruns;
        const uint64_t max_us = lp->timing.max_ns / 1000u;
        ls.latency_max_us = max_us > INT32_MAX ? INT32_MAX : (uint32_t)max_us;
        fwi_ctrl_set_loop_stats(&lp->ctrl, &ls);
        if (end_ns && rig_rt_now_ns() >= end_ns && !is_busy(fwi_ctrl_mode(&lp->ctrl))) {
            ex = RIG_EXIT_DURATION;
            break;
        }
    }
    safe_out(lp);
    lp->n.send_errors = rig_tx_send_errors(lp->tx);
    lp->n.tx_dropped = rig_tx_dropped(lp->tx);
    return ex;
}

const char *rig_loop_detail(const rig_loop *lp) { return lp->err; }
const rig_rt_stats *rig_loop_timing(const rig_loop *lp) { return &lp->timing; }
const rig_loop_counters *rig_loop_get_counters(const rig_loop *lp) { return &lp->n; }
const fwi_ctrl *rig_loop_ctrl(const rig_loop *lp) { return &lp->ctrl; }

void rig_loop_destroy(rig_loop *lp)
{
    if (!lp) return;
    rig_tx_destroy(lp->tx, 500);
    free(lp);
}
