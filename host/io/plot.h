/* Plots of gaintune output (libgt_io; `gaintune plot` is host/cli/cmd_plot.c).
 * Both draw with gnuplot's pngcairo terminal; they return 0, or -1 with one line in err that
 * names the file (and line for a CSV). */
#ifndef GT_HOST_PLOT_H
#define GT_HOST_PLOT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Cost per evaluation (marking aborted and rejected ones), best so far; for a 2-D search
 * space a second panel with the domain box after each event and the evaluated points. */
int plot_journal(const char *journal_path, const char *png, const char *title, char *err,
                 size_t cap);
/* The same with the nominal LQR's cost J_nom drawn as a dashed reference line (and η of the
 * best in the title); nominal_cost NAN or <= 0 = unknown, no line (= plot_journal). */
int plot_journal_ref(const char *journal_path, const char *png, const char *title,
                     double nominal_cost, char *err, size_t cap);
/* `method,run,iter,value` rows: median and 25-75 % band per method over iter. */
int plot_bench_csv(const char *csv, const char *png, const char *title, char *err, size_t cap);

int gt_cmd_plot(int argc, char **argv);

#ifdef __cplusplus
}
#endif
#endif
