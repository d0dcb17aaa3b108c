/* gaintuned's reporting: tuner_status_t messages, progress lines, the summary, best K and the
 * convergence plot (daemon_internal.h). */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <string.h>
#include <unistd.h>

#include "daemon_internal.h"
#include "io/hard_episode.h"
#include "io/plot.h"

void report_status(sess *s, int state) {
    if (!s->status_lk) return;
    static gtmsg_tuner_status_t ts;
    memset(&ts, 0, sizeof ts);
    ts.rig_id = (int32_t)(s->status_rig ? s->status_rig : s->c->rig_id);
    ts.seq = ++s->status_seq;
    ts.iteration = s->j.n_evals;
    ts.max_iterations = s->c->evaluations;
    ts.state = state;
    ts.last_cost = s->last_cost;
    static report_figures f;
    report_best(s, &f);
    ts.best_cost = f.best;
    ts.j_nominal = f.confirmed && isfinite(f.res.nominal) ? f.res.nominal : f.ref;
    ts.eta = f.eta;
    ts.n_x = s->c->nx;
    ts.n_u = s->c->nu;
    if (f.K)
        for (int i = 0; i < s->c->nu; ++i)
            for (int k = 0; k < s->c->nx; ++k) ts.best_K[i][k] = f.K[i * s->c->nx + k];
    if (s->tu) {
        gt_tuner_info ti;
        gt_tuner_get_info(s->tu, &ti);
        ts.dim = ti.d;
        gt_tuner_box(s->tu, ts.box_lo, ts.box_hi);
    }
    ts.dda_events = s->dda_events;
    ts.n_rejected = s->n_rejected;
    ts.posterior_scale = s->scale.present ? s->scale.c : NAN;
    ts.n_hard = report_hard(s);
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_TUNER_STATUS, &ts, buf, sizeof buf);
    if (n > 0) {  /* monitoring only: a status that does not go out never stops the session */
        gt_status sent = link_send(s->status_lk, FWI_MSG_TUNER_STATUS, buf, (size_t)n);
        (void)sent;
    }
}

void report_scale(sess *s, const gt_tuner_info *ti) {
    const config *c = s->c;
    gt_tuner_settings ts;
    daemon_tuner_settings(c, &ts);
    fprintf(s->out, "posterior scale c=%.6g (", s->scale.c);
    if (s->scale.source == JOURNAL_SCALE_CALIBRATED)
        fprintf(s->out, "calibrated), coverage %.3f at c, %.3f at c=1 (target %.2f; %d folds, %d "
                "predictions, worst horizon %d of %d%s)", ti->calib.coverage,
                ti->calib.coverage_raw, ts.calib.coverage, ti->calib.folds,
                ti->calib.predictions, ti->calib.worst_horizon, ti->calib.horizon,
                ti->calib.capped ? ", capped at max_factor" : "");
    else if (s->scale.source == JOURNAL_SCALE_FIXED)
        fprintf(s->out, "fixed by [tuner] posterior_scale), coverage not measured");
    else
        fprintf(s->out, "not calibratable: %s gave no calibration data), coverage not measured",
                c->sysid_log);
    fprintf(s->out, "; search box beta=%g x c x the posterior's spread\n", c->tuner.beta);
}

/* What eta is relative to. */
enum { REF_NONE, REF_LQR_COST, REF_NOMINAL, REF_INITIAL };

/* The reference cost of eta: [task] lqr_cost, else the nominal gain's cost measured on the rig
 * (its N record) when that episode completed, else the initial policy's J when its episode
 * completed (an aborted or rejected one has no cost to compare with); NAN if none. */
static double eta_ref(const sess *s, int *which) {
    *which = REF_LQR_COST;
    if (!isnan(s->c->lqr_cost)) return s->c->lqr_cost;
    *which = REF_NOMINAL;
    if (s->j.nominal.present && s->j.nominal.status == JOURNAL_OK) return s->j.nominal.J;
    *which = REF_INITIAL;
    int i = journal_find_eval(&s->j, 1);
    if (i >= 0 && s->j.evals[i].status == JOURNAL_OK) return s->j.evals[i].J;
    *which = REF_NONE;
    return NAN;
}

void report_best(const sess *s, report_figures *f) {
    memset(f, 0, sizeof *f);
    int which;
    f->ref = eta_ref(s, &which);
    static confirm_plan p;
    confirm_plan_of(s, &p);
    if (p.on && s->j.n_evals >= s->c->evaluations && confirm_next(&p, NULL) < 0) {
        f->confirmed = 1;
        confirm_result_of(&p, &f->res);
        f->best = f->res.mean;
        if (f->res.best >= 0) {
            f->K = p.c[f->res.best].K;
            f->eval = p.c[f->res.best].eval;
        }
        if (isfinite(f->res.nominal) && f->res.nominal > 0) f->eta = f->best / f->res.nominal - 1;
        else f->eta = f->K && f->ref > 0 ? (f->best - f->ref) / f->ref : NAN;
        return;
    }
    int b = journal_best(&s->j);
    f->best = b >= 0 ? s->j.evals[b].J : NAN;
    f->K = b >= 0 ? s->j.evals[b].K : NULL;
    f->eval = b >= 0 ? s->j.evals[b].eval : 0;
    f->eta = b >= 0 && f->ref > 0 ? (f->best - f->ref) / f->ref : NAN;
}

/* An episode that ran on the rig (every status but the rejections, which never moved it). */
static int ran(journal_status st) {
    return st != JOURNAL_REJECTED_RIG && st != JOURNAL_REJECTED_PRECHECK &&
           st != JOURNAL_REJECTED_INVALID;
}

int report_hard(const sess *s) {
    int which, n = 0;
    const double ref = eta_ref(s, &which);
    const journal *j = &s->j;
    for (int i = 0; i < j->n_evals; ++i)
        n += ran(j->evals[i].status) && hard_episode(j->evals[i].status == JOURNAL_OK, j->evals[i].J, ref);
    if (j->nominal.present)
        n += ran(j->nominal.status) && hard_episode(j->nominal.status == JOURNAL_OK, j->nominal.J, ref);
    for (int i = 0; i < j->n_confirm; ++i)
        n += ran(j->confirm[i].status) && hard_episode(j->confirm[i].status == JOURNAL_OK, j->confirm[i].J, ref);
    return n;
}

void report_progress(sess *s, const journal_eval *e) {
    if (s->o->quiet) return;
    static report_figures f;
    report_best(s, &f);
    const double best = f.best, eta = f.eta;
    fprintf(s->out, "eval %u/%d seq=%" PRIu32 " %s J=%.6g cost=%.6g best=%.6g eta=%+.4f "
            "p_unstable=%.3f reason=%s box_events=%d\n", e->eval, s->c->evaluations, e->seq,
            journal_status_name(e->status), e->J, e->cost, best, eta,
            e->p_unstable, e->reason, s->dda_events);
    fflush(s->out);
}

/* The nominal candidate's evaluation (0: the [sysid] gain), or -1. */
static int p_nominal_eval(const sess *s) {
    static confirm_plan p;
    confirm_plan_of(s, &p);
    return p.nominal >= 0 ? (int)p.c[p.nominal].eval : -1;
}

static int write_best_k(sess *s, const double *K) {
    const char *p = s->c->best_k;
    if (!p[0]) return 0;
    char tmp[CONFIG_STR_MAX + 8];
    snprintf(tmp, sizeof tmp, "%s.tmp", p);
    FILE *f = fopen(tmp, "w");
    if (!f) return fail(s, "%s: %s", tmp, strerror(errno));
    for (int i = 0; i < s->c->nu; ++i)
        for (int k = 0; k < s->c->nx; ++k)
            fprintf(f, "%.17g%s", K[i * s->c->nx + k], k + 1 < s->c->nx ? "," : "\n");
    if (fflush(f) || fsync(fileno(f)) || fclose(f) || rename(tmp, p))
        return fail(s, "%s: %s", p, strerror(errno));
    return 0;
}

daemon_result report_finish(sess *s) {
    char e[JOURNAL_ERR_MAX];
    const int hard = report_hard(s);
    if (!s->j.ended && journal_append_end(&s->j, "done", hard, e, sizeof e)) {
        fail(s, "%s", e);
        return DAEMON_FAILED;
    }
    static report_figures f;
    report_best(s, &f);
    const double best = f.best, ref = f.ref, eta = f.eta;
    report_status(s, ST_DONE);
    if (f.K && write_best_k(s, f.K)) return DAEMON_FAILED;
    int which;
    (void)eta_ref(s, &which);
    if (s->c->plot[0]) {
        char pe[600];
        /* the nominal cost as the reference line when [task] lqr_cost gives it or the rig
         * measured the nominal gain */
        double line = which == REF_LQR_COST || which == REF_NOMINAL ? ref : NAN;
        if (plot_journal_ref(s->c->journal, s->c->plot, "gaintuned", line, pe, sizeof pe))
            fprintf(s->diag, "warning: %s (the session itself is complete)\n", pe);
    }
    int rejected = 0, aborted = 0;
    for (int i = 0; i < s->j.n_evals; ++i) {
        rejected += s->j.evals[i].status == JOURNAL_REJECTED_PRECHECK;
        aborted += s->j.evals[i].status == JOURNAL_ABORTED;
    }
    if (f.confirmed) confirm_print(s);
    if (f.confirmed && f.K && f.eval)
        fprintf(s->out, "summary: best evaluation %u (mean J=%.6g over %d confirmation episodes, "
                "sd %.6g); ", f.eval, best, f.res.episodes, f.res.sd);
    else if (f.confirmed && f.K)
        fprintf(s->out, "summary: best the nominal gain (mean J=%.6g over %d confirmation "
                "episodes, sd %.6g); ", best, f.res.episodes, f.res.sd);
    else if (f.confirmed && journal_best(&s->j) >= 0)
        fprintf(s->out, "summary: no candidate completed its confirmation (no best K); ");
    else if (!f.confirmed && f.K) {
        int b = journal_best(&s->j);
        fprintf(s->out, "summary: best evaluation %u (J=%.6g, status %s); ", s->j.evals[b].eval,
                best, journal_status_name(s->j.evals[b].status));
    } else
        fprintf(s->out, "summary: no episode completed (no best K); ");
    fprintf(s->out, "%d rejected by the pre-check, %d aborted; posterior scale c=%.6g (%s); eta "
            "relative to %s%s%s\n", rejected, aborted, s->scale.c,
            journal_scale_source_name(s->scale.source),
            f.confirmed && isfinite(f.res.nominal)
                ? (p_nominal_eval(s) == 0 ? "the confirmed mean of the [sysid] gain (the nominal candidate)"
                                          : "the confirmed mean of the initial (MAP LQR) policy (the nominal candidate)")
            : which == REF_LQR_COST ? "[task] lqr_cost"
            : which == REF_NOMINAL ? "the [sysid] gain's cost measured on the rig"
            : which == REF_INITIAL ? "the initial (MAP LQR) policy's cost"
                                   : "nothing (no reference cost: the initial policy did not complete)",
            f.K && s->c->best_k[0] ? "; best K in " : "", f.K ? s->c->best_k : "");
    if (f.confirmed)
        fprintf(s->out, "best_cost=%.6g best_episodes=%d best_sd=%.6g nominal_cost=%.6g "
                "noise=%.6g eta=%.4f evaluations=%d hard=%d\n", best, f.res.episodes, f.res.sd,
                f.res.nominal, f.res.noise, eta, s->j.n_evals, hard);
    else
        fprintf(s->out, "best_cost=%.6g eta=%.4f evaluations=%d hard=%d\n", best, eta,
                s->j.n_evals, hard);
    fflush(s->out);
    return DAEMON_DONE;
}
