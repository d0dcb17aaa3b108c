// gt_tuner's internals shared by tuner.cpp (create, ask, tell), tuner_space.cpp (the search
// space of each method) and tuner_settings.cpp (defaults, validation, names).
#ifndef GT_TUNER_INTERNAL_HPP
#define GT_TUNER_INTERNAL_HPP

#include <cstdint>

#include "gaintune/gt_tuner.h"

namespace gt_tuner_detail {

constexpr int MAXK = GT_MAX_NU * GT_MAX_NX;
constexpr int EVQ = 16;
// rng streams of the seed: one per consumer so adding one never shifts another.
constexpr uint64_t STREAM_KDOMAIN = 1, STREAM_PRECHECK = 2, STREAM_BO = 3;

// Methods whose BO box is a hard bound on z (DDA and VD grow it; UBQ and REMBO have none).
inline bool is_hard_box_method(gt_tuner_method m) {
    return m != GT_TUNER_UBQ && m != GT_TUNER_REMBO;
}

inline bool is_kbox_method(gt_tuner_method m) {
    return m == GT_TUNER_K_PCA_DDA || m == GT_TUNER_K_PCA || m == GT_TUNER_K_INDEP_DDA ||
           m == GT_TUNER_K_INDEP || m == GT_TUNER_VD || m == GT_TUNER_UBQ || m == GT_TUNER_REMBO;
}

}  // namespace gt_tuner_detail

struct gt_tuner {
    gt_tuner_settings s;
    int nx, nu, D;                  // D = nu·nx
    double Q[GT_MAX_NX * GT_MAX_NX], R[GT_MAX_NU * GT_MAX_NU];
    double Kmap[gt_tuner_detail::MAXK];
    gt_kdomain kd;                  // K methods only (kd_built)
    bool kd_built;
    const gt_kdomain_box *box;      // base box of a K method
    double rembo_c[GT_MAX_DIM];     // REMBO: base-box coordinates of K_MAP (clipped)
    gt_policy pol;                  // AB / QR
    gt_bo *bo;
    int npre;
    double preA[GT_TUNER_MAX_PRECHECK_SAMPLES][GT_MAX_NX * GT_MAX_NX];
    double preB[GT_TUNER_MAX_PRECHECK_SAMPLES][GT_MAX_NX * GT_MAX_NU];
    bool has_episode;               // gt_tuner_set_episode was called
    gt_tuner_episode ep;
    double preJ0[GT_TUNER_MAX_PRECHECK_SAMPLES];  // K_MAP's predicted cost per model (inf: aborts)
    int npend;                      // queries asked and not yet told, in ask order
    gt_tuner_query pend[GT_MAX_PENDING];
    int asked;                      // queries asked so far: the next query's index
    gt_tuner_query q;               // the query being told
    double init_lo[GT_MAX_DIM], init_hi[GT_MAX_DIM];  // the search box at create
    double risk_initial, box_cut;   // risk_max: face-centre risk before the cut, its factor
    int evals, rollouts, aborted, budget_stops, rej_pre, rej_inf, rej_inv, dda_events, vd_events, grow_events,
        shrink_events;
    double post_scale;              // c of the K domain (1 = the posterior as identified)
    bool calibrated;                // c came from gt_calib
    gt_calib_result calib;
    double J0, penalty, best_J;
    int best_index;
    double best_K[gt_tuner_detail::MAXK];

    gt_bo_event evq[gt_tuner_detail::EVQ];
    int ev_head, ev_n;
    char msg[GT_TUNER_MESSAGE_CAP];
};

namespace gt_tuner_detail {

// The first u64 of the seed's stream `stream`.
uint64_t stream_seed(uint64_t seed, uint64_t stream);

// Search spaces of the methods: each fills the BO settings b, or writes why not into buf and
// returns the status (tuner_space.cpp).
using Msg = char[GT_TUNER_MESSAGE_CAP + 64];
gt_status bo_of_kdomain(gt_tuner *t, const gt_sysid_post *post, const double *Q, const double *R,
                        gt_bo_settings *b, Msg &buf);
gt_status bo_of_vanilla(gt_tuner *t, gt_bo_settings *b, Msg &buf);
gt_status bo_of_policy(gt_tuner *t, const gt_sysid_post *post, const double *A, const double *B,
                       const double *Q, const double *R, gt_bo_settings *b, Msg &buf);
void bo_apply_settings(const gt_tuner_settings *s, gt_bo_settings *b);
void draw_precheck_models(gt_tuner *t, const gt_sysid_post *post);
// Pre-check model i is unstable under K (the rig's filtered loop with precheck_filter_hz).
bool model_unstable(const gt_tuner *t, int i, const double *K);
// P[ρ ≥ 1] and P[hard] of K over the pre-check models in one pass (tuner_risk.cpp); NaN without
// models, P[hard] NaN without an episode.
void precheck_fractions(const gt_tuner *t, const double *K, double *unstable, double *hard);
void setmsg(gt_tuner *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
// risk_max: cuts the initial box of a K-box DDA method (b, affine map) about its centre until
// no face centre is predicted unstable above risk_max (settings contract).
void cut_by_risk(gt_tuner *t, gt_bo_settings *b);

}  // namespace gt_tuner_detail

#endif
