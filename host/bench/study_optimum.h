/* The attainable optimum of a linear-gain task: a direct search over K with common random
 * numbers, for any episode cost (`gaintune bench optimum` runs it on the simulated plants).
 *
 * Coordinates: K = K0 + diag(scale) z, scale_i = max(|K0_i|, 1e-3 · max_j |K0_j|), so z is the
 * relative change of each gain. Cost of a candidate on a seed set = the mean of cost(K, seed)
 * over that set; every candidate of a stage is scored on the same seeds (common random numbers:
 * the comparison sees the gains, not the noise).
 *   1. search: Nelder–Mead (reflection 1, expansion 2, contraction ½, shrink ½; initial simplex
 *      z + step·e_i) from z = 0 and from starts−1 points drawn uniformly in [−spread, spread]^n,
 *      each on the seeds_search seeds of the search set and an equal share of the episode
 *      budget; a start whose simplex has collapsed (size < 1e-4 and cost range < 1e-9 relative)
 *      restarts at its best point;
 *   2. selection: each start's best point and z = 0 on the seeds_select seeds of a fresh set;
 *      the cheapest is K_star (the search set's own winner is biased low by the choice);
 *   3. check: K_star and K0 on seeds_check fresh seeds: means, standard errors, and
 *      η_star = (J_star − J_0)/J_0 with the standard error of the paired differences / J_0.
 * Seeds: seed j of set s is the first u64 of gt_rng stream (seed, (s << 32) | j), s = 1, 2, 3.
 * Episodes: the budget bounds stages 1–3 together (stages 2 and 3 are taken from it first).
 * jobs > 1 runs the starts in forked processes (cost and user must survive a fork); the result
 * depends only on the settings, not on jobs.
 * Errors: -1 with err (cap bytes) naming what is wrong.
 */
#ifndef GT_HOST_STUDY_OPTIMUM_H
#define GT_HOST_STUDY_OPTIMUM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define STUDY_OPTIMUM_MAX_N 64

/* Episode cost of gain K (size n) on noise seed `seed`; must be finite (score failures with a
 * bounded penalty). */
typedef double (*study_cost_fn)(void *user, const double *K, uint64_t seed);

typedef struct study_optimum_settings {
    long budget;        /* episodes in all (default STUDY_OPTIMUM_BUDGET) */
    int starts;         /* Nelder–Mead starts, the first at K0 (default 6) */
    double spread;      /* random starts within ±spread relative to K0 (default 0.5) */
    double step;        /* initial simplex step, relative (default 0.1) */
    int seeds_search;   /* seeds per candidate in the search (default 16) */
    int seeds_select;   /* seeds of the selection (default 48) */
    int seeds_check;    /* fresh seeds of the final check (default 64) */
    uint64_t seed;      /* seeds of the sets and the random starts (default 1) */
    int jobs;           /* processes for the starts (default 1) */
} study_optimum_settings;

#define STUDY_OPTIMUM_BUDGET 40000L

typedef struct study_optimum_result {
    double K[STUDY_OPTIMUM_MAX_N]; /* K_star */
    double J_star, J_star_se;      /* K_star on the check seeds: mean, standard error */
    double J_0, J_0_se;            /* K0 on the same seeds */
    double eta, eta_se;            /* (J_star − J_0)/J_0 and its paired standard error */
    double J_search;               /* K_star's cost on the search seeds */
    long episodes;                 /* episodes run */
    int chosen_start;              /* the start K_star came from (−1: K0 itself) */
} study_optimum_result;

void study_optimum_settings_default(study_optimum_settings *s);
/* 0, or -1 with err for a budget too small for the stages, counts < 1 (seeds_search ≥ 2),
 * spread or step not in (0, 1], starts > 64, jobs outside [1, 256]. */
int study_optimum_settings_validate(const study_optimum_settings *s, char *err, size_t cap);

/* The search above from K0 (size n ≤ STUDY_OPTIMUM_MAX_N). 0, or -1 with err. */
int study_optimum_search(const study_optimum_settings *s, int n, const double *K0,
                         study_cost_fn cost, void *user, study_optimum_result *out, char *err,
                         size_t cap);

#ifdef __cplusplus
}
#endif
#endif
