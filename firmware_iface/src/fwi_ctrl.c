/* fwi_ctrl — see fwi_ctrl.h for the contract (modes, order of checks, cost). */
#include "fwi_ctrl.h"

#include <math.h>
#include <string.h>

int fwi_ctrl_init(fwi_ctrl *ctrl, const fwi_ctrl_config *cfg, const fwi_ctrl_io *io,
                  uint64_t now_us)
{
    if (!ctrl || !io || !io->send) return FWI_E_ARG;
    if (fwi_ctrl_config_validate(cfg, NULL) != FWI_OK) return FWI_E_ARG;
    memset(ctrl, 0, sizeof *ctrl);
    ctrl->cfg = *cfg;
    ctrl->io = *io;
    ctrl->mode = cfg->heartbeat_timeout_us ? FWI_MODE_SAFE : FWI_MODE_IDLE;
    ctrl->next_status_us = now_us;
    ctrl->tick_start = -1;
    ctrl->end_tick = -1;
    if (fwi_auth_rig_init(&ctrl->auth, cfg->key, cfg->auth_required ? cfg->key_len : 0,
                          cfg->nonce_seed) != FWI_OK)
        return FWI_E_ARG;
    return FWI_OK;
}

/* ---- helpers ---- */

/* Encodes, signs (with auth: under the active session, or the pending one with how = 1; never
 * with how = -1) and sends. */
static void emit_as(fwi_ctrl *c, int type, const void *msg, int how)
{
    int n = fwi_msg_encode(type, msg, c->tx, sizeof c->tx);
    if (n >= 0 && how >= 0) (void)fwi_auth_rig_seal(&c->auth, (uint8_t)type, c->tx, (size_t)n, how);
    if (n < 0 || c->io.send(c->io.user, (uint8_t)type, c->tx, (size_t)n) != 0)
        c->stats.n_send_errors++;
}

static void emit(fwi_ctrl *c, int type, const void *msg) { emit_as(c, type, msg, 0); }

/* A message not taken, under its cause. */
static void count_bad(fwi_ctrl *c, uint32_t *cause)
{
    (*cause)++;
    c->stats.n_bad_messages++;
}

int fwi_ctrl_link_error(fwi_ctrl *ctrl, int status)
{
    if (!ctrl) return FWI_E_ARG;
    switch (status) {
    case FWI_E_CRC: count_bad(ctrl, &ctrl->stats.n_crc); return FWI_OK;
    case FWI_E_OVERSIZE: count_bad(ctrl, &ctrl->stats.n_oversize); return FWI_OK;
    case FWI_E_FRAMING:
    case FWI_E_TRUNCATED:
    case FWI_E_SEQUENCE:
    case FWI_E_TIMEOUT:
    case FWI_E_STATE: count_bad(ctrl, &ctrl->stats.n_framing); return FWI_OK;
    default: return FWI_E_ARG;
    }
}

static uint64_t since(uint64_t now, uint64_t then) { return now >= then ? now - then : 0; }

static int hb_live(const fwi_ctrl *c, uint64_t now)
{
    if (c->cfg.heartbeat_timeout_us == 0) return 1;
    return c->hb_seen && since(now, c->last_hb_us) <= c->cfg.heartbeat_timeout_us;
}

static int in_limits(const fwi_ctrl *c, const double *x)
{
    for (int i = 0; i < c->cfg.n_x; i++)
        if (!(x[i] >= c->cfg.x_min[i] && x[i] <= c->cfg.x_max[i])) return 0;
    return 1;
}

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++) if (!isfinite(v[i])) return 0;
    return 1;
}

static double sat(const fwi_ctrl *c, int i, double u)
{
    if (u != u) return 0.0; /* NaN from inf*0 in an extreme state: output nothing */
    if (u < c->cfg.u_min[i]) return c->cfg.u_min[i];
    if (u > c->cfg.u_max[i]) return c->cfg.u_max[i];
    return u;
}

/* u = sat(-K (x - x_ref)); K row-major with row stride `stride`. */
static void feedback(const fwi_ctrl *c, const double *K, int stride, const double *x,
                     const double *x_ref, double *u)
{
    for (int i = 0; i < c->cfg.n_u; i++) {
        double s = 0.0;
        for (int j = 0; j < c->cfg.n_x; j++)
            s += K[i * stride + j] * (x[j] - (x_ref ? x_ref[j] : 0.0));
        u[i] = sat(c, i, -s);
    }
}

static void safe_output(const fwi_ctrl *c, const double *x, double *u)
{
    if (c->cfg.has_safe && all_finite(x, c->cfg.n_x) && fwi_home_safe_may_act(&c->cfg, x))
        feedback(c, c->cfg.K_safe, c->cfg.n_x, x, NULL, u);
}

static int busy(int mode)
{
    return mode == FWI_MODE_HOMING || mode == FWI_MODE_RUNNING || mode == FWI_MODE_EXCITING;
}

/* The answer to a request that did not change the sequence state. An authentication failure
 * is answered unsigned: the rig never signs an answer to a message it could not authenticate. */
static void send_ack(fwi_ctrl *c, int64_t seq, int64_t id, int reason)
{
    gtmsg_ack_t a;
    memset(&a, 0, sizeof a);
    a.rig_id = c->cfg.rig_id;
    a.seq = seq;
    a.episode_id = id;
    a.accepted = reason == FWI_REASON_NONE;
    a.reason = reason;
    a.tick = c->tick;
    const int auth_failed = reason == FWI_REASON_AUTH_MISSING || reason == FWI_REASON_AUTH_BAD;
    emit_as(c, FWI_MSG_ACK, &a, auth_failed ? -1 : 0);
}

/* Ends the episode: report, counters, mode IDLE (the caller may override, e.g. SAFE); the
 * hold, if configured, starts from x. */
static void finish(fwi_ctrl *c, int reason, const double *x, uint64_t now_us)
{
    gtmsg_report_t *r = &c->last_report;
    memset(r, 0, sizeof *r);
    r->rig_id = c->cfg.rig_id;
    r->seq = c->g.seq;
    r->episode_id = c->g.episode_id;
    r->cost = c->cost;
    r->steps = c->steps;
    r->abort_reason = reason;
    r->n_x = c->cfg.n_x;
    for (int i = 0; i < c->cfg.n_x; i++) r->x_final[i] = x[i];
    r->tick_start = c->tick_start;
    r->tick_end = c->tick;
    r->homing_ticks = c->homing_ticks;
    c->have_report = 1;
    c->report_acked = 0;
    c->report_timer = 0;
    if (reason) {
        c->stats.n_aborted++;
        c->last_reason = reason;
    } else {
        c->stats.n_completed++;
    }
    c->mode = FWI_MODE_IDLE;
    c->end_tick = c->tick;
    fwi_home_episode_end(&c->home, &c->cfg, x, now_us);
    emit(c, FWI_MSG_REPORT, r);
}

/* An accepted excitation as an episode: K, x0, seq, id and duration go into g. */
static void start_excite(fwi_ctrl *c, const gtmsg_excite_t *e)
{
    memset(&c->g, 0, sizeof c->g);
    c->g.rig_id = e->rig_id;
    c->g.seq = e->seq;
    c->g.episode_id = e->experiment_id;
    c->g.n_x = e->n_x;
    c->g.n_u = e->n_u;
    c->has_gain = e->has_gain != 0;
    if (c->has_gain) memcpy(c->g.K, e->K, sizeof c->g.K);
    memcpy(c->g.x0, e->x0, sizeof c->g.x0);
    c->g.horizon = e->duration;
    memcpy(c->x_limit, e->x_limit, sizeof c->x_limit);
    c->excite = 1;
    /* fwi_excite_check accepted the signal fields, so this cannot fail (if it did, the
       generator outputs zeros) */
    const int rc = fwi_excite_gen_init(&c->gen, e, c->cfg.dt);
    (void)rc;
}

/* gains_t and excite_t share the checks, the sequence space and the stored answers. */
static int on_request(fwi_ctrl *c, int type, const uint8_t *pl, size_t n, uint64_t now)
{
    union { gtmsg_gains_t g; gtmsg_excite_t e; } m;
    if (fwi_msg_decode(type, pl, n, &m) != FWI_OK) {
        count_bad(c, &c->stats.n_fingerprint);
        return FWI_E_DECODE;
    }
    const int ex = type == FWI_MSG_EXCITE;
    const int32_t rig = ex ? m.e.rig_id : m.g.rig_id;
    const int64_t seq = ex ? m.e.seq : m.g.seq, id = ex ? m.e.experiment_id : m.g.episode_id;
    if (rig != c->cfg.rig_id) {
        count_bad(c, &c->stats.n_foreign);
        return FWI_E_NOT_MINE;
    }
    int reason = FWI_REASON_NONE;
    /* Checks that do not trust the sequence number: answer, but remember nothing. */
    if (c->cfg.auth_required && !(ex ? m.e.auth : m.g.auth))
        reason = FWI_REASON_AUTH_MISSING;
    else if (c->cfg.auth_required && fwi_auth_rig_request(&c->auth, type, pl, n) != FWI_OK)
        reason = FWI_REASON_AUTH_BAD;
    else if (c->last_seq != 0 && seq == c->last_seq) {
        c->stats.n_duplicates++;
        emit(c, FWI_MSG_ACK, &c->last_ack);
        if (c->have_report && c->last_report.seq == seq) emit(c, FWI_MSG_REPORT, &c->last_report);
        return c->last_ack.accepted ? 0 : c->last_ack.reason;
    } else if (seq <= c->last_seq || seq <= c->cfg.seq_floor)
        reason = FWI_REASON_STALE_SEQ;
    if (reason) {
        c->stats.n_rejected++;
        c->last_reason = reason;
        count_bad(c, reason == FWI_REASON_STALE_SEQ ? &c->stats.n_stale : &c->stats.n_auth);
        send_ack(c, seq, id, reason);
        return reason;
    }
    /* The sequence number is fresh: from here on it is answered for good. A newer seq also
     * tells that the host has the previous report. */
    if (c->have_report && seq > c->last_report.seq) c->report_acked = 1;
    if (busy(c->mode)) reason = FWI_REASON_BUSY;
    else if (!hb_live(c, now)) reason = FWI_REASON_NO_HEARTBEAT;
    else reason = ex ? fwi_excite_check(&c->cfg, &m.e) : fwi_gains_check(&c->cfg, &m.g);
    c->last_seq = seq;
    memset(&c->last_ack, 0, sizeof c->last_ack);
    c->last_ack.rig_id = c->cfg.rig_id;
    c->last_ack.seq = seq;
    c->last_ack.episode_id = id;
    c->last_ack.accepted = reason == FWI_REASON_NONE;
    c->last_ack.reason = reason;
    c->last_ack.tick = c->tick;
    if (reason) {
        c->stats.n_rejected++;
        c->last_reason = reason;
    } else {
        c->stats.n_accepted++;
        if (ex) {
            start_excite(c, &m.e);
        } else {
            c->g = m.g;
            c->excite = 0;
        }
        c->cost = 0.0;
        c->steps = 0;
        c->tick_start = -1;
        c->homing_ticks = 0;
        c->homing_start_us = now;
        c->home_begun = 0;
        c->mode = FWI_MODE_HOMING;
    }
    emit(c, FWI_MSG_ACK, &c->last_ack);
    return reason;
}

int fwi_ctrl_on_message(fwi_ctrl *ctrl, uint8_t type, const uint8_t *payload, size_t len,
                        uint64_t now_us)
{
    if (!ctrl || (!payload && len > 0)) return FWI_E_ARG;
    if (type == FWI_MSG_GAINS || type == FWI_MSG_EXCITE)
        return on_request(ctrl, type, payload, len, now_us);
    if (type == FWI_MSG_HOST_HEARTBEAT) {
        gtmsg_host_heartbeat_t hb;
        if (fwi_msg_decode(FWI_MSG_HOST_HEARTBEAT, payload, len, &hb) != FWI_OK) {
            count_bad(ctrl, &ctrl->stats.n_fingerprint);
            return FWI_E_DECODE;
        }
        if (hb.rig_id != ctrl->cfg.rig_id && hb.rig_id != -1) {
            count_bad(ctrl, &ctrl->stats.n_foreign);
            return FWI_E_NOT_MINE;
        }
        const int a = fwi_auth_rig_heartbeat(&ctrl->auth, hb.seq, payload, len);
        if (a < 0) {
            count_bad(ctrl, a == FWI_E_STALE ? &ctrl->stats.n_stale : &ctrl->stats.n_auth);
            return a;
        }
        if (a == FWI_AUTH_HB_HELLO) { /* answer with the pending session's nonce at once */
            gtmsg_rig_status_t s;
            ctrl->status_seq++;
            fwi_ctrl_fill_status(ctrl, now_us, &s);
            emit_as(ctrl, FWI_MSG_RIG_STATUS, &s, 1);
            return 0;
        }
        if (ctrl->have_report && hb.report_ack_seq >= ctrl->last_report.seq)
            ctrl->report_acked = 1;
        ctrl->hb_seen = 1;
        ctrl->last_hb_us = now_us;
        ctrl->stats.n_heartbeats++;
        if (ctrl->mode == FWI_MODE_SAFE) ctrl->mode = FWI_MODE_IDLE;
        return 0;
    }
    if (fwi_msg_size(type) < 0) {
        count_bad(ctrl, &ctrl->stats.n_fingerprint);
        return FWI_E_TYPE;
    }
    count_bad(ctrl, &ctrl->stats.n_foreign);
    return FWI_E_NOT_MINE;
}

static int in_excite_limits(const fwi_ctrl *c, const double *x)
{
    for (int i = 0; i < c->cfg.n_x; i++) if (!(fabs(x[i]) <= c->x_limit[i])) return 0;
    return 1;
}

/* u = sat(-K x + e) (or sat(e) without a gain), e the experiment's next excitation. */
static void excite_input(fwi_ctrl *c, const double *x, double *u)
{
    double e[FWI_MAX_NU];
    fwi_excite_gen_next(&c->gen, e);
    for (int i = 0; i < c->cfg.n_u; i++) {
        double s = 0.0;
        if (c->has_gain)
            for (int j = 0; j < c->cfg.n_x; j++) s += c->g.K[i][j] * x[j];
        u[i] = sat(c, i, e[i] - s);
    }
}

/* One running tick t = steps with state x; returns the mode that produced u. */
static int run_tick(fwi_ctrl *c, const double *x, uint64_t now_us, double *u)
{
    const int nx = c->cfg.n_x, nu = c->cfg.n_u;
    if (c->steps >= c->g.horizon) {
        finish(c, FWI_REASON_NONE, x, now_us);
        return FWI_MODE_IDLE;
    }
    if (fwi_cost_budget_passed(c->g.cost_budget, c->cost)) {
        finish(c, FWI_REASON_COST_BUDGET, x, now_us);
        return FWI_MODE_IDLE;
    }
    if (!all_finite(x, nx)) {
        finish(c, FWI_REASON_BAD_MEASUREMENT, x, now_us);
        return FWI_MODE_IDLE;
    }
    if (!in_limits(c, x) || (c->excite && !in_excite_limits(c, x))) {
        finish(c, FWI_REASON_STATE_LIMIT, x, now_us);
        return FWI_MODE_IDLE;
    }
    if (c->steps == 0) c->tick_start = c->tick;
    if (c->excite) excite_input(c, x, u);
    else feedback(c, &c->g.K[0][0], FWI_MAX_NX, x, NULL, u);
    double j = 0.0;
    for (int a = 0; a < nx; a++) {
        double qa = 0.0;
        for (int b = 0; b < nx; b++) qa += c->cfg.Q[a * nx + b] * x[b];
        j += x[a] * qa;
    }
    for (int a = 0; a < nu; a++) {
        double ra = 0.0;
        for (int b = 0; b < nu; b++) ra += c->cfg.R[a * nu + b] * u[b];
        j += u[a] * ra;
    }
    c->cost += j;
    c->steps++;
    return c->excite ? FWI_MODE_EXCITING : FWI_MODE_RUNNING;
}

/* The last report again, every report_repeat_us until the host acknowledged it. */
static void repeat_report(fwi_ctrl *c, uint64_t now)
{
    if (!c->cfg.report_repeat_us || !c->have_report || c->report_acked) return;
    if (!c->report_timer) { /* sent on this tick or just before: the period starts now */
        c->report_timer = 1;
        c->next_report_us = now + c->cfg.report_repeat_us;
        return;
    }
    if (now < c->next_report_us) return;
    c->next_report_us = now + c->cfg.report_repeat_us;
    c->last_report.repeat++;
    c->stats.n_report_repeats++;
    emit(c, FWI_MSG_REPORT, &c->last_report);
}

static void send_status(fwi_ctrl *c, uint64_t now)
{
    gtmsg_rig_status_t s;
    c->status_seq++;
    fwi_ctrl_fill_status(c, now, &s);
    emit(c, FWI_MSG_RIG_STATUS, &s);
}

/* The homing tick; returns the mode that produced u. */
static int homing_tick(fwi_ctrl *c, const double **xp, uint64_t now_us, double *u)
{
    const int nx = c->cfg.n_x;
    const double *x = *xp;
    if (c->io.teleport) {
        if (c->io.teleport(c->io.user, c->g.x0, nx) != 0) {
            finish(c, FWI_REASON_HOMING_FAILED, x, now_us);
            return FWI_MODE_IDLE;
        }
        /* The plant is at x0 now: this tick is running tick 0 from exactly x0. */
        c->mode = c->excite ? FWI_MODE_EXCITING : FWI_MODE_RUNNING;
        *xp = c->g.x0;
        return run_tick(c, c->g.x0, now_us, u);
    }
    if (!all_finite(x, nx)) {
        finish(c, FWI_REASON_BAD_MEASUREMENT, x, now_us);
        return FWI_MODE_IDLE;
    }
    if (!c->home_begun) {
        fwi_home_begin(&c->home, &c->cfg, c->g.x0, x, c->homing_start_us);
        c->home_begun = 1;
    }
    const int r = fwi_home_step(&c->home, &c->cfg, x, now_us, u);
    if (r == FWI_HOME_DONE) {
        c->mode = c->excite ? FWI_MODE_EXCITING : FWI_MODE_RUNNING;
        return run_tick(c, x, now_us, u);
    }
    if (r != FWI_HOME_BUSY) {
        for (int i = 0; i < c->cfg.n_u; i++) u[i] = 0.0;
        finish(c, r, x, now_us);
        return FWI_MODE_IDLE;
    }
    c->homing_ticks++;
    return FWI_MODE_HOMING;
}

static void send_state(fwi_ctrl *c, int used, const double *x, const double *u, uint64_t now_us)
{
    const int nx = c->cfg.n_x, nu = c->cfg.n_u;
    const int in_ep = busy(used);
    /* every tick of an experiment, including the one that ends it, is streamed */
    const int ex = c->excite && (in_ep || c->end_tick == c->tick);
    if (!ex && !(c->cfg.state_decimation && c->tick % (int64_t)c->cfg.state_decimation == 0))
        return;
    gtmsg_rig_state_t s;
    memset(&s, 0, sizeof s);
    s.rig_id = c->cfg.rig_id;
    s.tick = c->tick;
    s.t_us = (int64_t)now_us;
    s.mode = used;
    s.active_seq = (in_ep || ex) ? c->g.seq : 0;
    s.n_x = nx;
    s.n_u = nu;
    for (int i = 0; i < nx; i++) s.x[i] = x[i];
    for (int i = 0; i < nu; i++) s.u[i] = u[i];
    if (c->raw) {
        s.n_enc = c->raw->n_enc;
        for (int i = 0; i < c->raw->n_enc; i++) s.enc[i] = c->raw->enc[i];
        s.tach = (int32_t)(c->raw->tach & 0xFFFFFFu);
        s.sensor_status = c->raw->status;
    }
    s.experiment_id = ex ? c->g.episode_id : 0;
    emit(c, FWI_MSG_RIG_STATE, &s);
}

/* The abort reason of a tick's device status bits, FWI_REASON_NONE without a fault. */
static int device_fault(int32_t status)
{
    if (status & FWI_STATUS_AMP_FAULT) return FWI_REASON_AMP_FAULT;
    if (status & FWI_STATUS_STALL_ERROR) return FWI_REASON_STALL_ERROR;
    if (status & FWI_STATUS_STALL_DETECTED) return FWI_REASON_STALL_DETECTED;
    return FWI_REASON_NONE;
}

int fwi_ctrl_step_raw(fwi_ctrl *ctrl, const double *x_measured, const fwi_ctrl_raw *raw,
                      uint64_t now_us, double *u_out)
{
    if (!ctrl || !x_measured || !u_out) return FWI_E_ARG;
    if (raw && (raw->n_enc < 0 || raw->n_enc > FWI_MAX_ENC)) return FWI_E_ARG;
    fwi_ctrl *c = ctrl;
    double u[FWI_MAX_NU] = {0};
    const double *x = x_measured;
    int used;

    if (!hb_live(c, now_us) && c->mode != FWI_MODE_SAFE) {
        if (busy(c->mode)) finish(c, FWI_REASON_WATCHDOG, x, now_us);
        fwi_home_release(&c->home);
        c->mode = FWI_MODE_SAFE;
    }
    const int fault = raw ? device_fault(raw->status) : FWI_REASON_NONE;
    if (fault) {
        if (busy(c->mode)) finish(c, fault, x, now_us);
        fwi_home_release(&c->home);
    }
    used = c->mode;
    if (fault) {
        /* zero output in every mode while the device reports a fault */
    } else switch (c->mode) {
    case FWI_MODE_SAFE:
        safe_output(c, x, u);
        break;
    case FWI_MODE_HOMING:
        used = homing_tick(c, &x, now_us, u);
        break;
    case FWI_MODE_RUNNING:
    case FWI_MODE_EXCITING:
        used = run_tick(c, x, now_us, u);
        break;
    default: /* IDLE: zero output, or the hold */
        fwi_home_idle(&c->home, &c->cfg, x, now_us, u);
        break;
    }
    for (int i = 0; i < c->cfg.n_u; i++) u_out[i] = u[i];
    c->raw = raw;
    send_state(c, used, x, u, now_us);
    c->raw = NULL;
    if (c->cfg.status_period_us && (!c->status_started || now_us >= c->next_status_us)) {
        c->status_started = 1;
        c->next_status_us = now_us + c->cfg.status_period_us;
        send_status(c, now_us);
    }
    repeat_report(c, now_us);
    c->tick++;
    return c->mode;
}

int fwi_ctrl_step(fwi_ctrl *ctrl, const double *x_measured, uint64_t now_us, double *u_out)
{
    return fwi_ctrl_step_raw(ctrl, x_measured, NULL, now_us, u_out);
}

int fwi_ctrl_mode(const fwi_ctrl *ctrl) { return ctrl->mode; }

int64_t fwi_ctrl_active_seq(const fwi_ctrl *ctrl)
{
    return busy(ctrl->mode) ? ctrl->g.seq : 0;
}

int64_t fwi_ctrl_tick(const fwi_ctrl *ctrl) { return ctrl->tick; }

const fwi_ctrl_stats *fwi_ctrl_get_stats(const fwi_ctrl *ctrl) { return &ctrl->stats; }

const fwi_home_stats *fwi_ctrl_home_stats(const fwi_ctrl *ctrl) { return &ctrl->home.stats; }

void fwi_ctrl_fill_status(const fwi_ctrl *c, uint64_t now_us, gtmsg_rig_status_t *s)
{
    memset(s, 0, sizeof *s);
    s->rig_id = c->cfg.rig_id;
    s->seq = c->status_seq;
    s->tick = c->tick;
    s->t_us = (int64_t)now_us;
    s->mode = c->mode;
    s->active_seq = fwi_ctrl_active_seq(c);
    s->last_seq = c->last_seq;
    s->last_report_seq = c->have_report ? c->last_report.seq : 0;
    s->last_reason = c->last_reason;
    s->heartbeat_age_us = c->hb_seen ? (int64_t)since(now_us, c->last_hb_us) : -1;
    s->n_accepted = (int32_t)c->stats.n_accepted;
    s->n_rejected = (int32_t)c->stats.n_rejected;
    s->n_aborted = (int32_t)c->stats.n_aborted;
    s->n_bad_messages = (int32_t)c->stats.n_bad_messages;
    s->n_crc_errors = (int32_t)c->stats.n_crc;
    s->n_framing_errors = (int32_t)c->stats.n_framing;
    s->n_oversize = (int32_t)c->stats.n_oversize;
    s->n_bad_fingerprint = (int32_t)c->stats.n_fingerprint;
    s->n_foreign_rig = (int32_t)c->stats.n_foreign;
    s->n_auth_failures = (int32_t)c->stats.n_auth;
    s->n_stale_seq = (int32_t)c->stats.n_stale;
    s->loop_overruns = (int32_t)c->loop.overruns;
    s->loop_latency_max_us = (int32_t)c->loop.latency_max_us;
    s->n_swingups = (int32_t)c->home.stats.n_swingups;
    s->n_falls = (int32_t)c->home.stats.n_falls;
    s->homing_last_us = c->home.stats.last_homing_us > INT32_MAX ? INT32_MAX
                                                                 : (int32_t)c->home.stats.last_homing_us;
}

void fwi_ctrl_set_loop_stats(fwi_ctrl *ctrl, const fwi_ctrl_loop_stats *st)
{
    if (ctrl && st) ctrl->loop = *st;
}
