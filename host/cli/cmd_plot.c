/* gaintune plot JOURNAL --out FILE.png  — convergence of a tuning session.
 * gaintune plot BENCH.csv --out FILE.png — median and 25/75 % band per method of a bench CSV.
 *
 * Drawing is gnuplot's (Debian gnuplot-nox, pngcairo terminal): the data are written to a
 * temporary file and a script is piped to `gnuplot` (GAINTUNE_GNUPLOT overrides the program).
 * Why gnuplot rather than our own PNG writer: antialiased text, log axes, legends and tick
 * labelling are most of the work of a readable plot; gnuplot-nox is one small Debian package
 * with no X dependency, and the daemon works without it (the plot is skipped with a message).
 */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "io/plot.h"

int gt_cmd_plot(int argc, char **argv) {
    const char *in = NULL, *out = NULL, *title = NULL;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
        else if (!strcmp(argv[i], "--title") && i + 1 < argc) title = argv[++i];
        else if (argv[i][0] != '-' && !in) in = argv[i];
        else {
            fprintf(stderr, "plot: unexpected argument '%s'\n", argv[i]);
            in = NULL;
            break;
        }
    }
    if (!in || !out) {
        fprintf(stderr, "usage: gaintune plot JOURNAL|BENCH.csv --out FILE.png [--title T]\n");
        return 2;
    }
    char head[8] = "";
    FILE *f = fopen(in, "r");
    if (!f) { fprintf(stderr, "plot: %s: cannot open: %s\n", in, strerror(errno)); return 1; }
    size_t got = fread(head, 1, 5, f);
    fclose(f);
    head[got] = 0;
    char err[600];
    int rc = !strcmp(head, "GTJ1 ") ? plot_journal(in, out, title, err, sizeof err)
                                   : plot_bench_csv(in, out, title, err, sizeof err);
    if (rc) { fprintf(stderr, "%s\n", err); return 1; }
    printf("wrote %s\n", out);
    return 0;
}
