/* Calibration data from a rig_state log (contract in rig_log_calib.h). */
#include "rig_log_calib.h"

#include <stdio.h>

typedef struct calib_feed {
    gt_calib *cal;
    long episode;
} calib_feed;

static int feed_transition(void *user, long episode, const double *x, const double *u,
                           const double *x_next) {
    calib_feed *f = (calib_feed *)user;
    if (episode != f->episode) {
        gt_calib_end_episode(f->cal);
        f->episode = episode;
    }
    return gt_calib_add_transition(f->cal, x, u, x_next) == GT_OK ? 0 : 1;
}

int rig_log_calib_fill(const char *path, const rig_log_sysid_opts *o, double dt_used, gt_calib *cal,
                       int *calibratable, char *err, size_t cap) {
    if (calibratable) *calibratable = 0;
    gt_calib_reset(cal);
    if (dt_used != 0) return 0; /* rebuilt velocities: no calibration data (header) */
    calib_feed f = {cal, -1};
    char e2[RIG_LOG_ERR_MAX];
    if (rig_log_read(path, o->rig_id, gt_calib_nx(cal), gt_calib_nu(cal), feed_transition, &f, NULL,
                     e2, sizeof e2)) {
        gt_calib_reset(cal);
        snprintf(err, cap, "calibration data of %s: %s", path, e2);
        return -1;
    }
    gt_calib_end_episode(cal);
    if (calibratable) *calibratable = 1;
    return 0;
}
