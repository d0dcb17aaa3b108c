// Private to lib/src: the calibration store shared by calib.cpp (folds, fits, coverage) and
// calib_recon.cpp (raw samples of encoder logs, their held-out transitions and residual lags).
#ifndef GT_CALIB_INTERNAL_HPP
#define GT_CALIB_INTERNAL_HPP
#include "gaintune/gt_calib.h"

namespace gtc_calib {
constexpr int MAXH = 8;                       // horizons checked: 1, 2, 4, ..., and the longest
constexpr int MAXLAG = GT_SYSID_RING_CAP - 1; // residual lags of a rebuilt log: up to L + 1
enum Mode { EMPTY = 0, TRANSITIONS = 1, SAMPLES = 2 };

struct Fold {
    int ok;                 // 1: fitted
    long train;             // transitions fitted
    double M[GT_SYSID_MAX_THETA];
};
}  // namespace gtc_calib

struct gt_calib {
    gt_calib_settings s;
    int draws_cap, starts_cap;  // what create allocated for
    int nx, nu, d;
    long cap, n;         // capacity; transitions (stored, or in SAMPLES mode held out at run)
    long episode;        // current episode number
    int ep_open;         // the current episode has data
    int mode;            // gtc_calib::Mode: what was added since reset
    int recon_on;        // SAMPLES: the fold fits and held-out states use recon
    gt_sysid_recon recon;
    long ns;             // raw samples (SAMPLES)
    double *sx, *su;     // ns × nx, ns × nu raw samples
    long *sep;           // episode of each sample
    int *sfold;          // fold of each sample (run)
    double *x, *u, *xn;  // n × nx, n × nu, n × nx
    long *ep;            // episode (SAMPLES: held-out segment) of each transition
    int *fold;           // fold of each transition (run)
    long *starts;        // chosen start transitions (run)
    int *start_fold;
    gtc_calib::Fold *folds; // GT_CALIB_MAX_FOLDS
    double *delta;       // folds × draws × nx·d: draw − M
    double *pnoise;      // folds × MAXH × nx²: process-noise covariance at each checked horizon
    double *traj;        // draws × MAXH × nx scratch
    double *lag;         // (MAXLAG + 1) × nx² residual autocovariances of one fold (scratch)
    int hs[gtc_calib::MAXH], nh;  // the checked horizons
    int nstarts, nfolds;
    char msg[GT_CALIB_MESSAGE_CAP];
};

// calib.cpp: folds over n items with episode ids ep (e mod F, or blocks); returns the count.
int gtc_calib_assign_folds(const gt_calib *c, const long *ep, int *fold, long n);
// calib_recon.cpp (SAMPLES): sample folds, then the held-out transitions of every fold's
// segments (the prefiltered states) into x, u, xn, ep, fold, n; returns the fold count.
int gtc_calib_build_heldout(gt_calib *c);
// Feeds the raw samples outside fold f to sid (initialised, recon set), segment by segment.
gt_status gtc_calib_feed_samples(gt_calib *c, int f, gt_sysid *sid);
// R(k) = E[ε_t ε_{t+k}ᵀ], k = 0..K = L + 1, of the prefiltered one-step residuals under
// [A B] = M when the raw model's innovations are white: the innovations through F plus the
// positions' quantisation (step as sid estimated it) through the rebuild, with the innovation
// covariance that makes R(0) = Sigma. Into c->lag; returns K (−1 on a numerical failure).
int gtc_calib_noise_lags(gt_calib *c, const gt_sysid *sid, const double *M, const double *Sigma);
#endif
