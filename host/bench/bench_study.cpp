// `gaintune bench disk|cartpole|furuta|quadcopter`: the paper's studies through gt_tuner (the
// pipeline gaintuned runs).
//
// One run r of one method m (independent, seeded):
//   1. task = sim_task_get(plant); plant with the sim's nominal process noise;
//      K_LQR = the nominal LQR on the true linearisation; J_LQR = its cost on the evaluation
//      noise seed e_r;
//   2. a fresh system-ID experiment (sim_record, seed x_r) written as an LCM log and read back
//      as gaintuned reads its log (bench_run_experiment; the same log for every method of run r,
//      so methods are compared on the same data), system ID (gt_sysid, MNIW), posterior. Disk
//      and Furuta: the rig's excitation experiment through the simulated Qube (sensors and
//      estimator of the rig; white dither around the task's nominal LQR — the gain a rig ships
//      with — 5.7 s in all for the Furuta, sim_record.h); cart-pole and quadcopter: their
//      random-input experiments;
//   3. tuner (seed t_r) for method m: domain selection (the posterior calibrated on the same
//      log, gt_calib.h), the MAP LQR first, then BO;
//      "NAME-paper" runs NAME with the paper's domain rule (gt_tuner_settings_paper);
//   4. each evaluation the tuner lets through is one episode with its own noise seed (r, i);
//      rejected ones cost the penalty and use no episode;
//   5. value at iteration i (1-based: evaluations so far, MAP LQR included) =
//      η_i = (J_e(K*_i) − J_LQR)/J_LQR, K*_i = the best completed episode's K so far (by its
//      tuning cost), J_e its cost re-run on the evaluation seed e_r (common random numbers with
//      J_LQR, and no winner's-curse from picking the luckiest noisy episode). Best-so-far, as in
//      the paper's plots. An aborting re-run costs max(J + (H − s)·x_sᵀQx_s, 2·J_LQR); with no
//      completed episode yet η uses the penalty. The tuner's penalty_floor is 2·J_LQR: when the
//      MAP LQR aborts, the penalty derived from it never undercuts the nominal design.
//      --eval-episodes N: J_e and J_LQR are the means over N evaluation seeds (e_r and N − 1
//      more, common to both); the tuner's reference (its penalty floor, the cost budget, the
//      hard-episode count) stays J_LQR on e_r. --evaluated and --confirmed measure, in the same
//      way, the best gain evaluated so far and the best gaintuned's confirmation would pick.
// Diagnostics: --verbose prints each run's MAP model, K_MAP against the nominal K and how K_MAP
// does on the task; --no-quantize records the system-ID log without the Qube encoders (a
// diagnostic only: the studies keep the rig's sensors); --experiment random|rig, --amplitude,
// --signal and --hold choose the experiment; --face-value identifies the log as logged (no
// velocities rebuilt: the old path); --identify measures the identification alone
// (bench_experiment.h). Disk and Furuta pre-check the loop the rig runs (precheck_filter_hz =
// the rig's 20 Hz velocity filter; --set precheck_filter_hz=0 for the plain ρ(A − BK)).
// --eta-star E (< 0: the attainable η of `gaintune bench optimum PLANT`) adds the table of
// the fraction of the attainable improvement reached, η_t / E, at 10, 20 and 30 evaluations.
// Plants: the paper's four and the real-Qube variants disk-real, furuta-real (dead zone and
// Coulomb friction, sim_plant.h) and disk-real-spi, furuta-real-spi (and the one-tick delay),
// each with its plant's task, experiment and defaults.
// Rows `method,run,iter,value`. --stats FILE adds one row per (method, run): rollouts,
// rejections, aborts, DDA events, dimension, wall time, the posterior scale c, growth events,
// and how many pre-check rejections would have completed (each rejected gain's episode is run
// on the same noise seed for this count only; the tuner is told the penalty), the simulated
// wall-clock at 20, 40 and all evaluations, and `hard` (last column): the run's hard episodes —
// evaluations that ran and were aborted (state limit, diverging simulation), stopped by the cost
// budget, or completed above 3·J_LQR. Rejected
// evaluations (pre-check, infeasible, invalid) never ran: they are no episode and never hard.
// --evals FILE adds one row per evaluation, in completion order: method,run,iter,status,J,J_lqr,
// p_unstable,steps with status ok|aborted|budget|rejected; J is the episode's cost on its noise
// seed (for an aborted or budget-stopped one the partial cost up to the stop; NaN when rejected
// or when the simulation diverged), J_lqr the run's J_LQR, p_unstable the pre-check's
// P[unstable] of the gain (NaN when the method computes none), steps the running ticks the
// episode took (nan when rejected). --set cost_budget=F (the tuner setting, 0 = off) gives
// every episode after the initial policy the rig's cost budget F·J_LQR (sim_task.cost_budget:
// the firmware's rule, stopped with status budget and told censored, gt_tuner_tell_censored). Tasks (method × run) run in forked
// processes (-j, default one per online core); every task's result depends only on its seeds.
// --batch Q runs every method a second time (label "m/qQ") with Q simulated rigs in parallel
// (study_batch.h: evaluations told in completion order, the same seeds, episode i's noise seed
// by its ask index) and adds a table: median η at 20 and 40 evaluations of both, and the
// simulated wall-clock (an episode lasts its ticks × dt plus --episode-overhead seconds;
// rejected proposals take none) to 20 evaluations and to the last, batched over sequential.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_sysid.h"
#include "io/rig_log.h"
#include "sim_plant.h"
#include "sim_record.h"
#include "fwi_proto.h"
#include "sim_task.h"
#include "gaintune/gt_calib.h"
#include "bench_settings.h"
#include "bench_study.h"
#include "study_batch.h"
#include "study_pipeline.h"
#include "gaintune/gt_tuner.h"
#include "bench_experiment.h"
#include "daemon/config.h"

namespace {
using namespace study;

uint64_t mix(uint64_t seed, uint64_t a, uint64_t b) { return bench_mix(seed, a, b); }

// The paper plant a study's plant is built on ("furuta-real" → "furuta").
std::string base_of(const std::string &plant) {
    const char *b = sim_plant_base_name(plant.c_str());
    return b ? b : plant;
}

const char *default_methods(const std::string &plant) {
    if (plant == "disk") return "vanilla,k-indep";
    if (plant == "cartpole") return "k-indep,k-pca,k-pca-dda,qr,ab";
    if (plant == "furuta") return "k-pca-dda,qr,ab,k-indep";
    return "k-indep,k-pca,k-indep-dda,k-pca-dda,rembo10,rembo20";
}

double rollout_cost(const sim_task &task, sim_plant *p, const double *K, uint64_t seed, bool *aborted) {
    sim_episode_result res;
    if (sim_task_rollout(&task, p, K, seed, &res) != GT_OK) {
        *aborted = true;
        return NAN;
    }
    *aborted = res.steps < task.horizon;
    return res.cost;
}

// One (method, run): the plant, its nominal cost, and what the observer keeps between calls.
struct Run {
    const Opts *o;
    int run;
    uint64_t S, eval_seed;
    sim_task task;
    sim_plant *p = nullptr;
    double J_lqr = NAN, J_best_eval = NAN;  // J_lqr on e_r: the tuner's reference (penalty floor, budget, hard)
    double J_lqr_eval = NAN;                 // J_LQR over the evaluation seeds: η's reference
    double J_evaluated = INFINITY;           // --evaluated: the lowest mean cost of a gain evaluated
    // --confirmed: each completed evaluation's gain, its episode's J, its confirmation mean
    // (NaN: not confirmed yet; inf: a confirmation episode did not complete) and its η measured
    // as the best-so-far is (NaN: not yet); the nominal LQR's confirmation mean.
    struct Done { std::vector<double> K; int index; double J, conf, eta; };
    std::vector<Done> done;
    double nominal_conf = NAN;
    int best_seen = -1, would_complete = 0;
    double Kbest[SIM_MAX_NX * SIM_MAX_NU], Knom[SIM_MAX_NX * SIM_MAX_NU];
    double *val, *stat, *evals;            // evals: EVAL_FIELDS per completion
    std::vector<unsigned char> diverged;   // by ask index: the episode's simulation failed
    int told = 0;          // evaluations told so far
    double clock = 0;      // simulated seconds at the last tell
    double budget = 0;     // cost_budget on: the rig's cost budget, cost_budget · J_LQR; 0 = off
};

// Evaluation i's episode on the plant with its own noise seed (r, i).
int sim_episode(void *user, const gt_tuner_query *q, study_outcome *out) {
    Run *r = static_cast<Run *>(user);
    sim_episode_result res;
    // Every episode after the initial policy (the tuner's reference) carries the budget.
    r->task.cost_budget = q->index > 0 ? r->budget : 0;
    const gt_status st = sim_task_rollout_traced(&r->task, r->p, q->K, mix(r->S, (uint64_t)r->run, 100 + (uint64_t)q->index),
                                                 nullptr, &res, nullptr);
    r->task.cost_budget = 0;
    if (st != GT_OK) {
        out->J = 1, out->steps = 0;  // a diverging simulation is an aborted episode
        if ((size_t)q->index < r->diverged.size()) r->diverged[(size_t)q->index] = 1;
    } else {
        out->J = res.cost, out->steps = res.steps;
        std::memcpy(out->x_final, res.x_final, sizeof(double) * (size_t)r->task.nx);
        if (res.abort_reason == FWI_REASON_COST_BUDGET) out->budget = r->budget;
    }
    out->has_x_final = 1;
    if (out->steps == r->task.horizon && !(out->J > 0)) out->J = 1e-300;
    return 0;
}

// Simulated seconds of q's episode on a rig: its ticks at the control period plus the overhead.
double episode_seconds(void *user, const gt_tuner_query *, const study_outcome *out) {
    Run *r = static_cast<Run *>(user);
    return out->steps * r->task.dt + r->o->overhead;
}

// The task's episode as the pre-check predicts it (gt_tuner_set_episode).
void episode_of_task(const sim_task &t, gt_tuner_episode *e) {
    gt_tuner_episode_default(e);
    e->horizon = t.horizon;
    for (int i = 0; i < t.nx; ++i) e->x0[i] = t.x0[i], e->x_min[i] = t.x_min[i], e->x_max[i] = t.x_max[i];
    for (int i = 0; i < t.nu; ++i) e->u_min[i] = t.u_min[i], e->u_max[i] = t.u_max[i];
}

// Evaluation seed j of run r: e_r itself for j = 0, then its own stream.
uint64_t eval_seed_of(const Run &r, long j) { return j == 0 ? r.eval_seed : mix(r.S, (uint64_t)r.run, (1u << 19) + (uint64_t)j); }

// J_e of the best K so far: its mean cost over the evaluation seeds (e_r alone by default; an
// abort completed at its abort state, as the tuner's penalty rule does, and at least 2·J_LQR);
// NaN when a re-run fails.
double rerun_best(const Run &r, const double *K) {
    const sim_task &task = r.task;
    double sum = 0;
    for (long j = 0; j < r.o->eval_episodes; ++j) {
        sim_episode_result res;
        if (sim_task_rollout(&task, r.p, K, eval_seed_of(r, j), &res) != GT_OK || res.steps < 1) return NAN;
        if (res.steps >= task.horizon) {
            sum += res.cost;
            continue;
        }
        double l = 0;
        for (int a = 0; a < task.nx; ++a)
            for (int b = 0; b < task.nx; ++b) l += res.x_final[a] * task.Q[a * task.nx + b] * res.x_final[b];
        sum += std::fmax(res.cost + (double)(task.horizon - res.steps) * l, 2 * r.J_lqr);
    }
    return sum / (double)r.o->eval_episodes;
}

// gaintuned's confirmation of one gain: the mean cost of confirm_episodes fresh episodes (its
// own seeds by ask index, index −1 the nominal LQR; the cost budget as the rig would carry it,
// none for the nominal and the initial policy); inf once one does not complete, as gaintuned
// drops such a candidate.
double confirm_mean(Run &r, const double *K, int index) {
    double sum = 0;
    const uint64_t base = index < 0 ? (1u << 21) : (1u << 20) + 16 * (uint64_t)index;
    for (long j = 0; j < r.o->confirm_episodes; ++j) {
        sim_episode_result res;
        r.task.cost_budget = index > 0 ? r.budget : 0;
        const gt_status st = sim_task_rollout(&r.task, r.p, K, mix(r.S, (uint64_t)r.run, base + (uint64_t)j), &res);
        r.task.cost_budget = 0;
        if (st != GT_OK || res.steps < r.task.horizon) return INFINITY;
        sum += res.cost;
    }
    return sum / (double)r.o->confirm_episodes;
}

// η of the best gaintuned would report now: the nominal LQR and the confirm_top cheapest
// distinct completed gains (by their one episode, ties: the earliest), the lowest confirmed
// mean chosen (the nominal's when none beats it: η = 0), measured as the best-so-far is.
double confirmed_eta(Run &r) {
    if (std::isnan(r.nominal_conf)) r.nominal_conf = confirm_mean(r, r.Knom, -1);
    double best = r.nominal_conf;
    Run::Done *pick = nullptr;
    std::vector<size_t> taken;
    for (long t = 0; t < r.o->confirm_top; ++t) {
        size_t b = r.done.size();
        for (size_t i = 0; i < r.done.size(); ++i) {
            if (std::find(taken.begin(), taken.end(), i) != taken.end()) continue;
            bool same = false;  // a gain already taken (the nominal's, or a repeat) is not a new candidate
            for (size_t k : taken) same |= r.done[k].K == r.done[i].K;
            same |= std::equal(r.done[i].K.begin(), r.done[i].K.end(), r.Knom);
            if (!same && (b == r.done.size() || r.done[i].J < r.done[b].J)) b = i;
        }
        if (b == r.done.size()) break;
        taken.push_back(b);
        Run::Done &c = r.done[b];
        if (std::isnan(c.conf)) c.conf = confirm_mean(r, c.K.data(), c.index);
        if (c.conf < best) best = c.conf, pick = &c;
    }
    if (!pick) return std::isfinite(best) ? 0.0 : NAN;  // the nominal stays the best
    if (std::isnan(pick->eta)) pick->eta = (rerun_best(r, pick->K.data()) - r.J_lqr_eval) / r.J_lqr_eval;
    return pick->eta;
}

// --verbose: the posterior scale c and where the nominal K lies in the PCA box: the RMS and the
// largest |z_i| of (K_nom − K_MAP) in units of c·σ_i (about 1 and 2–3 when c is right).
void print_domain(const Run &r, const gt_tuner *tu, const gt_tuner_info &inf) {
    std::fprintf(stderr, "run %d posterior scale %.3g (%s; fold %.3g, unclamped %.3g, coverage %.3f -> %.3f, horizon %d of %d, %d folds, %d predictions%s)\n",
                 r.run, inf.posterior_scale, inf.calibrated ? "calibrated" : "set or not calibrated", inf.calib.fold_factor,
                 inf.calib.factor_unclamped,
                 inf.calib.coverage_raw, inf.calib.coverage, inf.calib.worst_horizon, inf.calib.horizon,
                 inf.calib.folds, inf.calib.predictions, inf.calib.capped ? ", capped" : "");
    if (std::isfinite(inf.risk_initial))
        std::fprintf(stderr, "run %d face-centre risk %.2f, box cut to %.3g\n", r.run, inf.risk_initial, inf.box_cut);
    const gt_kdomain *kd = gt_tuner_kdomain(tu);
    if (!kd) return;
    const gt_kdomain_box *bx = &kd->pca;
    double zn[GT_KDOMAIN_MAX_D], zm[GT_KDOMAIN_MAX_D], Km[GT_KDOMAIN_MAX_D], ss = 0, mx = 0;
    gt_tuner_k_map(tu, Km);
    gt_kdomain_box_project(bx, r.Knom, zn);
    gt_kdomain_box_project(bx, Km, zm);
    for (int k = 0; k < bx->d; ++k) {
        const double z = (zn[k] - zm[k]) / (inf.posterior_scale * std::sqrt(kd->eigval[k]));
        ss += z * z;
        mx = std::fmax(mx, std::fabs(z));
    }
    std::fprintf(stderr, "run %d K_nom - K_MAP in calibrated posterior std (PCA axes): RMS %.3g, max %.3g over %d axes\n",
                 r.run, bx->d ? std::sqrt(ss / bx->d) : 0.0, mx, bx->d);
}

// After each tell: the value η_i of the best-so-far policy, and at the end the run's stats.
int observe(void *user, const gt_tuner *tu, const gt_tuner_query *q, const study_outcome *out, double) {
    Run *r = static_cast<Run *>(user);
    const int k = r->told++;  // completion number (the ask index differs on several rigs)
    double Jb;
    int bi;
    if (gt_tuner_best(tu, r->Kbest, &Jb, &bi) == GT_OK && bi != r->best_seen) {
        r->J_best_eval = rerun_best(*r, r->Kbest);
        r->best_seen = bi;
    }
    if (q->verdict == GT_TUNER_REJECT_PRECHECK) {
        // Diagnostic only (not told): would the rejected gain's episode have completed?
        sim_episode_result res;
        if (sim_task_rollout(&r->task, r->p, q->K, mix(r->S, (uint64_t)r->run, 100 + (uint64_t)q->index), &res) == GT_OK &&
            res.steps == r->task.horizon)
            ++r->would_complete;
    }
    gt_tuner_info inf;
    gt_tuner_get_info(tu, &inf);
    if (r->o->verbose && q->index == 0) print_domain(*r, tu, inf);
    if (r->o->verbose)
        std::fprintf(stderr, "run %d it %d %s J=%g steps=%d p_unstable=%.2f p_hard=%.2f log10vol=%.2f dda=%d shrink=%d\n", r->run, q->index + 1,
                     gt_tuner_verdict_name(q->verdict), out->J, out->steps, q->unstable_fraction, q->hard_fraction, inf.log10_volume, inf.dda_events,
                     inf.shrink_events);
    double *e = r->evals + (size_t)k * EVAL_FIELDS;
    const bool ran = q->verdict == GT_TUNER_RUN;
    e[0] = !ran ? EVAL_REJECTED : out->budget > 0 ? EVAL_BUDGET : out->steps < r->task.horizon ? EVAL_ABORTED : EVAL_OK;
    e[1] = ran && !((size_t)q->index < r->diverged.size() && r->diverged[(size_t)q->index]) ? out->J : NAN;
    e[2] = q->unstable_fraction;
    e[3] = q->hard_fraction;
    e[4] = ran ? out->steps : NAN;
    if (eval_is_hard((int)e[0], e[1], r->J_lqr)) r->stat[STAT_HARD] += 1;
    if (r->o->evaluated) {
        // Every gain that completed its episode, measured as the best-so-far is: the best of them.
        if (e[0] == EVAL_OK && std::isfinite(e[1])) {
            const double Jm = rerun_best(*r, q->K);
            if (Jm < r->J_evaluated) r->J_evaluated = Jm;
        }
        const double Je = std::isfinite(r->J_evaluated) ? r->J_evaluated : inf.penalty;
        e[EVAL_EVALUATED] = (Je - r->J_lqr_eval) / r->J_lqr_eval;
    }
    if (r->o->confirmed) {
        if (e[0] == EVAL_OK && std::isfinite(e[1]))
            r->done.push_back({std::vector<double>(q->K, q->K + r->task.nx * r->task.nu), q->index, e[1], NAN, NAN});
        e[EVAL_CONFIRMED] = confirmed_eta(*r);
    }
    double Jv = r->best_seen >= 0 && std::isfinite(r->J_best_eval) ? r->J_best_eval : inf.penalty;
    r->val[k] = (Jv - r->J_lqr_eval) / r->J_lqr_eval;
    if (k + 1 == 20) r->stat[STAT_WALL20] = r->clock;
    if (k + 1 == 40) r->stat[STAT_WALL40] = r->clock;
    if (k == r->o->iters - 1) {
        double *stat = r->stat;
        stat[STAT_WALL_LAST] = r->clock;
        stat[0] = inf.rollouts;
        stat[1] = inf.aborted;
        stat[2] = inf.rejected_precheck;
        stat[3] = inf.rejected_infeasible;
        stat[4] = inf.rejected_invalid;
        stat[5] = inf.dda_events;
        stat[6] = inf.d;
        stat[7] = inf.evaluations;
        stat[9] = inf.kd_accepted;
        stat[10] = inf.posterior_scale;
        stat[11] = inf.grow_events;
        stat[12] = r->would_complete;
        stat[STAT_SHRINK] = inf.shrink_events;
    }
    return 0;
}

// --verbose: the run's MAP model, K_MAP against the nominal K and how K_MAP does on the task.
void print_model(const Run &r, const gt_sysid_post &post, const double *Knom) {
    const sim_task &task = r.task;
    double A[144], B[48];
    gt_sysid_map(&post, A, B);
    std::fprintf(stderr, "run %d T=%ld\nA_MAP:", r.run, post.transitions);
    for (int i = 0; i < task.nx * task.nx; ++i) std::fprintf(stderr, " %.4g", A[i]);
    std::fprintf(stderr, "\nB_MAP:");
    for (int i = 0; i < task.nx * task.nu; ++i) std::fprintf(stderr, " %.4g", B[i]);
    std::fprintf(stderr, "\nstd:");
    for (int i = 0; i < task.nx * (task.nx + task.nu); ++i) std::fprintf(stderr, " %.2g", post.std[i]);
    std::fprintf(stderr, "\n");
    double At[144], Bt[48], Km[48];
    if (sim_task_linearize(&task, r.p, At, Bt) == GT_OK && gt_dlqr(task.nx, task.nu, A, B, task.Q, task.R, Km, nullptr, nullptr) == GT_OK) {
        sim_episode_result rr;
        if (sim_task_rollout(&task, r.p, Km, r.eval_seed, &rr) == GT_OK)
            std::fprintf(stderr, "K_MAP rho_true=%.4f steps=%d cost=%g abort=%d  J_lqr=%g\n", gt_closed_loop_radius(task.nx, task.nu, At, Bt, Km), rr.steps, rr.cost, rr.abort_reason, r.J_lqr);
        std::fprintf(stderr, "K_MAP:");
        for (int i = 0; i < task.nx * task.nu; ++i) std::fprintf(stderr, " %.4g", Km[i]);
        std::fprintf(stderr, "\nK_nom:");
        for (int i = 0; i < task.nx * task.nu; ++i) std::fprintf(stderr, " %.4g", Knom[i]);
        std::fprintf(stderr, "\n");
    }
}

// The plant, the nominal LQR's cost J_LQR, the experiment and the posterior of run r.
int prepare_run(Run &r, const char *pl, gt_sysid &id, gt_sysid_post *post, gt_calib *cal, double *Knom, std::string *err) {
    char detail[256] = "";
    gt_status st;
    bool ab;
    if ((st = sim_task_get(pl, &r.task)) != GT_OK) { *err = "unknown plant"; return 1; }
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    ps.seed = mix(r.S, (uint64_t)r.run, 3);
    if ((st = sim_task_make_plant(&r.task, &ps, &r.p)) != GT_OK) { *err = "plant create failed"; return 1; }
    if ((st = sim_task_nominal_lqr(&r.task, r.p, Knom, detail)) != GT_OK) { *err = std::string("nominal LQR: ") + detail; return 1; }
    r.J_lqr = rollout_cost(r.task, r.p, Knom, r.eval_seed, &ab);
    if (ab || !(r.J_lqr > 0)) { *err = "the nominal LQR does not complete the task"; return 1; }
    double sum = r.J_lqr;
    for (long j = 1; j < r.o->eval_episodes; ++j) {
        const double J = rollout_cost(r.task, r.p, Knom, eval_seed_of(r, j), &ab);
        if (ab || !(J > 0)) { *err = "the nominal LQR does not complete the task on an evaluation seed"; return 1; }
        sum += J;
    }
    r.J_lqr_eval = sum / (double)r.o->eval_episodes;
    if ((st = gt_sysid_init(&id, r.task.nx, r.task.nu, nullptr)) != GT_OK) { *err = "sysid init"; return 1; }
    int calibratable = 0;
    if (bench_run_experiment(r.task, mix(r.S, (uint64_t)r.run, 2), r.o->x, &id, cal, &calibratable, nullptr, err)) return 1;
    if (!calibratable) gt_calib_reset(cal);  // no calibration data: the tuner uses c = 1
    if ((st = gt_sysid_posterior(&id, post)) != GT_OK) { *err = std::string("sysid: ") + post->message; return 1; }
    return 0;
}

// One (method, run): writes iters values, NSTAT stats and iters × EVAL_FIELDS evaluations. Returns 0 or 1 (message on stderr).
int run_task(const Opts &o, const Method &m, int run, double *val, double *stat) {
    auto t0 = std::chrono::steady_clock::now();
    Run r;
    r.o = &o;
    r.run = run;
    r.S = (uint64_t)o.seed;
    r.eval_seed = mix(r.S, (uint64_t)run, 1u << 19);
    r.val = val;
    r.stat = stat;
    r.evals = stat + NSTAT;
    r.diverged.assign((size_t)o.iters, 0);
    stat[STAT_WALL20] = stat[STAT_WALL40] = stat[STAT_WALL_LAST] = NAN;  // NaN unless reached
    stat[STAT_HARD] = 0;
    std::fill(r.evals, r.evals + (size_t)o.iters * EVAL_FIELDS, NAN);  // NaN: never told
    std::string err;
    gt_sysid id;
    gt_sysid_post post;
    double *Knom = r.Knom;
    gt_status cst;
    gt_calib *cal = nullptr;
    int rc = 0;
    if (sim_task_get(o.plant.c_str(), &r.task) == GT_OK &&
        !(cal = gt_calib_create(r.task.nx, r.task.nu, CALIB_MAX_TRANSITIONS, nullptr, &cst))) {
        err = "calibration store: " + std::string(gt_strerror(cst));
        rc = 1;
    }
    if (rc == 0) rc = prepare_run(r, o.plant.c_str(), id, &post, cal, Knom, &err);
    if (rc == 0) {
        stat[STAT_JLQR] = r.J_lqr;
        gt_tuner_settings ts = m.s;
        ts.seed = mix(r.S, (uint64_t)run, 4);
        // A run whose MAP LQR aborts must not score failures below the nominal design: the
        // penalty derived from that abort is at least 2·J_LQR (a rig sets [tuner] penalty_floor).
        if (ts.penalty_floor <= 0) ts.penalty_floor = 2 * r.J_lqr;
        // cost_budget on: every episode after the initial policy carries cost_budget · J_LQR,
        // the reference η is measured against (gaintuned: its η reference).
        r.budget = ts.cost_budget > 0 ? ts.cost_budget * r.J_lqr : 0;
        if (o.verbose) print_model(r, post, Knom);
        char e2[GT_TUNER_MESSAGE_CAP + 64];
        gt_calib *data = cal && gt_calib_transitions(cal) > 0 ? cal : nullptr;
        gt_tuner_episode ep;
        episode_of_task(r.task, &ep);
        rc = study_tune_async(&ts, &post, data, &ep, r.task.Q, r.task.R, (int)o.iters, r.task.horizon, m.rigs, sim_episode,
                              episode_seconds, observe, &r, &r.clock, e2, sizeof e2) ? 1 : 0;
        if (rc) err = e2;
    }
    if (rc) std::fprintf(stderr, "bench %s: %s run %d: %s\n", o.plant.c_str(), m.label.c_str(), run, err.c_str());
    if (r.p) sim_plant_destroy(r.p);
    gt_calib_destroy(cal);
    stat[8] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rc;
}

const char USAGE[] = "--runs N --iters T --seed S --out FILE.csv [-j J] [--methods a,b] [--set key=value,...] [--stats FILE.csv] [--evals FILE.csv] [--batch Q [--episode-overhead S]] [--eta-star E] [--eval-episodes N] [--evaluated FILE.csv] [--confirmed FILE.csv [--confirm TOP,EPISODES]] [--quiet] [--verbose] [--no-quantize] [--experiment rig|random] [--amplitude A] [--signal white|prbs] [--hold N] [--face-value] [--identify] [--help]";
const char HELP_HARD[] =
    "Hard episodes (--stats column hard, the summary's table): evaluations that ran on the rig and\n"
    "were aborted for any reason (state limit, diverging simulation), stopped by a cost budget, or\n"
    "completed above 3 J_LQR. Rejections (pre-check, infeasible, invalid) never ran: they are no\n"
    "episode and none counts.\n"
    "--evals FILE.csv: method,run,iter,status,J,J_lqr,p_unstable,p_hard,steps per evaluation\n"
    "(completion order); status ok|aborted|budget|rejected; J of an aborted or budget-stopped\n"
    "episode is its partial cost up to the stop (nan when rejected or when the simulation diverged);\n"
    "p_unstable the pre-check's P[unstable], p_hard its P[hard] of the predicted episode (nan when\n"
    "not computed); steps the running ticks (nan when rejected).\n"
    "--set cost_budget=F: every episode after the initial policy stops once its cost passes F J_LQR\n"
    "(status budget, told to the tuner as censored); 0 (default) = no budget.\n"
    "--eval-episodes N: the value eta_t measures the best-so-far gain and the nominal LQR as their\n"
    "mean cost over N evaluation seeds (common to both; default 1, the run's evaluation seed).\n"
    "--evaluated FILE.csv: method,run,iter,value with value the eta of the best gain evaluated by\n"
    "then (every completed episode's gain measured as the best-so-far is; the tuner's choice\n"
    "among its evaluations against the best of them); with --eta-star also its fraction table.\n"
    "--confirmed FILE.csv: the same for the best gaintuned would report after that many\n"
    "evaluations: the nominal LQR and the TOP cheapest distinct completed gains (--confirm\n"
    "TOP,EPISODES, default [tuner] confirm_top,confirm_episodes = 2,3) each run EPISODES fresh\n"
    "episodes, the lowest mean chosen (the nominal: eta 0); episodes beyond the evaluations.\n";

// Command line into o (methods and --set still as text). 0, -1 after --help, or the exit code
// (usage printed).
int parse_args(int argc, char **argv, Opts &o, std::string &methods, std::vector<std::string> &sets) {
    o.plant = argv[0];
    {
        sim_task tk;
        if (sim_task_get(o.plant.c_str(), &tk) != GT_OK) {
            std::fprintf(stderr, "bench: unknown study '%s' (disk, cartpole, furuta, quadcopter, disk-real, furuta-real, disk-real-spi, furuta-real-spi)\n", argv[0]);
            return 2;
        }
    }
    const std::string base = base_of(o.plant);
    methods = default_methods(base);
    o.runs = (base == "disk") ? 10 : 30;
    o.iters = (base == "quadcopter") ? 50 : 30;
    o.jobs = sysconf(_SC_NPROCESSORS_ONLN);
    o.x.kind = (base == "disk" || base == "furuta") ? SIM_RECORD_RIG_EXCITE : SIM_RECORD_RANDOM_INPUT;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!std::strcmp(a, "--runs") && has) { if (!bench_parse_long(argv[++i], 1, 100000, &o.runs)) goto bad; }
        else if (!std::strcmp(a, "--iters") && has) { if (!bench_parse_long(argv[++i], 1, GT_MAX_OBS, &o.iters)) goto bad; }
        else if (!std::strcmp(a, "--seed") && has) { if (!bench_parse_long(argv[++i], 0, 0x7fffffffL, &o.seed)) goto bad; }
        else if (!std::strcmp(a, "--out") && has) o.out = argv[++i];
        else if (!std::strcmp(a, "--stats") && has) o.stats = argv[++i];
        else if (!std::strcmp(a, "--evals") && has) o.evals = argv[++i];
        else if (!std::strcmp(a, "--evaluated") && has) o.evaluated = argv[++i];
        else if (!std::strcmp(a, "--confirmed") && has) o.confirmed = argv[++i];
        else if (!std::strcmp(a, "--confirm") && has) {
            char *end;
            const char *v = argv[++i];
            o.confirm_top = std::strtol(v, &end, 10);
            if (end == v || *end != ',' || o.confirm_top < 1 || o.confirm_top > CONFIG_CONFIRM_TOP_MAX) goto bad;
            v = end + 1;
            o.confirm_episodes = std::strtol(v, &end, 10);
            if (end == v || *end || o.confirm_episodes < 1 || o.confirm_episodes > CONFIG_CONFIRM_EPISODES_MAX) goto bad;
        }
        else if (!std::strcmp(a, "-j") && has) { if (!bench_parse_long(argv[++i], 1, 256, &o.jobs)) goto bad; }
        else if (!std::strcmp(a, "--methods") && has) methods = argv[++i];
        else if (!std::strcmp(a, "--set") && has) sets.push_back(argv[++i]);
        else if (!std::strcmp(a, "--batch") && has) { if (!bench_parse_long(argv[++i], 2, GT_MAX_PENDING, &o.batch)) goto bad; }
        else if (!std::strcmp(a, "--episode-overhead") && has) {
            char *end;
            o.overhead = std::strtod(argv[++i], &end);
            if (*end || end == argv[i] || !(o.overhead >= 0) || !std::isfinite(o.overhead)) goto bad;
        }
        else if (!std::strcmp(a, "--eval-episodes") && has) { if (!bench_parse_long(argv[++i], 1, 1024, &o.eval_episodes)) goto bad; }
        else if (!std::strcmp(a, "--eta-star") && has) {
            char *end;
            o.eta_star = std::strtod(argv[++i], &end);
            if (*end || end == argv[i] || !(o.eta_star < 0) || !std::isfinite(o.eta_star)) goto bad;
        }
        else if (!std::strcmp(a, "--help")) {
            std::printf("usage: gaintune bench %s %s\n%s", argv[0], USAGE, HELP_HARD);
            return -1;
        }
        else if (!std::strcmp(a, "--quiet")) o.quiet = true;
        else if (!std::strcmp(a, "--verbose")) o.verbose = true;
        else if (!std::strcmp(a, "--identify")) o.identify = true;
        else if (int used = bench_experiment_option(a, has ? argv[i + 1] : nullptr, &o.x)) {
            if (used < 0 && has) { ++i; goto bad; }
            if (used < 0) goto incomplete;
            i += used - 1;
        } else {
        incomplete:
            std::fprintf(stderr, "bench %s: unknown or incomplete option '%s' (usage: %s)\n", argv[0], a, USAGE);
            return 2;
        }
        continue;
    bad:
        std::fprintf(stderr, "bench %s: bad value '%s' for %s\n", argv[0], argv[i], a);
        return 2;
    }
    return 0;
}

// The comma-separated tokens of a list ("a,b,,c" → a, b, c).
std::vector<std::string> split_list(const std::string &list) {
    std::vector<std::string> out;
    size_t pos = 0;
    while (pos <= list.size()) {
        size_t c = list.find(',', pos);
        std::string tok = list.substr(pos, c == std::string::npos ? std::string::npos : c - pos);
        pos = c == std::string::npos ? list.size() + 1 : c + 1;
        if (!tok.empty()) out.push_back(tok);
    }
    return out;
}

// Methods: "name" or "label:name" (a label lets the choices study run one method twice), then
// every --set applied to each, then validated. 0, or the exit code (message printed).
int build_methods(Opts &o, const std::string &methods, const std::vector<std::string> &sets, const char *cmd) {
    sim_task task;
    if (sim_task_get(o.plant.c_str(), &task) != GT_OK) return 2;
    for (const std::string &tok : split_list(methods)) {
        Method m;
        gt_tuner_settings_default(&m.s);
        std::string name = tok;
        size_t colon = tok.find(':');
        m.label = tok;
        if (colon != std::string::npos) { m.label = tok.substr(0, colon); name = tok.substr(colon + 1); }
        const std::string paper_sfx = "-paper";  // "NAME-paper": NAME with the paper's domain rule
        if (name.size() > paper_sfx.size() && name.compare(name.size() - paper_sfx.size(), paper_sfx.size(), paper_sfx) == 0) {
            name.resize(name.size() - paper_sfx.size());
            m.paper = true;
        }
        if (gt_tuner_method_parse(name.c_str(), &m.s.method, &m.s.rembo_dim)) {
            std::fprintf(stderr, "bench %s: unknown method '%s'\n", cmd, name.c_str());
            return 2;
        }
        // disk: vanilla BO on a large hand-set box, K_MAP ± [40 V/rad, 2 V·s/rad] (the nominal
        // gain is about [10, 0.4]: the box spans far more than the useful region).
        const std::string base = base_of(o.plant);
        if (base == "disk" && m.s.method == GT_TUNER_VANILLA) m.s.vanilla_half[0] = 40, m.s.vanilla_half[1] = 2;
        // The Qube plants' pre-check judges the loop their rig runs: K on the estimator's states,
        // velocities low-passed at the rig's filter (measured: same η, fewer aborted episodes,
        // docs/RESULTS.md); --set precheck_filter_hz=0 turns it off.
        m.s.precheck_dt = task.dt;
        if (base == "disk" || base == "furuta") m.s.precheck_filter_hz = SIM_DEFAULT_VELOCITY_FILTER_HZ;
        o.methods.push_back(m);
    }
    if (o.methods.empty()) { std::fprintf(stderr, "bench %s: no method\n", cmd); return 2; }
    for (const std::string &set : sets)
        for (const std::string &kv : split_list(set)) {
            std::string err;
            for (Method &m : o.methods)
                if (!bench_apply_set(&m.s, kv, &err)) { std::fprintf(stderr, "bench %s: --set: %s\n", cmd, err.c_str()); return 2; }
        }
    for (Method &m : o.methods)
        if (m.paper) gt_tuner_settings_paper(&m.s);
    if (o.batch) {  // the batched twin of every method, after the sequential ones
        const size_t nm = o.methods.size();
        for (size_t i = 0; i < nm; ++i) {
            Method b = o.methods[i];
            b.rigs = (int)o.batch;
            b.label += "/q" + std::to_string(o.batch);
            o.methods.push_back(b);
        }
    }
    for (const Method &m : o.methods) {
        const char *why;
        if (gt_tuner_settings_validate(&m.s, &why) != GT_OK) {
            std::fprintf(stderr, "bench %s: method %s: %s\n", cmd, m.label.c_str(), why);
            return 2;
        }
    }
    return 0;
}

// Every (method, run) task in `jobs` forked children; each writes [task, ok, values..., stats...]
// records to an unlinked temp file, read back into res/ok. Returns 1 when a child failed to run.
int run_tasks(const Opts &o, long jobs, std::vector<double> &res, std::vector<int> &ok, const char *cmd) {
    const long nm = (long)o.methods.size(), ntask = nm * o.runs, T = o.iters;
    const size_t rowlen = row_len(T);
    std::vector<int> fds;
    std::vector<pid_t> pids;
    for (long c = 0; c < jobs; ++c) {
        char path[] = "/tmp/gaintune-study-XXXXXX";
        int fd = mkstemp(path);
        if (fd < 0) { std::fprintf(stderr, "bench %s: mkstemp: %s\n", cmd, std::strerror(errno)); return -1; }
        unlink(path);
        std::fflush(nullptr);
        pid_t pid = fork();
        if (pid < 0) { std::fprintf(stderr, "bench %s: fork: %s\n", cmd, std::strerror(errno)); return -1; }
        if (pid == 0) {
            std::vector<double> rec(rowlen + 2);
            int bad = 0;
            // Interleave methods so each child gets a mix (similar load per child).
            for (long t = c; t < ntask; t += jobs) {
                long mi = t % nm, run = t / nm;
                rec[0] = (double)(mi * o.runs + run);
                rec[1] = run_task(o, o.methods[(size_t)mi], (int)run, &rec[2], &rec[2 + T]) == 0;
                bad |= rec[1] == 0;
                const char *pb = reinterpret_cast<const char *>(rec.data());
                size_t left = rec.size() * sizeof(double);
                while (left) {
                    ssize_t w = write(fd, pb, left);
                    if (w <= 0) _exit(3);
                    pb += w;
                    left -= (size_t)w;
                }
            }
            _exit(bad ? 1 : 0);
        }
        fds.push_back(fd);
        pids.push_back(pid);
    }
    int failed = 0;
    for (size_t c = 0; c < pids.size(); ++c) {
        int wst;
        waitpid(pids[c], &wst, 0);
        if (!WIFEXITED(wst) || WEXITSTATUS(wst) == 3) failed = 1;
        lseek(fds[c], 0, SEEK_SET);
        std::vector<double> rec(rowlen + 2);
        for (;;) {
            size_t need = rec.size() * sizeof(double), got = 0;
            char *pb = reinterpret_cast<char *>(rec.data());
            while (got < need) {
                ssize_t r = read(fds[c], pb + got, need - got);
                if (r <= 0) break;
                got += (size_t)r;
            }
            if (got < need) break;
            long t = (long)rec[0];
            if (t < 0 || t >= ntask) { failed = 1; break; }
            ok[(size_t)t] = rec[1] != 0;
            std::memcpy(&res[(size_t)t * rowlen], &rec[2], rowlen * sizeof(double));
        }
        close(fds[c]);
    }
    return failed;
}

}  // namespace

extern "C" int gt_bench_study(int argc, char **argv) {
    Opts o;
    std::string methods;
    std::vector<std::string> sets;
    int rc = parse_args(argc, argv, o, methods, sets);
    if (rc < 0) return 0;  // --help
    if (rc == 0 && o.identify) return bench_identify(o.plant.c_str(), o.runs, o.seed, o.x, o.out);
    if (rc == 0) rc = build_methods(o, methods, sets, argv[0]);
    if (rc) return rc;
    const long ntask = (long)o.methods.size() * o.runs;
    std::vector<double> res((size_t)ntask * row_len(o.iters), NAN);
    std::vector<int> ok((size_t)ntask, 0);
    int failed = run_tasks(o, std::max(1L, std::min(o.jobs, ntask)), res, ok, argv[0]);
    if (failed < 0) return 1;
    long nbad = 0;
    for (long t = 0; t < ntask; ++t) nbad += !ok[(size_t)t];
    if (o.out && write_values(o, res, ok, argv[0])) return 1;
    if (o.evaluated && write_evaluated(o, res, ok, argv[0])) return 1;
    if (o.confirmed && write_confirmed(o, res, ok, argv[0])) return 1;
    if (o.stats && write_stats(o, res, ok, argv[0])) return 1;
    if (o.evals && write_evals(o, res, ok, argv[0])) return 1;
    if (!o.quiet) print_summary(o, res, ok);
    if (!o.quiet && o.batch) print_batch_summary(o, res, ok);
    if (!o.quiet && std::isfinite(o.eta_star)) print_fraction_summary(o, res, ok);
    if (nbad) std::fprintf(stderr, "bench %s: %ld of %ld runs failed\n", argv[0], nbad, ntask);
    return (failed || nbad) ? 1 : 0;
}
