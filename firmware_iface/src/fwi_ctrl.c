/* fwi_ctrl — see fwi_ctrl.h for the contract (modes, order of checks, cost). */
#include "fwi_ctrl.h"

#include <math.h>
#include <string.h>

void fwi_ctrl_config_default(fwi_ctrl_config *c)
{
    memset(c, 0, sizeof *c);
    c->rig_id = 1;
    c->dt = FWI_CTRL_DEFAULT_DT;
    c->n_x = 4;
    c->n_u = 1;
    for (int i = 0; i < c->n_x; i++) c->Q[i * c->n_x + i] = 1.0;
    for (int i = 0; i < FWI_MAX_NX; i++) {
        c->x_min[i] = -INFINITY;
        c->x_max[i] = INFINITY;
        c->homing_tol[i] = FWI_CTRL_DEFAULT_HOMING_TOL;
    }
    for (int i = 0; i < c->n_u; i++) c->R[i * c->n_u + i] = 1.0;
    for (int i = 0; i < FWI_MAX_NU; i++) {
        c->u_min[i] = -FWI_CTRL_DEFAULT_U_LIMIT;
        c->u_max[i] = FWI_CTRL_DEFAULT_U_LIMIT;
    }
    c->k_abs_max = FWI_CTRL_DEFAULT_K_ABS_MAX;
    c->horizon_max = FWI_CTRL_DEFAULT_HORIZON_MAX;
    c->heartbeat_timeout_us = FWI_CTRL_DEFAULT_HEARTBEAT_TIMEOUT_US;
    c->has_safe = 0;
    c->homing_settle_ticks = FWI_CTRL_DEFAULT_HOMING_SETTLE_TICKS;
    c->homing_timeout_us = FWI_CTRL_DEFAULT_HOMING_TIMEOUT_US;
    c->auth_required = 0;
    c->key_len = 0;
    c->state_decimation = 1;
    c->status_period_us = FWI_CTRL_DEFAULT_STATUS_PERIOD_US;
    c->report_repeat_us = FWI_CTRL_DEFAULT_REPORT_REPEAT_US;
    c->seq_floor = 0;
}

#define BAD(name) do { if (what) *what = (name); return FWI_E_ARG; } while (0)

int fwi_ctrl_config_validate(const fwi_ctrl_config *c, const char **what)
{
    if (!c) BAD("config");
    if (c->rig_id < 0) BAD("rig_id");
    if (!(c->dt > 0.0) || !isfinite(c->dt)) BAD("dt");
    if (c->n_x < 1 || c->n_x > FWI_MAX_NX) BAD("n_x");
    if (c->n_u < 1 || c->n_u > FWI_MAX_NU) BAD("n_u");
    const int nx = c->n_x, nu = c->n_u;
    for (int i = 0; i < nx * nx; i++) if (!isfinite(c->Q[i])) BAD("Q");
    for (int i = 0; i < nx; i++) if (c->Q[i * nx + i] < 0.0) BAD("Q");
    for (int i = 0; i < nu * nu; i++) if (!isfinite(c->R[i])) BAD("R");
    for (int i = 0; i < nu; i++) if (c->R[i * nu + i] < 0.0) BAD("R");
    for (int i = 0; i < nu; i++) {
        if (!isfinite(c->u_min[i]) || !isfinite(c->u_max[i])) BAD("u_min/u_max");
        if (!(c->u_min[i] < c->u_max[i])) BAD("u_min/u_max");
    }
    for (int i = 0; i < nx; i++) {
        if (isnan(c->x_min[i]) || isnan(c->x_max[i]) || !(c->x_min[i] < c->x_max[i]))
            BAD("x_min/x_max");
        if (!isfinite(c->homing_tol[i]) || c->homing_tol[i] < 0.0) BAD("homing_tol");
    }
    if (!(c->k_abs_max > 0.0) || !isfinite(c->k_abs_max)) BAD("k_abs_max");
    if (c->horizon_max < 1) BAD("horizon_max");
    if (c->has_safe != 0 && c->has_safe != 1) BAD("has_safe");
    if (c->has_safe)
        for (int i = 0; i < nu * nx; i++) if (!isfinite(c->K_safe[i])) BAD("K_safe");
    if (c->homing_settle_ticks < 1) BAD("homing_settle_ticks");
    if (c->homing_timeout_us == 0) BAD("homing_timeout_us");
    if (c->auth_required != 0 && c->auth_required != 1) BAD("auth_required");
    if (c->key_len > FWI_HMAC_KEY_MAX || (c->auth_required && c->key_len == 0)) BAD("key_len");
    if (c->seq_floor < 0) BAD("seq_floor");
    return FWI_OK;
}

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

static void safe_output(const fwi_ctrl *c, const double *x, const double *x_ref, double *u)
{
    if (c->cfg.has_safe && all_finite(x, c->cfg.n_x))
        feedback(c, c->cfg.K_safe, c->cfg.n_x, x, x_ref, u);
}

/* The answer to gains that did not change the sequence state. An authentication failure is
 * answered unsigned: the rig never signs an answer to a message it could not authenticate. */
static void send_ack(fwi_ctrl *c, const gtmsg_gains_t *g, int reason)
{
    gtmsg_ack_t a;
    memset(&a, 0, sizeof a);
    a.rig_id = c->cfg.rig_id;
    a.seq = g->seq;
    a.episode_id = g->episode_id;
    a.accepted = reason == FWI_REASON_NONE;
    a.reason = reason;
    a.tick = c->tick;
    const int auth_failed = reason == FWI_REASON_AUTH_MISSING || reason == FWI_REASON_AUTH_BAD;
    emit_as(c, FWI_MSG_ACK, &a, auth_failed ? -1 : 0);
}

/* Ends the episode: report, counters, mode IDLE (the caller may override, e.g. SAFE). */
static void finish(fwi_ctrl *c, int reason, const double *x)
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
    emit(c, FWI_MSG_REPORT, r);
}

/* An unused entry must be +0.0 bit for bit: -0.0 and NaN are not zero (PROTOCOL.md §2). */
static int plus_zero(double v) { return v == 0.0 && !signbit(v); }

int fwi_gains_check(const fwi_ctrl_config *cfg, const gtmsg_gains_t *g)
{
    const int nx = cfg->n_x, nu = cfg->n_u;
    if (g->n_x != nx || g->n_u != nu) return FWI_REASON_DIMENSION;
    for (int i = 0; i < FWI_MAX_NU; i++)
        for (int j = 0; j < FWI_MAX_NX; j++)
            if ((i >= nu || j >= nx) && !plus_zero(g->K[i][j])) return FWI_REASON_DIMENSION;
    for (int j = nx; j < FWI_MAX_NX; j++) if (!plus_zero(g->x0[j])) return FWI_REASON_DIMENSION;
    for (int i = 0; i < nu; i++) if (!all_finite(g->K[i], nx)) return FWI_REASON_NOT_FINITE;
    if (!all_finite(g->x0, nx)) return FWI_REASON_NOT_FINITE;
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nx; j++)
            if (fabs(g->K[i][j]) > cfg->k_abs_max) return FWI_REASON_GAIN_BOUND;
    for (int i = 0; i < nx; i++)
        if (!(g->x0[i] >= cfg->x_min[i] && g->x0[i] <= cfg->x_max[i])) return FWI_REASON_X0_LIMIT;
    if (g->horizon < 1 || g->horizon > cfg->horizon_max) return FWI_REASON_HORIZON;
    return FWI_REASON_NONE;
}

static int check_gains(const fwi_ctrl *c, const gtmsg_gains_t *g, uint64_t now)
{
    if (c->mode == FWI_MODE_HOMING || c->mode == FWI_MODE_RUNNING) return FWI_REASON_BUSY;
    if (!hb_live(c, now)) return FWI_REASON_NO_HEARTBEAT;
    return fwi_gains_check(&c->cfg, g);
}

static int on_gains(fwi_ctrl *c, const uint8_t *pl, size_t n, uint64_t now)
{
    gtmsg_gains_t g;
    if (fwi_msg_decode(FWI_MSG_GAINS, pl, n, &g) != FWI_OK) {
        count_bad(c, &c->stats.n_fingerprint);
        return FWI_E_DECODE;
    }
    if (g.rig_id != c->cfg.rig_id) {
        count_bad(c, &c->stats.n_foreign);
        return FWI_E_NOT_MINE;
    }
    int reason = FWI_REASON_NONE;
    /* Checks that do not trust the sequence number: answer, but remember nothing. */
    if (c->cfg.auth_required && !g.auth)
        reason = FWI_REASON_AUTH_MISSING;
    else if (c->cfg.auth_required && fwi_auth_rig_gains(&c->auth, pl, n) != FWI_OK)
        reason = FWI_REASON_AUTH_BAD;
    else if (c->last_seq != 0 && g.seq == c->last_seq) {
        c->stats.n_duplicates++;
        emit(c, FWI_MSG_ACK, &c->last_ack);
        if (c->have_report && c->last_report.seq == g.seq) emit(c, FWI_MSG_REPORT, &c->last_report);
        return c->last_ack.accepted ? 0 : c->last_ack.reason;
    } else if (g.seq <= c->last_seq || g.seq <= c->cfg.seq_floor)
        reason = FWI_REASON_STALE_SEQ;
    if (reason) {
        c->stats.n_rejected++;
        c->last_reason = reason;
        count_bad(c, reason == FWI_REASON_STALE_SEQ ? &c->stats.n_stale : &c->stats.n_auth);
        send_ack(c, &g, reason);
        return reason;
    }
    /* The sequence number is fresh: from here on it is answered for good. A newer seq also
     * tells that the host has the previous report. */
    if (c->have_report && g.seq > c->last_report.seq) c->report_acked = 1;
    reason = check_gains(c, &g, now);
    c->last_seq = g.seq;
    memset(&c->last_ack, 0, sizeof c->last_ack);
    c->last_ack.rig_id = c->cfg.rig_id;
    c->last_ack.seq = g.seq;
    c->last_ack.episode_id = g.episode_id;
    c->last_ack.accepted = reason == FWI_REASON_NONE;
    c->last_ack.reason = reason;
    c->last_ack.tick = c->tick;
    if (reason) {
        c->stats.n_rejected++;
        c->last_reason = reason;
    } else {
        c->stats.n_accepted++;
        c->g = g;
        c->cost = 0.0;
        c->steps = 0;
        c->tick_start = -1;
        c->homing_ticks = 0;
        c->settle = 0;
        c->homing_start_us = now;
        c->reset_done = 0;
        c->mode = FWI_MODE_HOMING;
    }
    emit(c, FWI_MSG_ACK, &c->last_ack);
    return reason;
}

int fwi_ctrl_on_message(fwi_ctrl *ctrl, const uint8_t *msg, size_t len, uint64_t now_us)
{
    if (!ctrl) return FWI_E_ARG;
    if (!msg || len < 1) return FWI_E_TRUNCATED;
    const uint8_t type = msg[0];
    if (type == FWI_MSG_GAINS) return on_gains(ctrl, msg + 1, len - 1, now_us);
    if (type == FWI_MSG_HOST_HEARTBEAT) {
        gtmsg_host_heartbeat_t hb;
        if (fwi_msg_decode(FWI_MSG_HOST_HEARTBEAT, msg + 1, len - 1, &hb) != FWI_OK) {
            count_bad(ctrl, &ctrl->stats.n_fingerprint);
            return FWI_E_DECODE;
        }
        if (hb.rig_id != ctrl->cfg.rig_id && hb.rig_id != -1) {
            count_bad(ctrl, &ctrl->stats.n_foreign);
            return FWI_E_NOT_MINE;
        }
        const int a = fwi_auth_rig_heartbeat(&ctrl->auth, hb.seq, msg + 1, len - 1);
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

/* One running tick t = steps with state x; returns the mode that produced u. */
static int run_tick(fwi_ctrl *c, const double *x, double *u)
{
    const int nx = c->cfg.n_x, nu = c->cfg.n_u;
    if (c->steps >= c->g.horizon) {
        finish(c, FWI_REASON_NONE, x);
        return FWI_MODE_IDLE;
    }
    if (!all_finite(x, nx)) {
        finish(c, FWI_REASON_BAD_MEASUREMENT, x);
        return FWI_MODE_IDLE;
    }
    if (!in_limits(c, x)) {
        finish(c, FWI_REASON_STATE_LIMIT, x);
        return FWI_MODE_IDLE;
    }
    if (c->steps == 0) c->tick_start = c->tick;
    feedback(c, &c->g.K[0][0], FWI_MAX_NX, x, NULL, u);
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
    return FWI_MODE_RUNNING;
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

int fwi_ctrl_step(fwi_ctrl *ctrl, const double *x_measured, uint64_t now_us, double *u_out)
{
    if (!ctrl || !x_measured || !u_out) return FWI_E_ARG;
    fwi_ctrl *c = ctrl;
    const int nx = c->cfg.n_x, nu = c->cfg.n_u;
    double u[FWI_MAX_NU] = {0};
    const double *x = x_measured;
    int used;

    if (!hb_live(c, now_us) && c->mode != FWI_MODE_SAFE) {
        if (c->mode == FWI_MODE_HOMING || c->mode == FWI_MODE_RUNNING)
            finish(c, FWI_REASON_WATCHDOG, x);
        c->mode = FWI_MODE_SAFE;
    }
    used = c->mode;
    switch (c->mode) {
    case FWI_MODE_SAFE:
        safe_output(c, x, NULL, u);
        break;
    case FWI_MODE_HOMING:
        if (c->io.reset_state) {
            if (c->io.reset_state(c->io.user, c->g.x0, nx) != 0) {
                finish(c, FWI_REASON_HOMING_FAILED, x);
                used = FWI_MODE_IDLE;
                break;
            }
            /* The plant is at x0 now: this tick is running tick 0 from exactly x0. */
            c->mode = FWI_MODE_RUNNING;
            x = c->g.x0;
            used = run_tick(c, x, u);
            break;
        }
        if (!all_finite(x, nx)) {
            finish(c, FWI_REASON_BAD_MEASUREMENT, x);
            used = FWI_MODE_IDLE;
            break;
        }
        if (!in_limits(c, x)) {
            finish(c, FWI_REASON_STATE_LIMIT, x);
            used = FWI_MODE_IDLE;
            break;
        }
        {
            int at = 1;
            for (int i = 0; i < nx; i++)
                if (!(fabs(x[i] - c->g.x0[i]) <= c->cfg.homing_tol[i])) at = 0;
            c->settle = at ? c->settle + 1 : 0;
        }
        if (c->settle >= c->cfg.homing_settle_ticks) {
            c->mode = FWI_MODE_RUNNING;
            used = run_tick(c, x, u);
            break;
        }
        if (since(now_us, c->homing_start_us) > c->cfg.homing_timeout_us) {
            finish(c, FWI_REASON_HOMING_TIMEOUT, x);
            used = FWI_MODE_IDLE;
            break;
        }
        safe_output(c, x, c->g.x0, u);
        c->homing_ticks++;
        break;
    case FWI_MODE_RUNNING:
        used = run_tick(c, x, u);
        break;
    default: /* IDLE: zero output */
        break;
    }
    for (int i = 0; i < nu; i++) u_out[i] = u[i];

    if (c->cfg.state_decimation && c->tick % (int64_t)c->cfg.state_decimation == 0) {
        gtmsg_rig_state_t s;
        memset(&s, 0, sizeof s);
        s.rig_id = c->cfg.rig_id;
        s.tick = c->tick;
        s.t_us = (int64_t)now_us;
        s.mode = used;
        s.active_seq = (used == FWI_MODE_HOMING || used == FWI_MODE_RUNNING) ? c->g.seq : 0;
        s.n_x = nx;
        s.n_u = nu;
        for (int i = 0; i < nx; i++) s.x[i] = x[i];
        for (int i = 0; i < nu; i++) s.u[i] = u[i];
        emit(c, FWI_MSG_RIG_STATE, &s);
    }
    if (c->cfg.status_period_us && (!c->status_started || now_us >= c->next_status_us)) {
        c->status_started = 1;
        c->next_status_us = now_us + c->cfg.status_period_us;
        send_status(c, now_us);
    }
    repeat_report(c, now_us);
    c->tick++;
    return c->mode;
}

int fwi_ctrl_mode(const fwi_ctrl *ctrl) { return ctrl->mode; }

int64_t fwi_ctrl_active_seq(const fwi_ctrl *ctrl)
{
    return (ctrl->mode == FWI_MODE_HOMING || ctrl->mode == FWI_MODE_RUNNING) ? ctrl->g.seq : 0;
}

int64_t fwi_ctrl_tick(const fwi_ctrl *ctrl) { return ctrl->tick; }

const fwi_ctrl_stats *fwi_ctrl_get_stats(const fwi_ctrl *ctrl) { return &ctrl->stats; }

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
}
