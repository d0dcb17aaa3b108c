// Batch suggestions of gt_bo: kriging believer on the GP's fantasies (gt_gp.h). Each point of
// a batch is chosen as gt_bo_suggest chooses one (the same R_d candidates ranked by the
// acquisition, the best acq_starts and the forced starts refined by local search), with the
// pending points and the batch's earlier points fantasised. Two things carry over from one
// point of a batch to the next: the candidates' predictions (only the new fantasy rows are
// added) and the local searches, which restart from where the same start's search ended.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "gaintune/gt_rng.h"
#include "bo_batch.hpp"
#include "gp_internal.hpp"

namespace {

constexpr int DM = GT_MAX_DIM;
constexpr int NFORCED = 8;  // room for the forced starts of a suggestion (θ* + best observations)

}  // namespace

struct gt::BoBatch {
    int ncand;
    double *v;       // ncand × GP_SCREEN_ROW: L⁻¹k* per candidate
    int *filled;     // ncand: valid entries of each row of v
    double *mu;      // ncand: posterior mean per candidate
    double *end;     // (NFORCED + ncand) × DM: where the last local search from each start ended
    int *ended;      // NFORCED + ncand: 1 once `end` holds a search of the current batch
    int top[GT_MAX_STARTS];
    double topv[GT_MAX_STARTS];
    double shift[DM], x[DM], xbest[DM];
};

gt::BoBatch *gt::bo_batch_create(int candidates) {
    BoBatch *b = static_cast<BoBatch *>(std::calloc(1, sizeof(BoBatch)));
    if (!b) return nullptr;
    b->ncand = candidates;
    b->v = static_cast<double *>(std::calloc((size_t)candidates * GP_SCREEN_ROW, sizeof(double)));
    b->filled = static_cast<int *>(std::calloc((size_t)candidates, sizeof(int)));
    b->mu = static_cast<double *>(std::calloc((size_t)candidates, sizeof(double)));
    b->end = static_cast<double *>(std::calloc((size_t)(NFORCED + candidates) * DM, sizeof(double)));
    b->ended = static_cast<int *>(std::calloc((size_t)(NFORCED + candidates), sizeof(int)));
    if (!b->v || !b->filled || !b->mu || !b->end || !b->ended) {
        bo_batch_destroy(b);
        return nullptr;
    }
    return b;
}

void gt::bo_batch_destroy(BoBatch *b) {
    if (!b) return;
    std::free(b->v);
    std::free(b->filled);
    std::free(b->mu);
    std::free(b->end);
    std::free(b->ended);
    std::free(b);
}

namespace {

gt_status fail(gt_bo *bo, gt_status st, const char *m) {
    gt::bo_set_message(bo, m);
    return st;
}

// Candidate c of the R_d set shifted by b->shift, on the box (as gt_bo_suggest draws them).
void candidate(const gt::BoBatch *b, const double *rd, const double *lo, const double *hi, int d, int c, double *x) {
    for (int k = 0; k < d; ++k) {
        double u = b->shift[k] + (c + 1) * rd[k];
        u -= std::floor(u);
        x[k] = lo[k] + u * (hi[k] - lo[k]);
    }
}

// The acquisition screening: the best `starts` candidates into b->top (ascending, ties keep
// the earlier candidate), predictions through the cache. Returns how many.
int screen(gt::BoBatch *b, gt_gp *gp, const gt_acq_params *acq, const double *rd, const double *lo,
           const double *hi, int d, int ncand, int starts) {
    int cnt = 0;
    for (int c = 0; c < ncand; ++c) {
        candidate(b, rd, lo, hi, d, c, b->x);
        double var, am, av;
        if (gt::gp_screen(gp, b->x, b->v + (size_t)c * gt::GP_SCREEN_ROW, &b->filled[c], &b->mu[c], &var) != GT_OK) continue;
        double v = gt_acq_eval(acq, b->mu[c], var, &am, &av);
        if (!std::isfinite(v)) continue;
        if (cnt < starts) {
            ++cnt;
        } else if (!(v < b->topv[cnt - 1])) {
            continue;
        }
        int i = cnt - 1;
        while (i > 0 && b->topv[i - 1] > v) {
            b->topv[i] = b->topv[i - 1];
            b->top[i] = b->top[i - 1];
            --i;
        }
        b->topv[i] = v;
        b->top[i] = c;
    }
    return cnt;
}

// One point of the batch into z. The first point of a batch searches from the forced starts
// and the screened candidates exactly as gt_bo_suggest; later points restart each search that
// already ran in this batch from its end point with a quarter of the evaluations (it has had
// its full budget; the new fantasy only reshapes the acquisition around itself).
gt_status suggest_one(gt_bo *bo, gt::BoBatch *b, double *z) {
    gt_gp *gp = gt_bo_gp(bo);
    const int d = gt_bo_dim(bo), n = gt_bo_count(bo);
    if (n == 0 && gt_gp_fantasy_count(gp) == 0) return gt_bo_suggest(bo, z);  // the box centre
    const gt_bo_settings &s = *gt::bo_settings(bo);
    const gt_acq_params *acq = gt::bo_prepare_acq(bo);
    double lo[DM], hi[DM];
    gt_bo_box(bo, lo, hi);
    const double *rd = gt::bo_rd(bo);
    gt_rng rng;
    gt_rng_seed_stream(&rng, s.seed, 3 * (uint64_t)n + 2);
    for (int k = 0; k < d; ++k) b->shift[k] = gt_rng_uniform(&rng);
    const int ncand = s.acq_candidates < b->ncand ? s.acq_candidates : b->ncand;
    const int cnt = screen(b, gp, acq, rd, lo, hi, d, ncand, s.acq_starts);
    const double *forced[NFORCED];
    const int nf = gt::bo_forced_starts(bo, forced);
    const int warm_evals = s.acq_evals / 4 > 1 ? s.acq_evals / 4 : 1;
    double fbest = INFINITY;
    for (int i = 0; i < nf + cnt; ++i) {
        const int slot = i < nf ? i : NFORCED + b->top[i - nf];
        double *end = b->end + (size_t)slot * DM;
        int evals = s.acq_evals;
        if (b->ended[slot]) {
            std::memcpy(b->x, end, sizeof(double) * d);
            evals = warm_evals;
        } else if (i < nf) {
            std::memcpy(b->x, forced[i], sizeof(double) * d);
        } else {
            candidate(b, rd, lo, hi, d, b->top[i - nf], b->x);
        }
        double f;
        if (gt::bo_acq_search(bo, b->x, evals, &f, nullptr) != GT_OK) continue;
        std::memcpy(end, b->x, sizeof(double) * d);
        b->ended[slot] = 1;
        if (f < fbest) {
            fbest = f;
            std::memcpy(b->xbest, b->x, sizeof(double) * d);
        }
    }
    if (!(fbest < INFINITY))  // nothing finite: the centre, as gt_bo_suggest
        for (int k = 0; k < d; ++k) b->xbest[k] = 0.5 * (lo[k] + hi[k]);
    std::memcpy(z, b->xbest, sizeof(double) * d);
    return GT_OK;
}

}  // namespace

extern "C" {

gt_status gt_bo_suggest_batch(gt_bo *bo, const double *pending_z, int n_pending, int q, double *z_out) {
    if (!bo) return GT_E_INVALID_ARG;
    if (!z_out) return fail(bo, GT_E_INVALID_ARG, "suggest_batch: z_out is NULL");
    if (n_pending < 0 || q < 1) return fail(bo, GT_E_INVALID_ARG, "suggest_batch: need n_pending >= 0 and q >= 1");
    if (n_pending > 0 && !pending_z) return fail(bo, GT_E_INVALID_ARG, "suggest_batch: pending_z is NULL with n_pending > 0");
    if (n_pending + q > GT_MAX_PENDING) return fail(bo, GT_E_CAPACITY, "suggest_batch: n_pending + q exceeds GT_MAX_PENDING");
    const int d = gt_bo_dim(bo);
    for (int i = 0; i < n_pending * d; ++i)
        if (!std::isfinite(pending_z[i])) {
            char m[96];
            std::snprintf(m, sizeof m, "suggest_batch: pending_z[%d] (point %d) is not finite", i, i / d);
            return fail(bo, GT_E_NOT_FINITE, m);
        }
    gt_gp *gp = gt_bo_gp(bo);
    gt::BoBatch *b = gt::bo_batch_of(bo);
    std::memset(b->filled, 0, sizeof(int) * (size_t)b->ncand);
    std::memset(b->ended, 0, sizeof(int) * (size_t)(NFORCED + b->ncand));
    gt_gp_fantasy_clear(gp);
    // A pending point the factor cannot take (pivot <= 0) duplicates what it already holds:
    // leaving it out changes no prediction beyond rounding.
    for (int i = 0; i < n_pending; ++i) {
        gt_status fs = gt_gp_fantasy_add(gp, pending_z + (size_t)i * d);
        (void)fs;
    }
    gt_status st = GT_OK;
    for (int i = 0; i < q && st == GT_OK; ++i) {
        st = suggest_one(bo, b, z_out + (size_t)i * d);
        if (st == GT_OK && i + 1 < q) {
            gt_status fs = gt_gp_fantasy_add(gp, z_out + (size_t)i * d);
            (void)fs;
        }
    }
    gt_gp_fantasy_clear(gp);
    if (st == GT_OK) gt::bo_set_message(bo, "");
    return st;
}

gt_status gt_bo_suggest_pending(gt_bo *bo, const double *pending_z, int n_pending, double *z_out) {
    return gt_bo_suggest_batch(bo, pending_z, n_pending, 1, z_out);
}

} /* extern "C" */
