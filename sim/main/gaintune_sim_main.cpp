// gaintune-sim: the simulated rig and its offline tools (usage below, details in sim/README.md).
#include <signal.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <lcm/eventlog.h>

#include "fwi_auth.h"
#include "fwi_proto.h"
#include "link/link.h"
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
    "    --link URL [--realtime] [--rig-id N] [--duration SECONDS] [--heartbeat-timeout-ms MS]\n"
    "               [--state-decimation N] [--key-file KEY] [--report-repeat-ms MS]\n"
    "                               serve as a rig on a link (lcm://, serial://, pty://, can...);\n"
    "                               --duration is wall-clock time (the episode in progress is\n"
    "                               finished first); --key-file (hex, mode 600): signed sessions\n"
    "    --excite white|prbs|multisine --log LOG.lcm [--amplitude A] [--ticks N] [--hold N]\n"
    "             [--limit I=V]... [--closed-loop] [--runs R]\n"
    "                               R excitation experiments (excite_t) through the firmware\n"
    "                               controller from the task's x0 = 0, |x_I| <= V, dithering\n"
    "                               around the nominal LQR with --closed-loop; LOG gets every\n"
    "                               message the rig sends (rig_state with raw counts, ack, report)\n";

// sig_atomic_t is int on this platform, which is what sim_rig_run polls.
volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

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

// K.csv: nu lines of nx comma-separated numbers; blank lines and '#' comments ignored.
bool read_gains(const char *path, int nu, int nx, double *K, std::string *err) {
    FILE *f = std::fopen(path, "r");
    if (!f) {
        *err = std::string(path) + ": " + std::strerror(errno);
        return false;
    }
    char line[4096];
    int row = 0, lineno = 0;
    bool ok = true;
    while (ok && std::fgets(line, sizeof line, f)) {
        ++lineno;
        const std::string where = std::string(path) + ":" + std::to_string(lineno);
        if (!std::strchr(line, '\n') && !std::feof(f)) {
            *err = where + ": line too long";
            ok = false;
            break;
        }
        char *p = line;
        while (*p == ' ' || *p == '\t') ++p;
        if (*p == '#' || *p == '\n' || *p == '\r' || *p == 0) continue;
        if (row >= nu) {
            *err = where + ": more than " + std::to_string(nu) + " rows (K is " +
                   std::to_string(nu) + "x" + std::to_string(nx) + ")";
            ok = false;
            break;
        }
        int col = 0;
        for (;;) {
            char *end = nullptr;
            errno = 0;
            double v = std::strtod(p, &end);
            if (end == p || errno) {
                *err = where + ": entry " + std::to_string(col + 1) + " is not a number";
                ok = false;
                break;
            }
            if (!std::isfinite(v)) {
                *err = where + ": entry " + std::to_string(col + 1) + " is not finite";
                ok = false;
                break;
            }
            if (col >= nx) {
                *err = where + ": more than " + std::to_string(nx) + " columns";
                ok = false;
                break;
            }
            K[row * nx + col++] = v;
            p = end;
            while (*p == ' ' || *p == '\t') ++p;
            if (*p == ',') {
                ++p;
                continue;
            }
            if (*p == '\n' || *p == '\r' || *p == 0 || *p == '#') break;
            *err = where + ": unexpected character '" + std::string(1, *p) + "'";
            ok = false;
            break;
        }
        if (ok && col != nx) {
            *err = where + ": " + std::to_string(col) + " columns, expected " + std::to_string(nx);
            ok = false;
        }
        ++row;
    }
    std::fclose(f);
    if (ok && row != nu) {
        *err = std::string(path) + ": " + std::to_string(row) + " rows, expected " +
               std::to_string(nu) + " (K is nu x nx = " + std::to_string(nu) + "x" +
               std::to_string(nx) + ")";
        ok = false;
    }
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
int log_send_cb(void *user, const uint8_t *msg, size_t len) {
    log_io *io = static_cast<log_io *>(user);
    const char *ch = fwi_channel(msg[0]);
    if (!ch) return -1;
    lcm_eventlog_event_t ev;
    ev.eventnum = io->events++;
    ev.timestamp = (int64_t)sim_rig_now_us(io->rig);
    ev.channellen = (int32_t)std::strlen(ch);
    ev.datalen = (int32_t)(len - 1);
    ev.channel = const_cast<char *>(ch);
    ev.data = const_cast<uint8_t *>(msg + 1);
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

// Link transport: the rig's message is type | payload, link.h carries (type, payload).
struct link_io {
    link_t *l;
    link_msg m;
    uint64_t send_errors = 0;
    sim_rig *r = nullptr;      // set once created: the link's decoder errors go to its counters
    uint64_t crc = 0, framing = 0, oversize = 0;
};

// Decoder errors the link counted since the last poll, handed to the controller by cause.
void forward_link_errors(link_io *io) {
    if (!io->r) return;
    link_stats st;
    link_get_stats(io->l, &st);
    for (; io->crc < st.rx_crc; ++io->crc) sim_rig_link_error(io->r, FWI_E_CRC);
    for (; io->framing < st.rx_framing; ++io->framing) sim_rig_link_error(io->r, FWI_E_FRAMING);
    for (; io->oversize < st.rx_oversize; ++io->oversize) sim_rig_link_error(io->r, FWI_E_OVERSIZE);
}

// --key-file: a regular file only its owner may access, 1..64 bytes as hex.
bool read_key_file(const char *path, sim_rig_settings *rs, std::string *err) {
    struct stat st;
    if (stat(path, &st) != 0) {
        *err = std::string("--key-file ") + path + ": " + std::strerror(errno);
        return false;
    }
    if (!S_ISREG(st.st_mode) || (st.st_mode & 077)) {
        char m[16];
        std::snprintf(m, sizeof m, "%04o", (unsigned)(st.st_mode & 07777));
        *err = std::string("--key-file ") + path + " is not a regular file readable by its owner "
               "only (mode " + m + "): refusing it; chmod 600 " + path;
        return false;
    }
    FILE *f = std::fopen(path, "r");
    if (!f) {
        *err = std::string("--key-file ") + path + ": " + std::strerror(errno);
        return false;
    }
    char text[512];
    const size_t n = std::fread(text, 1, sizeof text, f);
    std::fclose(f);
    if (n == sizeof text || fwi_key_parse_hex(text, n, rs->key, &rs->key_len) != FWI_OK) {
        *err = std::string("--key-file ") + path + " is malformed: it must hold 1..64 bytes as hex";
        return false;
    }
    if (getrandom(rs->nonce_seed, sizeof rs->nonce_seed, 0) != (ssize_t)sizeof rs->nonce_seed) {
        *err = "getrandom: no nonce seed for the signed session";
        return false;
    }
    return true;
}

double wall_s() {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
int link_send_cb(void *user, const uint8_t *msg, size_t len) {
    link_io *io = static_cast<link_io *>(user);
    if (len < 1 || link_send(io->l, msg[0], msg + 1, len - 1) != GT_OK) {
        io->send_errors++;
        return -1;
    }
    return 0;
}
int link_poll_cb(void *user, uint8_t *buf, size_t cap) {
    link_io *io = static_cast<link_io *>(user);
    for (;;) {
        int rc = link_recv(io->l, &io->m, 0);
        forward_link_errors(io);
        if (rc < 0) return -1;
        if (rc == 0) return 0;
        if (io->m.len + 1 > cap) continue;
        buf[0] = (uint8_t)io->m.type;
        std::memcpy(buf + 1, io->m.payload, io->m.len);
        return (int)io->m.len + 1;
    }
}
}  // namespace

int main(int argc, char **argv) {
    const char *system = nullptr, *gains = nullptr, *record = nullptr, *url = nullptr,
               *csv = nullptr, *key_file = nullptr;
    bool linearize = false, episode = false, lqr = false, realtime = false, quantize = true,
         arm_tach = false;
    double dt = NAN, noise = 1.0, duration = -1, vfilt = SIM_DEFAULT_VELOCITY_FILTER_HZ;
    uint64_t seed = 0, rig_id = 1, hb_ms = FWI_CTRL_DEFAULT_HEARTBEAT_TIMEOUT_US / 1000,
             decimation = 1, repeat_ms = FWI_CTRL_DEFAULT_REPORT_REPEAT_US / 1000;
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
        } else if (!std::strcmp(a, "--realtime")) {
            realtime = true;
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
            if (!(url = value(a))) return fail("--link needs a URL");
        } else if (!std::strcmp(a, "--dt")) {
            if (!(v = value(a)) || !parse_double(v, &dt) || dt <= 0 || dt > 1)
                return fail("--dt needs a period in (0, 1] s, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--noise")) {
            if (!(v = value(a)) || !parse_double(v, &noise) || noise < 0)
                return fail("--noise needs a scale >= 0, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--velocity-filter-hz")) {
            if (!(v = value(a)) || !parse_double(v, &vfilt) || vfilt < 0)
                return fail("--velocity-filter-hz needs a cutoff >= 0 (0 = raw difference), got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--report-repeat-ms")) {
            if (!(v = value(a)) || !parse_u64(v, &repeat_ms) || repeat_ms > 3600000)
                return fail("--report-repeat-ms needs 0..3600000 (0 = never), got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--key-file")) {
            if (!(key_file = value(a))) return fail("--key-file needs a path");
        } else if (!std::strcmp(a, "--duration")) {
            if (!(v = value(a)) || !parse_double(v, &duration) || duration <= 0)
                return fail("--duration needs seconds > 0, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--seed")) {
            if (!(v = value(a)) || !parse_u64(v, &seed))
                return fail("--seed needs an unsigned integer, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--rig-id")) {
            if (!(v = value(a)) || !parse_u64(v, &rig_id) || rig_id > 0x7fffffff)
                return fail("--rig-id needs a non-negative integer, got '%s'", v ? v : "");
        } else if (!std::strcmp(a, "--state-decimation")) {
            if (!(v = value(a)) || !parse_u64(v, &decimation) || decimation > 1000000)
                return fail("--state-decimation needs 0..1000000, got '%s'", v ? v : "");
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
        } else if (!std::strcmp(a, "--heartbeat-timeout-ms")) {
            if (!(v = value(a)) || !parse_u64(v, &hb_ms) || hb_ms > 3600000)
                return fail("--heartbeat-timeout-ms needs 0..3600000, got '%s'", v ? v : "");
        } else {
            return fail("unknown argument '%s' (try --help)", a);
        }
    }
    if (!system) return fail("--system NAME is required (disk, furuta, cartpole, quadcopter)");
    sim_task task;
    if (sim_task_get(system, &task) != GT_OK)
        return fail("unknown system '%s' (disk, furuta, cartpole, quadcopter)", system);
    const int modes = linearize + lqr + episode + (record != nullptr) + (url != nullptr) +
                      (xo.signal != nullptr);
    if (modes != 1)
        return fail("give exactly one of --linearize, --lqr, --episode, --record, --link, --excite");
    for (int i = 0; i < n_limit_args; ++i)
        if (!parse_limit(limit_arg[i], task.nx, &xo))
            return fail("--limit needs I=V with 0 <= I < nx and V > 0, got '%s'", limit_arg[i]);
    if (episode && !gains) return fail("--episode needs --gains K.csv");
    if (csv && !record) return fail("--csv goes with --record");
    if (key_file && !url) return fail("--key-file goes with --link");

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
        std::string err;
        if (!read_gains(gains, task.nu, task.nx, K, &err)) return fail("%s", err.c_str());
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

    // --link URL: serve as a rig until SIGINT/SIGTERM (or --duration).
    link_error lerr;
    link_io io;
    io.l = link_open(url, LINK_ROLE_RIG, &lerr);
    if (!io.l) return fail("%s", lerr.text);
    rs.clock = SIM_RIG_CLOCK_WALL;
    rs.state_decimation = (uint32_t)decimation;
    rs.heartbeat_timeout_us = (uint32_t)(hb_ms * 1000);
    rs.realtime = realtime;
    rs.report_repeat_us = (uint32_t)(repeat_ms * 1000);
    if (key_file) {
        std::string kerr;
        if (!read_key_file(key_file, &rs, &kerr)) {
            link_close(io.l);
            return fail("%s", kerr.c_str());
        }
    }
    sim_rig_transport tr = {link_send_cb, link_poll_cb, &io};
    sim_rig *r = nullptr;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    if (sim_rig_create(system, &rs, &tr, &r, detail) != GT_OK) {
        link_close(io.l);
        return fail("%s", detail);
    }
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    io.r = r;
    std::fprintf(stderr, "gaintune-sim: %s rig %d on %s (dt %g s, %s%s)\n", system, (int)rig_id,
                 url, task.dt, realtime ? "real time" : "episodes as fast as possible",
                 key_file ? ", signed sessions" : "");
    // --duration is wall-clock time; it never ends an episode: run in slices of 10 ticks and
    // stop at the first slice end after the deadline with no episode homing or running.
    gt_status st = GT_OK;
    if (duration > 0) {
        const double end = wall_s() + duration;
        while (!g_stop) {
            st = sim_rig_run(r, 10, &g_stop);
            if (st == GT_E_IO) break;
            const int mode = fwi_ctrl_mode(sim_rig_ctrl(r));
            if (wall_s() >= end && mode != FWI_MODE_HOMING && mode != FWI_MODE_RUNNING) break;
        }
    } else {
        st = sim_rig_run(r, -1, &g_stop);
    }
    const fwi_ctrl_stats *cs = fwi_ctrl_get_stats(sim_rig_ctrl(r));
    std::fprintf(stderr,
                 "gaintune-sim: stopped: %u accepted, %u rejected, %u completed, %u aborted, "
                 "%llu send errors, %u reports repeated; refused: %u crc, %u framing, %u oversize, "
                 "%u fingerprint, %u foreign, %u auth, %u stale\n",
                 cs->n_accepted, cs->n_rejected, cs->n_completed, cs->n_aborted,
                 (unsigned long long)io.send_errors, cs->n_report_repeats, cs->n_crc, cs->n_framing,
                 cs->n_oversize, cs->n_fingerprint, cs->n_foreign, cs->n_auth, cs->n_stale);
    int rc = 0;
    if (st == GT_E_IO && link_peer_closed(io.l)) {  // the host left: the session is over
        std::fprintf(stderr, "gaintune-sim: the host closed link %s (%s): stopping\n", url, link_last_error(io.l));
    } else if (st == GT_E_IO) {
        std::fprintf(stderr, "gaintune-sim: link %s failed: %s\n", url, link_last_error(io.l));
        rc = 1;
    }
    sim_rig_destroy(r);
    link_close(io.l);
    return rc;
}
