// sim_task: the four tasks (values and reasons in sim/README.md), nominal LQR, reference rollout.
#include "sim_task.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "fwi_ctrl.h"
#include "fwi_proto.h"
#include "gaintune/gt_lqr.h"
#include "sim_cartpole.h"

namespace {
constexpr double kDeg = M_PI / 180.0;

void diag(double *M, int n, const double *d) {
    for (int i = 0; i < n * n; ++i) M[i] = 0;
    for (int i = 0; i < n; ++i) M[i * n + i] = d[i];
}
void limits(sim_task *t, const double *xmax) {
    for (int i = 0; i < t->nx; ++i) {
        t->x_max[i] = xmax[i];
        t->x_min[i] = -xmax[i];
    }
}

void disk(sim_task *t) {
    t->nx = 2, t->nu = 1;
    t->dt = 0.01;
    t->horizon = 200;
    t->substep = 2e-3;
    t->x0[0] = 90 * kDeg;
    const double q[] = {1.0, 1e-3}, r[] = {1e-3}, xm[] = {180 * kDeg, 200.0};
    diag(t->Q, 2, q);
    diag(t->R, 1, r);
    limits(t, xm);
    t->u_min[0] = -10, t->u_max[0] = 10;
}

void furuta(sim_task *t) {
    t->nx = 4, t->nu = 1;
    t->dt = 0.004;
    t->horizon = 1250;
    t->substep = 4e-3;
    t->x0[0] = 45 * kDeg;
    const double q[] = {1.0, 1.0, 0.01, 0.01}, r[] = {0.1};
    const double xm[] = {150 * kDeg, 40 * kDeg, 60.0, 80.0};
    diag(t->Q, 4, q);
    diag(t->R, 1, r);
    limits(t, xm);
    t->u_min[0] = -10, t->u_max[0] = 10;
}

void cartpole(sim_task *t) {
    t->nx = 4, t->nu = 1;
    t->dt = 0.02;
    t->horizon = 250;
    t->substep = 4e-3;
    t->x0[1] = 45 * kDeg;
    t->x0[2] = 2.0;
    const double q[] = {10, 10, 1, 1}, r[] = {1.0}, xm[] = {10.0, 90 * kDeg, 20.0, 20.0};
    diag(t->Q, 4, q);
    diag(t->R, 1, r);
    limits(t, xm);
    t->u_min[0] = -SIM_CARTPOLE_F_MAX, t->u_max[0] = SIM_CARTPOLE_F_MAX;
}

void quadcopter(sim_task *t) {
    t->nx = 12, t->nu = 4;
    t->dt = 0.01;
    t->horizon = 500;
    t->substep = 2e-3;
    t->x0[0] = 2.0;
    t->x0[6] = 30 * kDeg;
    t->x0[7] = 30 * kDeg;
    const double q[] = {1, 1, 1, 0.1, 0.1, 0.1, 1, 1, 1, 0.01, 0.01, 0.01};
    const double r[] = {1e-5, 1e-5, 1e-5, 1e-5};
    const double xm[] = {6, 6, 6, 20, 20, 20, 80 * kDeg, 80 * kDeg, 180 * kDeg, 30, 30, 30};
    diag(t->Q, 12, q);
    diag(t->R, 4, r);
    limits(t, xm);
    const double wh = std::sqrt(0.5 * 9.81 / (4 * 3e-6));
    for (int i = 0; i < 4; ++i) t->u_min[i] = -wh, t->u_max[i] = 1000.0 - wh;
}
}  // namespace

extern "C" {

const char *const *sim_task_names(void) { return sim_plant_names(); }

gt_status sim_task_get(const char *name, sim_task *out) {
    if (!name || !out) return GT_E_INVALID_ARG;
    sim_task t;
    std::memset(&t, 0, sizeof t);
    const char *base = sim_plant_base_name(name);  // a real-Qube variant has its plant's task
    if (!base) return GT_E_INVALID_ARG;
    if (!std::strcmp(base, "disk")) disk(&t);
    else if (!std::strcmp(base, "furuta")) furuta(&t);
    else if (!std::strcmp(base, "cartpole")) cartpole(&t);
    else quadcopter(&t);
    std::snprintf(t.name, sizeof t.name, "%s", name);
    *out = t;
    return GT_OK;
}

gt_status sim_task_make_plant(const sim_task *t, const sim_plant_settings *s, sim_plant **out) {
    if (!t) return GT_E_INVALID_ARG;
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    if (s) ps = *s;
    ps.substep = t->substep;
    return sim_plant_create(t->name, &ps, out);
}

static gt_status check_pair(const sim_task *t, const sim_plant *p) {
    if (!t || !p) return GT_E_INVALID_ARG;
    if (std::strcmp(t->name, sim_plant_name(p)) || sim_plant_nx(p) != t->nx ||
        sim_plant_nu(p) != t->nu)
        return GT_E_DIMENSION;
    return GT_OK;
}

gt_status sim_task_linearize(const sim_task *t, sim_plant *p, double *A, double *B) {
    gt_status st = check_pair(t, p);
    if (st != GT_OK) return st;
    return sim_plant_linearize(p, nullptr, nullptr, t->dt, A, B);
}

gt_status sim_task_nominal_lqr(const sim_task *t, sim_plant *p, double *K, char *detail) {
    double A[SIM_MAX_NX * SIM_MAX_NX], B[SIM_MAX_NX * SIM_MAX_NU];
    gt_status st = sim_task_linearize(t, p, A, B);
    if (st != GT_OK) {
        if (detail) std::snprintf(detail, 160, "linearisation of %s failed: %s", t ? t->name : "?", gt_strerror(st));
        return st;
    }
    gt_lqr_info info;
    st = gt_dlqr(t->nx, t->nu, A, B, t->Q, t->R, K, nullptr, &info);
    if (st != GT_OK && detail) std::snprintf(detail, 160, "dlqr on %s: %.120s", t->name, info.message);
    return st;
}

gt_status sim_task_rollout(const sim_task *t, sim_plant *p, const double *K, uint64_t seed,
                           sim_episode_result *out) {
    return sim_task_rollout_sensed(t, p, K, seed, nullptr, out);
}

gt_status sim_task_rollout_sensed(const sim_task *t, sim_plant *p, const double *K, uint64_t seed,
                                  const sim_sensor_settings *ss, sim_episode_result *out) {
    return sim_task_rollout_traced(t, p, K, seed, ss, out, nullptr);
}

gt_status sim_task_rollout_traced(const sim_task *t, sim_plant *p, const double *K, uint64_t seed,
                                  const sim_sensor_settings *ss, sim_episode_result *out,
                                  sim_episode_trace *tr) {
    gt_status st = check_pair(t, p);
    if (st != GT_OK) return st;
    if (!K || !out || (tr && (!tr->x || !tr->u || tr->cap < 0))) return GT_E_INVALID_ARG;
    if (tr) tr->n = 0;
    const int nx = t->nx, nu = t->nu;
    for (int i = 0; i < nx * nu; ++i)
        if (!std::isfinite(K[i])) return GT_E_NOT_FINITE;
    sim_sensor sens;
    st = sim_sensor_init(&sens, p, t->dt, ss);
    if (st != GT_OK) return st;
    sim_plant_seed(p, seed);
    st = sim_plant_reset(p, t->x0);
    if (st != GT_OK) return st;
    sim_sensor_reset(&sens, p, t->x0);
    sim_episode_result r;
    std::memset(&r, 0, sizeof r);
    double y[SIM_MAX_NX], u[SIM_MAX_NU];
    for (int k = 0; k < t->horizon; ++k) {
        // Tick 0 runs from exactly x0, as fwi_ctrl does after its teleport hook.
        if (k == 0) std::memcpy(y, t->x0, sizeof(double) * nx);
        else (void)sim_sensor_read(&sens, p, y);  // non-finite: y is NaN, the check aborts
        if (fwi_cost_budget_passed(t->cost_budget, r.cost)) {
            r.abort_reason = FWI_REASON_COST_BUDGET;
            break;
        }
        int bad = 0, out_of = 0;
        for (int i = 0; i < nx; ++i) {
            if (!std::isfinite(y[i])) bad = 1;
            else if (y[i] < t->x_min[i] || y[i] > t->x_max[i]) out_of = 1;
        }
        if (bad || out_of) {
            r.abort_reason = bad ? FWI_REASON_BAD_MEASUREMENT : FWI_REASON_STATE_LIMIT;
            break;
        }
        // Same arithmetic, in the same order, as fwi_ctrl (bit-identical costs).
        for (int i = 0; i < nu; ++i) {
            double v = 0;
            for (int j = 0; j < nx; ++j) v += K[i * nx + j] * y[j];
            v = -v;
            if (v != v) v = 0;  // NaN from inf·0 in an extreme state: fwi_ctrl outputs 0
            u[i] = v < t->u_min[i] ? t->u_min[i] : (v > t->u_max[i] ? t->u_max[i] : v);
        }
        double c = 0;
        for (int a = 0; a < nx; ++a) {
            double qa = 0;
            for (int b = 0; b < nx; ++b) qa += t->Q[a * nx + b] * y[b];
            c += y[a] * qa;
        }
        for (int a = 0; a < nu; ++a) {
            double ra = 0;
            for (int b = 0; b < nu; ++b) ra += t->R[a * nu + b] * u[b];
            c += u[a] * ra;
        }
        r.cost += c;
        r.steps++;
        if (tr && tr->n < tr->cap) {
            std::memcpy(tr->x + (size_t)tr->n * nx, y, sizeof(double) * nx);
            std::memcpy(tr->u + (size_t)tr->n * nu, u, sizeof(double) * nu);
            tr->n++;
        }
        // A diverged step leaves a non-finite observation: the next tick aborts on it.
        if (sim_plant_step(p, u, t->dt) != GT_OK) {
        }
    }
    // Completed: the report carries the measurement of tick H; aborted: that of the abort tick.
    if (r.abort_reason == 0) (void)sim_sensor_read(&sens, p, y);
    for (int i = 0; i < nx; ++i) r.x_final[i] = y[i];
    bool finite = true;
    for (int i = 0; i < nx; ++i) finite &= std::isfinite(y[i]) != 0;
    if (tr && finite && tr->n < tr->cap) {
        std::memcpy(tr->x + (size_t)tr->n * nx, y, sizeof(double) * nx);
        for (int i = 0; i < nu; ++i) tr->u[(size_t)tr->n * nu + i] = 0;
        tr->n++;
    }
    *out = r;
    return GT_OK;
}

}  // extern "C"
