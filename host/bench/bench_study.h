// `gaintune bench PLANT`: what the study's runner (bench_study.cpp) and its reports
// (bench_study_report.cpp) share — the options, the methods, and the row layout of a result:
// iters values η_1..η_T (by completion), then NSTAT stats, then EVAL_FIELDS per evaluation.
#ifndef GT_HOST_BENCH_STUDY_H
#define GT_HOST_BENCH_STUDY_H

#include <cmath>
#include <string>
#include <vector>

#include "bench_experiment.h"
#include "gaintune/gt_tuner.h"
#include "io/hard_episode.h"
#include "daemon/config.h"

namespace study {

// rollouts aborted rej_pre rej_inf rej_inv dda d evals seconds kd_accepted posterior_scale
// grow_events precheck_would_complete, then the simulated wall-clock at 20, 40, all evaluations,
// then shrink_events, the hard episodes (eval_is_hard) and J_LQR
constexpr int NSTAT = 19;
constexpr int STAT_WALL20 = 13, STAT_WALL40 = 14, STAT_WALL_LAST = 15, STAT_SHRINK = 16;
constexpr int STAT_HARD = 17, STAT_JLQR = 18;
// Per evaluation (by completion), after the stats: status (EvalStatus), the episode's J (its
// partial cost when aborted or stopped by the budget; NaN when rejected or when the simulation
// diverged), the pre-check's P[unstable] and P[hard] of the gain (NaN when not computed) and the
// running ticks the episode took on the rig (NaN when rejected), and with --evaluated the η of
// the best gain evaluated so far by its mean over the evaluation seeds, with --confirmed the η of
// gaintuned's confirmed best (NaN otherwise). NaN status: never told.
constexpr int EVAL_FIELDS = 7;
constexpr int EVAL_EVALUATED = 5, EVAL_CONFIRMED = 6;
enum EvalStatus { EVAL_OK = 0, EVAL_ABORTED = 1, EVAL_BUDGET = 2, EVAL_REJECTED = 3 };
// A hard episode costs more than GT_TUNER_HARD_COST_FACTOR · J_LQR, or was aborted or stopped by
// a budget (io/hard_episode.h: the definition gaintuned counts by too).

// Doubles in one (method, run) result row of T evaluations.
inline size_t row_len(long T) { return (size_t)T * (1 + EVAL_FIELDS) + NSTAT; }
// "ok", "aborted", "budget", "rejected" ("?" otherwise).
const char *eval_status_name(int status);
// Whether an evaluation is a hard episode: aborted or budget, or ok with J > 3·J_LQR. Rejected
// evaluations never ran and are never hard.
bool eval_is_hard(int status, double J, double J_lqr);
constexpr long CALIB_MAX_TRANSITIONS = 20000;  // the longest experiment (quadcopter) has 5000

struct Method {
    std::string label;
    gt_tuner_settings s;
    bool paper = false;  // "NAME-paper": the paper's domain rule, applied after --set
    int rigs = 1;        // evaluations in flight
};

struct Opts {
    std::string plant;
    long runs = 10, iters = 30, seed = 1, jobs = 0;
    const char *out = nullptr, *stats = nullptr, *evals = nullptr;
    const char *evaluated = nullptr;  // --evaluated FILE: η of the best gain evaluated so far
    const char *confirmed = nullptr;  // --confirmed FILE: η of gaintuned's confirmed best
    long confirm_top = CONFIG_DEFAULT_CONFIRM_TOP;            // --confirm TOP,EPISODES: gaintuned's
    long confirm_episodes = CONFIG_DEFAULT_CONFIRM_EPISODES;  // [tuner] defaults
    std::vector<Method> methods;
    bool quiet = false, verbose = false, identify = false;
    bench_experiment x;     // the system-ID experiment (bench_experiment.h)
    long batch = 0;         // --batch Q: every method also on Q rigs
    double overhead = 0;    // --episode-overhead: seconds per episode beyond its ticks
    double eta_star = NAN;  // --eta-star: the attainable η (< 0); NaN = not known
    long eval_episodes = 1; // --eval-episodes: evaluation seeds η_t averages over (1: e_r alone)
};

// The q-quantile of v (linear interpolation); NaN when empty.
double quantile(std::vector<double> v, double q);
// Rows method,run,iter,value of the completed runs into o.out; 0 or 1 (message printed).
int write_values(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd);
// One row per (method, run) into o.stats; 0 or 1.
int write_stats(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd);
// --evals: one row per told evaluation of the completed runs,
// method,run,iter,status,J,J_lqr,p_unstable,steps; 0 or 1.
int write_evals(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd);
// The median η [25 %, 75 %] table, rollouts / rejections per run, and the hard episodes.
void print_summary(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok);
// --batch: the batched twins against the sequential methods (η at 20 and 40, wall-clock).
void print_batch_summary(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok);
// --evaluated: rows method,run,iter,value, value the η of the best gain evaluated by then (the
// lowest mean cost over the evaluation seeds among the completed episodes' gains); 0 or 1.
int write_evaluated(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd);
// --confirmed: the same rows, value the η of the best gaintuned would report after that many
// evaluations (the nominal LQR and the confirm_top cheapest distinct completed gains, each run
// confirm_episodes fresh episodes, the lowest mean chosen), measured as the best-so-far is; 0 or 1.
int write_confirmed(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd);
// --eta-star: per method, the median [25 %, 75 %] over runs of η_t / η_star at 10, 20 and 30
// evaluations (1 = the attainable optimum reached, 0 = no better than the nominal LQR, < 0 worse);
// with --evaluated also a row "METHOD/evaluated": the same for the best gain evaluated, with
// --confirmed a row "METHOD/confirmed" for gaintuned's confirmed best.
void print_fraction_summary(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok);

}  // namespace study

#endif
