// Episode learning: the tuner keeps the identifier its posterior came from, adds each episode
// to it and redraws the pre-check models from the updated posterior (contract in gt_tuner.h).
#include <cstdio>

#include "tuner_internal.hpp"

using namespace gt_tuner_detail;

extern "C" {

gt_tuner *gt_tuner_create_sysid(const gt_tuner_settings *s, const gt_sysid *id, gt_calib *data,
                                const double *Q, const double *R, gt_status *stp, char *err,
                                size_t cap) {
    gt_sysid_post post;
    gt_status st = id ? gt_sysid_posterior(id, &post) : GT_E_INVALID_ARG;
    if (st != GT_OK) {
        if (stp) *stp = st;
        if (err && cap) std::snprintf(err, cap, "tuner: system ID: %s", id ? post.message : "identifier is NULL");
        return nullptr;
    }
    gt_tuner *t = gt_tuner_create_calibrated(s, &post, data, Q, R, stp, err, cap);
    if (!t) return nullptr;
    t->sid = *id;
    t->has_sid = true;
    return t;
}

gt_status gt_tuner_learn_episode(gt_tuner *t, const double *x, const double *u, long T) {
    if (!t) return GT_E_INVALID_ARG;
    if (!t->s.learn || !t->has_sid) {
        setmsg(t, "tuner: learn: %s", !t->s.learn ? "settings.learn is 0" : "the tuner was not created from an identifier (gt_tuner_create_sysid)");
        return GT_E_STATE;
    }
    if (!x || !u || T < 2) {
        setmsg(t, "tuner: learn: an episode needs x and u with at least 2 samples (got %ld)", T);
        ++t->learn_refused;
        return GT_E_INVALID_ARG;
    }
    t->sid_try = t->sid;
    const long before = t->sid_try.transitions, skipped = t->sid_try.outside_window;
    gt_status st = gt_sysid_add_episode(&t->sid_try, x, u, T);
    if (st != GT_OK) {
        setmsg(t, "tuner: learn: %s", t->sid_try.message);
        ++t->learn_refused;
        return st;
    }
    const long added = t->sid_try.transitions - before;
    if (added < 1) {
        setmsg(t, "tuner: learn: the episode of %ld samples forms no transition (%ld outside the state window; the velocity reconstruction needs more than %d samples)",
               T, t->sid_try.outside_window - skipped, t->sid_try.recon_on ? t->sid_try.recon.smooth_len + 1 : 1);
        ++t->learn_refused;
        return GT_E_DATA;
    }
    if ((st = gt_sysid_posterior(&t->sid_try, &t->post_try)) != GT_OK) {
        setmsg(t, "tuner: learn: the updated posterior: %s", t->post_try.message);
        ++t->learn_refused;
        return st;
    }
    t->sid = t->sid_try;
    draw_precheck_models(t, &t->post_try);
    ++t->learned_eps;
    t->learned_tr += added;
    t->msg[0] = 0;
    return GT_OK;
}

const gt_sysid *gt_tuner_sysid(const gt_tuner *t) { return t && t->has_sid ? &t->sid : nullptr; }

}  // extern "C"
