/* Calibration data from a rig_state log (contract in rig_log_calib.h). */
#include "rig_log_calib.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct calib_feed {
    gt_calib *cal;
    long episode;
    int rebuilt;              /* raw samples instead of transitions */
    int open;                 /* a segment of in-window samples is being stored */
    const double *window;     /* |x_i| ≤ window[i] at both ends of a stored transition */
    double last_x[GT_MAX_NX]; /* the current episode's last sample (its x_next) */
    double last_u[GT_MAX_NU];
} calib_feed;

static int in_window(const calib_feed *f, const double *x, const double *x_next) {
    for (int i = 0; i < gt_calib_nx(f->cal); ++i)
        if (fabs(x[i]) > f->window[i] || fabs(x_next[i]) > f->window[i]) return 0;
    return 1;
}

/* The last sample of the stored segment: the one only a transition's x_next carries. */
static int close_segment(calib_feed *f) {
    if (!f->open) return 0;
    f->open = 0;
    if (gt_calib_add_sample(f->cal, f->last_x, f->last_u) != GT_OK) return 1;
    gt_calib_end_episode(f->cal);
    return 0;
}

static int feed_transition(void *user, long episode, const double *x, const double *u,
                           const double *x_next) {
    calib_feed *f = (calib_feed *)user;
    const int first = episode != f->episode;
    const int keep = in_window(f, x, x_next);
    if (!f->rebuilt) {
        if (first || !keep) gt_calib_end_episode(f->cal);
        f->episode = episode;
        return !keep || gt_calib_add_transition(f->cal, x, u, x_next) == GT_OK ? 0 : 1;
    }
    if (first && close_segment(f)) return 1;
    f->episode = episode;
    if (!keep) {
        if (close_segment(f)) return 1;
    } else {
        if (gt_calib_add_sample(f->cal, x, u) != GT_OK) return 1;
        f->open = 1;
    }
    memcpy(f->last_x, x_next, sizeof(double) * (size_t)gt_calib_nx(f->cal));
    memcpy(f->last_u, u, sizeof(double) * (size_t)gt_calib_nu(f->cal));
    return 0;
}

int rig_log_calib_fill(const char *path, const rig_log_sysid_opts *o, const gt_sysid *id,
                       gt_calib *cal, int *calibratable, char *err, size_t cap) {
    if (calibratable) *calibratable = 0;
    gt_calib_reset(cal);
    calib_feed f;
    memset(&f, 0, sizeof f);
    f.cal = cal;
    f.episode = -1;
    f.rebuilt = id->recon_on;
    f.window = o->window;
    char e2[RIG_LOG_ERR_MAX];
    if (rig_log_read(path, o->rig_id, gt_calib_nx(cal), gt_calib_nu(cal), feed_transition, &f, NULL,
                     e2, sizeof e2) ||
        close_segment(&f)) {
        snprintf(err, cap, "calibration data of %s: %s", path,
                 gt_calib_message(cal)[0] ? gt_calib_message(cal) : e2);
        gt_calib_reset(cal);
        return -1;
    }
    gt_calib_end_episode(cal);
    /* the fold fits rebuild the velocities exactly as the identification did */
    if (gt_calib_set_recon(cal, id->recon_on ? &id->recon : NULL) != GT_OK) {
        snprintf(err, cap, "calibration data of %s: %s", path, gt_calib_message(cal));
        gt_calib_reset(cal);
        return -1;
    }
    if (calibratable) *calibratable = 1;
    return 0;
}
