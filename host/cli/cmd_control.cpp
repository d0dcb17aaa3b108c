// gaintune lqr | sysid | domain — the control core on the command line.
// Each prints its result on stdout, one-line errors on stderr, and returns non-zero on failure.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>

#include "io/csv.h"
#include "daemon/config.h"
#include "io/rig_log.h"
#include "gaintune/gt_kdomain.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_sysid.h"

namespace {

struct Opt {
    const char *name;
    const char **value;  // nullptr for a flag
    int *flag;
};

// Parse "--name value" pairs; unknown options and missing values are errors.
bool parse(const char *cmd, int argc, char **argv, Opt *opts, int nopts) {
    for (int i = 1; i < argc; ++i) {
        int k = 0;
        for (; k < nopts; ++k)
            if (!std::strcmp(argv[i], opts[k].name)) break;
        if (k == nopts) {
            std::fprintf(stderr, "gaintune %s: unknown option '%s' (try --help)\n", cmd, argv[i]);
            return false;
        }
        if (!opts[k].value) {
            *opts[k].flag = 1;
            continue;
        }
        if (i + 1 >= argc) {
            std::fprintf(stderr, "gaintune %s: option %s needs a value\n", cmd, argv[i]);
            return false;
        }
        *opts[k].value = argv[++i];
    }
    return true;
}

bool to_long(const char *cmd, const char *opt, const char *s, long lo, long hi, long *out) {
    char *end;
    errno = 0;
    long v = std::strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi) {
        std::fprintf(stderr, "gaintune %s: %s must be an integer in %ld..%ld, got '%s'\n", cmd, opt,
                     lo, hi, s);
        return false;
    }
    *out = v;
    return true;
}

bool to_double(const char *cmd, const char *opt, const char *s, double *out) {
    char *end;
    errno = 0;
    double v = std::strtod(s, &end);
    if (errno || end == s || *end || !std::isfinite(v)) {
        std::fprintf(stderr, "gaintune %s: %s must be a number, got '%s'\n", cmd, opt, s);
        return false;
    }
    *out = v;
    return true;
}

bool need(const char *cmd, const char *opt, const char *v) {
    if (v) return true;
    std::fprintf(stderr, "gaintune %s: missing %s (try --help)\n", cmd, opt);
    return false;
}

struct Matrix {
    double v[64 * 64];
    int rows = 0, cols = 0;
};

bool read_matrix(const char *cmd, const char *path, Matrix *m) {
    char err[GT_CSV_ERR_CAP];
    if (gt_csv_read_matrix(path, m->v, 64, 64, &m->rows, &m->cols, err, sizeof err) != 0) {
        std::fprintf(stderr, "gaintune %s: %s\n", cmd, err);
        return false;
    }
    return true;
}

bool shape(const char *cmd, const char *what, const char *path, const Matrix &m, int r, int c) {
    if (m.rows == r && m.cols == c) return true;
    std::fprintf(stderr, "gaintune %s: %s (%s) is %d x %d, expected %d x %d\n", cmd, what, path,
                 m.rows, m.cols, r, c);
    return false;
}

void print_rows(const double *a, int r, int c) {
    for (int i = 0; i < r; ++i)
        for (int j = 0; j < c; ++j) std::printf("%.17g%c", a[i * c + j], j + 1 < c ? ',' : '\n');
}

double now_s() {
    timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

// CPU time of this process: less disturbed than wall time on a loaded machine.
double cpu_s() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

bool load_config(const char *cmd, const char *path, config *c);

/* Q and R: the config's [task] weights (when a config is given), then the files given as well
 * in their place; each checked against nx, nu. */
bool task_weights(const char *cmd, const config *conf, const char *q, const char *r, int nx, int nu,
                  Matrix *Q, Matrix *R) {
    if (conf) {
        Q->rows = Q->cols = nx;
        R->rows = R->cols = nu;
        std::memcpy(Q->v, conf->Q, sizeof(double) * (size_t)(nx * nx));
        std::memcpy(R->v, conf->R, sizeof(double) * (size_t)(nu * nu));
    }
    return !((q && !(read_matrix(cmd, q, Q) && shape(cmd, "Q", q, *Q, nx, nx))) ||
             (r && !(read_matrix(cmd, r, R) && shape(cmd, "R", r, *R, nu, nu))));
}

}  // namespace

extern "C" int gt_cmd_lqr(int argc, char **argv) {
    const char *cmd = "lqr";
    const char *a = nullptr, *b = nullptr, *q = nullptr, *r = nullptr, *rep = nullptr,
               *cfg = nullptr;
    int help = 0, print_p = 0;
    Opt opts[] = {{"--A", &a, nullptr}, {"--B", &b, nullptr}, {"--Q", &q, nullptr},
                  {"--R", &r, nullptr}, {"--repeat", &rep, nullptr}, {"--P", nullptr, &print_p},
                  {"--config", &cfg, nullptr}, {"--help", nullptr, &help}};
    if (!parse(cmd, argc, argv, opts, 8)) return 2;
    if (help) {
        std::printf("usage: gaintune lqr --A A.csv --B B.csv (--Q Q.csv --R R.csv | --config GAINTUNED.ini)\n"
                    "         [--P] [--repeat N]\n"
                    "  prints K (nu rows, nx columns, u = -K x) as CSV; --P also prints P after a blank\n"
                    "  line; --repeat N times N solves and reports microseconds per dlqr on stderr.\n"
                    "  --config takes Q and R from gaintuned's config ([task]).\n");
        return 0;
    }
    std::unique_ptr<config> conf;
    if (cfg) {
        conf.reset(new config);
        if (!load_config(cmd, cfg, conf.get())) return 1;
    }
    if (!need(cmd, "--A", a) || !need(cmd, "--B", b) ||
        (!conf && (!need(cmd, "--Q", q) || !need(cmd, "--R", r))))
        return 2;
    long repeat = 0;
    if (rep && !to_long(cmd, "--repeat", rep, 1, 100000000, &repeat)) return 2;
    std::unique_ptr<Matrix> A(new Matrix), B(new Matrix), Q(new Matrix), R(new Matrix);
    if (!read_matrix(cmd, a, A.get()) || !read_matrix(cmd, b, B.get())) return 1;
    const int nx = A->rows, nu = B->cols;
    if (A->cols != nx) {
        std::fprintf(stderr, "gaintune lqr: A (%s) is %d x %d, must be square\n", a, A->rows, A->cols);
        return 1;
    }
    if (nx > GT_MAX_NX || nu > GT_MAX_NU) {
        std::fprintf(stderr, "gaintune lqr: %d states, %d inputs exceed the capacity %d, %d\n", nx, nu,
                     GT_MAX_NX, GT_MAX_NU);
        return 1;
    }
    if (!shape(cmd, "B", b, *B, nx, nu)) return 1;
    if (conf && (conf->nx != nx || conf->nu != nu)) {
        std::fprintf(stderr, "gaintune lqr: A, B are for nx = %d, nu = %d; %s has nx = %d, nu = %d\n",
                     nx, nu, cfg, conf->nx, conf->nu);
        return 1;
    }
    if (!task_weights(cmd, conf.get(), q, r, nx, nu, Q.get(), R.get())) return 1;
    double K[GT_MAX_NU * GT_MAX_NX], P[GT_MAX_NX * GT_MAX_NX];
    gt_lqr_info info;
    gt_status st = gt_dlqr(nx, nu, A->v, B->v, Q->v, R->v, K, P, &info);
    if (st != GT_OK) {
        std::fprintf(stderr, "gaintune lqr: %s\n", info.message);
        return 1;
    }
    if (repeat > 0) {
        double t0 = now_s(), c0 = cpu_s(), sink = 0;
        for (long i = 0; i < repeat; ++i) {
            if (gt_dlqr(nx, nu, A->v, B->v, Q->v, R->v, K, nullptr, &info) != GT_OK) return 1;
            sink += K[0];
        }
        double us = (now_s() - t0) / (double)repeat * 1e6, cus = (cpu_s() - c0) / (double)repeat * 1e6;
        std::fprintf(stderr,
                     "dlqr %dx%d: %ld solves, %.2f us per solve (wall), %.2f us (cpu), %d doubling "
                     "iterations%s\n",
                     nx, nu, repeat, us, cus, info.iterations, std::isfinite(sink) ? "" : " (!)");
    }
    print_rows(K, nu, nx);
    if (print_p) {
        std::printf("\n");
        print_rows(P, nx, nx);
    }
    return 0;
}

/* gaintune sysid --log: host/rig_log.h's feeder, with the options gaintuned's [sysid] section
 * gives it (velocities rebuilt from the logged angles on the encoder logs gaintuned records). */
static int finish_sysid(gt_sysid *s, const char *source, const char *out, int nx, int w, int sd);

namespace {

// "a,b,c" (commas or blanks) into exactly n numbers > 0.
bool to_window(const char *cmd, const char *s, int n, double *w) {
    const char *p = s;
    for (int i = 0; i < n; ++i) {
        while (*p == ',' || *p == ' ') ++p;
        char *end;
        errno = 0;
        w[i] = std::strtod(p, &end);
        if (errno || end == p || !(w[i] > 0)) {
            std::fprintf(stderr, "gaintune %s: --state-window needs %d numbers > 0 (one per state), "
                         "got '%s'\n", cmd, n, s);
            return false;
        }
        p = end;
    }
    while (*p == ',' || *p == ' ') ++p;
    if (*p) {
        std::fprintf(stderr, "gaintune %s: --state-window needs %d numbers (one per state), got "
                     "more: '%s'\n", cmd, n, s);
        return false;
    }
    return true;
}

// The daemon's config (host/daemon/config.h), loaded and checked as gaintuned loads it.
bool load_config(const char *cmd, const char *path, config *c) {
    char err[CONFIG_ERR_MAX];
    if (config_load(c, path, err, sizeof err)) {
        std::fprintf(stderr, "gaintune %s: %s\n", cmd, err);
        return false;
    }
    return true;
}

}  // namespace

extern "C" int gt_cmd_sysid(int argc, char **argv) {
    const char *cmd = "sysid";
    const char *csv = nullptr, *log = nullptr, *nxs = nullptr, *nus = nullptr, *out = nullptr,
               *cfg = nullptr, *dts = nullptr, *wins = nullptr, *rigs = nullptr, *recs = nullptr;
    int help = 0, sd = 0;
    Opt opts[] = {{"--csv", &csv, nullptr},       {"--log", &log, nullptr},
                  {"--nx", &nxs, nullptr},        {"--nu", &nus, nullptr},
                  {"--out", &out, nullptr},       {"--std", nullptr, &sd},
                  {"--config", &cfg, nullptr},    {"--dt", &dts, nullptr},
                  {"--state-window", &wins, nullptr}, {"--rig-id", &rigs, nullptr},
                  {"--reconstruct", &recs, nullptr},  {"--help", nullptr, &help}};
    if (!parse(cmd, argc, argv, opts, 12)) return 2;
    if (help) {
        std::printf("usage: gaintune sysid (--csv DATA.csv | --log RIG.lcm) --nx N --nu M [--out MODEL] [--std]\n"
                    "       gaintune sysid --config GAINTUNED.ini [--log RIG.lcm] [--out MODEL] [--std]\n"
                    "  DATA rows are x_1..x_N,u_1..u_M at consecutive steps; a blank line starts a new\n"
                    "  episode. RIG.lcm is an LCM log of gtmsg.rig_state_t (gaintuned's [sysid] log,\n"
                    "  gaintune record, gaintune-sim --record, lcm-logger); episodes as host/io/rig_log.h\n"
                    "  defines them, identified as gaintuned identifies them. --log takes the options of\n"
                    "  gaintuned's [sysid] section:\n"
                    "    --dt S              control period the velocities are rebuilt on ([sysid] dt;\n"
                    "                        default: from the log's controller clock)\n"
                    "    --state-window W    transitions with |x_i| > w_i are skipped ([sysid] state_window,\n"
                    "                        N numbers; default none)\n"
                    "    --rig-id ID         the rig's samples only ([rig] rig_id; default: the first rig)\n"
                    "    --reconstruct auto|rebuild|face  velocities rebuilt on encoder logs (auto,\n"
                    "                        gaintuned's), always, or the logged state at face value\n"
                    "  --config reads them, N, M and the log from gaintuned's config file: the same\n"
                    "  model gaintuned identifies (options given as well override the file).\n"
                    "  Prints the MAP [A B] (N rows, N+M columns); --std also prints the\n"
                    "  posterior std of each entry after a blank line; --out writes the posterior\n"
                    "  (docs/MODEL_FORMAT.md) for `gaintune domain --model`.\n");
        return 0;
    }
    std::unique_ptr<config> conf;
    if (cfg) {
        if (csv) {
            std::fprintf(stderr, "gaintune sysid: --config identifies from the config's [sysid] log, not --csv\n");
            return 2;
        }
        conf.reset(new config);
        if (!load_config(cmd, cfg, conf.get())) return 1;
        if (!log) log = conf->sysid_log;
    }
    if ((csv != nullptr) == (log != nullptr)) {
        std::fprintf(stderr, "gaintune sysid: give exactly one of --csv DATA.csv or --log RIG.lcm\n");
        return 2;
    }
    if (csv && (dts || wins || rigs || recs)) {
        std::fprintf(stderr, "gaintune sysid: --dt, --state-window, --rig-id and --reconstruct are "
                     "options of --log\n");
        return 2;
    }
    long nx = conf ? conf->nx : 0, nu = conf ? conf->nu : 0;
    if (!conf && (!need(cmd, "--nx", nxs) || !need(cmd, "--nu", nus))) return 2;
    if ((nxs && !to_long(cmd, "--nx", nxs, 1, GT_MAX_NX, &nx)) ||
        (nus && !to_long(cmd, "--nu", nus, 1, GT_MAX_NU, &nu)))
        return 2;
    std::unique_ptr<gt_sysid> s(new gt_sysid);
    if (gt_sysid_init(s.get(), (int)nx, (int)nu, nullptr) != GT_OK) {
        std::fprintf(stderr, "gaintune sysid: %s\n", s->message);
        return 1;
    }
    const int w = (int)(nx + nu);
    if (log) {
        rig_log_sysid_opts lo;
        rig_log_sysid_opts_default(&lo, (int)nx);
        if (conf) {  /* as gaintuned sets them (host/daemon/daemon.c) */
            lo.rig_id = (int)conf->rig_id;
            lo.dt = conf->sysid_dt;
            std::memcpy(lo.window, conf->state_window, sizeof(double) * (size_t)nx);
        }
        long rig = 0;
        if (rigs) {
            if (!to_long(cmd, "--rig-id", rigs, 0, 0x7fffffffL, &rig)) return 2;
            lo.rig_id = (int)rig;
        }
        if (dts && (!to_double(cmd, "--dt", dts, &lo.dt) || !(lo.dt > 0))) {
            if (lo.dt <= 0) std::fprintf(stderr, "gaintune sysid: --dt must be > 0 [s], got '%s'\n", dts);
            return 2;
        }
        if (wins && !to_window(cmd, wins, (int)nx, lo.window)) return 2;
        if (recs) {
            if (!std::strcmp(recs, "auto")) lo.reconstruct = RIG_LOG_AUTO;
            else if (!std::strcmp(recs, "rebuild")) lo.reconstruct = RIG_LOG_REBUILD;
            else if (!std::strcmp(recs, "face")) lo.reconstruct = RIG_LOG_FACE_VALUE;
            else {
                std::fprintf(stderr, "gaintune sysid: --reconstruct must be auto, rebuild or face, "
                             "got '%s'\n", recs);
                return 2;
            }
        }
        rig_log_stats st;
        double dt_used = 0, kappa = 0;
        char err[RIG_LOG_ERR_MAX];
        if (rig_log_identify(log, &lo, s.get(), &st, &dt_used, &kappa, err, sizeof err) != 0) {
            std::fprintf(stderr, "gaintune sysid: %s%s\n", err,
                         std::strstr(err, "(set dt)") ? "; give --dt (gaintuned's [sysid] dt) or --config" : "");
            return 1;
        }
        const long outside = s->outside_window;
        std::fprintf(stderr, "gaintune sysid: %s: %ld transitions in %ld episodes (%ld events, %ld "
                     "skipped; %ld transitions outside the state window); ", log,
                     st.transitions - outside, st.episodes, st.events, st.events - st.used, outside);
        if (dt_used > 0)
            std::fprintf(stderr, "velocities rebuilt on dt=%.6g s, kappa=%.6g\n", dt_used, kappa);
        else
            std::fprintf(stderr, "the logged state at face value\n");
        return finish_sysid(s.get(), log, out, (int)nx, w, sd);
    }
    gt_csv_reader rd;
    char err[GT_CSV_ERR_CAP];
    if (gt_csv_open(&rd, csv, err, sizeof err) != 0) {
        std::fprintf(stderr, "gaintune sysid: %s\n", err);
        return 1;
    }
    double prev[GT_SYSID_MAX_D], cur[64];
    bool have_prev = false;
    long in_episode = 0;
    int rc = 0;
    for (;;) {
        int n = 0, blanks = 0;
        int got = gt_csv_next(&rd, cur, 64, &n, &blanks, err, sizeof err);
        if (got < 0) {
            std::fprintf(stderr, "gaintune sysid: %s\n", err);
            rc = 1;
            break;
        }
        if (got == 0) break;
        if (n != w) {
            std::fprintf(stderr, "gaintune sysid: %s:%ld:%ld: expected %d columns (nx + nu), found %d\n",
                         csv, rd.line, gt_csv_field_column(&rd, w + 1), w, n);
            rc = 1;
            break;
        }
        if (blanks > 0 && have_prev) {
            if (in_episode > 0) gt_sysid_end_episode(s.get());
            have_prev = false;
            in_episode = 0;
        }
        if (have_prev) {
            if (gt_sysid_add_transition(s.get(), prev, prev + nx, cur) != GT_OK) {
                std::fprintf(stderr, "gaintune sysid: %s:%ld: %s\n", csv, rd.line, s->message);
                rc = 1;
                break;
            }
            ++in_episode;
        }
        std::memcpy(prev, cur, sizeof(double) * w);
        have_prev = true;
    }
    long rows = rd.rows;
    gt_csv_close(&rd);
    if (rc) return rc;
    if (rows == 0) {
        std::fprintf(stderr, "gaintune sysid: %s:1:1: empty file (no numeric rows)\n", csv);
        return 1;
    }
    if (in_episode > 0) gt_sysid_end_episode(s.get());
    return finish_sysid(s.get(), csv, out, (int)nx, w, sd);
}

/* The posterior of the data added to s: --out file, MAP rows, optional std rows. */
static int finish_sysid(gt_sysid *s, const char *source, const char *out, int nx, int w, int sd) {
    std::unique_ptr<gt_sysid_post> p(new gt_sysid_post);
    if (gt_sysid_posterior(s, p.get()) != GT_OK) {
        std::fprintf(stderr, "gaintune sysid: %s: %s\n", source, p->message);
        return 1;
    }
    if (out) {
        char m[256];
        if (gt_sysid_posterior_save(p.get(), out, m, sizeof m) != GT_OK) {
            std::fprintf(stderr, "gaintune sysid: %s\n", m);
            return 1;
        }
    }
    print_rows(p->M, nx, w);
    if (sd) {
        std::printf("\n");
        print_rows(p->std, nx, w);
    }
    return 0;
}

extern "C" int gt_cmd_domain(int argc, char **argv) {
    const char *cmd = "domain";
    const char *model = nullptr, *kind = nullptr, *beta = nullptr, *ns = nullptr, *q = nullptr,
               *r = nullptr, *seed = nullptr, *scale = nullptr, *collapse = nullptr, *cfg = nullptr;
    int help = 0, timeit = 0;
    Opt opts[] = {{"--model", &model, nullptr}, {"--kind", &kind, nullptr},
                  {"--beta", &beta, nullptr},   {"--samples", &ns, nullptr},
                  {"--Q", &q, nullptr},         {"--R", &r, nullptr},
                  {"--seed", &seed, nullptr},   {"--scale", &scale, nullptr},
                  {"--collapse", &collapse, nullptr}, {"--config", &cfg, nullptr},
                  {"--time", nullptr, &timeit}, {"--help", nullptr, &help}};
    if (!parse(cmd, argc, argv, opts, 12)) return 2;
    if (help) {
        std::printf(
            "usage: gaintune domain --model MODEL --kind indep|pca --beta B --samples NS --Q Q.csv\n"
            "         --R R.csv [--seed S] [--scale std|eigenvalue] [--collapse REL] [--time]\n"
            "       gaintune domain --config GAINTUNED.ini --model MODEL [options above]\n"
            "  Samples NS models from the posterior, computes their LQR gains, and prints the\n"
            "  domain theta = center + T z, |z_i| <= half_i as CSV lines:\n"
            "    kind,scale,beta,samples,accepted,rejected,rejected_<reason>...,D,d,\n"
            "    log10_volume_indep,log10_volume_pca,log10_volume (of the chosen kind),\n"
            "    mean (mu_K), std (sigma_K), eigenvalues (of Sigma_K, descending),\n"
            "    center, half (d values), then d lines axis,i,<D values> (column i of T).\n"
            "  --config takes Q and R ([task]), NS ([sysid] model_samples), B and the scale ([tuner]\n"
            "  beta, domain_scale) and the kind (k-pca* or k-indep* [tuner] method) from gaintuned's\n"
            "  config; options given as well override it. gaintuned widens B by the posterior\n"
            "  scale c it prints (1 when calibrated on its log at c = 1).\n"
            "  K entries are row-major (nu x nx). --time reports the build time on stderr.\n");
        return 0;
    }
    std::unique_ptr<config> conf;
    if (cfg) {
        conf.reset(new config);
        if (!load_config(cmd, cfg, conf.get())) return 1;
        if (!kind) {
            const gt_tuner_method m = conf->tuner.method;
            kind = m == GT_TUNER_K_PCA || m == GT_TUNER_K_PCA_DDA       ? "pca"
                   : m == GT_TUNER_K_INDEP || m == GT_TUNER_K_INDEP_DDA ? "indep"
                                                                        : nullptr;
            if (!kind) {
                std::fprintf(stderr, "gaintune domain: %s: [tuner] method %s selects no K domain; "
                             "give --kind\n", cfg, gt_tuner_method_name(m));
                return 2;
            }
        }
    }
    if (!need(cmd, "--model", model) || !need(cmd, "--kind", kind) ||
        (!conf && (!need(cmd, "--beta", beta) || !need(cmd, "--samples", ns) ||
                   !need(cmd, "--Q", q) || !need(cmd, "--R", r))))
        return 2;
    gt_kdomain_kind k;
    if (!std::strcmp(kind, "indep"))
        k = GT_KDOMAIN_INDEP;
    else if (!std::strcmp(kind, "pca"))
        k = GT_KDOMAIN_PCA;
    else {
        std::fprintf(stderr, "gaintune domain: --kind must be indep or pca, got '%s'\n", kind);
        return 2;
    }
    gt_kdomain_settings s;
    gt_kdomain_settings_default(&s);
    long n = 0, sd = 0;
    if (conf) {
        s.beta = conf->tuner.beta;
        n = conf->tuner.model_samples;
        s.scale = conf->tuner.scale;
    }
    if ((beta && !to_double(cmd, "--beta", beta, &s.beta)) ||
        (ns && !to_long(cmd, "--samples", ns, 2, GT_MAX_K_SAMPLES, &n)))
        return 2;
    if (!(s.beta > 0)) {
        std::fprintf(stderr, "gaintune domain: --beta must be > 0, got '%s'\n", beta ? beta : "?");
        return 2;
    }
    s.n_samples = (int)n;
    if (seed) {
        if (!to_long(cmd, "--seed", seed, 0, 0x7fffffffffffffffL, &sd)) return 2;
        s.seed = (uint64_t)sd;
    }
    if (scale) {
        if (!std::strcmp(scale, "std"))
            s.scale = GT_KDOMAIN_SCALE_STD;
        else if (!std::strcmp(scale, "eigenvalue"))
            s.scale = GT_KDOMAIN_SCALE_EIGENVALUE;
        else {
            std::fprintf(stderr, "gaintune domain: --scale must be std or eigenvalue, got '%s'\n", scale);
            return 2;
        }
    }
    if (collapse && (!to_double(cmd, "--collapse", collapse, &s.collapse_rel) ||
                     !(s.collapse_rel >= 0 && s.collapse_rel < 1))) {
        if (s.collapse_rel < 0 || s.collapse_rel >= 1)
            std::fprintf(stderr, "gaintune domain: --collapse must be in [0, 1)\n");
        return 2;
    }
    std::unique_ptr<gt_sysid_post> p(new gt_sysid_post);
    if (gt_sysid_posterior_load(p.get(), model) != GT_OK) {
        std::fprintf(stderr, "gaintune domain: %s\n", p->message);
        return 1;
    }
    const int nx = p->nx, nu = p->nu;
    std::unique_ptr<Matrix> Q(new Matrix), R(new Matrix);
    if (conf && (conf->nx != nx || conf->nu != nu)) {
        std::fprintf(stderr, "gaintune domain: %s is %d x %d, %s has nx = %d, nu = %d\n", model, nx,
                     nu, cfg, conf->nx, conf->nu);
        return 1;
    }
    if (!task_weights(cmd, conf.get(), q, r, nx, nu, Q.get(), R.get())) return 1;
    std::unique_ptr<gt_kdomain> dom(new gt_kdomain);
    double t0 = now_s(), c0 = cpu_s();
    gt_status st = gt_kdomain_build_from_posterior(dom.get(), p.get(), Q->v, R->v, &s);
    double t1 = now_s(), c1 = cpu_s();
    if (st != GT_OK) {
        std::fprintf(stderr, "gaintune domain: %s\n", dom->message);
        return 1;
    }
    if (timeit)
        std::fprintf(stderr, "domain %dx%d: %d samples in %.2f ms wall, %.2f ms cpu (%.1f us cpu per sample)\n",
                     nx, nu, s.n_samples, (t1 - t0) * 1e3, (c1 - c0) * 1e3, (c1 - c0) * 1e6 / s.n_samples);
    const gt_kdomain_box *b = gt_kdomain_get(dom.get(), k);
    int rejected = 0;
    for (int i = 0; i < GT_LQR_REASON_COUNT; ++i) rejected += dom->rejected[i];
    std::printf("kind,%s\nscale,%s\nbeta,%.17g\nsamples,%d\naccepted,%d\nrejected,%d\n", kind,
                s.scale == GT_KDOMAIN_SCALE_STD ? "std" : "eigenvalue", s.beta, dom->n_drawn,
                dom->n_accepted, rejected);
    static const char *const tags[GT_LQR_REASON_COUNT] = {
        "sampler_failed", "bad_dimension",   "not_finite",  "q_not_psd",   "r_not_pd",
        "not_stabilisable", "no_convergence", "residual", "unstable"};
    static_assert(GT_LQR_REASON_COUNT == 9, "one tag per gt_lqr_reason");
    for (int i = 0; i < GT_LQR_REASON_COUNT; ++i) std::printf("rejected_%s,%d\n", tags[i], dom->rejected[i]);
    std::printf("D,%d\nd,%d\nlog10_volume_indep,%.17g\nlog10_volume_pca,%.17g\nlog10_volume,%.17g\n",
                b->D, b->d, dom->indep.log10_volume, dom->pca.log10_volume, b->log10_volume);
    auto line = [](const char *tag, const double *v, int m) {
        std::printf("%s", tag);
        for (int i = 0; i < m; ++i) std::printf(",%.17g", v[i]);
        std::printf("\n");
    };
    line("mean", dom->mean, dom->D);
    line("std", dom->std, dom->D);
    line("eigenvalues", dom->eigval, dom->D);
    line("center", b->center, b->D);
    line("half", b->half, b->d);
    for (int c = 0; c < b->d; ++c) {
        std::printf("axis,%d", c + 1);
        for (int i = 0; i < b->D; ++i) std::printf(",%.17g", b->T[i * b->d + c]);
        std::printf("\n");
    }
    return 0;
}
