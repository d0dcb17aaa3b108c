/* gaintuned's session: model, tuner and the one-rig evaluation loop (contract in daemon.h; the
 * rig conversation is rig_peer.c, an evaluation's journal records and tell daemon_eval.c, the
 * resume daemon_resume.c, several rigs daemon_multi.c, the reporting daemon_report.c). */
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
}

void daemon_tuner_episode(const config *c, gt_tuner_episode *e) {
    gt_tuner_episode_default(e);
    e->horizon = c->horizon;
    memcpy(e->x0, c->x0, sizeof(double) * (size_t)c->nx);
    for (int i = 0; i < c->nx; ++i) e->x_min[i] = -c->task_x_limit[i], e->x_max[i] = c->task_x_limit[i];
    for (int i = 0; i < c->nu; ++i) e->u_min[i] = -c->task_u_limit[i], e->u_max[i] = c->task_u_limit[i];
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
    gt_tuner_episode ep;
    daemon_tuner_episode(c, &ep);
    if (gt_tuner_set_episode(s->tu, &ep) != GT_OK)
        return fail(s, "%s: [rig] x0/horizon: %s", c->path, gt_tuner_message(s->tu));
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


/* ---- one evaluation on the rig ------------------------------------------------------------ */

enum { EP_DONE = 0, EP_REJECTED, EP_STOP, EP_FAIL, EP_CRASH, EP_HOMING };

static int ep_of(sess *s, int r) {
    if (r == PEER_STOP) return EP_STOP;
    if (r != PEER_GOT) { fail(s, "%s", s->rig.err); return EP_FAIL; }
    return EP_DONE;
}

/* A new sequence above the journal's and the rig's last, journaled as intent before use (an
 * evaluation; the nominal gain's episode, eval 0, has its N record only, a confirmation episode
 * its V record only). */
static int new_sequence(sess *s, uint32_t eval, const double *z) {
    char je[JOURNAL_ERR_MAX];
    int64_t seq = peer_next_seq(&s->rig, (int64_t)s->j.last_seq);
    if (seq > UINT32_MAX) { fail(s, "sequence numbers exhausted"); return EP_FAIL; }
    if (eval && !s->confirm_ep && journal_append_intent(&s->j, (uint32_t)seq, z, s->q.d, je, sizeof je)) {
        fail(s, "%s", je);
        return EP_FAIL;
    }
    if (crash_here(s, DAEMON_CRASH_AFTER_INTENT, eval)) return EP_CRASH;
    peer_begin_seq(&s->rig, seq);
    return EP_DONE;
}

/* What the episode in flight is, for messages: "evaluation 3", "the nominal gain",
 * "confirmation 2 (evaluation 3's gain)". */
static void episode_name(const sess *s, uint32_t eval, char *dst, size_t cap) {
    char g[32];
    if (eval) snprintf(g, sizeof g, "evaluation %u", eval);
    else snprintf(g, sizeof g, "the nominal gain");
    if (!s->confirm_ep) snprintf(dst, cap, "%s", g);
    else if (eval) snprintf(dst, cap, "confirmation %d (evaluation %u's gain)", s->confirm_ep, eval);
    else snprintf(dst, cap, "confirmation %d (the nominal gain)", s->confirm_ep);
}

/* One episode of evaluation `eval` (0: the nominal gain; s->confirm_ep: a confirmation episode
 * of its gain): intent journaled, gains sent until acked (a transient refusal asks again with a
 * new sequence once the rig is idle), report awaited (the same sequence re-sent on silence);
 * fills e's outcome. EP_* result. */
static int run_episode(sess *s, uint32_t eval, const double *z, const double *K, journal_eval *e) {
    rig_peer *p = &s->rig;
    char what[160], label[32], name[64];
    int r;
    episode_name(s, eval, name, sizeof name);
    for (int new_seqs = 0;; ++new_seqs) {
        if ((r = new_sequence(s, eval, z)) != EP_DONE) return r;
        p->cost_budget = eval_cost_budget(s, eval);
        if (peer_send_gains(p, eval, s->c->nx, s->c->nu, K, s->c->x0, s->c->horizon) < 0)
            return ep_of(s, PEER_LINK);
        if (crash_here(s, DAEMON_CRASH_AFTER_SEND, eval) ||
            crash_confirm(s, DAEMON_CRASH_CONFIRM_AFTER_SEND))
            return EP_CRASH;
        snprintf(what, sizeof what, "gains seq %" PRId64 " (%s)", p->seq, name);
        snprintf(label, sizeof label, "seq %" PRId64, p->seq);
        if ((r = ep_of(s, peer_await_ack(p, what, label))) != EP_DONE)
            return r;
        if (p->have_report || !p->have_ack || p->ack.accepted) break;
        int why = p->ack.reason;
        if (peer_refusal_is_transient(why) && new_seqs < s->c->retries) {
            /* a transient refusal burns this sequence: wait for IDLE, then ask with a new one */
            fprintf(s->diag, "rig refused seq %" PRId64 " (%s): waiting for IDLE, then a new "
                    "sequence\n", p->seq, fwi_reason_str(why));
            if ((r = ep_of(s, peer_wait_idle(p))) != EP_DONE) return r;
            continue;
        }
        peer_outcome_of_refusal(&p->ack, (uint32_t)p->seq, e);
        return EP_REJECTED;
    }
    snprintf(what, sizeof what, "episode report for gains seq %" PRId64 " (%s)", p->seq, name);
    if ((r = ep_of(s, peer_await_report(p, what, label))) != EP_DONE)
        return r;
    if (crash_here(s, DAEMON_CRASH_AFTER_REPORT, eval)) return EP_CRASH;
    if (peer_report_is_homing_fault(&p->report)) return EP_HOMING;
    if (peer_report_is_device_fault(&p->report)) {
        peer_device_fault_error(s->err, sizeof s->err, p->id, &p->report, name, s->c->journal);
        return EP_FAIL;
    }
    peer_outcome_of_report(&p->report, e);
    return EP_DONE;
}

/* run_episode until the rig homes: a homing timeout or failure (the gain never ran) is the
 * rig's fault — journaled (Q record, reason homing-timeout / homing-failed; a confirmation
 * episode, which has no intent, none) and run again with a new sequence once the rig is back, up
 * to [rig] homing_retries consecutive times, then the session stops. Never told to the tuner.
 * EP_* result. */
static int run_homed(sess *s, uint32_t eval, const double *z, const double *K, journal_eval *e) {
    rig_peer *p = &s->rig;
    for (;;) {
        int r = run_episode(s, eval, z, K, e);
        if (r != EP_HOMING) {
            if (r == EP_DONE) s->homing_failures = 0;
            return r;
        }
        char reason[JOURNAL_REASON_MAX], what[64];
        peer_reason_word(reason, sizeof reason, p->report.abort_reason);
        episode_name(s, eval, what, sizeof what);
        if (++s->homing_failures > s->c->homing_retries) {
            peer_homing_stop_error(s->err, sizeof s->err, p->id, &p->report, s->homing_failures,
                                   what, s->c->journal);
            return EP_FAIL;
        }
        char je[JOURNAL_ERR_MAX];
        if (eval && !s->confirm_ep && journal_append_requeue(&s->j, eval, 0, reason, je, sizeof je)) {
            fail(s, "%s", je);
            return EP_FAIL;
        }
        fprintf(s->out, "rig %u: homing failed for seq %" PRId64 " (%s, x =", s->c->rig_id, p->seq,
                fwi_reason_str(p->report.abort_reason));
        for (int i = 0; i < s->c->nx && i < FWI_MAX_NX; ++i) fprintf(s->out, " %.4g", p->report.x_final[i]);
        fprintf(s->out, "): %s never ran; run again with a new sequence once the rig is back (%d "
                "of %d)\n", what, s->homing_failures, s->c->homing_retries);
        fflush(s->out);
        if ((r = ep_of(s, peer_wait_idle(p))) != EP_DONE) return r;
    }
}

/* ---- the session ----------------------------------------------------------------------------- */

static daemon_result failed(sess *s) {
    peer_go_safe(&s->rig);
    return DAEMON_FAILED;
}

/* One evaluation: ask, run it on the rig if the verdict lets it, journal, tell.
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
        int ep = run_homed(s, eval, e.z, e.K, &e);
        if (ep == EP_CRASH) return DAEMON_STOPPED;
        if (ep == EP_STOP) { peer_go_safe(&s->rig); return DAEMON_STOPPED; }
        if (ep == EP_FAIL) { report_status(s, ST_FAILED); return failed(s); }
    }
    int r = eval_finish(s, q, &e);
    if (r > 0) return DAEMON_STOPPED;
    if (r < 0) return failed(s);
    report_status(s, ST_OPT);
    return NEXT_EVALUATION;
}

/* No [task] lqr_cost and a [sysid] gain (the rig's balance gain): that gain runs once on the
 * rig before the first evaluation, its cost the reference of eta (the N record; a resume that
 * has it never runs it again). Never told to the tuner. A gain file that does not exist (a
 * config identifying from a given log needs none) is said and skipped: eta is then relative to
 * the initial policy, as the summary says. NEXT_EVALUATION, or how it ends. */
static int measure_nominal(sess *s) {
    const config *c = s->c;
    if (!isnan(c->lqr_cost) || !c->excite_has_gain || s->j.nominal.present) return NEXT_EVALUATION;
    if (access(c->excite_gain_file, F_OK) != 0) {
        if (!s->o->quiet)
            fprintf(s->out, "nominal: [sysid] gain %s does not exist: not measured on the rig; eta "
                    "is relative to the initial policy's cost\n", c->excite_gain_file);
        return NEXT_EVALUATION;
    }
    double K[GT_MAX_NX * GT_MAX_NU];
    char ce[CONFIG_ERR_MAX];
    if (config_excite_read_gain(c, K, ce, sizeof ce)) {
        fail(s, "%s (the nominal gain eta is measured against: set [task] lqr_cost, or [sysid] "
             "gain = none to compare with the initial policy)", ce);
        return failed(s);
    }
    static journal_eval e;
    memset(&e, 0, sizeof e);
    e.nx = c->nx;
    e.nu = c->nu;
    e.J = NAN;
    e.steps = -1;
    int ep = run_homed(s, 0, NULL, K, &e);
    if (ep == EP_CRASH) return DAEMON_STOPPED;
    if (ep == EP_STOP) { peer_go_safe(&s->rig); return DAEMON_STOPPED; }
    if (ep == EP_FAIL) { report_status(s, ST_FAILED); return failed(s); }
    journal_nominal n;
    memset(&n, 0, sizeof n);
    n.seq = e.seq;
    n.status = e.status;
    snprintf(n.reason, sizeof n.reason, "%s", e.reason);
    n.J = e.J;
    n.steps = e.steps;
    memcpy(n.x_final, e.x_final, sizeof n.x_final);
    memcpy(n.K, K, sizeof(double) * (size_t)(c->nx * c->nu));
    char je[JOURNAL_ERR_MAX];
    if (journal_append_nominal(&s->j, &n, je, sizeof je)) {
        fail(s, "%s", je);
        return failed(s);
    }
    if (!s->o->quiet) {
        fprintf(s->out, "nominal: the [sysid] gain ran on the rig (seq=%" PRIu32 "): %s J=%.6g "
                "reason=%s; eta is relative to %s\n", n.seq, journal_status_name(n.status), n.J,
                n.reason, n.status == JOURNAL_OK ? "its cost" : "the initial policy's cost instead");
        fflush(s->out);
    }
    return NEXT_EVALUATION;
}

/* After the evaluations: every candidate's confirmation episodes (daemon_confirm.c) not yet
 * journaled, round robin, each a fresh episode with a new sequence through the same rig peer
 * (re-sends, refusals, homing retries as for an evaluation), journaled as its V record; never
 * told to the tuner. NEXT_EVALUATION, or how the session ends. */
static int confirm_phase(sess *s) {
    static confirm_plan p;
    for (;;) {
        confirm_plan_of(s, &p);
        int k = confirm_next(&p, NULL);
        if (k < 0) return NEXT_EVALUATION;
        if (stop_requested(s)) { peer_go_safe(&s->rig); return DAEMON_STOPPED; }
        int r;
        if (!s->rig.lk && (r = session_connect(s)) != NEXT_EVALUATION) return r;
        static journal_eval e;
        memset(&e, 0, sizeof e);
        e.nx = s->c->nx;
        e.nu = s->c->nu;
        e.J = NAN;
        e.steps = -1;
        const uint32_t eval = p.c[k].eval;
        s->confirm_ep = s->j.n_confirm + 1;
        int ep = run_homed(s, eval, NULL, p.c[k].K, &e);
        if (ep == EP_CRASH) return DAEMON_STOPPED;
        if (ep == EP_STOP) { peer_go_safe(&s->rig); return DAEMON_STOPPED; }
        if (ep == EP_FAIL) { s->confirm_ep = 0; report_status(s, ST_FAILED); return failed(s); }
        r = confirm_finish(s, eval, &e);
        s->confirm_ep = 0;
        if (r > 0) return DAEMON_STOPPED;
        if (r < 0) return failed(s);
        report_status(s, ST_OPT);
    }
}

/* After replay: the evaluations the journal says were run again because the rig's homing
 * failed (its Q records), on stdout. */
static void resume_note_homing(const sess *s) {
    for (int i = 0; i < s->j.n_rig_events && !s->o->quiet; ++i) {
        const journal_rig_event *ev = &s->j.rig_events[i];
        if (ev->kind == JOURNAL_REQUEUE)
            fprintf(s->out, "journal: evaluation %u (seq %u) was run again: %s, after %d "
                    "evaluations\n", ev->eval, ev->seq, ev->reason, ev->after_evals);
    }
}

static daemon_result session(sess *s) {
    const config *c = s->c;
    s->fingerprint = config_fingerprint(c, NULL, 0);
    report_status(s, ST_SYSID);
    int r = excite_before_sysid(s);
    if (r != SESS_GO_ON) return (daemon_result)r;
    if (identify(s)) return s->rig.lk ? failed(s) : DAEMON_FAILED;
    report_status(s, ST_DOMAIN);
    if (setup_tuner(s)) return s->rig.lk ? failed(s) : DAEMON_FAILED;
    if (c->n_rigs > 1) {
        /* the experiments ran on the first rig; the rigs' session opens the link again */
        if (s->rig.lk) {
            peer_go_safe(&s->rig);
            peer_close(&s->rig);
        }
        return multi_session(s);
    }
    if (resume_check_scale(s) || resume_journal(s) || excite_journal(s) || resume_note_scale(s))
        return s->rig.lk ? failed(s) : DAEMON_FAILED;
    resume_note_homing(s);
    static confirm_plan p;
    confirm_plan_of(s, &p);
    if (s->j.n_evals >= c->evaluations && confirm_next(&p, NULL) < 0) {
        daemon_result res = report_finish(s);
        if (s->rig.lk) peer_go_safe(&s->rig);
        return res;
    }
    if (s->j.n_confirm && !s->o->quiet)
        fprintf(s->out, "journal: %d confirmation episodes journaled; the rest are run\n",
                s->j.n_confirm);
    if (!s->rig.lk && (r = session_connect(s)) != NEXT_EVALUATION) return (daemon_result)r;
    if (s->j.n_evals < c->evaluations) {
        if ((r = measure_nominal(s)) != NEXT_EVALUATION) return (daemon_result)r;
        report_status(s, ST_OPT);
    }
    while (s->j.n_evals < c->evaluations) {
        if (stop_requested(s)) { peer_go_safe(&s->rig); return DAEMON_STOPPED; }
        if ((r = evaluate(s, (uint32_t)s->j.n_evals + 1)) != NEXT_EVALUATION) return (daemon_result)r;
    }
    if ((r = confirm_phase(s)) != NEXT_EVALUATION) return (daemon_result)r;
    daemon_result res = report_finish(s);
    peer_go_safe(&s->rig);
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
    if (peer_init(&s.rig, s.c, s.c->rig_id, s.c->key, s.c->key_len, s.c->key_file, s.diag,
                  o->stop, err, errcap))
        return DAEMON_FAILED;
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
    if (s.rig.lk) daemon_wire_summary(&s.rig.w, s.diag); /* the one rig's counters */
    journal_close(&s.j);
    peer_close(&s.rig);
    gt_tuner_destroy(s.tu);
    gt_calib_destroy(s.cal);
    link_close(s.status_lk);
    return r;
}
