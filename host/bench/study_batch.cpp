// The studies' pipeline on several simulated rigs (contract in study_batch.h).
#include "study_batch.h"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace {

struct Session {
    gt_tuner *tu;
    int horizon;
    study_episode_fn episode;
    study_duration_fn duration;
    study_observe_fn observe;
    void *user;
    double *clock;
    char *err;
    size_t cap;
};

// Tells q its outcome at the current clock and hands it to the observer.
int tell(Session &S, const gt_tuner_query &q, const study_outcome &o) {
    double told;
    if (study_tell(S.tu, &q, &o, S.horizon, &told) != GT_OK) {
        std::snprintf(S.err, S.cap, "%s", gt_tuner_message(S.tu));
        return -1;
    }
    if (S.observe && S.observe(S.user, S.tu, &q, &o, told)) {
        std::snprintf(S.err, S.cap, "evaluation %d: stopped by the observer", q.index);
        return -1;
    }
    return 0;
}

// Asks the next query (the first alone, later ones with others pending) and runs its episode.
int ask(Session &S, bool first, gt_tuner_query *q, study_outcome *o, double *dur) {
    if ((first ? gt_tuner_ask(S.tu, q) : gt_tuner_ask_more(S.tu, q)) != GT_OK) {
        std::snprintf(S.err, S.cap, "%s", gt_tuner_message(S.tu));
        return -1;
    }
    std::memset(o, 0, sizeof *o);
    *dur = 0;
    if (q->verdict != GT_TUNER_RUN) return 0;
    if (S.episode && S.episode(S.user, q, o)) {
        std::snprintf(S.err, S.cap, "evaluation %d: the episode failed", q->index);
        return -1;
    }
    *dur = S.duration ? S.duration(S.user, q, o) : 0;
    return 0;
}

}  // namespace

extern "C" int study_tune_async(const gt_tuner_settings *s, const gt_sysid_post *post, gt_calib *cal,
                                const gt_tuner_episode *ep, const double *Q, const double *R, int iters, int horizon, int rigs,
                                study_episode_fn episode,
                                study_duration_fn duration, study_observe_fn observe, void *user,
                                double *clock, char *err, size_t cap) {
    if (rigs < 1 || rigs > GT_MAX_PENDING || !clock) {
        std::snprintf(err, cap, "rigs must be in 1..%d and clock given", GT_MAX_PENDING);
        return -1;
    }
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
    Session S{tu, horizon, episode, duration, observe, user, clock, err, cap};
    gt_tuner_query q[GT_MAX_PENDING];
    study_outcome o[GT_MAX_PENDING];
    double fin[GT_MAX_PENDING];
    bool busy[GT_MAX_PENDING] = {false};
    *clock = 0;
    double dur;
    int rc = iters > 0 ? ask(S, true, &q[0], &o[0], &dur) : 0;
    int asked = iters > 0, told = 0;
    if (rc == 0 && iters > 0) {
        *clock = dur;
        rc = tell(S, q[0], o[0]);
        ++told;
    }
    while (rc == 0 && told < iters) {
        for (int r = 0; r < rigs && rc == 0; ++r)
            while (!busy[r] && asked < iters && rc == 0) {
                rc = ask(S, false, &q[r], &o[r], &dur);
                ++asked;
                if (rc) break;
                if (q[r].verdict != GT_TUNER_RUN) {  // no episode: told now
                    rc = tell(S, q[r], o[r]);
                    ++told;
                    continue;
                }
                busy[r] = true;
                fin[r] = *clock + dur;
            }
        int w = -1;
        for (int r = 0; r < rigs; ++r)
            if (busy[r] && (w < 0 || fin[r] < fin[w])) w = r;
        if (rc || w < 0) break;
        *clock = fin[w];
        for (int r = w; r < rigs && rc == 0; ++r)  // every rig done at this instant, in rig order
            if (busy[r] && fin[r] == *clock) {
                busy[r] = false;
                rc = tell(S, q[r], o[r]);
                ++told;
            }
    }
    gt_tuner_destroy(tu);
    return rc;
}
