// Posterior calibration by held-out multi-step prediction (contract in gt_calib.h).
#include "gaintune/gt_calib.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "calib_internal.hpp"
#include "control_eigen.hpp"

using namespace gtc;

using namespace gtc_calib;

namespace {

void say(gt_calib *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void say(gt_calib *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(c->msg, sizeof c->msg, fmt, ap);
    va_end(ap);
}

// Regularised lower incomplete gamma P(a, x) (series for x < a + 1, continued fraction else).
double gamma_p(double a, double x) {
    if (x <= 0) return 0;
    const double gln = std::lgamma(a);
    if (x < a + 1) {
        double ap = a, sum = 1.0 / a, del = sum;
        for (int n = 0; n < 500; ++n) {
            ap += 1;
            del *= x / ap;
            sum += del;
            if (std::fabs(del) < std::fabs(sum) * 1e-15) break;
        }
        return sum * std::exp(-x + a * std::log(x) - gln);
    }
    double b = x + 1 - a, cc = 1e300, dd = 1 / b, h = dd;
    for (int i = 1; i < 500; ++i) {
        double an = -i * (i - a);
        b += 2;
        dd = an * dd + b;
        if (std::fabs(dd) < 1e-300) dd = 1e-300;
        cc = b + an / cc;
        if (std::fabs(cc) < 1e-300) cc = 1e-300;
        dd = 1 / dd;
        double del = dd * cc;
        h *= del;
        if (std::fabs(del - 1) < 1e-15) break;
    }
    return 1 - std::exp(-x + a * std::log(x) - gln) * h;
}

// The checked horizons: 1, 2, 4, ... below the longest, and the longest.
void set_horizons(gt_calib *c) {
    c->nh = 0;
    for (int h = 1; h < c->s.horizon && c->nh < MAXH - 1; h *= 2) c->hs[c->nh++] = h;
    c->hs[c->nh++] = c->s.horizon;
}

}  // namespace

// Folds: episode e → e mod F when there are enough episodes, else contiguous blocks.
int gtc_calib_assign_folds(const gt_calib *c, const long *ep, int *fold, long n) {
    long neps = n ? ep[n - 1] + 1 : 0;
    int F = c->s.folds;
    if (neps >= F) {
        for (long i = 0; i < n; ++i) fold[i] = (int)(ep[i] % F);
        return F;
    }
    int b = (int)((F + neps - 1) / neps);
    while (neps * b > GT_CALIB_MAX_FOLDS) --b;
    long i = 0;
    while (i < n) {
        long j = i;
        while (j < n && ep[j] == ep[i]) ++j;
        const long L = j - i;
        for (long k = i; k < j; ++k) {
            long blk = (k - i) * b / L;
            fold[k] = (int)(ep[i] * b + (blk < b ? blk : b - 1));
        }
        i = j;
    }
    return (int)(neps * b);
}

namespace {

// The noise part of the h-step prediction error Σ_{i<h} A^i ε_{t+h−1−i} with the fold's MAP A:
// P_h = Σ_{a,b<h} A^a R(a − b) A^bᵀ, R(k) = E[ε_t ε_{t+k}ᵀ] (R(−k) = R(k)ᵀ), by
// P_{h+1} = A P_h Aᵀ + R(0) + S_h + S_hᵀ, S_h = Σ_{k=1}^{min(h,K)} A^k R(k). White residuals
// (K = 0, R(0) = E[Σ]) unless the fold was fitted on rebuilt velocities, whose prefiltered
// residuals are a moving average over L + 2 samples: then R(0..L+1) of that moving average.
void propagate_noise(gt_calib *c, int f, const gt_sysid *sid, const gt_sysid_post *post) {
    const int nx = c->nx, d = c->d;
    const double *M = c->folds[f].M;
    MatXX Am, P, R0, S;
    Am.resize(nx, nx);
    for (int r = 0; r < nx; ++r)
        for (int k = 0; k < nx; ++k) Am(r, k) = M[r * d + k];
    int K = 0;
    if (c->mode == SAMPLES && c->recon_on) K = gtc_calib_noise_lags(c, sid, M, post->Sigma_mean);
    if (K < 0) K = 0;
    if (K == 0) load(R0, post->Sigma_mean, nx, nx);
    else load(R0, c->lag, nx, nx);
    MatXX Ak = MatXX::Identity(nx, nx), AR[MAXLAG + 1];  // AR[k] = A^k R(k)
    for (int k = 1; k <= K; ++k) {
        MatXX Rk;
        load(Rk, c->lag + (long)k * nx * nx, nx, nx);
        Ak = Am * Ak;
        AR[k] = Ak * Rk;
    }
    P = R0;
    int hi = 0;
    for (int h = 1; h <= c->s.horizon && hi < c->nh; ++h) {
        if (h == c->hs[hi]) store(P, c->pnoise + ((long)f * MAXH + hi++) * nx * nx);
        S = MatXX::Zero(nx, nx);
        for (int k = 1; k <= K && k <= h; ++k) S += AR[k];
        P = Am * P * Am.transpose() + R0 + S + S.transpose();
    }
}

// Fits fold f on the other folds; draws and noise propagation.
gt_status fit_fold(gt_calib *c, int f, gt_sysid *sid, gt_sysid_post *post, gt_rng *rng) {
    Fold &fo = c->folds[f];
    fo.ok = 0;
    if (gt_sysid_init(sid, c->nx, c->nu, &c->s.sysid) != GT_OK) return GT_E_INVALID_ARG;
    if (c->mode == SAMPLES) {
        if (gtc_calib_feed_samples(c, f, sid) != GT_OK) return GT_E_DATA;
    } else {
        long prev = -2;
        for (long i = 0; i < c->n; ++i) {
            if (c->fold[i] == f) continue;
            if (prev >= 0 && (i != prev + 1 || c->ep[i] != c->ep[prev])) gt_sysid_end_episode(sid);
            if (gt_sysid_add_transition(sid, c->x + i * c->nx, c->u + i * c->nu, c->xn + i * c->nx) != GT_OK)
                return GT_E_DATA;
            prev = i;
        }
    }
    if (gt_sysid_posterior(sid, post) != GT_OK) return GT_E_DATA;
    const int nx = c->nx, d = c->d, nth = nx * d;
    std::memcpy(fo.M, post->M, sizeof(double) * nth);
    fo.train = post->transitions;
    double A[GT_MAX_NX * GT_MAX_NX], B[GT_MAX_NX * GT_MAX_NU];
    for (int j = 0; j < c->s.draws; ++j) {
        gt_sysid_sample(post, rng, A, B, nullptr);
        double *dl = c->delta + ((long)f * c->s.draws + j) * nth;
        for (int r = 0; r < nx; ++r) {
            for (int k = 0; k < nx; ++k) dl[r * d + k] = A[r * nx + k] - fo.M[r * d + k];
            for (int k = 0; k < c->nu; ++k) dl[r * d + nx + k] = B[r * c->nu + k] - fo.M[r * d + nx + k];
        }
    }
    propagate_noise(c, f, sid, post);
    fo.ok = 1;
    return GT_OK;
}

// Start states: every stride-th transition whose next horizon−1 transitions are in the same
// fold and episode (a contiguous held-out segment).
void choose_starts(gt_calib *c) {
    const int H = c->s.horizon;
    long cand = 0;
    for (int pass = 0; pass < 2; ++pass) {
        long stride = pass ? (cand + c->s.max_starts - 1) / c->s.max_starts : 1, k = 0;
        if (stride < 1) stride = 1;
        c->nstarts = 0;
        for (long i = 0; i + H <= c->n; ++i) {
            const int f = c->fold[i];
            if (!c->folds[f].ok) continue;
            if (c->fold[i + H - 1] != f || c->ep[i + H - 1] != c->ep[i]) continue;
            bool contiguous = true;  // fold ids are constant over blocks; check the run
            for (long t = i + 1; t < i + H && contiguous; ++t) contiguous = c->fold[t] == f && c->ep[t] == c->ep[i];
            if (!contiguous) continue;
            if (pass == 0) {
                ++cand;
            } else if (k++ % stride == 0 && c->nstarts < c->s.max_starts) {
                c->starts[c->nstarts] = i;
                c->start_fold[c->nstarts++] = f;
            }
        }
    }
}

// Smallest margin coverage_h − (target − slack_h) over the checked horizons at inflation cf
// (≥ 0: no horizon is significantly below the target); *worst_h gets that horizon and
// *worst_cov its coverage. slack_h = 2 binomial standard errors with n_eff = min(starts,
// transitions / h) (overlapping windows of one segment are not independent).
double coverage(gt_calib *c, double cf, double chi2, int *worst_h, double *worst_cov) {
    const int nx = c->nx, nu = c->nu, d = c->d, S = c->s.draws, nh = c->nh;
    int hits[MAXH * GT_MAX_NX] = {0};
    double th[GT_SYSID_MAX_THETA], xa[GT_MAX_NX], xb[GT_MAX_NX];
    for (int s = 0; s < c->nstarts; ++s) {
        const long i0 = c->starts[s];
        const int f = c->start_fold[s];
        const double *M = c->folds[f].M;
        for (int j = 0; j < S; ++j) {
            const double *dl = c->delta + ((long)f * S + j) * nx * d;
            for (int q = 0; q < nx * d; ++q) th[q] = M[q] + cf * dl[q];
            std::memcpy(xa, c->x + i0 * nx, sizeof(double) * nx);
            int hi = 0;
            for (int h = 1; h <= c->s.horizon && hi < nh; ++h) {
                const double *uu = c->u + (i0 + h - 1) * nu;
                for (int r = 0; r < nx; ++r) {
                    double v = 0;
                    for (int k = 0; k < nx; ++k) v += th[r * d + k] * xa[k];
                    for (int k = 0; k < nu; ++k) v += th[r * d + nx + k] * uu[k];
                    xb[r] = v;
                }
                std::memcpy(xa, xb, sizeof(double) * nx);
                if (h == c->hs[hi]) std::memcpy(c->traj + ((long)j * MAXH + hi++) * nx, xa, sizeof(double) * nx);
            }
        }
        for (int hi = 0; hi < nh; ++hi) {
            VecX mean = VecX::Zero(nx);
            for (int j = 0; j < S; ++j)
                for (int r = 0; r < nx; ++r) mean(r) += c->traj[((long)j * MAXH + hi) * nx + r];
            mean /= S;
            MatXX P;
            load(P, c->pnoise + ((long)f * MAXH + hi) * nx * nx, nx, nx);
            for (int j = 0; j < S; ++j) {
                VecX dv(nx);
                for (int r = 0; r < nx; ++r) dv(r) = c->traj[((long)j * MAXH + hi) * nx + r] - mean(r);
                P += dv * dv.transpose() / (double)(S - 1);
            }
            const double *xo = c->xn + (i0 + c->hs[hi] - 1) * nx;  // observed x_{i0 + h}
            VecX e(nx);
            for (int r = 0; r < nx; ++r) e(r) = xo[r] - mean(r);
            if (c->s.marginal) {  // each state's own interval
                for (int r = 0; r < nx; ++r) {
                    const double zz = e(r) * e(r) / P(r, r);
                    if (!std::isfinite(zz) || zz <= chi2) ++hits[hi * GT_MAX_NX + r];
                }
                continue;
            }
            Eigen::LLT<MatXX> llt(P);
            double nees = NAN;
            if (llt.info() == Eigen::Success) nees = llt.matrixL().solve(e).squaredNorm();
            if (!std::isfinite(nees) || nees <= chi2) ++hits[hi * GT_MAX_NX];  // a diverged prediction covers
        }
    }
    const double p = c->s.coverage;
    double worst = INFINITY;
    const int nch = c->s.marginal ? nx : 1;
    for (int q = 0; q < nh * nch; ++q) {
        const int hi = q / nch;
        const double cv = (double)hits[hi * GT_MAX_NX + q % nch] / c->nstarts;
        double neff = (double)c->n / c->hs[hi];
        if (neff > c->nstarts) neff = c->nstarts;
        const double margin = cv - (p - 2 * std::sqrt(p * (1 - p) / neff));
        if (margin < worst) {
            worst = margin;
            if (worst_h) *worst_h = c->hs[hi];
            if (worst_cov) *worst_cov = cv;
        }
    }
    return worst;
}

// The smallest factor in [GT_CALIB_MIN_FACTOR, 1] that still covers (coverage at 1 does), by the
// same bisection in log c.
double shrink(gt_calib *c, double chi2) {
    double lo = GT_CALIB_MIN_FACTOR, hi = 1;
    if (coverage(c, lo, chi2, nullptr, nullptr) >= 0) return lo;
    for (int it = 0; it < 40 && hi / lo > 1.01; ++it) {
        const double mid = std::sqrt(lo * hi);
        if (coverage(c, mid, chi2, nullptr, nullptr) >= 0) hi = mid;
        else lo = mid;
    }
    return hi;
}

// Transitions the full-data fit regresses on.
long train_total(const gt_calib *c) { return c->mode == SAMPLES ? gt_calib_transitions(c) : c->n; }

}  // namespace

extern "C" {

void gt_calib_settings_default(gt_calib_settings *s) {
    s->folds = GT_CALIB_DEFAULT_FOLDS;
    s->horizon = GT_CALIB_DEFAULT_HORIZON;
    s->max_starts = GT_CALIB_DEFAULT_MAX_STARTS;
    s->draws = GT_CALIB_DEFAULT_DRAWS;
    s->coverage = GT_CALIB_DEFAULT_COVERAGE;
    s->max_factor = GT_CALIB_DEFAULT_MAX_FACTOR;
    s->marginal = 0;
    s->seed = 1;
    gt_sysid_settings_default(&s->sysid);
}

gt_status gt_calib_settings_validate(const gt_calib_settings *s, const char **why) {
    const char *w = nullptr;
    if (!s) w = "settings pointer is NULL";
    else if (s->folds < 2 || s->folds > GT_CALIB_MAX_FOLDS) w = "folds must be in 2..GT_CALIB_MAX_FOLDS";
    else if (s->horizon < 1 || s->horizon > GT_CALIB_MAX_HORIZON) w = "horizon must be in 1..GT_CALIB_MAX_HORIZON";
    else if (s->max_starts < 1) w = "max_starts must be >= 1";
    else if (s->draws < 8 || s->draws > GT_CALIB_MAX_DRAWS) w = "draws must be in 8..GT_CALIB_MAX_DRAWS";
    else if (!(s->coverage > 0 && s->coverage < 1)) w = "coverage must lie in (0, 1)";
    else if (!(s->max_factor > 1) || !std::isfinite(s->max_factor)) w = "max_factor must be > 1 and finite";
    else if (s->marginal != 0 && s->marginal != 1) w = "marginal must be 0 or 1";
    if (why) *why = w ? w : "";
    return w ? GT_E_INVALID_ARG : GT_OK;
}

gt_calib *gt_calib_create(int nx, int nu, long max_transitions, const gt_calib_settings *sp,
                          gt_status *st) {
    gt_calib_settings s;
    if (sp) s = *sp;
    else gt_calib_settings_default(&s);
    gt_status v = GT_OK;
    if (nx < 1 || nx > GT_MAX_NX || nu < 1 || nu > GT_MAX_NU) v = GT_E_DIMENSION;
    else if (max_transitions < 2 || gt_calib_settings_validate(&s, nullptr) != GT_OK ||
             gt_sysid_settings_validate(&s.sysid, nx) != GT_OK) v = GT_E_INVALID_ARG;
    if (v != GT_OK) {
        if (st) *st = v;
        return nullptr;
    }
    gt_calib *c = static_cast<gt_calib *>(std::calloc(1, sizeof(gt_calib)));
    const int d = nx + nu;
    const long nth = (long)nx * d;
    if (c) {
        c->x = static_cast<double *>(std::malloc(sizeof(double) * max_transitions * nx));
        c->xn = static_cast<double *>(std::malloc(sizeof(double) * max_transitions * nx));
        c->u = static_cast<double *>(std::malloc(sizeof(double) * max_transitions * nu));
        c->ep = static_cast<long *>(std::malloc(sizeof(long) * max_transitions));
        c->fold = static_cast<int *>(std::malloc(sizeof(int) * max_transitions));
        c->starts = static_cast<long *>(std::malloc(sizeof(long) * s.max_starts));
        c->start_fold = static_cast<int *>(std::malloc(sizeof(int) * s.max_starts));
        c->folds = static_cast<Fold *>(std::calloc(GT_CALIB_MAX_FOLDS, sizeof(Fold)));
        c->delta = static_cast<double *>(std::malloc(sizeof(double) * GT_CALIB_MAX_FOLDS * s.draws * nth));
        c->pnoise = static_cast<double *>(std::malloc(sizeof(double) * GT_CALIB_MAX_FOLDS * MAXH * nx * nx));
        c->traj = static_cast<double *>(std::malloc(sizeof(double) * s.draws * MAXH * nx));
        c->lag = static_cast<double *>(std::malloc(sizeof(double) * (MAXLAG + 1) * nx * nx));
        c->sx = static_cast<double *>(std::malloc(sizeof(double) * max_transitions * nx));
        c->su = static_cast<double *>(std::malloc(sizeof(double) * max_transitions * nu));
        c->sep = static_cast<long *>(std::malloc(sizeof(long) * max_transitions));
        c->sfold = static_cast<int *>(std::malloc(sizeof(int) * max_transitions));
    }
    if (!c || !c->x || !c->xn || !c->u || !c->ep || !c->fold || !c->starts || !c->start_fold ||
        !c->folds || !c->delta || !c->pnoise || !c->traj || !c->lag || !c->sx || !c->su ||
        !c->sep || !c->sfold) {
        gt_calib_destroy(c);
        if (st) *st = GT_E_CAPACITY;
        return nullptr;
    }
    c->draws_cap = s.draws;
    c->starts_cap = s.max_starts;
    c->nx = nx;
    c->nu = nu;
    c->d = d;
    c->cap = max_transitions;
    gt_status ss = gt_calib_set_settings(c, &s);
    (void)ss;  // validated above
    gt_calib_reset(c);
    if (st) *st = GT_OK;
    return c;
}

gt_status gt_calib_set_settings(gt_calib *c, const gt_calib_settings *s) {
    const char *why = nullptr;
    if (!c || !s) return GT_E_INVALID_ARG;
    if (gt_calib_settings_validate(s, &why) != GT_OK || gt_sysid_settings_validate(&s->sysid, c->nx) != GT_OK) {
        say(c, "calib: settings: %s", why && *why ? why : "sysid settings are invalid");
        return GT_E_INVALID_ARG;
    }
    if (s->draws > c->draws_cap || s->max_starts > c->starts_cap) {
        say(c, "calib: settings need %d draws and %d starts; the store was made for %d and %d", s->draws,
            s->max_starts, c->draws_cap, c->starts_cap);
        return GT_E_INVALID_ARG;
    }
    c->s = *s;
    set_horizons(c);
    return GT_OK;
}

void gt_calib_destroy(gt_calib *c) {
    if (!c) return;
    std::free(c->x);
    std::free(c->xn);
    std::free(c->u);
    std::free(c->ep);
    std::free(c->fold);
    std::free(c->starts);
    std::free(c->start_fold);
    std::free(c->folds);
    std::free(c->delta);
    std::free(c->pnoise);
    std::free(c->traj);
    std::free(c->lag);
    std::free(c->sx);
    std::free(c->su);
    std::free(c->sep);
    std::free(c->sfold);
    std::free(c);
}

void gt_calib_reset(gt_calib *c) {
    c->n = 0;
    c->ns = 0;
    c->mode = EMPTY;
    c->episode = 0;
    c->ep_open = 0;
    c->msg[0] = 0;
}

gt_status gt_calib_add_transition(gt_calib *c, const double *x, const double *u, const double *x_next) {
    if (!c || !x || !u || !x_next) return GT_E_INVALID_ARG;
    if (c->mode == SAMPLES) {
        say(c, "calib: the store holds raw samples; a transition cannot join them (reset first)");
        return GT_E_STATE;
    }
    if (c->n >= c->cap) {
        say(c, "calib: all %ld transitions of the store are used", c->cap);
        return GT_E_CAPACITY;
    }
    if (!all_finite(x, c->nx) || !all_finite(u, c->nu) || !all_finite(x_next, c->nx)) {
        say(c, "calib: transition %ld has a non-finite entry", c->n);
        return GT_E_NOT_FINITE;
    }
    std::memcpy(c->x + c->n * c->nx, x, sizeof(double) * c->nx);
    std::memcpy(c->u + c->n * c->nu, u, sizeof(double) * c->nu);
    std::memcpy(c->xn + c->n * c->nx, x_next, sizeof(double) * c->nx);
    c->ep[c->n++] = c->episode;
    c->ep_open = 1;
    c->mode = TRANSITIONS;
    return GT_OK;
}

void gt_calib_end_episode(gt_calib *c) {
    if (c && c->ep_open) {
        ++c->episode;
        c->ep_open = 0;
    }
}

int gt_calib_nx(const gt_calib *c) { return c ? c->nx : 0; }
int gt_calib_nu(const gt_calib *c) { return c ? c->nu : 0; }

gt_status gt_calib_run(gt_calib *c, gt_calib_result *out) {
    if (!c || !out) return GT_E_INVALID_ARG;
    std::memset(out, 0, sizeof *out);
    if (c->mode == SAMPLES) c->nfolds = gtc_calib_build_heldout(c);
    if (c->n < 2) {
        say(c, "calib: %ld transitions; need data to hold out", c->mode == SAMPLES ? gt_calib_transitions(c) : c->n);
        return GT_E_DATA;
    }
    if (c->mode != SAMPLES) c->nfolds = gtc_calib_assign_folds(c, c->ep, c->fold, c->n);
    // Short held-out segments: predict as far as the longest one reaches (>= 2 steps).
    const int horizon = c->s.horizon;
    long longest = 0;
    for (long i = 0, len = 0; i < c->n; ++i) {
        len = (i > 0 && c->fold[i] == c->fold[i - 1] && c->ep[i] == c->ep[i - 1]) ? len + 1 : 1;
        if (len > longest) longest = len;
    }
    if (longest < c->s.horizon && longest >= 2) {
        c->s.horizon = (int)longest;
        set_horizons(c);
    }
    gt_sysid sid;
    gt_sysid_post post;
    gt_rng rng;
    gt_rng_seed(&rng, c->s.seed);
    int fitted = 0;
    double train = 0;
    for (int f = 0; f < c->nfolds; ++f)
        if (fit_fold(c, f, &sid, &post, &rng) == GT_OK) {
            ++fitted;
            train += (double)c->folds[f].train;
        }
    if (fitted == 0) {
        c->s.horizon = horizon;
        set_horizons(c);
        say(c, "calib: no fold could be identified without its held-out part (%d folds, %ld transitions)",
            c->nfolds, c->n);
        return GT_E_DATA;
    }
    choose_starts(c);
    out->horizon = c->s.horizon;
    if (c->nstarts == 0) {
        c->s.horizon = horizon;
        set_horizons(c);
        say(c, "calib: no held-out segment of 2 or more steps in %d folds", c->nfolds);
        return GT_E_DATA;
    }
    const double chi2 = gt_calib_chi2_quantile(c->s.marginal ? 1 : c->nx, c->s.coverage);
    int wh = 1;
    double cov = NAN, lo = 1;
    const double m_lo = coverage(c, 1.0, chi2, &wh, &cov);
    out->coverage_raw = cov;
    double f = 1;
    if (m_lo < 0) {
        double hi = c->s.max_factor, cov_hi = NAN;
        if (coverage(c, hi, chi2, &wh, &cov_hi) < 0) {
            out->capped = 1;
            f = hi, cov = cov_hi;
        } else {
            for (int it = 0; it < 40 && hi / lo > 1.01; ++it) {  // bisection in log c
                double mid = std::sqrt(lo * hi), cm = NAN;
                int w2 = 1;
                if (coverage(c, mid, chi2, &w2, &cm) >= 0) hi = mid, cov_hi = cm, wh = w2;
                else lo = mid;
            }
            f = hi, cov = cov_hi;
        }
    }
    // Full-data posterior: spread² ∝ 1/T, the bias part of c² does not shrink.
    const double r = (double)train_total(c) / (train / fitted);
    out->fold_factor = f;
    out->factor = std::sqrt(1 + (f * f - 1) * r);
    out->factor_unclamped = m_lo < 0 ? out->factor : shrink(c, chi2);
    out->coverage = cov;
    out->worst_horizon = wh;
    out->folds = fitted;
    out->predictions = c->nstarts;
    c->s.horizon = horizon;
    set_horizons(c);
    c->msg[0] = 0;
    return GT_OK;
}

void gt_calib_sample(const gt_sysid_post *p, double factor, gt_rng *rng, double *A, double *B) {
    gt_sysid_sample(p, rng, A, B, nullptr);
    const int nx = p->nx, nu = p->nu, d = p->d;
    for (int r = 0; r < nx; ++r) {
        for (int k = 0; k < nx; ++k) A[r * nx + k] = p->M[r * d + k] + factor * (A[r * nx + k] - p->M[r * d + k]);
        for (int k = 0; k < nu; ++k) B[r * nu + k] = p->M[r * d + nx + k] + factor * (B[r * nu + k] - p->M[r * d + nx + k]);
    }
}

int gt_calib_sampler_fn(void *user, gt_rng *rng, double *A, double *B) {
    const gt_calib_sampler *s = static_cast<const gt_calib_sampler *>(user);
    if (!s || !s->post) return 1;
    gt_calib_sample(s->post, s->factor, rng, A, B);
    return 0;
}

double gt_calib_chi2_quantile(int k, double p) {
    if (k < 1 || !(p > 0 && p < 1)) return NAN;
    double lo = 0, hi = k + 10 * std::sqrt(2.0 * k) + 50;
    while (gamma_p(0.5 * k, 0.5 * hi) < p) hi *= 2;
    for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
        double mid = 0.5 * (lo + hi);
        if (gamma_p(0.5 * k, 0.5 * mid) < p) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

const char *gt_calib_message(const gt_calib *c) { return c ? c->msg : "calib is NULL"; }

}  // extern "C"
