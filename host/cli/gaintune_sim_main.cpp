// gaintune-sim: the simulator's offline tools (usage below, details in sim/README.md), on the
// sim library and io/csv. The simulated rig on a link is gaintune-rig --device sim:PLANT
// (host/rig/).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <lcm/eventlog.h>

#include "fwi_proto.h"
#include "io/csv.h"
#include "sim_record.h"
#include "sim_rig.h"

namespace {
const char kUsage[] =
    "usage: gaintune-sim --system NAME [--seed S] [--noise SCALE] [--no-quantize]\n"
    "                    [--velocity-filter-hz F] [--arm-tach] MODE\n"
    "  NAME: disk | furuta | cartpole | quadcopter\n"
    "  MODE:\n"
    "    --linearize [--dt DT]      discrete A and B at the target (FD of the ODE model), CSV\n"
    "    --lqr                      the task's nominal LQR gain K (nu rows), CSV\n"
    "    --episode --gains K.csv    one task episode through the firmware controller:\n"
    "                               prints cost=J steps=N abort=REASON\n"
    "    --record LOG.lcm [--csv DATA.csv]\n"
    "                               the random-input experiment as an LCM log (GT_RIG_STATE),\n"
    "                               and optionally as the CSV `gaintune sysid --csv` reads\n"
    "    --excite white|prbs|multisine --log LOG.lcm [--amplitude A] [--ticks N] [--hold N]\n"
    "             [--limit I=V]... [--closed-loop] [--runs R]\n"
    "                               R excitation experiments (excite_t) through the firmware\n"
    "                               controller from the task's x0 = 0, |x_I| <= V, dithering\n"
    "                               around the nominal LQR with --closed-loop; LOG gets every\n"
    "                               message the rig sends (rig_state with raw counts, ack, report)\n"
    "  A simulated rig on a link: gaintune-rig --device sim:NAME --link URL (gaintune-rig --help).\n";

int fail(const char *fmt, const char *a = "", const char *b = "") {
    std::fprintf(stderr, "gaintune-sim: ");
    std::fprintf(stderr, fmt, a, b);
    std::fprintf(stderr, "\n");
    return 2;
}

bool parse_double(const char *s, double *out) {
    char *end = nullptr;
    errno = 0;
    double v = std::strtod(s, &end);
    if (end == s || *end || errno || !std::isfinite(v)) return false;
    *out = v;
    return true;
}

bool parse_u64(const char *s, uint64_t *out) {
    char *end = nullptr;
    errno = 0;
    unsigned long long v = std::strtoull(s, &end, 10);
    if (end == s || *end || errno || s[0] == '-') return false;
    *out = v;
    return true;
}

// K.csv: nu rows of nx numbers in io/csv's format (blank lines and '#' comment lines
// ignored). Every error names the file and the line ("FILE:LINE:COL: ", as io/csv's own).
bool read_gains(const char *path, int nu, int nx, double *K, char *err, size_t cap) {
    gt_csv_reader rd;
    if (gt_csv_open(&rd, path, err, cap) != 0) return false;
    double row[SIM_MAX_NX + 1];  // one more than any K has, to count an extra column
    int rows = 0, n = 0, got = 0;
    bool ok = true;
    while (ok && (got = gt_csv_next(&rd, row, SIM_MAX_NX + 1, &n, nullptr, err, cap)) == 1) {
        if (rows == nu) {
            std::snprintf(err, cap, "%s:%ld:1: more than %d rows (K is nu x nx = %dx%d)", path,
                          rd.line, nu, nu, nx);
            ok = false;
        } else if (n != nx) {
            std::snprintf(err, cap, "%s:%ld:%ld: %d columns, expected %d (K is nu x nx = %dx%d)",
                          path, rd.line, gt_csv_field_column(&rd, nx + 1), n, nx, nu, nx);
            ok = false;
        } else {
            std::memcpy(K + rows * nx, row, sizeof(double) * (size_t)nx);
            ++rows;
        }
    }
    if (got < 0) ok = false;
    if (ok && rows != nu) {
        std::snprintf(err, cap, "%s:%ld:1: %d rows, expected %d (K is nu x nx = %dx%d)", path,
                      rd.line + 1, rows, nu, nu, nx);
        ok = false;
    }
    gt_csv_close(&rd);
    return ok;
}

void print_matrix(const double *M, int rows, int cols) {
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j)
            std::printf("%.17g%s", M[i * cols + j], j + 1 < cols ? "," : "\n");
}

const char *abort_token(int reason) {
    switch (reason) {
    case FWI_REASON_NONE: return "none";
    case FWI_REASON_STATE_LIMIT: return "state_limit";
    case FWI_REASON_BAD_MEASUREMENT: return "bad_measurement";
    case FWI_REASON_WATCHDOG: return "watchdog";
    case FWI_REASON_HOMING_TIMEOUT: return "homing_timeout";
    case FWI_REASON_HOMING_FAILED: return "homing_failed";
    case FWI_REASON_COST_BUDGET: return "cost_budget";
    default: return "other";
    }
}

// --excite: every message the rig sends goes into an LCM event log on its channel.
struct excite_opts {
    const char *signal = nullptr, *log = nullptr;
    double amplitude = 1.0;
    uint64_t ticks = 0, hold = 1, runs = 1;
    bool closed_loop = false;
    double limit[SIM_MAX_NX];
    int n_limits = 0;
};
struct log_io {
    lcm_eventlog_t *log;
    const sim_rig *rig;
    int64_t events = 0;
    bool ok = true;
};
int log_send_cb(void *user, uint8_t type, const uint8_t *payload, size_t len) {
    log_io *io = static_cast<log_io *>(user);
    const char *ch = fwi_channel(type);
    if (!ch) return -1;
    lcm_eventlog_event_t ev;
    ev.eventnum = io->events++;
    ev.timestamp = (int64_t)sim_rig_now_us(io->rig);
    ev.channellen = (int32_t)std::strlen(ch);
    ev.datalen = (int32_t)len;
    ev.channel = const_cast<char *>(ch);
    ev.data = const_cast<uint8_t *>(payload);
    if (lcm_eventlog_write_event(io->log, &ev) != 0) io->ok = false;
    return 0;
}

bool parse_limit(const char *v, int nx, excite_opts *o) {
    char *end = nullptr;
    errno = 0;
    long i = std::strtol(v, &end, 10);
    if (end == v || *end != '=' || errno || i < 0 || i >= nx) return false;
    double lim;
    if (!parse_double(end + 1, &lim) || lim <= 0) return false;
    o->limit[i] = lim;
    o->n_limits++;
    return true;
}

int run_excite(const char *system, sim_rig_settings rs, const excite_opts &o, uint64_t seed) {
    int signal = 0;
    if (!std::strcmp(o.signal, "white")) signal = FWI_EXCITE_WHITE;
    else if (!std::strcmp(o.signal, "prbs")) signal = FWI_EXCITE_PRBS;
    else if (!std::strcmp(o.signal, "multisine")) signal = FWI_EXCITE_MULTISINE;
    else return fail("--excite takes white, prbs or multisine, not '%s'", o.signal);
    if (!o.log) return fail("--excite needs --log LOG.lcm");
    log_io io;
    io.log = lcm_eventlog_create(o.log, "w");
    if (!io.log) return fail("cannot write %s: %s", o.log, std::strerror(errno));
    rs.status_period_us = 0;
    rs.state_decimation = 0;  // the experiment streams every one of its ticks regardless
    sim_rig_transport tr = {log_send_cb, nullptr, &io};
    sim_rig *r = nullptr;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    if (sim_rig_create(system, &rs, &tr, &r, detail) != GT_OK) {
        lcm_eventlog_destroy(io.log);
        return fail("%s", detail);
    }
    io.rig = r;
    const sim_task *t = sim_rig_task(r);
    int rc = 0;
    for (uint64_t run = 1; run <= o.runs && rc == 0; ++run) {
        gtmsg_excite_t e;
        sim_rig_excite_fill(r, &e);
        e.experiment_id = (int64_t)run;
        e.signal = signal;
        e.amplitude[0] = o.amplitude;
        for (int i = 1; i < t->nu; ++i) e.amplitude[i] = o.amplitude;
        e.seed = (int64_t)(seed + run);
        e.hold_ticks = (int32_t)o.hold;
        e.duration = (int32_t)(o.ticks ? o.ticks : (uint64_t)t->horizon);
        for (int i = 0; i < t->nx; ++i)
            if (o.limit[i] > 0) e.x_limit[i] = o.limit[i];
        if (o.closed_loop) {
            e.has_gain = 1;
            for (int i = 0; i < t->nu; ++i)
                for (int j = 0; j < t->nx; ++j) e.K[i][j] = sim_rig_nominal_K(r)[i * t->nx + j];
        }
        gtmsg_report_t rep;
        if (sim_rig_excite(r, &e, seed + run, &rep, detail) != GT_OK) {
            rc = fail("%s", detail);
            break;
        }
        std::printf("run=%llu steps=%d abort=%s\n", (unsigned long long)run, rep.steps,
                    abort_token(rep.abort_reason));
    }
    sim_rig_destroy(r);
    lcm_eventlog_destroy(io.log);
    if (!io.ok && rc == 0) rc = fail("writing %s failed", o.log);
    if (rc == 0) std::printf("events=%lld\n", (long long)io.events);
    return rc;
}

}  // namespace

int main(int argc, char **argv) {
    const char *system = nullptr, *gains = nullptr, *record = nullptr, *csv = nullptr;
    bool linearize = false, episode = false, lqr = false, quantize = true, arm_tach = false;
    double dt = NAN, noise = 1.0, vfilt = SIM_DEFAULT_VELOCITY_FILTER_HZ;
    uint64_t seed = 0, rig_id = 1;
    excite_opts xo;
    for (double &l : xo.limit) l = 0;
    const char *limit_arg[SIM_MAX_NX * 4];
    int n_limit_args = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        auto value = [&](const char *name) -> const char * {
            if (i + 1 >= argc) return nullptr;
            (void)name;
            return argv[++i];
        };
        const char *v = nullptr;
        if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
            std::fputs(kUsage, stdout);
            return 0;
        } else if (!std::strcmp(a, "--system")) {
            if (!(system = value(a))) return fail("--system needs a name");
        } else if (!std::strcmp(a, "--linearize")) {
            linearize = true;
        } else if (!std::strcmp(a, "--lqr")) {
            lqr = true;
        } else if (!std::strcmp(a, "--episode")) {
            episode = true;
        } else if (!std::strcmp(a, "--no-quantize")) {
            quantize = false;
        } else if (!std::strcmp(a, "--arm-tach")) {
            arm_tach = true;
        } else if (!std::strcmp(a, "--gains")) {
            if (!(gains = value(a))) return fail("--gains needs a file");
        } else if (!std::strcmp(a, "--record")) {
            if (!(record = value(a))) return fail("--record needs a file");
        } else if (!std::strcmp(a, "--csv")) {
            if (!(csv = value(a))) return fail("--csv needs a file");
        } else if (!std::strcmp(a, "--link")) {
            return fail("--link: a simulated rig on a link is `gaintune-rig --device sim:NAME "
                        "--link URL` now (gaintune-rig --help)");
        } else if (!std::strcmp(a, "--dt")) {
            if (!(v = value(a)) || !parse_double(v, &dt) || dt <= 0 || dt > 1)
                return fail("--dt needs a period in (0, 1] s, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--noise")) {
            if (!(v = value(a)) || !parse_double(v, &noise) || noise < 0)
                return fail("--noise needs a scale >= 0, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--velocity-filter-hz")) {
            if (!(v = value(a)) || !parse_double(v, &vfilt) || vfilt < 0)
                return fail("--velocity-filter-hz needs a cutoff >= 0 (0 = raw difference), got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--seed")) {
            if (!(v = value(a)) || !parse_u64(v, &seed))
                return fail("--seed needs an unsigned integer, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--rig-id")) {
            if (!(v = value(a)) || !parse_u64(v, &rig_id) || rig_id > 0x7fffffff)
                return fail("--rig-id needs a non-negative integer, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--excite")) {
            if (!(xo.signal = value(a))) return fail("--excite needs white, prbs or multisine");
        } else if (!std::strcmp(a, "--log")) {
            if (!(xo.log = value(a))) return fail("--log needs a file");
        } else if (!std::strcmp(a, "--amplitude")) {
            if (!(v = value(a)) || !parse_double(v, &xo.amplitude) || xo.amplitude < 0)
                return fail("--amplitude needs a value >= 0, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--ticks")) {
            if (!(v = value(a)) || !parse_u64(v, &xo.ticks) || xo.ticks < 1 || xo.ticks > 100000)
                return fail("--ticks needs 1..100000, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--hold")) {
            if (!(v = value(a)) || !parse_u64(v, &xo.hold) || xo.hold < 1 || xo.hold > 100000)
                return fail("--hold needs 1..100000 ticks, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--runs")) {
            if (!(v = value(a)) || !parse_u64(v, &xo.runs) || xo.runs < 1 || xo.runs > 1000)
                return fail("--runs needs 1..1000, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--limit")) {
            if (!(v = value(a)) || n_limit_args >= (int)(sizeof limit_arg / sizeof *limit_arg))
                return fail("--limit needs I=V (state index, bound > 0)");
            limit_arg[n_limit_args++] = v;
        } else if (!std::strcmp(a, "--closed-loop")) {
            xo.closed_loop = true;
        } else {
            return fail("unknown argument '%s' (try --help)", a);
        }
    }
    if (!system) return fail("--system NAME is required (disk, furuta, cartpole, quadcopter)");
    sim_task task;
    if (sim_task_get(system, &task) != GT_OK)
        return fail("unknown system '%s' (disk, furuta, cartpole, quadcopter)", system);
    const int modes = linearize + lqr + episode + (record != nullptr) + (xo.signal != nullptr);
    if (modes != 1)
        return fail("give exactly one of --linearize, --lqr, --episode, --record, --excite");
    for (int i = 0; i < n_limit_args; ++i)
        if (!parse_limit(limit_arg[i], task.nx, &xo))
            return fail("--limit needs I=V with 0 <= I < nx and V > 0, got '%s'", limit_arg[i]);
    if (episode && !gains) return fail("--episode needs --gains K.csv");
    if (csv && !record) return fail("--csv goes with --record");

    if (record) {
        sim_record_settings rs;
        sim_record_settings_default(&rs);
        rs.seed = seed;
        rs.noise_scale = noise;
        rs.quantize = quantize;
        rs.rig_id = (int32_t)rig_id;
        rs.csv_path = csv;
        rs.velocity_filter_hz = vfilt;
        rs.arm_tach = arm_tach;
        sim_record_info info;
        char detail[160] = "";
        gt_status st = sim_record(system, record, &rs, &info, detail);
        if (st != GT_OK) return fail("%s (%s)", detail, gt_strerror(st));
        std::printf("runs=%d events=%lld seconds=%.3f\n", info.runs, (long long)info.events,
                    info.seconds);
        return 0;
    }
    if (linearize || lqr) {
        sim_plant_settings ps;
        sim_plant_settings_default(&ps);
        ps.noise_scale = 0;
        sim_plant *p = nullptr;
        if (sim_task_make_plant(&task, &ps, &p) != GT_OK) return fail("cannot create the plant");
        double A[SIM_MAX_NX * SIM_MAX_NX], B[SIM_MAX_NX * SIM_MAX_NU], K[SIM_MAX_NU * SIM_MAX_NX];
        int rc = 0;
        if (linearize) {
            gt_status st = sim_plant_linearize(p, nullptr, nullptr, std::isnan(dt) ? task.dt : dt, A, B);
            if (st != GT_OK) rc = fail("linearisation failed: %s", gt_strerror(st));
            else {
                print_matrix(A, task.nx, task.nx);
                std::printf("\n");
                print_matrix(B, task.nx, task.nu);
            }
        } else {
            char detail[160] = "";
            gt_status st = sim_task_nominal_lqr(&task, p, K, detail);
            if (st != GT_OK) rc = fail("%s", detail);
            else print_matrix(K, task.nu, task.nx);
        }
        sim_plant_destroy(p);
        return rc;
    }

    sim_rig_settings rs;
    sim_rig_settings_default(&rs);
    rs.seed = seed;
    rs.noise_scale = noise;
    rs.quantize = quantize;
    rs.velocity_filter_hz = vfilt;
    rs.arm_tach = arm_tach;
    rs.rig_id = (int32_t)rig_id;
    if (xo.signal) return run_excite(system, rs, xo, seed);
    if (episode) {
        double K[SIM_MAX_NU * SIM_MAX_NX];
        char err[GT_CSV_ERR_CAP];
        if (!read_gains(gains, task.nu, task.nx, K, err, sizeof err)) return fail("%s", err);
        rs.state_decimation = 0;  // nobody listens in process
        rs.status_period_us = 0;
        sim_rig *r = nullptr;
        char detail[SIM_RIG_DETAIL_CAP] = "";
        if (sim_rig_create(system, &rs, nullptr, &r, detail) != GT_OK) return fail("%s", detail);
        sim_episode_result e;
        gt_status st = sim_rig_episode(r, K, seed, &e, detail);
        sim_rig_destroy(r);
        if (st != GT_OK) return fail("%s", detail);
        std::printf("cost=%.17g steps=%d abort=%s\n", e.cost, e.steps, abort_token(e.abort_reason));
        return 0;
    }

    return 0;
}
