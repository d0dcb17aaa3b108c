// gt_tuner's predicted episode: the pre-check's P[hard] on the posterior models (contract in
// gt_tuner.h, gt_tuner_set_episode).
#include <cmath>
#include <cstring>

#include "tuner_internal.hpp"

namespace {

// One noise-free episode of K on (A, B): its cost, or +inf when it leaves the limits or is
// not finite.
double predicted_cost(const gt_tuner *t, const double *A, const double *B, const double *K) {
    const int nx = t->nx, nu = t->nu;
    const gt_tuner_episode &e = t->ep;
    double x[GT_MAX_NX], xn[GT_MAX_NX], u[GT_MAX_NU];
    std::memcpy(x, e.x0, sizeof(double) * nx);
    double J = 0;
    for (int k = 0; k < e.horizon; ++k) {
        for (int i = 0; i < nx; ++i)
            if (!std::isfinite(x[i]) || x[i] < e.x_min[i] || x[i] > e.x_max[i]) return INFINITY;
        for (int i = 0; i < nu; ++i) {
            double v = 0;
            for (int j = 0; j < nx; ++j) v -= K[i * nx + j] * x[j];
            u[i] = v < e.u_min[i] ? e.u_min[i] : (v > e.u_max[i] ? e.u_max[i] : v);
        }
        for (int a = 0; a < nx; ++a)
            for (int b = 0; b < nx; ++b) J += x[a] * t->Q[a * nx + b] * x[b];
        for (int a = 0; a < nu; ++a)
            for (int b = 0; b < nu; ++b) J += u[a] * t->R[a * nu + b] * u[b];
        for (int i = 0; i < nx; ++i) {
            double v = 0;
            for (int j = 0; j < nx; ++j) v += A[i * nx + j] * x[j];
            for (int j = 0; j < nu; ++j) v += B[i * nu + j] * u[j];
            xn[i] = v;
        }
        std::memcpy(x, xn, sizeof(double) * nx);
    }
    return std::isfinite(J) ? J : INFINITY;
}

}  // namespace

extern "C" {

void gt_tuner_episode_default(gt_tuner_episode *e) {
    std::memset(e, 0, sizeof *e);
    e->horizon = 1;
    for (int i = 0; i < GT_MAX_NX; ++i) e->x_min[i] = -INFINITY, e->x_max[i] = INFINITY;
    for (int i = 0; i < GT_MAX_NU; ++i) e->u_min[i] = -INFINITY, e->u_max[i] = INFINITY;
}

gt_status gt_tuner_set_episode(gt_tuner *t, const gt_tuner_episode *e) {
    using gt_tuner_detail::setmsg;
    if (!t || !e) return GT_E_INVALID_ARG;
    if (t->asked > 0) {
        setmsg(t, "tuner: set_episode after the first ask");
        return GT_E_STATE;
    }
    if (e->horizon < 1) {
        setmsg(t, "tuner: episode horizon %d must be >= 1", e->horizon);
        return GT_E_INVALID_ARG;
    }
    for (int i = 0; i < t->nx; ++i) {
        if (!std::isfinite(e->x0[i])) {
            setmsg(t, "tuner: episode x0[%d] is not finite", i);
            return GT_E_NOT_FINITE;
        }
        if (std::isnan(e->x_min[i]) || std::isnan(e->x_max[i]) || !(e->x_min[i] < e->x_max[i])) {
            setmsg(t, "tuner: episode state limit %d: x_min %g must be below x_max %g", i, e->x_min[i], e->x_max[i]);
            return GT_E_INVALID_ARG;
        }
    }
    for (int i = 0; i < t->nu; ++i)
        if (std::isnan(e->u_min[i]) || std::isnan(e->u_max[i]) || !(e->u_min[i] < e->u_max[i])) {
            setmsg(t, "tuner: episode input limit %d: u_min %g must be below u_max %g", i, e->u_min[i], e->u_max[i]);
            return GT_E_INVALID_ARG;
        }
    t->ep = *e;
    t->has_episode = true;
    for (int i = 0; i < t->npre; ++i) t->preJ0[i] = predicted_cost(t, t->preA[i], t->preB[i], t->Kmap);
    t->msg[0] = 0;
    return GT_OK;
}

double gt_tuner_hard_fraction(const gt_tuner *t, const double *K) {
    double unstable, hard;
    if (!t || !K) return NAN;
    gt_tuner_detail::precheck_fractions(t, K, &unstable, &hard);
    return hard;
}

} /* extern "C" */

void gt_tuner_detail::precheck_fractions(const gt_tuner *t, const double *K, double *unstable,
                                         double *hard) {
    *unstable = *hard = NAN;
    if (t->npre == 0) return;
    int nu = 0, nh = 0;
    for (int i = 0; i < t->npre; ++i) {
        if (model_unstable(t, i, K)) {
            ++nu;
            ++nh;
        } else if (t->has_episode) {
            const double J = predicted_cost(t, t->preA[i], t->preB[i], K);
            nh += !std::isfinite(J) || J > GT_TUNER_HARD_COST_FACTOR * t->preJ0[i];
        }
    }
    *unstable = (double)nu / t->npre;
    if (t->has_episode) *hard = (double)nh / t->npre;
}
