/* gaintuned's session: model, tuner and the evaluation loop (contract in daemon.h; the rig
 * session, the journal replay and the reporting are daemon_rig.c, daemon_replay.c and
 * daemon_report.c). */
#include "daemon.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "daemon_internal.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_sysid.h"
#include "io/rig_log_calib.h"

#define NEXT_EVALUATION SESS_GO_ON /* evaluate(): go on with the next evaluation */

/* ---- model, domain, optimiser ---------------------------------------------------------------- */

/* The held-out data the tuner calibrates the posterior on: the same log, read with the same
 * options (none when [tuner] posterior_scale fixes c). Sized for the log at start-up: its
 * rig_state_t samples bound both its transitions (face value) and the raw samples a rebuilt
 * log gives. */
static int calibration_data(sess *s, const rig_log_sysid_opts *lo) {
    const config *c = s->c;
    if (c->tuner.posterior_scale > 0) return 0;
    gt_tuner_settings ts;
    daemon_tuner_settings(c, &ts);
    gt_status st;
    long cap = s->log_stats.used > s->log_stats.transitions ? s->log_stats.used
                                                            : s->log_stats.transitions;
    s->cal = gt_calib_create(c->nx, c->nu, cap + 1, &ts.calib, &st);
    if (!s->cal)
        return fail(s, "%s: calibration store for %ld samples: %s", c->sysid_log, cap,
                    gt_strerror(st));
    int calibratable = 0;
    char e[RIG_LOG_ERR_MAX + 64];
    if (rig_log_calib_fill(c->sysid_log, lo, &s->sid, s->cal, &calibratable, e, sizeof e))
        return fail(s, "%s", e);
    return 0;
}

static int identify(sess *s) {
    const config *c = s->c;
    if (access(c->sysid_log, R_OK) != 0)
        return fail(s, "%s: no system-ID log (%s); set [sysid] record = true to run the "
                    "excitation experiment on the rig through the link and record it there, or "
                    "record one first (`gaintune-sim --system furuta --excite white --log %s "
                    "--closed-loop ...` for the simulated rig)", c->sysid_log, strerror(errno),
                    c->sysid_log);
    if (gt_sysid_init(&s->sid, c->nx, c->nu, NULL) != GT_OK)
        return fail(s, "sysid init: %s", s->sid.message);
    char e[RIG_LOG_ERR_MAX];
    rig_log_sysid_opts lo;
    rig_log_sysid_opts_default(&lo, c->nx);
    lo.rig_id = (int)c->rig_id;
    lo.dt = c->sysid_dt;
    memcpy(lo.window, c->state_window, sizeof(double) * (size_t)c->nx);
    int rr = rig_log_identify(c->sysid_log, &lo, &s->sid, &s->log_stats, NULL, NULL, e,
                              sizeof e);
    s->outside_window = s->sid.outside_window;
    if (rr) return fail(s, "%s", e);
    gt_status r = gt_sysid_posterior(&s->sid, &s->post);
    if (r != GT_OK)
        return fail(s, "%s: identification failed: %s (%s)", c->sysid_log, gt_strerror(r),
                    s->post.message);
    return calibration_data(s, &lo);
}

void daemon_tuner_settings(const config *c, gt_tuner_settings *ts) {
    *ts = c->tuner;
    /* Every aborted episode costs the penalty: the journal keeps (J, cost), not the abort state,
     * and resume must tell the tuner exactly what the live session told it. */
    ts->abort_cost = GT_TUNER_ABORT_PENALTY;
}

static int setup_tuner(sess *s) {
    const config *c = s->c;
    gt_tuner_settings ts;
    daemon_tuner_settings(c, &ts);
    gt_status st;
    char e[GT_TUNER_MESSAGE_CAP + 64];
    gt_calib *data = s->cal && gt_calib_transitions(s->cal) > 0 ? s->cal : NULL;
    s->tu = gt_tuner_create_calibrated(&ts, &s->post, data, c->Q, c->R, &st, e, sizeof e);
    gt_calib_destroy(s->cal); /* the tuner keeps c, not the data */
    s->cal = NULL;
    if (!s->tu)
        return fail(s, "%s: method %s: %s%s", c->path, gt_tuner_method_name(c->tuner.method), e,
                    data && st == GT_E_DATA ? " (set [tuner] posterior_scale to fix c instead)" : "");
    gt_tuner_info ti;
    gt_tuner_get_info(s->tu, &ti);
    s->scale.present = 1;
    s->scale.c = ti.posterior_scale;
    s->scale.source = c->tuner.posterior_scale > 0 ? JOURNAL_SCALE_FIXED
                      : ti.calibrated        ? JOURNAL_SCALE_CALIBRATED
                                             : JOURNAL_SCALE_NOT_CALIBRATABLE;
    s->scale.coverage = ti.calibrated ? ti.calib.coverage : NAN;
    if (ti.param_dim > JOURNAL_THETA_MAX)
        return fail(s, "method %s needs %d parameters, more than the journal holds (%d)",
                    gt_tuner_method_name(c->tuner.method), ti.param_dim, JOURNAL_THETA_MAX);
    int D = c->nx * c->nu;
    double K0[GT_MAX_NX * GT_MAX_NU], A[GT_MAX_NX * GT_MAX_NX], B[GT_MAX_NX * GT_MAX_NU];
    gt_tuner_k_map(s->tu, K0);
    /* The journal's fingerprint covers what the model made of the log too, so a changed log
     * file is refused, not mixed in. */
    s->fingerprint = gt_tuner_fingerprint(s->tu, s->fingerprint);
    if (!s->o->quiet) {
        gt_sysid_map(&s->post, A, B);
        fprintf(s->out, "sysid: %ld transitions in %ld episodes from %s (%ld events, %ld skipped; "
                "%ld transitions outside the state window); MAP LQR rho=%.4f K=[",
                s->log_stats.transitions - s->outside_window, s->log_stats.episodes, c->sysid_log,
                s->log_stats.events, s->log_stats.events - s->log_stats.used, s->outside_window,
                gt_closed_loop_radius(c->nx, c->nu, A, B, K0));
        for (int i = 0; i < D; ++i)
            fprintf(s->out, "%s%.6g", i ? (i % c->nx ? ", " : "; ") : "", K0[i]);
        fprintf(s->out, "]\n");
        report_scale(s, &ti);
        if (gt_tuner_kdomain(s->tu))
            fprintf(s->out, "domain: %s, %d search dimensions for %d gains, %d/%d model samples "
                    "accepted, log10 volume %.3f\n", gt_tuner_method_name(ti.method), ti.d, D,
                    ti.kd_accepted, ti.kd_drawn, ti.log10_volume);
        else
            fprintf(s->out, "domain: %s box over %d parameters around the MAP LQR\n",
                    gt_tuner_method_name(ti.method), ti.d);
    }
    return 0;
}


/* ---- the session ----------------------------------------------------------------------------- */

/* Opens the link and waits for the rig's first status: NEXT_EVALUATION when it is alive. */
int daemon_connect_rig(sess *s) {
    const config *c = s->c;
    link_settings ls;
    link_settings_default(&ls);
    ls.role = LINK_ROLE_HOST;
    if (c->status_url[0]) ls.republish_url = c->status_url;  /* LCM links ignore it */
    link_error le;
    s->lk = link_open_with(c->link, &ls, &le);
    if (!s->lk) { fail(s, "%s", le.text); return DAEMON_FAILED; }
    s->heartbeats_on = 1;
    s->next_hb_ms = 0;
    /* The rig must be alive, and its last answered sequence known, before anything is sent. */
    int r = rig_pump(s, W_STATUS, c->report_timeout_ms);
    if (r == P_STOP) { rig_go_safe(s); return DAEMON_STOPPED; }
    if (r == P_LINK) return DAEMON_FAILED;
    if (r == P_TIMEOUT) {
        char hint[200];
        fail(s, "rig %u silent: no rig_status on %s within %d ms%s", c->rig_id, c->link,
             c->report_timeout_ms, daemon_wire_hint(&s->wire, hint, sizeof hint));
        return DAEMON_FAILED;
    }
    return NEXT_EVALUATION;
}

/* The journal record of a query before its outcome is known. */
void eval_of_query(const sess *s, const gt_tuner_query *q, uint32_t eval, journal_eval *e) {
    memset(e, 0, sizeof *e);
    e->eval = eval;
    e->dim = q->d;
    memcpy(e->z, q->z, sizeof(double) * (size_t)q->d);
    e->ntheta = q->param_dim;
    memcpy(e->theta, q->theta, sizeof(double) * (size_t)q->param_dim);
    e->nx = s->c->nx;
    e->nu = s->c->nu;
    memcpy(e->K, q->K, sizeof(double) * (size_t)(s->c->nx * s->c->nu));
    e->J = NAN;
    e->p_unstable = q->unstable_fraction;
    replay_journal_verdict(q, e);
}

static daemon_result failed(sess *s) {
    rig_go_safe(s);
    return DAEMON_FAILED;
}

/* One evaluation: ask, run it on the rig if the verdict lets it, tell, journal.
 * NEXT_EVALUATION, or how the session ends. */
static int evaluate(sess *s, uint32_t eval) {
    gt_tuner_query *q = &s->q;
    if (gt_tuner_ask(s->tu, q) != GT_OK) {
        fail(s, "optimiser: %s", gt_tuner_message(s->tu));
        return failed(s);
    }
    if (s->j.pending && memcmp(s->j.pending_z, q->z, sizeof(double) * (size_t)q->d)) {
        fail(s, "%s: the episode in flight (intent seq %" PRIu32 ") is not the evaluation the "
             "tuner asks on replay: the journal was written by another pipeline",
             s->c->journal, s->j.pending_seq);
        return failed(s);
    }
    static journal_eval e;
    eval_of_query(s, q, eval, &e);
    if (q->verdict == GT_TUNER_RUN) {
        int ep = rig_run_episode(s, eval, e.z, e.K, &e);
        if (ep == EP_CRASH) return DAEMON_STOPPED;
        if (ep == EP_STOP) { rig_go_safe(s); return DAEMON_STOPPED; }
        if (ep == EP_FAIL) { report_status(s, ST_FAILED); return failed(s); }
    }
    gt_status st = replay_tell(s, q, &e, &e.cost);
    if (st == GT_E_DATA && eval == 1) {
        fail(s, "the initial policy (MAP LQR) was %s (%s), so the default penalty (its "
             "cost) is undefined: set [tuner] penalty, or record more system-ID data",
             journal_status_name(e.status), e.reason);
        return failed(s);
    }
    if (st != GT_OK) {
        fail(s, "optimiser refused evaluation %u: %s (%s)", eval, gt_strerror(st),
             gt_tuner_message(s->tu));
        return failed(s);
    }
    if (e.status != JOURNAL_OK) s->n_rejected++;
    char je[JOURNAL_ERR_MAX];
    if (journal_append_eval(&s->j, &e, je, sizeof je)) {
        fail(s, "%s", je);
        return failed(s);
    }
    if (crash_here(s, DAEMON_CRASH_AFTER_EVAL, eval)) return DAEMON_STOPPED;
    int none = 0;
    if (replay_journal_events(s, 0, &none)) return failed(s);
    s->last_cost = e.cost;
    report_progress(s, &e);
    report_status(s, ST_OPT);
    return NEXT_EVALUATION;
}

static daemon_result session(sess *s) {
    const config *c = s->c;
    s->fingerprint = config_fingerprint(c, NULL, 0);
    report_status(s, ST_SYSID);
    int r = excite_before_sysid(s);
    if (r != SESS_GO_ON) return (daemon_result)r;
    if (identify(s)) return s->lk ? failed(s) : DAEMON_FAILED;
    report_status(s, ST_DOMAIN);
    if (setup_tuner(s)) return s->lk ? failed(s) : DAEMON_FAILED;
    if (c->n_rigs > 1) {
        /* the experiments ran on the first rig; the rigs' session opens the link again */
        if (s->lk) {
            rig_go_safe(s);
            link_close(s->lk);
            s->lk = NULL;
        }
        return multi_session(s);
    }
    if (replay_check_scale(s) || replay_open_journal(s) || excite_journal(s) ||
        replay_journal_scale(s))
        return s->lk ? failed(s) : DAEMON_FAILED;
    if (s->j.n_evals >= c->evaluations) {
        daemon_result res = report_finish(s);
        if (s->lk) rig_go_safe(s);
        return res;
    }
    if (!s->lk && (r = daemon_connect_rig(s)) != NEXT_EVALUATION) return (daemon_result)r;
    report_status(s, ST_OPT);
    while (s->j.n_evals < c->evaluations) {
        if (stop_requested(s)) { rig_go_safe(s); return DAEMON_STOPPED; }
        if ((r = evaluate(s, (uint32_t)s->j.n_evals + 1)) != NEXT_EVALUATION) return (daemon_result)r;
    }
    daemon_result res = report_finish(s);
    rig_go_safe(s);
    return res;
}

daemon_result daemon_run(const daemon_opts *o, char *err, size_t errcap) {
    static sess s; /* large (journal, domain): one session per process */
    memset(&s, 0, sizeof s);
    s.c = o->cfg;
    s.o = o;
    s.out = o->out ? o->out : stdout;
    s.diag = o->diag ? o->diag : s.out;
    s.last_cost = NAN;
    s.j.fd = -1;
    if (daemon_wire_init(&s.wire, s.c, s.diag, err, errcap)) return DAEMON_FAILED;
    if (s.c->status_url[0]) {
        link_settings ss;
        link_settings_default(&ss);
        ss.role = LINK_ROLE_PUBLISH;
        ss.lcm_channel[FWI_MSG_TUNER_STATUS] = s.c->status_channel;
        link_error le;
        s.status_lk = link_open_with(s.c->status_url, &ss, &le);
        if (!s.status_lk) {
            snprintf(err, errcap, "%s: [output] status_url '%s': %s", s.c->path, s.c->status_url, le.text);
            return DAEMON_FAILED;
        }
    }
    daemon_result r = session(&s);
    if (r == DAEMON_FAILED) {
        report_status(&s, ST_FAILED);
        snprintf(err, errcap, "%s", s.err);
    }
    if (s.lk && s.c->n_rigs <= 1) daemon_wire_summary(&s.wire, s.diag); /* one rig's counters */
    journal_close(&s.j);
    if (s.lk) link_close(s.lk);
    gt_tuner_destroy(s.tu);
    gt_calib_destroy(s.cal);
    link_close(s.status_lk);
    return r;
}
