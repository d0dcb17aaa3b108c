/* Plots of gaintune output with gnuplot (contract in plot.h; `gaintune plot` is host/cli/cmd_plot.c). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "journal.h"
#include "plot.h"

static int tmpfile_open(char *path, size_t cap, FILE **f) {
    const char *dir = getenv("TMPDIR");
    snprintf(path, cap, "%s/gaintune-plot-XXXXXX", dir && *dir ? dir : "/tmp");
    int fd = mkstemp(path);
    if (fd < 0) return -1;
    *f = fdopen(fd, "w");
    if (!*f) { close(fd); unlink(path); return -1; }
    return 0;
}

static int run_gnuplot(const char *script, const char *out, char *err, size_t cap) {
    const char *prog = getenv("GAINTUNE_GNUPLOT");
    char cmd[512];
    snprintf(cmd, sizeof cmd, "%s 2>&1", prog && *prog ? prog : "gnuplot");
    unlink(out);
    FILE *p = popen(cmd, "w");
    if (!p) { snprintf(err, cap, "plot: cannot start gnuplot: %s", strerror(errno)); return -1; }
    fputs(script, p);
    int st = pclose(p);
    struct stat sb;
    if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        snprintf(err, cap, "plot: gnuplot failed (exit %d; is gnuplot-nox installed? `make deps`)",
                 st == -1 ? -1 : WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st));
        return -1;
    }
    if (stat(out, &sb) || sb.st_size == 0) {
        snprintf(err, cap, "plot: gnuplot wrote no %s", out);
        return -1;
    }
    return 0;
}

/* gnuplot string literal: single quotes, doubled. */
static void q(char *dst, size_t cap, const char *s) {
    size_t n = 0;
    if (cap < 3) return;
    dst[n++] = '\'';
    for (; *s && n + 3 < cap; ++s) {
        if (*s == '\'') dst[n++] = '\'';
        dst[n++] = *s;
    }
    dst[n++] = '\'';
    dst[n] = 0;
}

int plot_journal(const char *journal_path, const char *png, const char *title, char *err,
                 size_t cap) {
    return plot_journal_ref(journal_path, png, title, NAN, err, cap);
}

int plot_journal_ref(const char *journal_path, const char *png, const char *title,
                     double nominal_cost, char *err, size_t cap) {
    static journal j;
    char jerr[JOURNAL_ERR_MAX];
    if (journal_read(&j, journal_path, jerr, sizeof jerr)) {
        snprintf(err, cap, "plot: %s", jerr);
        return -1;
    }
    if (j.n_evals == 0) {
        snprintf(err, cap, "plot: %s: no evaluations yet", journal_path);
        return -1;
    }
    char data[256], dom[256];
    FILE *f, *g;
    if (tmpfile_open(data, sizeof data, &f)) {
        snprintf(err, cap, "plot: temporary file: %s", strerror(errno));
        return -1;
    }
    /* columns: eval cost best status(0 ok, 1 aborted, 2 rejected) z1 z2 */
    double best = INFINITY, lo = INFINITY, hi = 0;
    for (int i = 0; i < j.n_evals; ++i) {
        if (j.evals[i].cost < lo) lo = j.evals[i].cost;
        if (j.evals[i].cost > hi) hi = j.evals[i].cost;
    }
    int has_ref = isfinite(nominal_cost) && nominal_cost > 0;
    if (has_ref && nominal_cost < lo) lo = nominal_cost;
    if (has_ref && nominal_cost > hi) hi = nominal_cost;
    /* a log axis only pays off over a decade or more (gnuplot labels only its decades) */
    int logy = lo > 0 && hi / lo >= 10;
    for (int i = 0; i < j.n_evals; ++i) {
        const journal_eval *e = &j.evals[i];
        if (e->cost < best) best = e->cost;
        int st = e->status == JOURNAL_OK ? 0 : e->status == JOURNAL_ABORTED ? 1 : 2;
        fprintf(f, "%u %.17g %.17g %d %.17g %.17g\n", e->eval, e->cost, best, st, e->z[0],
                e->dim > 1 ? e->z[1] : 0.0);
    }
    fclose(f);
    int two_d = (j.h.dim == 2 && j.n_domain > 0);
    if (two_d) {
        if (tmpfile_open(dom, sizeof dom, &g)) {
            unlink(data);
            snprintf(err, cap, "plot: temporary file: %s", strerror(errno));
            return -1;
        }
        /* each box as a closed polygon, blocks separated by blank lines */
        for (int i = 0; i < j.n_domain; ++i) {
            const journal_domain *d = &j.domain[i];
            fprintf(g, "%.17g %.17g\n%.17g %.17g\n%.17g %.17g\n%.17g %.17g\n%.17g %.17g\n\n",
                    d->lo[0], d->lo[1], d->hi[0], d->lo[1], d->hi[0], d->hi[1], d->lo[0],
                    d->hi[1], d->lo[0], d->lo[1]);
        }
        fclose(g);
    }
    static char script[8192 + 96 * 32];
    char qo[600], qd[600], qdom[600], qt[600];
    char marks[96 * 32] = "";      /* several rigs: a dashed line through each re-queued evaluation */
    size_t nm = 0;
    for (int i = 0, k = 0; i < j.n_rig_events && k < 32; ++i) {
        const journal_rig_event *ev = &j.rig_events[i];
        if (ev->kind != JOURNAL_REQUEUE) continue;
        nm += (size_t)snprintf(marks + nm, sizeof marks - nm, "set arrow from %.1f, graph 0 to %.1f, "
                               "graph 1 nohead dt 3 lc rgb '#9467bd'\n", (double)ev->eval, (double)ev->eval);
        if (nm >= sizeof marks) { marks[0] = 0; break; }
        ++k;
    }
    q(qo, sizeof qo, png);
    q(qd, sizeof qd, data);
    char t[300], ref[200] = "", eta[40] = "";
    if (has_ref) {
        snprintf(eta, sizeof eta, ", eta %+.4f", (best - nominal_cost) / nominal_cost);
        snprintf(ref, sizeof ref, ", %.17g with lines dt 2 lw 1.5 lc rgb '#555555' title "
                 "'nominal LQR (J = %.6g)'", nominal_cost, nominal_cost);
    }
    snprintf(t, sizeof t, "%s (%s, %d evaluations, best %.6g%s)", title && *title ? title : journal_path,
             j.h.method, j.n_evals, best, eta);
    q(qt, sizeof qt, t);
    int n = snprintf(script, sizeof script,
        "set terminal pngcairo noenhanced size %d,560 font 'sans,10'\n"
        "set output %s\n"
        "%s"
        "set title %s\n"
        "set xlabel 'evaluation'\nset ylabel 'cost J'\n%sset grid\n"
        "set autoscale yfix\nset offsets 0, 0, graph 0.05, graph 0.05\n"
        "set key top right opaque\nset xrange [0:%d]\n%s"
        "plot %s using 1:($4==0?$2:1/0) with points pt 7 ps 1 lc rgb '#1f77b4' title 'evaluated', "
        "'' using 1:($4==1?$2:1/0) with points pt 2 ps 1.5 lc rgb '#d62728' title 'aborted (penalty)', "
        "'' using 1:($4==2?$2:1/0) with points pt 8 ps 1.5 lc rgb '#ff7f0e' title 'rejected (penalty)', "
        "'' using 1:3 with steps lw 2 lc rgb '#2ca02c' title 'best so far'%s%s\n",
        two_d ? 1200 : 800, qo, two_d ? "set multiplot layout 1,2\n" : "", qt,
        logy ? "set logscale y\n" : "", j.n_evals + 1, marks, qd, ref,
        marks[0] ? ", NaN with lines dt 3 lc rgb '#9467bd' title 're-queued off a rig, run again'" : "");
    if (two_d) {
        q(qdom, sizeof qdom, dom);
        n += snprintf(script + n, sizeof script - (size_t)n,
            "unset logscale y\nset title 'domain growth (search coordinates)'\n"
            "set xlabel 'z_1'\nset ylabel 'z_2'\nunset xrange\nset size ratio -1\n"
            "plot %s with lines lc rgb '#888888' title 'box after each event', "
            "%s using 5:6 with points pt 7 ps 0.8 lc rgb '#1f77b4' title 'evaluations'\n"
            "unset multiplot\n", qdom, qd);
    }
    (void)n;
    int rc = run_gnuplot(script, png, err, cap);
    unlink(data);
    if (two_d) unlink(dom);
    return rc;
}

/* ---- bench CSV: method,run,iter,value ----------------------------------------------------- */

#define PB_METHODS 16
#define PB_ITERS 512
#define PB_RUNS 256

typedef struct pb { char name[64]; int n[PB_ITERS]; double v[PB_ITERS][PB_RUNS]; int max_iter; } pb;

static int cmp_d(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double quant(double *v, int n, double p) {
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    double h = (n - 1) * p;
    int lo = (int)floor(h);
    int hi = lo + 1 < n ? lo + 1 : lo;
    return v[lo] + (h - lo) * (v[hi] - v[lo]);
}

int plot_bench_csv(const char *csv, const char *png, const char *title, char *err, size_t cap) {
    static pb m[PB_METHODS];
    int nm = 0;
    memset(m, 0, sizeof m);
    FILE *f = fopen(csv, "r");
    if (!f) { snprintf(err, cap, "plot: %s: cannot open: %s", csv, strerror(errno)); return -1; }
    char line[256];
    int lineno = 0;
    while (fgets(line, sizeof line, f)) {
        ++lineno;
        if (lineno == 1 && !strncmp(line, "method,", 7)) continue;
        char name[64];
        int run, iter;
        double v;
        if (sscanf(line, "%63[^,],%d,%d,%lf", name, &run, &iter, &v) != 4 || iter < 1 ||
            iter > PB_ITERS || !isfinite(v)) {
            fclose(f);
            snprintf(err, cap, "plot: %s:%d: not a method,run,iter,value row (iter 1..%d)", csv,
                     lineno, PB_ITERS);
            return -1;
        }
        int k;
        for (k = 0; k < nm; ++k)
            if (!strcmp(m[k].name, name)) break;
        if (k == nm) {
            if (nm == PB_METHODS) { fclose(f); snprintf(err, cap, "plot: %s:%d: more than %d methods", csv, lineno, PB_METHODS); return -1; }
            snprintf(m[nm++].name, sizeof m[0].name, "%s", name);
        }
        if (m[k].n[iter - 1] < PB_RUNS) m[k].v[iter - 1][m[k].n[iter - 1]++] = v;
        if (iter > m[k].max_iter) m[k].max_iter = iter;
    }
    fclose(f);
    if (nm == 0) { snprintf(err, cap, "plot: %s: no rows", csv); return -1; }
    char data[256];
    if (tmpfile_open(data, sizeof data, &f)) {
        snprintf(err, cap, "plot: temporary file: %s", strerror(errno));
        return -1;
    }
    for (int k = 0; k < nm; ++k) {
        for (int i = 0; i < m[k].max_iter; ++i) {
            int n = m[k].n[i];
            if (!n) continue;
            fprintf(f, "%d %.17g %.17g %.17g\n", i + 1, quant(m[k].v[i], n, 0.5),
                    quant(m[k].v[i], n, 0.25), quant(m[k].v[i], n, 0.75));
        }
        fprintf(f, "\n\n");
    }
    fclose(f);
    static char script[8192];
    char qo[600], qd[600], qt[600];
    q(qo, sizeof qo, png);
    q(qd, sizeof qd, data);
    q(qt, sizeof qt, title && *title ? title : csv);
    int n = snprintf(script, sizeof script,
        "set terminal pngcairo noenhanced size 800,560 font 'sans,10'\nset output %s\nset title %s\n"
        "set xlabel 'evaluations'\nset ylabel 'value (median, 25-75 %%)'\nset grid\n"
        "set style fill transparent solid 0.2 noborder\nplot ", qo, qt);
    for (int k = 0; k < nm; ++k) {
        char qn[80];
        q(qn, sizeof qn, m[k].name);
        n += snprintf(script + n, sizeof script - (size_t)n,
                      "%s index %d using 1:3:4 with filledcurves lc %d notitle, "
                      "'' index %d using 1:2 with lines lw 2 lc %d title %s%s",
                      qd, k, k + 1, k, k + 1, qn, ", ");
    }
    /* The paper's reference line: eta = 0 is the nominal LQR (for regret, the optimum). */
    n += snprintf(script + n, sizeof script - (size_t)n,
                  "0 with lines dt 2 lw 1.5 lc rgb 'black' title 'eta = 0 (nominal LQR)'\n");
    int rc = run_gnuplot(script, png, err, cap);
    unlink(data);
    return rc;
}

