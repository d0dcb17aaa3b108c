/* The calibration data of a system-ID log: the held-out material gt_calib (gaintune/gt_calib.h)
 * predicts, read from the same rig_state log rig_log_identify identified, so gaintuned, the
 * studies and `gaintune sysid --log` calibrate the same posterior from the same data.
 *
 * rig_log_calib_fill(path, o, dt_used, cal, ...) resets cal and fills it from the log.
 * dt_used is what rig_log_identify reported (0 = the log was identified at face value). A face
 * value log gives its transitions (reconstruction off); a log whose velocities were rebuilt
 * gives its raw samples, episode by episode, and the reconstruction rig_log_identify used
 * (o->recon with dt = dt_used and κ from the same log when o->kappa_from_data), so the fold
 * fits are the full fit's estimator (gt_calib_add_sample, gt_calib_set_recon). Either way
 * *calibratable = 1. Returns 0, or -1 with err naming the log and the reader's or the store's
 * error (cal left empty; *calibratable = 0). */
#ifndef GT_HOST_RIG_LOG_CALIB_H
#define GT_HOST_RIG_LOG_CALIB_H

#include <stddef.h>

#include "gaintune/gt_calib.h"
#include "rig_log.h"

#ifdef __cplusplus
extern "C" {
#endif

int rig_log_calib_fill(const char *path, const rig_log_sysid_opts *o, double dt_used, gt_calib *cal,
                       int *calibratable, char *err, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
