/* A hard episode: one that ran on the rig (or the simulated plant) and was aborted for any
 * reason (a state limit, a cost budget, ...), or completed at more than GT_TUNER_HARD_COST_FACTOR
 * times the reference cost (J_LQR, or the nominal gain's measured cost) — the tuner's factor, at
 * which its pre-check predicts hard episodes and its default cost budget stops them. The one
 * definition that `gaintune bench` (host/bench/bench_study.h) and gaintuned (its summary's
 * hard=) count by. Episodes that never ran (rejected before the rig moved) and rig faults re-run
 * by gaintuned (a homing that failed) are not episodes. Header only. */
#ifndef GT_HOST_HARD_EPISODE_H
#define GT_HOST_HARD_EPISODE_H

#include <math.h>

#include "gaintune/gt_tuner.h"

/* 1 when an episode that ran is hard: not completed, or J > factor x ref (ref not positive or
 * NAN: only the aborts count). */
static inline int hard_episode(int completed, double J, double ref) {
    return !completed || (ref > 0 && J > GT_TUNER_HARD_COST_FACTOR * ref);
}

#endif
