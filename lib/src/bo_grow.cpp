// gt_bo's box growth and shrink rules after each observation (contract in gt_bo.h and bo_internal.hpp).
#include <cmath>
#include <cstring>

#include "bo_internal.hpp"
#include "gaintune/gt_domain.h"

namespace gt_bo_detail {

namespace {

// Queues a box event (old box given, new box = the current one); a full queue drops the oldest.
void push_event(gt_bo *bo, gt_bo_event_kind kind, const double *lo_old, const double *hi_old,
                uint64_t ml, uint64_t mh) {
    if (bo->ev_count == GT_BO_EVENT_QUEUE) {  // drop the oldest
        bo->ev_head = (bo->ev_head + 1) % GT_BO_EVENT_QUEUE;
        --bo->ev_count;
        ++bo->ev_dropped;
    }
    gt_bo_event &e = bo->ev[(bo->ev_head + bo->ev_count) % GT_BO_EVENT_QUEUE];
    ++bo->ev_count;
    std::memset(&e, 0, sizeof e);
    e.kind = kind;
    e.iteration = bo->n;
    e.dim = bo->d;
    e.moved_lo = ml;
    e.moved_hi = mh;
    std::memcpy(e.lo_old, lo_old, sizeof(double) * bo->d);
    std::memcpy(e.hi_old, hi_old, sizeof(double) * bo->d);
    std::memcpy(e.lo_new, bo->lo, sizeof(double) * bo->d);
    std::memcpy(e.hi_new, bo->hi, sizeof(double) * bo->d);
}

// The GP's unit cube follows the box. If refactorising fails the GP keeps its old
// normalisation, which is still a valid model of the same data.
void renormalise(gt_bo *bo) {
    gt_status st = gt_gp_set_box(bo->gp, bo->lo, bo->hi);
    (void)st;
}

// The GP test of growth when flat: on the R_d points of the box (acq_candidates of them, a fixed
// shift), the corners (d <= 10) and θ*, the band μ ± κσ of the modelled cost spans less than
// flat_rel: max(μ + κσ) − min(μ − κσ) < log(1 + flat_rel) on log J, < flat_rel·|best J| on J.
bool gp_flat(gt_bo *bo) {
    const gt_bo_settings &s = bo->s;
    const int d = bo->d;
    double ym, ys;
    gt_gp_standardisation(bo->gp, &ym, &ys);  // μ, σ are standardised: tol in those units
    const double tol = (s.log_cost ? std::log1p(s.adapt.flat_rel) : s.adapt.flat_rel * std::fabs(bo->J[bo->best])) / ys;
    double top = -INFINITY, bot = INFINITY;
    const int ncorner = d <= 10 ? 1 << d : 0;
    const int total = s.acq_candidates + ncorner + 1;
    for (int c = 0; c < total; ++c) {
        for (int k = 0; k < d; ++k) {
            double u;
            if (c < s.acq_candidates) {
                u = 0.5 + (c + 1) * bo->rd[k];
                u -= std::floor(u);
            } else if (c < s.acq_candidates + ncorner) {
                u = ((c - s.acq_candidates) >> k) & 1;
            } else {
                u = -1;
            }
            bo->xs[k] = u < 0 ? bo->tstar[k] : bo->lo[k] + u * (bo->hi[k] - bo->lo[k]);
        }
        double mu, var;
        if (gt_gp_predict(bo->gp, bo->xs, &mu, &var, nullptr, nullptr) != GT_OK) return false;
        const double w = s.adapt.flat_gp_kappa * std::sqrt(var > 0 ? var : 0);
        if (mu + w > top) top = mu + w;
        if (mu - w < bot) bot = mu - w;
    }
    return top - bot < tol;
}

// Growth when flat: the last flat_window observations, all made since the previous such growth,
// have distinct costs within a factor 1 + flat_rel of each other (or, flat_gp, the GP is flat
// over the box after at least one observation since that growth, and n > d): nothing in the box is worth
// resolving, so every face moves out by flat_frac·flat_accel^streak of its width (clamped).
void grow_if_flat(gt_bo *bo) {
    const gt_bo_settings &s = bo->s;
    const int n = bo->n;
    const bool by_costs = n - bo->flat_from >= s.adapt.flat_window &&
                          gt_domain_costs_flat(bo->J + (n - s.adapt.flat_window), s.adapt.flat_window, s.adapt.flat_rel);
    if (!by_costs && !(s.adapt.flat_gp && n > bo->flat_from && n > bo->d && gp_flat(bo))) return;
    double lo_old[DM], hi_old[DM];
    std::memcpy(lo_old, bo->lo, sizeof lo_old);
    std::memcpy(hi_old, bo->hi, sizeof hi_old);
    bo->flat_from = n;
    uint64_t ml, mh;
    double frac = (by_costs ? s.adapt.flat_frac : s.adapt.flat_gp_frac) * std::pow(s.adapt.flat_accel, bo->flat_streak);
    if (s.adapt.flat_dim_norm && bo->d > 2) frac = 0.5 * (std::pow(1 + 2 * frac, 2.0 / bo->d) - 1);
    if (gt_domain_expand(bo->d, bo->lo, bo->hi, frac, s.clamp_lo, s.clamp_hi, &ml, &mh) > 0) {
        push_event(bo, GT_BO_EVENT_GROW, lo_old, hi_old, ml, mh);
        renormalise(bo);
        ++bo->flat_streak;
    }
}

// Shrink on failures: after shrink_fails consecutive failures every side contracts about the
// incumbent, never below shrink_min of its initial width. True when the box moved.
bool shrink_if_failing(gt_bo *bo) {
    const gt_bo_settings &s = bo->s;
    if (s.adapt.shrink_fails <= 0 || bo->fails < s.adapt.shrink_fails) return false;
    if (s.domain != GT_BO_DDA && s.domain != GT_BO_VANILLA) return false;
    bo->fails = 0;
    double lo_old[DM], hi_old[DM], wmin[DM];
    std::memcpy(lo_old, bo->lo, sizeof lo_old);
    std::memcpy(hi_old, bo->hi, sizeof hi_old);
    for (int k = 0; k < bo->d; ++k) wmin[k] = s.adapt.shrink_min * (s.hi[k] - s.lo[k]);
    uint64_t ml, mh;
    if (gt_domain_contract(bo->d, bo->lo, bo->hi, bo->Z[bo->best], s.adapt.shrink_frac, wmin, &ml, &mh) == 0)
        return false;
    push_event(bo, GT_BO_EVENT_SHRINK, lo_old, hi_old, ml, mh);
    renormalise(bo);
    bo->flat_from = bo->n;
    bo->flat_streak = 0;
    return true;
}

}  // namespace

void grow_box(gt_bo *bo) {
    const gt_bo_settings &s = bo->s;
    const int d = bo->d, n = bo->n;
    if (shrink_if_failing(bo)) return;  // θ* was found on the box before the shrink
    double lo_old[DM], hi_old[DM];
    std::memcpy(lo_old, bo->lo, sizeof lo_old);
    std::memcpy(hi_old, bo->hi, sizeof hi_old);
    if (s.domain == GT_BO_VD) {
        int period = s.adapt.vd_period ? s.adapt.vd_period : 3 * d;
        if (n % period == 0 && gt_domain_vd(d, bo->lo, bo->hi, s.clamp_lo, s.clamp_hi) > 0) {
            uint64_t ml = 0, mh = 0;
            for (int k = 0; k < d; ++k) {
                if (bo->lo[k] < lo_old[k]) ml |= (uint64_t)1 << k;
                if (bo->hi[k] > hi_old[k]) mh |= (uint64_t)1 << k;
            }
            push_event(bo, GT_BO_EVENT_VD, lo_old, hi_old, ml, mh);
            renormalise(bo);
        }
    } else if (s.domain == GT_BO_DDA) {
        double mu, dmu[DM], ls[DM];
        if (gt_gp_predict(bo->gp, bo->tstar, &mu, nullptr, dmu, nullptr) == GT_OK) {
            for (int k = 0; k < d; ++k) dmu[k] *= bo->hi[k] - bo->lo[k];  // ∂μ/∂u
            gt_gp_lengthscales(bo->gp, ls);
            gt_dda_params p{s.adapt.dda_gamma, s.adapt.dda_cap, s.dda_tol};
            uint64_t ml, mh;
            if (gt_domain_dda(d, bo->lo, bo->hi, bo->tstar, dmu, ls, &p, s.clamp_lo, s.clamp_hi, &ml, &mh) > 0) {
                push_event(bo, GT_BO_EVENT_DDA, lo_old, hi_old, ml, mh);
                renormalise(bo);
            }
        }
    }
    if (s.domain == GT_BO_DDA && s.adapt.flat_rel > 0) grow_if_flat(bo);
}

}  // namespace gt_bo_detail
