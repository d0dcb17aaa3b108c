// sim_record: the system-ID experiments → LCM event log of rig_state_t (see sim_record.h).
#include "sim_record.h"

#include <lcm/eventlog.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "fwi_proto.h"
#include "gaintune/gt_rng.h"
#include "fwi_excite.h"
#include "sim_rig.h"
#include "sim_sensor.h"
#include "sim_task.h"

namespace {
constexpr double kDeg = M_PI / 180.0;

struct writer {
    lcm_eventlog_t *log = nullptr;
    FILE *csv = nullptr;
    int64_t eventnum = 0;
    int64_t t_offset_us = 0;
    int32_t rig_id = 1;
    const sim_task *t = nullptr;
    bool ok = true;

    const sim_sensor *sens = nullptr;
    int32_t n_enc = 0, enc[FWI_MAX_ENC] = {0}, status = 0;
    uint32_t tach = 0;

    // The raw readings behind the measurement just taken (before the plant steps on).
    void take_raw() { sim_sensor_raw(sens, &n_enc, enc, &tach, &status); }

    void put(int64_t run, int64_t tick, const double *y, const double *u) {
        gtmsg_rig_state_t s;
        std::memset(&s, 0, sizeof s);
        s.rig_id = rig_id;
        s.tick = tick;
        s.t_us = std::llround((double)tick * t->dt * 1e6);
        s.mode = FWI_MODE_RUNNING;
        s.active_seq = run;
        s.n_x = t->nx;
        s.n_u = t->nu;
        for (int i = 0; i < t->nx; ++i) s.x[i] = y[i];
        for (int i = 0; i < t->nu; ++i) s.u[i] = u[i];
        s.n_enc = n_enc;
        for (int i = 0; i < n_enc; ++i) s.enc[i] = enc[i];
        s.tach = (int32_t)tach;
        s.sensor_status = status;
        uint8_t buf[FWI_RIG_PAYLOAD_MAX];
        const int n = fwi_msg_encode(FWI_MSG_RIG_STATE, &s, buf, sizeof buf);
        if (n < 0) {
            ok = false;
            return;
        }
        char channel[] = "GT_RIG_STATE";
        lcm_eventlog_event_t ev;
        ev.eventnum = eventnum++;
        ev.timestamp = t_offset_us + s.t_us;
        ev.channellen = (int32_t)std::strlen(channel);
        ev.datalen = n;
        ev.channel = channel;
        ev.data = buf;
        if (lcm_eventlog_write_event(log, &ev) != 0) ok = false;
        if (csv) {
            for (int i = 0; i < t->nx; ++i) std::fprintf(csv, "%.17g,", y[i]);
            for (int i = 0; i < t->nu; ++i)
                std::fprintf(csv, "%.17g%s", u[i], i + 1 < t->nu ? "," : "\n");
        }
    }
};

double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// The rig's experiment: every message the rig sends goes into the log on its channel (as
// gaintuned records a rig), rig_state ticks also into the CSV.
struct rig_writer {
    lcm_eventlog_t *log = nullptr;
    FILE *csv = nullptr;
    const sim_rig *rig = nullptr;
    int64_t eventnum = 0, states = 0, last_exp = -1;
    bool ok = true;
};

int rig_send(void *user, uint8_t type, const uint8_t *payload, size_t len) {
    rig_writer *w = static_cast<rig_writer *>(user);
    const char *ch = fwi_channel(type);
    if (!ch) {
        w->ok = false;
        return -1;
    }
    lcm_eventlog_event_t ev;
    ev.eventnum = w->eventnum++;
    ev.timestamp = (int64_t)sim_rig_now_us(w->rig);
    ev.channellen = (int32_t)std::strlen(ch);
    ev.datalen = (int32_t)len;
    ev.channel = const_cast<char *>(ch);
    ev.data = const_cast<uint8_t *>(payload);
    if (lcm_eventlog_write_event(w->log, &ev) != 0) w->ok = false;
    if (type != FWI_MSG_RIG_STATE) return 0;
    gtmsg_rig_state_t st;
    if (fwi_msg_decode(FWI_MSG_RIG_STATE, payload, len, &st) < 0) {
        w->ok = false;
        return -1;
    }
    ++w->states;
    if (w->csv) {
        if (w->last_exp >= 0 && st.experiment_id != w->last_exp) std::fputc('\n', w->csv);
        for (int i = 0; i < st.n_x; ++i) std::fprintf(w->csv, "%.17g,", st.x[i]);
        for (int i = 0; i < st.n_u; ++i)
            std::fprintf(w->csv, "%.17g%s", st.u[i], i + 1 < st.n_u ? "," : "\n");
    }
    w->last_exp = st.experiment_id;
    return 0;
}

// The rig's experiment of a plant's base name (sim_record.h); false when it has none. The values
// are measured in sim/README.md "The rig's experiment"; every run starts at rest at 0 and stops
// only at the rig's own state limits.
bool rig_experiment_of_base(const char *base, sim_record_rig_experiment *x) {
    std::memset(x, 0, sizeof *x);
    if (!std::strcmp(base, "furuta")) {
        x->runs = 5, x->ticks = 285, x->signal = FWI_EXCITE_WHITE, x->amplitude = 3.0;
        x->hold_ticks = 5, x->nx = 4;
    } else if (!std::strcmp(base, "disk")) {
        x->runs = 1, x->ticks = 500, x->signal = FWI_EXCITE_WHITE, x->amplitude = 4.0;
        x->hold_ticks = 1, x->nx = 2;
    } else {
        return false;
    }
    for (int i = 0; i < SIM_MAX_NX; ++i) x->x_limit[i] = INFINITY;
    x->closed_loop = 1;
    return true;
}

// The plant's experiment with sim_record_settings' replacements.
sim_record_rig_experiment plan_for(const sim_record_rig_experiment &x,
                                   const sim_record_settings *s) {
    sim_record_rig_experiment q = x;
    if (s->amplitude > 0) q.amplitude = s->amplitude;
    if (s->signal > 0) q.signal = s->signal;
    if (s->hold_ticks > 0) q.hold_ticks = s->hold_ticks;
    return q;
}

// The runs of the plan through the rig r; the plant noise and the signal seeds of run k are
// drawn from the stream (seed, 1). GT_OK, or the rig's refusal in detail.
gt_status excite_runs(sim_rig *r, const sim_record_rig_experiment &x, uint64_t seed,
                      sim_record_info *inf, char *detail) {
    const sim_task *t = sim_rig_task(r);
    gt_rng in;
    gt_rng_seed_stream(&in, seed, 1);
    for (int run = 1; run <= x.runs; ++run) {
        gtmsg_excite_t e;
        sim_rig_excite_fill(r, &e);
        e.experiment_id = run;
        e.signal = x.signal;
        for (int i = 0; i < t->nu; ++i) e.amplitude[i] = x.amplitude;
        e.seed = (int64_t)(gt_rng_u64(&in) >> 1);
        e.hold_ticks = x.hold_ticks;
        e.duration = x.ticks;
        for (int i = 0; i < t->nx; ++i) {
            e.x0[i] = x.x0[i];
            e.x_limit[i] = x.x_limit[i];
        }
        e.has_gain = x.closed_loop;
        if (e.has_gain)
            for (int i = 0; i < t->nu; ++i)
                for (int j = 0; j < t->nx; ++j) e.K[i][j] = sim_rig_nominal_K(r)[i * t->nx + j];
        const uint64_t noise = gt_rng_u64(&in);
        gtmsg_report_t rep;
        char d2[SIM_RIG_DETAIL_CAP] = "";
        gt_status st = sim_rig_excite(r, &e, noise, &rep, d2);
        if (st != GT_OK) {
            if (detail) std::snprintf(detail, 160, "record: run %d: %.120s", run, d2);
            return st;
        }
        inf->runs++;
        inf->seconds += (double)rep.steps * t->dt;
    }
    return GT_OK;
}

gt_status record_rig(const sim_task &t, const char *path, const sim_record_settings *s,
                     sim_record_info *info, char *detail) {
    sim_record_rig_experiment x;
    if (!rig_experiment_of_base(sim_plant_base_name(t.name), &x)) {
        if (detail) std::snprintf(detail, 160, "record: %s has no rig experiment (disk and furuta have)", t.name);
        return GT_E_INVALID_ARG;
    }
    const sim_record_rig_experiment plan = plan_for(x, s);
    sim_rig_settings rs;
    sim_rig_settings_default(&rs);
    rs.rig_id = s->rig_id;
    rs.seed = s->seed;
    rs.noise_scale = s->noise_scale;
    rs.quantize = s->quantize;
    rs.velocity_filter_hz = s->velocity_filter_hz;
    rs.arm_tach = s->arm_tach;
    rs.status_period_us = 0;
    rs.state_decimation = 0;  // an experiment streams every one of its ticks regardless
    rig_writer w;
    if (!(w.log = lcm_eventlog_create(path, "w"))) {
        if (detail) std::snprintf(detail, 160, "record: cannot write %.100s: %s", path, std::strerror(errno));
        return GT_E_IO;
    }
    gt_status st = GT_OK;
    if (s->csv_path && !(w.csv = std::fopen(s->csv_path, "w"))) {
        if (detail) std::snprintf(detail, 160, "record: cannot write %.100s: %s", s->csv_path, std::strerror(errno));
        st = GT_E_IO;
    }
    sim_rig_transport tr = {rig_send, nullptr, &w};
    sim_rig *r = nullptr;
    char d2[SIM_RIG_DETAIL_CAP] = "";
    if (st == GT_OK && (st = sim_rig_create(t.name, &rs, &tr, &r, d2)) != GT_OK && detail)
        std::snprintf(detail, 160, "record: %.140s", d2);
    sim_record_info inf = {0, 0, 0.0};
    if (st == GT_OK) {
        w.rig = r;
        st = excite_runs(r, plan, s->seed, &inf, detail);
    }
    sim_rig_destroy(r);
    lcm_eventlog_destroy(w.log);
    if (w.csv && (std::ferror(w.csv) | std::fclose(w.csv))) w.ok = false;
    if (st == GT_OK && !w.ok) {
        if (detail) std::snprintf(detail, 160, "record: writing %.100s failed", path);
        st = GT_E_IO;
    }
    inf.events = w.states;
    if (st == GT_OK && info) *info = inf;
    return st;
}
}  // namespace

extern "C" {

gt_status sim_record_rig_experiment_of(const char *system, sim_record_rig_experiment *x,
                                       char *detail) {
    if (!system || !x) return GT_E_INVALID_ARG;
    if (!rig_experiment_of_base(sim_plant_base_name(system), x)) {
        if (detail)
            std::snprintf(detail, 160, "record: %.100s has no rig experiment (disk and furuta have)",
                          system);
        return GT_E_INVALID_ARG;
    }
    return GT_OK;
}

void sim_record_settings_default(sim_record_settings *s) {
    s->experiment = SIM_RECORD_RANDOM_INPUT;
    s->amplitude = 0;
    s->signal = 0;
    s->hold_ticks = 0;
    s->seed = 0;
    s->noise_scale = 1.0;
    s->quantize = 1;
    s->velocity_filter_hz = SIM_DEFAULT_VELOCITY_FILTER_HZ;
    s->arm_tach = 0;
    s->rig_id = 1;
    s->csv_path = nullptr;
}

// The experiment field may hold any int a C caller stored: read it as an int (loading an
// out-of-range value as the enum type is undefined behaviour in C++).
static int experiment_int(const sim_record_settings *s) {
    static_assert(sizeof s->experiment == sizeof(int), "enum is int-sized");
    int v;
    std::memcpy(&v, &s->experiment, sizeof v);
    return v;
}

gt_status sim_record(const char *system, const char *path, const sim_record_settings *s,
                     sim_record_info *info, char *detail) {
    sim_record_settings d;
    sim_record_settings_default(&d);
    if (!s) s = &d;
    if (!path) return GT_E_INVALID_ARG;
    if (!std::isfinite(s->noise_scale) || s->noise_scale < 0 || (s->quantize != 0 && s->quantize != 1) ||
        !std::isfinite(s->velocity_filter_hz) || s->velocity_filter_hz < 0 ||
        (s->arm_tach != 0 && s->arm_tach != 1) || !std::isfinite(s->amplitude) || s->amplitude < 0 ||
        (experiment_int(s) != SIM_RECORD_RANDOM_INPUT && experiment_int(s) != SIM_RECORD_RIG_EXCITE) ||
        (s->signal != 0 && s->signal != FWI_EXCITE_WHITE && s->signal != FWI_EXCITE_PRBS) || s->hold_ticks < 0) {
        if (detail) std::snprintf(detail, 160, "record: invalid noise_scale, quantize, velocity_filter_hz, arm_tach, amplitude, signal, hold_ticks or experiment");
        return GT_E_INVALID_ARG;
    }
    sim_task t;
    gt_status st = sim_task_get(system ? system : "", &t);
    if (st != GT_OK) {
        if (detail) std::snprintf(detail, 160, "record: unknown system '%.40s'", system ? system : "");
        return st;
    }
    if (s->experiment == SIM_RECORD_RIG_EXCITE) return record_rig(t, path, s, info, detail);
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    ps.noise_scale = s->noise_scale;
    sim_sensor_settings ss;
    sim_sensor_settings_default(&ss);
    ss.quantize = s->quantize;
    ss.velocity_filter_hz = s->velocity_filter_hz;
    ss.arm_tach = s->arm_tach;
    sim_plant *p = nullptr;
    st = sim_task_make_plant(&t, &ps, &p);
    if (st != GT_OK) return st;
    sim_sensor sens;
    if ((st = sim_sensor_init(&sens, p, t.dt, &ss)) != GT_OK) {
        sim_plant_destroy(p);
        return st;
    }
    double K[SIM_MAX_NU * SIM_MAX_NX];
    if (!std::strcmp(t.name, "quadcopter")) {
        st = sim_task_nominal_lqr(&t, p, K, detail);
        if (st != GT_OK) {
            sim_plant_destroy(p);
            return st;
        }
    }
    writer w;
    w.t = &t;
    w.sens = &sens;
    w.rig_id = s->rig_id;
    w.log = lcm_eventlog_create(path, "w");
    if (!w.log) {
        if (detail) std::snprintf(detail, 160, "record: cannot write %.100s: %s", path, std::strerror(errno));
        sim_plant_destroy(p);
        return GT_E_IO;
    }
    if (s->csv_path && !(w.csv = std::fopen(s->csv_path, "w"))) {
        if (detail) std::snprintf(detail, 160, "record: cannot write %.100s: %s", s->csv_path, std::strerror(errno));
        lcm_eventlog_destroy(w.log);
        sim_plant_destroy(p);
        return GT_E_IO;
    }
    gt_rng in;  // inputs and waypoints; the plant noise has its own stream
    gt_rng_seed_stream(&in, s->seed, 1);
    sim_plant_seed(p, s->seed);
    const double x_zero[SIM_MAX_NX] = {0};
    double y[SIM_MAX_NX], u[SIM_MAX_NU], u_app[SIM_MAX_NU];
    const double zero_u[SIM_MAX_NU] = {0};
    sim_record_info inf = {0, 0, 0.0};
    auto end_run = [&](int64_t ticks) {
        if (w.csv) std::fputc('\n', w.csv);
        w.t_offset_us += std::llround((double)ticks * t.dt * 1e6);
        inf.runs++;
        inf.seconds += (double)(ticks - 1) * t.dt;
    };

    const char *base = sim_plant_base_name(t.name);  // a real-Qube variant: its plant's experiment
    if (!std::strcmp(base, "disk") || !std::strcmp(base, "quadcopter")) {
        const bool quad = base[0] == 'q';
        const int64_t n = std::llround((quad ? 50.0 : 5.0) / t.dt);
        const int64_t per_wp = n / 10;
        // The reference walks to each waypoint at ≤ 0.5 m/s per axis and ≤ 0.5 rad/s in yaw, so
        // the LQR stays near hover, where the identified linear model is meant to hold.
        double ref[SIM_MAX_NX] = {0}, wp[SIM_MAX_NX] = {0};
        if (sim_plant_reset(p, x_zero) != GT_OK) w.ok = false;
        sim_sensor_reset(&sens, p, x_zero);
        for (int64_t k = 0; k <= n && w.ok; ++k) {
            std::memcpy(y, sens.y, sizeof y);
            w.take_raw();
            if (k == n) {
                w.put(1, k, y, zero_u);
                break;
            }
            if (quad) {
                if (k % per_wp == 0) {
                    for (int i = 0; i < 3; ++i) wp[i] = 2 * gt_rng_uniform(&in) - 1;
                    wp[8] = (2 * gt_rng_uniform(&in) - 1) * 90 * kDeg;
                }
                const int axes[] = {0, 1, 2, 8};
                for (int i : axes) ref[i] += clampd(wp[i] - ref[i], -0.5 * t.dt, 0.5 * t.dt);
                // The LQR is designed at ψ = 0: feed it position and velocity errors in the
                // yaw-aligned frame, Rz(−ψ)(·), so it steers right at any heading.
                double e[SIM_MAX_NX];
                for (int j = 0; j < 12; ++j) e[j] = y[j] - ref[j];
                const double c = std::cos(y[8]), sn = std::sin(y[8]);
                for (int b = 0; b < 6; b += 3) {
                    const double ex = e[b], ey = e[b + 1];
                    e[b] = c * ex + sn * ey;
                    e[b + 1] = -sn * ex + c * ey;
                }
                for (int i = 0; i < 4; ++i) {
                    double v = 0;
                    for (int j = 0; j < 12; ++j) v += K[i * 12 + j] * e[j];
                    u[i] = -v + 20.0 * gt_rng_normal(&in);
                }
            } else {
                u[0] = 4.0 * gt_rng_normal(&in);
            }
            for (int i = 0; i < t.nu; ++i) u[i] = clampd(u[i], t.u_min[i], t.u_max[i]);
            if (sim_plant_step(p, u, t.dt) != GT_OK) w.ok = false;
            (void)sim_sensor_read(&sens, p, nullptr);
            sim_plant_applied_input(p, u_app);
            w.put(1, k, y, u_app);
        }
        end_run(n + 1);
    } else {
        // Cart-pole (sim/README.md "Recorded experiments"): each run starts upright and at rest
        // but at a random rail position and cart speed, with a 3 N input. From z = ż = 0 with
        // 10 N the five ~0.6 s falls are one exponential mode, z and ż move with φ, the fit
        // cannot separate their columns and the MAP LQR aborted the task in 24 of 30 runs.
        const bool cp = !std::strcmp(base, "cartpole");
        const double sigma = 3.0;  // furuta V, cartpole N
        const int64_t kmax = std::llround(10.0 / t.dt);
        for (int run = 1; run <= 5 && w.ok; ++run) {
            double xs[SIM_MAX_NX] = {0};
            if (cp) {
                xs[0] = 2 * gt_rng_uniform(&in) - 1;  // z0 ∈ [−1, 1] m
                xs[2] = 2 * gt_rng_uniform(&in) - 1;  // ż0 ∈ [−1, 1] m/s
            }
            if (sim_plant_reset(p, xs) != GT_OK) w.ok = false;
            sim_sensor_reset(&sens, p, xs);
            int64_t k = 0;
            for (; k <= kmax && w.ok; ++k) {
                std::memcpy(y, sens.y, sizeof y);
                w.take_raw();
                if (std::fabs(y[1]) > 30 * kDeg || k == kmax) {
                    w.put(run, k, y, zero_u);
                    break;
                }
                u[0] = clampd(sigma * gt_rng_normal(&in), t.u_min[0], t.u_max[0]);
                if (sim_plant_step(p, u, t.dt) != GT_OK) w.ok = false;
                (void)sim_sensor_read(&sens, p, nullptr);
                sim_plant_applied_input(p, u_app);
                w.put(run, k, y, u_app);
            }
            end_run(k + 1);
        }
    }
    inf.events = w.eventnum;
    lcm_eventlog_destroy(w.log);
    if (w.csv && (std::ferror(w.csv) | std::fclose(w.csv))) w.ok = false;
    sim_plant_destroy(p);
    if (!w.ok) {
        if (detail) std::snprintf(detail, 160, "record: writing %.100s failed", path);
        return GT_E_IO;
    }
    if (info) *info = inf;
    return GT_OK;
}

}  // extern "C"
