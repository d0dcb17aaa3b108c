/* Calibration data from a rig_state log (contract in rig_log_calib.h). */
#include "rig_log_calib.h"

#include <stdio.h>
#include <string.h>

typedef struct calib_feed {
    gt_calib *cal;
    long episode;
    int rebuilt;              /* raw samples (and κ) instead of transitions */
    gt_sysid_kappa_est *ke;   /* κ as rig_log_identify finds it (may be NULL) */
    double last_x[GT_MAX_NX]; /* the current episode's last sample (its x_next) */
    double last_u[GT_MAX_NU];
} calib_feed;

/* The last sample of the episode being read: the one only a transition's x_next carries. */
static int close_episode(calib_feed *f) {
    if (f->episode < 0) return 0;
    if (f->ke) gt_sysid_kappa_add(f->ke, 0, f->last_x, f->last_u);
    if (gt_calib_add_sample(f->cal, f->last_x, f->last_u) != GT_OK) return 1;
    gt_calib_end_episode(f->cal);
    return 0;
}

static int feed_transition(void *user, long episode, const double *x, const double *u,
                           const double *x_next) {
    calib_feed *f = (calib_feed *)user;
    const int first = episode != f->episode;
    if (!f->rebuilt) {
        if (first) gt_calib_end_episode(f->cal);
        f->episode = episode;
        return gt_calib_add_transition(f->cal, x, u, x_next) == GT_OK ? 0 : 1;
    }
    if (first && close_episode(f)) return 1;
    f->episode = episode;
    if (f->ke) gt_sysid_kappa_add(f->ke, first, x, u);
    if (gt_calib_add_sample(f->cal, x, u) != GT_OK) return 1;
    memcpy(f->last_x, x_next, sizeof(double) * (size_t)gt_calib_nx(f->cal));
    memcpy(f->last_u, u, sizeof(double) * (size_t)gt_calib_nu(f->cal));
    return 0;
}

int rig_log_calib_fill(const char *path, const rig_log_sysid_opts *o, double dt_used, gt_calib *cal,
                       int *calibratable, char *err, size_t cap) {
    if (calibratable) *calibratable = 0;
    gt_calib_reset(cal);
    calib_feed f;
    memset(&f, 0, sizeof f);
    f.cal = cal;
    f.episode = -1;
    f.rebuilt = dt_used != 0;
    gt_sysid_kappa_est ke;
    if (f.rebuilt && o->kappa_from_data) {
        if (gt_sysid_kappa_init(&ke, gt_calib_nx(cal), gt_calib_nu(cal), o->recon.velocity_of) != GT_OK) {
            snprintf(err, cap, "calibration data of %s: bad velocity layout", path);
            return -1;
        }
        f.ke = &ke;
    }
    char e2[RIG_LOG_ERR_MAX];
    if (rig_log_read(path, o->rig_id, gt_calib_nx(cal), gt_calib_nu(cal), feed_transition, &f, NULL,
                     e2, sizeof e2) ||
        (f.rebuilt && close_episode(&f))) {
        if (gt_calib_message(cal)[0])
            snprintf(err, cap, "calibration data of %s: %s", path, gt_calib_message(cal));
        else
            snprintf(err, cap, "calibration data of %s: %s", path, e2);
        gt_calib_reset(cal);
        return -1;
    }
    gt_calib_end_episode(cal);
    gt_sysid_recon r = o->recon; /* the reconstruction rig_log_identify used */
    gt_status st = GT_OK;
    if (f.rebuilt) {
        r.dt = dt_used;
        if (f.ke && (st = gt_sysid_kappa_result(f.ke, &r.kappa)) != GT_OK) {
            snprintf(err, cap, "calibration data of %s: %s", path, f.ke->message);
            gt_calib_reset(cal);
            return -1;
        }
    }
    if ((st = gt_calib_set_recon(cal, f.rebuilt ? &r : NULL)) != GT_OK) {
        snprintf(err, cap, "calibration data of %s: %s", path, gt_calib_message(cal));
        gt_calib_reset(cal);
        return -1;
    }
    if (calibratable) *calibratable = 1;
    return 0;
}
