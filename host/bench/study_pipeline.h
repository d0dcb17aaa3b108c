/* The per-run pipeline of the paper studies (`gaintune bench`), callable outside the bench: read
 * a system-ID log into the identifier, then tune — create a gt_tuner, and for each evaluation
 * ask, run the episode when the verdict lets it (the caller's episode function), tell, and hand
 * the told query to the caller's observer. gaintuned runs the same gt_tuner with its journal
 * around it (the posterior calibrated on the same log); tests/daemon_calib_test.c checks that
 * both give the same entries.
 * Sizes: nx ≤ GT_MAX_NX. Errors: -1 with err (cap bytes) naming the step; 0 on success.
 */
#ifndef GT_HOST_STUDY_PIPELINE_H
#define GT_HOST_STUDY_PIPELINE_H

#include <stddef.h>

#include "gaintune/gt_calib.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"
#include "io/rig_log.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What an episode gave: cost J after `steps` of the horizon (steps < horizon = aborted) and,
 * when has_x_final, the state at its end (gt_tuner_tell's abort rule uses it). budget > 0: the
 * rig stopped the episode on that cost budget (J > budget), told censored
 * (gt_tuner_tell_censored); 0 otherwise. */
typedef struct study_outcome {
    double J;
    int steps;
    int has_x_final;
    double x_final[GT_MAX_NX];
    double budget;
} study_outcome;

/* Tells the tuner o for q: gt_tuner_tell, or gt_tuner_tell_censored when o->budget > 0. */
gt_status study_tell(gt_tuner *t, const gt_tuner_query *q, const study_outcome *o, int horizon,
                     double *told);

/* Runs the episode of q (verdict GT_TUNER_RUN); 0, or nonzero to stop the run. */
typedef int (*study_episode_fn)(void *user, const gt_tuner_query *q, study_outcome *out);
/* After each tell: the tuner, the query, its outcome (zero for rejected verdicts) and the cost
 * the GP was told. 0, or nonzero to stop the run. */
typedef int (*study_observe_fn)(void *user, const gt_tuner *t, const gt_tuner_query *q,
                                const study_outcome *o, double told);

/* Identifies the rig_state log at path (any rig id) into id through rig_log_identify, as gaintuned
 * does; reconstruct is RIG_LOG_AUTO, RIG_LOG_REBUILD or RIG_LOG_FACE_VALUE (io/rig_log.h). id
 * must be initialised (nx, nu) and empty. 0, or -1 with err. */
int study_identify_log(const char *path, int nx, int reconstruct, gt_sysid *id, char *err,
                       size_t cap);
/* The same, and the same log into cal (may be NULL) for the posterior's calibration
 * (gt_calib.h, io/rig_log_calib.h: transitions at face value; raw samples and the
 * reconstruction when the velocities were rebuilt); *calibratable = 1 then. */
int study_identify_log_calib(const char *path, int nx, int reconstruct, gt_sysid *id,
                             gt_calib *cal, int *calibratable, char *err, size_t cap);

/* Creates the tuner from settings, posterior and Q/R, runs `iters` evaluations of `horizon`
 * steps each, and destroys it. episode and observe may be NULL (no episode: every run
 * verdict is told as aborted after 0 steps; no observer). */
int study_tune(const gt_tuner_settings *s, const gt_sysid_post *post, const double *Q,
               const double *R, int iters, int horizon, study_episode_fn episode,
               study_observe_fn observe, void *user, char *err, size_t cap);
/* The same with the system-ID transitions for the calibration (gt_tuner_create_calibrated;
 * cal may be NULL) and the episode the pre-check predicts (gt_tuner_set_episode; ep may be
 * NULL). */
int study_tune_calibrated(const gt_tuner_settings *s, const gt_sysid_post *post, gt_calib *cal,
                          const gt_tuner_episode *ep, const double *Q, const double *R, int iters, int horizon,
                          study_episode_fn episode, study_observe_fn observe, void *user,
                          char *err, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
