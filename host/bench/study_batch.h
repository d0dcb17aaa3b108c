/* The studies' pipeline with evaluations in flight on several simulated rigs: study_tune with
 * `rigs` evaluations pending at once (gt_tuner_ask_more), on a simulated clock. Evaluation 0
 * (the initial policy) runs alone; then every idle rig, in rig order, is given the next query
 * (rejected verdicts are told at once and take no rig), and the rig whose episode ends first
 * (ties: the lower rig) is told next. An episode runs when it is asked (its outcome depends only
 * on its query), so the session is a function of the settings and the durations. rigs = 1 is
 * the sequential session of study_tune, ask for ask.
 * Sizes: 1 ≤ rigs ≤ GT_MAX_PENDING. Errors: -1 with err (cap bytes) naming the step.
 */
#ifndef GT_HOST_STUDY_BATCH_H
#define GT_HOST_STUDY_BATCH_H

#include <stddef.h>

#include "study_pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Seconds the episode of q takes on a rig (o its outcome); rejected queries take none. */
typedef double (*study_duration_fn)(void *user, const gt_tuner_query *q, const study_outcome *o);

/* As study_tune_calibrated (cal may be NULL; ep, the episode the pre-check predicts,
 * gt_tuner_set_episode, may be NULL), with *clock (seconds, from 0) set to the
 * completion time before each observe call; `iters` evaluations are asked and told. */
int study_tune_async(const gt_tuner_settings *s, const gt_sysid_post *post, gt_calib *cal,
                     const gt_tuner_episode *ep,
                     const double *Q, const double *R, int iters, int horizon, int rigs,
                     study_episode_fn episode,
                     study_duration_fn duration, study_observe_fn observe, void *user,
                     double *clock, char *err, size_t cap);
#ifdef __cplusplus
}
#endif
#endif
