// The studies' per-run pipeline (contract in study_pipeline.h).
#include "study_pipeline.h"

#include <cstdio>
#include <cstring>

#include "io/rig_log.h"
#include "io/rig_log_calib.h"

extern "C" int study_identify_log(const char *path, int nx, int reconstruct, gt_sysid *id,
                                  char *err, size_t cap) {
    return study_identify_log_calib(path, nx, reconstruct, id, nullptr, nullptr, err, cap);
}

extern "C" int study_identify_log_calib(const char *path, int nx, int reconstruct, gt_sysid *id,
                                        gt_calib *cal, int *calibratable, char *err, size_t cap) {
    rig_log_sysid_opts lo;
    rig_log_sysid_opts_default(&lo, nx);
    lo.reconstruct = reconstruct;
    char e2[RIG_LOG_ERR_MAX];
    if (calibratable) *calibratable = 0;
    if (rig_log_identify(path, &lo, id, nullptr, nullptr, nullptr, e2, sizeof e2)) {
        std::snprintf(err, cap, "%s", e2);
        return -1;
    }
    if (!cal) return 0;
    return rig_log_calib_fill(path, &lo, id, cal, calibratable, err, cap);
}

extern "C" gt_status study_tell(gt_tuner *t, const gt_tuner_query *q, const study_outcome *o,
                                int horizon, double *told) {
    if (o->budget > 0) return gt_tuner_tell_censored(t, q, o->budget, told);
    return gt_tuner_tell(t, q, o->J, o->steps, horizon, o->has_x_final ? o->x_final : nullptr, told);
}

extern "C" int study_tune(const gt_tuner_settings *s, const gt_sysid_post *post, const double *Q,
                          const double *R, int iters, int horizon, study_episode_fn episode,
                          study_observe_fn observe, void *user, char *err, size_t cap) {
    return study_tune_calibrated(s, post, nullptr, nullptr, Q, R, iters, horizon, episode, observe, user, err, cap);
}

extern "C" int study_tune_calibrated(const gt_tuner_settings *s, const gt_sysid_post *post,
                                     gt_calib *cal, const gt_tuner_episode *ep, const double *Q, const double *R, int iters,
                                     int horizon, study_episode_fn episode,
                                     study_observe_fn observe, void *user, char *err, size_t cap) {
    gt_status st;
    char e2[GT_TUNER_MESSAGE_CAP + 64];
    gt_tuner *tu = gt_tuner_create_calibrated(s, post, cal, Q, R, &st, e2, sizeof e2);
    if (!tu) {
        std::snprintf(err, cap, "%s", e2);
        return -1;
    }
    if (ep && gt_tuner_set_episode(tu, ep) != GT_OK) {
        std::snprintf(err, cap, "%s", gt_tuner_message(tu));
        gt_tuner_destroy(tu);
        return -1;
    }
    int rc = 0;
    for (int i = 0; i < iters && rc == 0; ++i) {
        gt_tuner_query q;
        if (gt_tuner_ask(tu, &q) != GT_OK) {
            std::snprintf(err, cap, "%s", gt_tuner_message(tu));
            rc = -1;
            break;
        }
        study_outcome o;
        std::memset(&o, 0, sizeof o);
        if (q.verdict == GT_TUNER_RUN && episode && episode(user, &q, &o)) {
            std::snprintf(err, cap, "evaluation %d: the episode failed", i);
            rc = -1;
            break;
        }
        double told;
        if (study_tell(tu, &q, &o, horizon, &told) != GT_OK) {
            std::snprintf(err, cap, "%s", gt_tuner_message(tu));
            rc = -1;
            break;
        }
        if (observe && observe(user, tu, &q, &o, told)) {
            std::snprintf(err, cap, "evaluation %d: stopped by the observer", i);
            rc = -1;
        }
    }
    gt_tuner_destroy(tu);
    return rc;
}
