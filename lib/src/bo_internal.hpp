// gt_bo's state, shared by bo.cpp (create, suggest, observe) and bo_grow.cpp (the box growth
// rules applied after each observation: shrink on failures, VD, DDA, growth when flat).
#ifndef GT_BO_INTERNAL_HPP
#define GT_BO_INTERNAL_HPP

#include <cstdint>

#include "gaintune/gt_bo.h"
#include "gaintune/gt_opt.h"
#include "bo_batch.hpp"

namespace gt_bo_detail {

constexpr int DM = GT_MAX_DIM;
constexpr int NM = GT_MAX_OBS;
constexpr int NSTART = GT_MAX_STARTS;
constexpr uint64_t REMBO_STREAM = ~(uint64_t)0;
static_assert(GT_MAX_DIM <= 64, "gt_bo_event face masks are 64-bit");

}  // namespace gt_bo_detail

struct gt_bo {
    gt_bo_settings s;
    int d, D, n;
    gt_gp *gp;
    double lo[gt_bo_detail::DM], hi[gt_bo_detail::DM]; // current box
    double Z[gt_bo_detail::NM][gt_bo_detail::DM]; // observations (search coordinates)
    double J[gt_bo_detail::NM];
    int best;
    int flat_from;                  // first observation after the last growth when flat or shrink
    int flat_streak;                // growths when flat in a row (no clear new best between)
    int fails;                      // consecutive failures (shrink on failures)
    double tstar[gt_bo_detail::DM];               // θ* after the last observe (on the box before growth)
    int have_tstar;
    double A[gt_bo_detail::DM * gt_bo_detail::DM];              // REMBO embedding, D×d_e
    double rd[gt_bo_detail::DM];                  // R_d quasi-random increments
    gt_bo_event ev[GT_BO_EVENT_QUEUE];
    int ev_head, ev_count;
    unsigned ev_dropped;
    // scratch (suggest/optimum/observe)
    double top[gt_bo_detail::NSTART][gt_bo_detail::DM], topv[gt_bo_detail::NSTART];
    double xs[gt_bo_detail::DM], xb[gt_bo_detail::DM], tmp[gt_bo_detail::DM];
    gt_acq_params acq;
    gt_opt_work ow;
    gt::BoBatch *batch;             // screening cache of batch suggestions (bo_batch.cpp)
    char msg[160];
};

namespace gt_bo_detail {

// After observation n (θ* found on the box before growth): shrink on failures, else VD / DDA,
// then growth when flat, as the settings ask; events queued.
void grow_box(gt_bo *bo);

}  // namespace gt_bo_detail

#endif
