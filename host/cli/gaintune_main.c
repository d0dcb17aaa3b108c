/* gaintune — the command-line tool. Each subcommand is one function in its own file
 * (host/cli/cmd_*.c, host/bench/bench_*.cpp); a subcommand whose file is not linked reports so. */
#include <stdio.h>
#include <string.h>

typedef int (*gt_cmd_fn)(int argc, char **argv);

#define GT_CMD(name) extern int name(int argc, char **argv) __attribute__((weak));
GT_CMD(gt_cmd_lqr)
GT_CMD(gt_cmd_sysid)
GT_CMD(gt_cmd_domain)
GT_CMD(gt_cmd_record)
GT_CMD(gt_cmd_plot)
GT_CMD(gt_cmd_journal)
GT_CMD(gt_bench_camel)
GT_CMD(gt_bench_speed)
GT_CMD(gt_bench_sim)
GT_CMD(gt_bench_study)
GT_CMD(gt_bench_optimum)
#undef GT_CMD

struct gt_cmd { const char *name; gt_cmd_fn fn; const char *help; };

static int usage(FILE *f, const struct gt_cmd *cmds, size_t n, const char *what) {
    fprintf(f, "usage: gaintune %s ...\n", what);
    for (size_t i = 0; i < n; ++i)
        fprintf(f, "  %-10s %s%s\n", cmds[i].name, cmds[i].help, cmds[i].fn ? "" : " (not built)");
    return 2;
}

static int dispatch(const struct gt_cmd *cmds, size_t n, const char *what, int argc, char **argv) {
    if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"))
        return usage(argc < 2 ? stderr : stdout, cmds, n, what);
    for (size_t i = 0; i < n; ++i) {
        if (strcmp(argv[1], cmds[i].name)) continue;
        if (!cmds[i].fn) {
            fprintf(stderr, "gaintune: '%s' is not built into this binary\n", argv[1]);
            return 2;
        }
        return cmds[i].fn(argc - 1, argv + 1);
    }
    fprintf(stderr, "gaintune: unknown %s '%s'\n", what, argv[1]);
    return usage(stderr, cmds, n, what);
}

static const struct gt_cmd bench_cmds[] = {
    {"camel", 0, "three-hump camel regret study: dda, vd, ubq, vanilla"},
    {"speed", 0, "milliseconds per BO iteration and peak memory over d x n"},
    {"sim", 0, "real-time factor of each simulated plant"},
    {"disk", 0, "paper study on the Qube disk"},
    {"cartpole", 0, "paper study on the cart-pole"},
    {"furuta", 0, "paper study on the Qube Furuta pendulum"},
    {"quadcopter", 0, "paper study on the quadcopter (48 gains)"},
    {"disk-real", 0, "study on the disk with a real Qube's dead zone and friction"},
    {"furuta-real", 0, "study on the Furuta with a real Qube's dead zone and friction"},
    {"disk-real-spi", 0, "disk-real with a one-tick input delay (one SPI frame a tick)"},
    {"furuta-real-spi", 0, "furuta-real with a one-tick input delay (one SPI frame a tick)"},
    {"optimum", 0, "attainable optimum of a plant's task: direct search over K"},
};

static int cmd_bench(int argc, char **argv) {
    struct gt_cmd b[sizeof bench_cmds / sizeof bench_cmds[0]];
    memcpy(b, bench_cmds, sizeof b);
    b[0].fn = gt_bench_camel;
    b[1].fn = gt_bench_speed;
    b[2].fn = gt_bench_sim;
    for (int i = 3; i < 11; ++i) b[i].fn = gt_bench_study; /* argv[0] names the study */
    b[11].fn = gt_bench_optimum;
    return dispatch(b, sizeof b / sizeof b[0], "bench EXPERIMENT", argc, argv);
}

int main(int argc, char **argv) {
    const struct gt_cmd cmds[] = {
        {"lqr", gt_cmd_lqr, "discrete LQR gain from A, B, Q, R (CSV)"},
        {"sysid", gt_cmd_sysid, "Bayesian linear regression of a logged system"},
        {"domain", gt_cmd_domain, "independence or PCA domain from a model posterior"},
        {"record", gt_cmd_record, "record the rig_state_t stream of a rig (gaintuned runs the excitation)"},
        {"plot", gt_cmd_plot, "plot a journal or a bench CSV to PNG"},
        {"journal", gt_cmd_journal, "print a gaintuned journal's records, checked, one line each"},
        {"bench", cmd_bench, "benchmarks and paper studies"},
    };
    return dispatch(cmds, sizeof cmds / sizeof cmds[0], "COMMAND", argc, argv);
}
