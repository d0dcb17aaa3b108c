// sim_rig: fwi_ctrl + an ODE plant + a message transport (see sim_rig.h).
#include "sim_rig.h"

#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>

#include "fwi_proto.h"
#include "gaintune/gt_rng.h"

struct sim_rig {
    sim_rig_settings s;
    sim_rig_transport tr;
    int has_tr;
    sim_task task;
    sim_plant *plant;
    sim_sensor sensor;
    fwi_ctrl_raw raw;          // the raw readings behind sensor.y (streamed in rig_state_t)
    double K_nom[SIM_MAX_NU * SIM_MAX_NX];
    fwi_ctrl ctrl;
    int64_t ticks;
    uint64_t t0_ns;
    // episode bookkeeping
    int64_t next_seq;
    int64_t hb_seq;
    int use_seed_override;
    uint64_t seed_override;
    int reset_this_tick;
    int have_report;
    gtmsg_report_t report;
    uint8_t rxbuf[FWI_PAYLOAD_MAX];
};

namespace {
void take_raw(sim_rig *r) {
    sim_sensor_raw(&r->sensor, &r->raw.n_enc, r->raw.enc, &r->raw.tach, &r->raw.status);
}

uint64_t mono_ns() {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

void set_detail(char *detail, const char *fmt, const char *a, const char *b = "") {
    if (detail) std::snprintf(detail, SIM_RIG_DETAIL_CAP, fmt, a, b);
}

int on_send(void *user, uint8_t type, const uint8_t *payload, size_t len) {
    sim_rig *r = static_cast<sim_rig *>(user);
    if (type == FWI_MSG_REPORT) {
        if (fwi_msg_decode(type, payload, len, &r->report) == FWI_OK) r->have_report = 1;
    }
    if (!r->has_tr || !r->tr.send) return 0;
    return r->tr.send(r->tr.user, type, payload, len);
}

int on_teleport(void *user, const double *x0, int n_x) {
    sim_rig *r = static_cast<sim_rig *>(user);
    if (n_x != r->task.nx) return -1;
    if (r->use_seed_override) {
        sim_plant_seed(r->plant, r->seed_override);
    } else {
        // Independent, reproducible noise per episode: stream (seed, seq) of the rig's seed.
        gt_rng g;
        gt_rng_seed_stream(&g, r->s.seed, (uint64_t)fwi_ctrl_active_seq(&r->ctrl));
        sim_plant_seed(r->plant, gt_rng_u64(&g));
    }
    if (sim_plant_reset(r->plant, x0) != GT_OK) return -1;
    sim_sensor_reset(&r->sensor, r->plant, x0);
    take_raw(r);  // fwi_ctrl reads it when it streams this tick, after this hook
    r->reset_this_tick = 1;
    return 0;
}

// A named parameter of the plant (sim_plant_params); NAN if it has none.
double plant_param(const sim_plant *p, const char *name) {
    const sim_param *ps = nullptr;
    const int n = sim_plant_params(p, &ps);
    for (int i = 0; i < n; ++i)
        if (!std::strcmp(ps[i].name, name)) return ps[i].value;
    return NAN;
}

// Physical homing of a Qube plant: the controller's homing settings, and the plant at rest
// where a real one starts (the Furuta pendulum hanging down, the disk at 0).
gt_status physical_homing(sim_rig *r, const sim_rig_settings *s, fwi_ctrl_config *c,
                          char *detail) {
    const sim_task &t = r->task;
    double start[SIM_MAX_NX] = {0};
    c->home.hold = s->hold;
    c->homing_timeout_us = s->homing_timeout_us;
    if (!std::strcmp(t.name, "furuta")) {
        const double Lp = plant_param(r->plant, "Lp"), g = plant_param(r->plant, "g");
        c->home.kind = FWI_HOME_SWINGUP;
        c->home.angle = 1;
        c->home.rate = 3;
        c->home.omega0 = std::sqrt(3 * g / (2 * Lp));  // uniform rod about its end: J = m Lp²/3
        c->home.swing_gain = s->swing_gain;
        double lo = 0, hi = 0;
        sim_plant_input_limits(r->plant, &lo, &hi);
        c->home.swing_u_max = s->swing_u_max > 0 ? s->swing_u_max : hi;
        c->home.ramp_rate[0] = s->arm_ramp;
        c->homing_tol[0] = c->homing_tol[1] = 2.0 * M_PI / 180;  // 2°
        c->homing_tol[2] = c->homing_tol[3] = 0.5;                // rad/s
        c->homing_settle_ticks = 25;                              // 0.1 s at 250 Hz
        start[1] = M_PI;
    } else {
        c->home.kind = FWI_HOME_POSITION;
        c->homing_tol[0] = 0.05;  // rad (2.9°)
        c->homing_tol[1] = 0.5;   // rad/s: the encoder's rate at 100 Hz moves in 0.3 rad/s steps
    }
    if (sim_plant_reset(r->plant, start) != GT_OK) {
        set_detail(detail, "physical homing: cannot put %s at its start%s", t.name);
        return GT_E_INVALID_ARG;
    }
    sim_sensor_reset(&r->sensor, r->plant, start);
    take_raw(r);
    return GT_OK;
}

uint64_t now_us(const sim_rig *r) {
    if (r->s.clock == SIM_RIG_CLOCK_WALL) return (mono_ns() - r->t0_ns) / 1000u;
    return (uint64_t)std::llround((double)r->ticks * r->task.dt * 1e6);
}

void sleep_until_ns(uint64_t t_ns) {
    struct timespec ts;
    ts.tv_sec = (time_t)(t_ns / 1000000000ull);
    ts.tv_nsec = (long)(t_ns % 1000000000ull);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    }
}

gt_status feed_heartbeat(sim_rig *r) {
    gtmsg_host_heartbeat_t hb;
    std::memset(&hb, 0, sizeof hb);
    hb.rig_id = r->s.rig_id;
    hb.seq = ++r->hb_seq;
    hb.host_time_us = (int64_t)now_us(r);
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_HOST_HEARTBEAT, &hb, buf, sizeof buf);
    if (n < 0) return GT_E_IO;
    return fwi_ctrl_on_message(&r->ctrl, FWI_MSG_HOST_HEARTBEAT, buf, (size_t)n, now_us(r)) == 0
               ? GT_OK
               : GT_E_STATE;
}
}  // namespace

extern "C" {

void sim_rig_settings_default(sim_rig_settings *s) {
    s->rig_id = 1;
    s->seed = 0;
    s->noise_scale = 1.0;
    s->quantize = 1;
    s->velocity_filter_hz = SIM_DEFAULT_VELOCITY_FILTER_HZ;
    s->arm_tach = 0;
    s->clock = SIM_RIG_CLOCK_SIM;
    s->heartbeat_timeout_us = 0;
    s->state_decimation = 1;
    s->status_period_us = FWI_CTRL_DEFAULT_STATUS_PERIOD_US;
    s->report_repeat_us = FWI_CTRL_DEFAULT_REPORT_REPEAT_US;
    s->realtime = 0;
    std::memset(s->key, 0, sizeof s->key);
    s->key_len = 0;
    std::memset(s->nonce_seed, 0, sizeof s->nonce_seed);
    s->homing = SIM_RIG_HOMING_TELEPORT;
    s->hold = 1;
    s->swing_u_max = 0.0;
    s->swing_gain = FWI_HOME_DEFAULT_SWING_GAIN;
    s->arm_ramp = SIM_RIG_DEFAULT_ARM_RAMP;
    s->homing_timeout_us = SIM_RIG_DEFAULT_HOMING_TIMEOUT_US;
}

gt_status sim_rig_settings_validate(const sim_rig_settings *s, const char **what) {
    const char *w = nullptr;
    if (!s) w = "settings";
    else if (!std::isfinite(s->noise_scale) || s->noise_scale < 0) w = "noise_scale";
    else if (s->quantize != 0 && s->quantize != 1) w = "quantize";
    else if (!std::isfinite(s->velocity_filter_hz) || s->velocity_filter_hz < 0) w = "velocity_filter_hz";
    else if (s->arm_tach != 0 && s->arm_tach != 1) w = "arm_tach";
    else if (s->clock != SIM_RIG_CLOCK_SIM && s->clock != SIM_RIG_CLOCK_WALL) w = "clock";
    else if (s->realtime != 0 && s->realtime != 1) w = "realtime";
    else if (s->homing != SIM_RIG_HOMING_TELEPORT && s->homing != SIM_RIG_HOMING_PHYSICAL)
        w = "homing";
    else if (s->hold != 0 && s->hold != 1) w = "hold";
    else if (!std::isfinite(s->swing_u_max) || s->swing_u_max < 0) w = "swing_u_max";
    else if (!std::isfinite(s->swing_gain) || s->swing_gain <= 0) w = "swing_gain";
    else if (!std::isfinite(s->arm_ramp) || s->arm_ramp <= 0) w = "arm_ramp";
    else if (s->homing_timeout_us == 0) w = "homing_timeout_us";
    if (what) *what = w;
    return w ? GT_E_INVALID_ARG : GT_OK;
}

gt_status sim_rig_create(const char *system, const sim_rig_settings *s,
                         const sim_rig_transport *transport, sim_rig **out, char *detail) {
    if (!out) return GT_E_INVALID_ARG;
    sim_rig_settings d;
    sim_rig_settings_default(&d);
    if (!s) s = &d;
    const char *what = nullptr;
    if (sim_rig_settings_validate(s, &what) != GT_OK) {
        set_detail(detail, "sim_rig: invalid setting %s", what);
        return GT_E_INVALID_ARG;
    }
    sim_rig *r = new (std::nothrow) sim_rig();
    if (!r) return GT_E_CAPACITY;
    r->s = *s;
    if (transport) {
        r->tr = *transport;
        r->has_tr = 1;
    }
    gt_status st = sim_task_get(system ? system : "", &r->task);
    if (st != GT_OK) {
        set_detail(detail, "unknown system '%s' (disk, furuta, cartpole, quadcopter)",
                   system ? system : "");
        delete r;
        return st;
    }
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    ps.noise_scale = s->noise_scale;
    ps.seed = s->seed;
    sim_sensor_settings ss;
    sim_sensor_settings_default(&ss);
    ss.quantize = s->quantize;
    ss.velocity_filter_hz = s->velocity_filter_hz;
    ss.arm_tach = s->arm_tach;
    st = sim_task_make_plant(&r->task, &ps, &r->plant);
    if (st == GT_OK) st = sim_task_nominal_lqr(&r->task, r->plant, r->K_nom, detail);
    if (st == GT_OK) {
        st = sim_sensor_init(&r->sensor, r->plant, r->task.dt, &ss);
        const double zero[SIM_MAX_NX] = {0};  // the linearisation leaves the plant reset at 0
        if (st == GT_OK) {
            sim_sensor_reset(&r->sensor, r->plant, zero);
            take_raw(r);
        }
    }
    if (st != GT_OK) {
        if (r->plant) sim_plant_destroy(r->plant);
        delete r;
        return st;
    }
    const sim_task &t = r->task;
    const bool physical = s->homing == SIM_RIG_HOMING_PHYSICAL;
    if (physical && !sim_plant_is_qube(r->plant)) {
        set_detail(detail, "physical homing: no real start modelled for %s (the Qube plants "
                   "disk and furuta only)%s", t.name);
        sim_plant_destroy(r->plant);
        delete r;
        return GT_E_INVALID_ARG;
    }
    fwi_ctrl_config c;
    fwi_ctrl_config_default(&c);
    c.rig_id = s->rig_id;
    c.dt = t.dt;
    c.n_x = t.nx;
    c.n_u = t.nu;
    std::memcpy(c.Q, t.Q, sizeof(double) * t.nx * t.nx);
    std::memcpy(c.R, t.R, sizeof(double) * t.nu * t.nu);
    double kmax = 0;
    for (int i = 0; i < t.nu; ++i) {
        c.u_min[i] = t.u_min[i];
        c.u_max[i] = t.u_max[i];
        for (int j = 0; j < t.nx; ++j) {
            c.K_safe[i * t.nx + j] = r->K_nom[i * t.nx + j];
            kmax = std::fmax(kmax, std::fabs(r->K_nom[i * t.nx + j]));
        }
    }
    for (int i = 0; i < t.nx; ++i) {
        c.x_min[i] = t.x_min[i];
        c.x_max[i] = t.x_max[i];
    }
    c.has_safe = 1;
    // Simulated plant: a gain bound well outside any domain the tuner explores (100 × nominal).
    c.k_abs_max = std::fmax(FWI_CTRL_DEFAULT_K_ABS_MAX, 100 * kmax);
    c.heartbeat_timeout_us = s->heartbeat_timeout_us;
    c.state_decimation = s->state_decimation;
    c.status_period_us = s->status_period_us;
    c.report_repeat_us = s->report_repeat_us;
    c.auth_required = s->key_len > 0;
    c.key_len = s->key_len;
    std::memcpy(c.key, s->key, sizeof c.key);
    std::memcpy(c.nonce_seed, s->nonce_seed, sizeof c.nonce_seed);
    if (physical && physical_homing(r, s, &c, detail) != GT_OK) {
        sim_plant_destroy(r->plant);
        delete r;
        return GT_E_INVALID_ARG;
    }
    fwi_ctrl_io io;
    io.send = on_send;
    io.teleport = physical ? nullptr : on_teleport;
    io.user = r;
    r->t0_ns = mono_ns();
    int fs = fwi_ctrl_init(&r->ctrl, &c, &io, now_us(r));
    if (fs != FWI_OK) {
        const char *w = nullptr;
        if (fwi_ctrl_config_validate(&c, &w) == FWI_OK) w = "io";
        set_detail(detail, "fwi_ctrl_init refused the %s task config (%s)", t.name, w ? w : "?");
        sim_plant_destroy(r->plant);
        delete r;
        return GT_E_INVALID_ARG;
    }
    r->next_seq = 1;
    *out = r;
    return GT_OK;
}

void sim_rig_destroy(sim_rig *r) {
    if (!r) return;
    sim_plant_destroy(r->plant);
    delete r;
}

const sim_task *sim_rig_task(const sim_rig *r) { return &r->task; }
sim_plant *sim_rig_plant(sim_rig *r) { return r->plant; }
const fwi_ctrl *sim_rig_ctrl(const sim_rig *r) { return &r->ctrl; }
const double *sim_rig_nominal_K(const sim_rig *r) { return r->K_nom; }
uint64_t sim_rig_now_us(const sim_rig *r) { return now_us(r); }

gt_status sim_rig_tick(sim_rig *r) {
    gt_status st = GT_OK;
    if (r->has_tr && r->tr.poll) {
        for (;;) {
            uint8_t type = 0;
            size_t len = 0;
            const int got = r->tr.poll(r->tr.user, &type, r->rxbuf, sizeof r->rxbuf, &len);
            if (got < 0) {
                st = GT_E_IO;
                break;
            }
            if (got == 0) break;
            // Rejections and foreign messages are answered/counted by the controller itself.
            (void)fwi_ctrl_on_message(&r->ctrl, type, r->rxbuf, len, now_us(r));
        }
    }
    // The measurement read after the last plant step (or at the last reset) is this tick's.
    double y[SIM_MAX_NX], u[SIM_MAX_NU];
    std::memcpy(y, r->sensor.y, sizeof(double) * (size_t)r->task.nx);
    r->reset_this_tick = 0;
    (void)fwi_ctrl_step_raw(&r->ctrl, y, &r->raw, now_us(r), u);
    // A non-finite u cannot come out of fwi_ctrl (it saturates a finite product or outputs 0);
    // a diverged plant reads as a non-finite measurement, which the controller aborts on.
    if (sim_plant_step(r->plant, u, r->task.dt) != GT_OK) {
        // Diverged: the sensor reads NaN and the controller aborts on it next tick.
    }
    (void)sim_sensor_read(&r->sensor, r->plant, nullptr);
    take_raw(r);
    r->ticks++;
    return st;
}

void sim_rig_link_error(sim_rig *r, int fwi_status) {
    if (r) (void)fwi_ctrl_link_error(&r->ctrl, fwi_status);
}

gt_status sim_rig_run(sim_rig *r, int64_t max_ticks, volatile int *stop) {
    gt_status worst = GT_OK;
    const uint64_t dt_ns = (uint64_t)std::llround(r->task.dt * 1e9);
    uint64_t slot = mono_ns();
    for (int64_t k = 0; (max_ticks < 0 || k < max_ticks) && !(stop && *stop); ++k) {
        const int mode = fwi_ctrl_mode(&r->ctrl);
        const int busy = mode == FWI_MODE_HOMING || mode == FWI_MODE_RUNNING;
        if (r->s.realtime || !busy) {
            slot += dt_ns;
            const uint64_t now = mono_ns();
            if (slot > now) sleep_until_ns(slot);
            else if (now - slot > 100 * dt_ns) slot = now;  // fell behind: do not burst
        } else {
            slot = mono_ns();
        }
        gt_status st = sim_rig_tick(r);
        if (st == GT_E_IO) return st;  // the link is gone: a rig without a host stops
        if (st != GT_OK) worst = st;
    }
    return worst;
}

}  // extern "C"

namespace {
// Ticks homing may take: one with the teleport hook, else up to its timeout.
int64_t homing_ticks_max(const sim_rig *r) {
    if (r->ctrl.io.teleport) return 1;
    return (int64_t)std::ceil(1e-6 * r->ctrl.cfg.homing_timeout_us / r->task.dt) + 1;
}

// Hands one request (type, payload) to the controller as a link would and ticks until its
// report (at most max_ticks), heartbeating if the watchdog is on.
gt_status run_request(sim_rig *r, uint8_t type, const uint8_t *payload, size_t len, uint64_t seed,
                      int64_t max_ticks, char *detail) {
    const sim_task &t = r->task;
    const int hb = r->s.heartbeat_timeout_us != 0;
    if (hb && feed_heartbeat(r) != GT_OK) return GT_E_STATE;
    r->have_report = 0;
    r->use_seed_override = 1;
    r->seed_override = seed;
    if (!r->ctrl.io.teleport) sim_plant_seed(r->plant, seed);  // physical: no reset to reseed at
    const int rc = fwi_ctrl_on_message(&r->ctrl, type, payload, len, now_us(r));
    if (rc != 0) {
        r->use_seed_override = 0;
        set_detail(detail, "controller rejected the request: %s%s",
                   rc > 0 ? fwi_reason_str(rc) : fwi_strerror(rc));
        return GT_E_INVALID_ARG;
    }
    const double hb_every = 0.1;  // s of controller time between in-process heartbeats
    double next_hb = hb_every;
    gt_status st = GT_OK;
    for (int64_t k = 0; k < max_ticks && !r->have_report; ++k) {
        if (hb && (double)k * t.dt >= next_hb) {
            next_hb += hb_every;
            if (feed_heartbeat(r) != GT_OK) st = GT_E_STATE;
        }
        gt_status ts = sim_rig_tick(r);
        if (ts != GT_OK) st = ts;
    }
    r->use_seed_override = 0;
    if (!r->have_report) {
        set_detail(detail, "no report from the controller within the horizon on %s%s", t.name);
        return GT_E_STATE;
    }
    return st;
}
}  // namespace

extern "C" {

gt_status sim_rig_episode(sim_rig *r, const double *K, uint64_t seed, sim_episode_result *out,
                          char *detail) {
    if (!r) return GT_E_INVALID_ARG;
    return sim_rig_episode_budget(r, K, seed, r->task.cost_budget, out, detail);
}

gt_status sim_rig_episode_budget(sim_rig *r, const double *K, uint64_t seed, double cost_budget,
                                 sim_episode_result *out, char *detail) {
    if (!r || !K || !out) return GT_E_INVALID_ARG;
    const sim_task &t = r->task;
    for (int i = 0; i < t.nx * t.nu; ++i)
        if (!std::isfinite(K[i])) {
            set_detail(detail, "gains for %s: K has a non-finite entry%s", t.name);
            return GT_E_NOT_FINITE;
        }
    gtmsg_gains_t g;
    std::memset(&g, 0, sizeof g);
    g.rig_id = r->s.rig_id;
    g.seq = r->next_seq++;
    g.episode_id = g.seq;
    g.n_x = t.nx;
    g.n_u = t.nu;
    for (int i = 0; i < t.nu; ++i)
        for (int j = 0; j < t.nx; ++j) g.K[i][j] = K[i * t.nx + j];
    for (int j = 0; j < t.nx; ++j) g.x0[j] = t.x0[j];
    g.horizon = t.horizon;
    g.cost_budget = cost_budget;
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    const int n = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    if (n < 0) return GT_E_IO;
    gt_status st =
        run_request(r, FWI_MSG_GAINS, buf, (size_t)n, seed, homing_ticks_max(r) + t.horizon + 16,
                    detail);
    if (st == GT_E_INVALID_ARG || !r->have_report) return st;
    sim_episode_result res;
    std::memset(&res, 0, sizeof res);
    res.cost = r->report.cost;
    res.steps = r->report.steps;
    res.abort_reason = r->report.abort_reason;
    for (int i = 0; i < t.nx; ++i) res.x_final[i] = r->report.x_final[i];
    *out = res;
    return st;
}

void sim_rig_excite_fill(const sim_rig *r, gtmsg_excite_t *e) {
    fwi_excite_fill(e, &r->ctrl.cfg);
}

gt_status sim_rig_excite(sim_rig *r, gtmsg_excite_t *e, uint64_t seed, gtmsg_report_t *out,
                         char *detail) {
    if (!r || !e || !out) return GT_E_INVALID_ARG;
    if (e->seq == 0) e->seq = r->next_seq++;
    else if (e->seq >= r->next_seq) r->next_seq = e->seq + 1;
    const int reason = fwi_excite_check(&r->ctrl.cfg, e);
    if (reason != FWI_REASON_NONE) {
        set_detail(detail, "excitation for %s refused: %s", r->task.name, fwi_reason_str(reason));
        return GT_E_INVALID_ARG;
    }
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    const int n = fwi_msg_encode(FWI_MSG_EXCITE, e, buf, sizeof buf);
    if (n < 0) return GT_E_IO;
    // homing + duration + the reporting tick, with margin
    gt_status st = run_request(r, FWI_MSG_EXCITE, buf, (size_t)n, seed,
                               homing_ticks_max(r) + e->duration + 16, detail);
    if (st == GT_E_INVALID_ARG || !r->have_report) return st;
    *out = r->report;
    return st;
}

}  // extern "C"
