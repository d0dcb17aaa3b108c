/* The calibration data of a system-ID log: the held-out material gt_calib (gaintune/gt_calib.h)
 * predicts, read from the same rig_state log rig_log_identify identified, so gaintuned, the
 * studies and `gaintune sysid --log` calibrate the same posterior from the same data.
 *
 * rig_log_calib_fill(path, o, id, cal, ...) resets cal and fills it from the log; o and id are
 * the options and the identifier rig_log_identify used and filled. A face-value log gives its
 * transitions (reconstruction off); a log whose velocities were rebuilt (id->recon_on) gives its
 * raw samples, episode by episode, and the identifier's own reconstruction (dt, κ, smoothing,
 * compensation), so the fold fits are the full fit's estimator (gt_calib_add_sample,
 * gt_calib_set_recon). Either way *calibratable = 1. The state window o->window holds as in the
 * fit: a transition with a state outside it at either end is not stored and cuts the data there
 * (a new held-out segment starts at the next transition inside it). Returns 0, or -1 with err
 * naming the log and the reader's or the store's
 * error (cal left empty; *calibratable = 0). */
#ifndef GT_HOST_RIG_LOG_CALIB_H
#define GT_HOST_RIG_LOG_CALIB_H

#include <stddef.h>

#include "gaintune/gt_calib.h"
#include "rig_log.h"

#ifdef __cplusplus
extern "C" {
#endif

int rig_log_calib_fill(const char *path, const rig_log_sysid_opts *o, const gt_sysid *id,
                       gt_calib *cal, int *calibratable, char *err, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
