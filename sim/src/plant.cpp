// sim_plant C facade: validation, stepping, noise, encoders, finite-difference linearisation.
#include "plant_impl.h"

#include "fwi_est.h"
#include "fwi_qube.h"
#include "qube.h"

#include <cmath>
#include <cstring>
#include <mutex>

namespace {
std::once_flag ode_once;
void ode_init() {
    dInitODE2(0);
    dAllocateODEDataForThread(dAllocateMaskAll);
}
bool finite_all(const double *v, int n) {
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(v[i])) return false;
    return true;
}

// The real-Qube variants: name, the paper plant it is built on, the input delay.
struct variant {
    const char *name, *base;
    int input_delay;
};
const variant kVariants[] = {
    {"disk-real", "disk", 0},
    {"furuta-real", "furuta", 0},
    {"disk-real-spi", "disk", 1},
    {"furuta-real-spi", "furuta", 1},
};

bool real_effects_on(const sim_plant_settings *s) {
    bool on = s->deadband != 0 || s->input_delay != 0;
    for (int j = 0; j < SIM_MAX_JOINTS; ++j) on |= s->coulomb[j] != 0;
    return on;
}

bool any_friction(const sim_plant *p) {
    for (int j = 0; j < p->njoints; ++j)
        if (p->coulomb[j] > 0) return true;
    return false;
}
}  // namespace

void sim::unwrapper::update(double raw_now) {
    double d = raw_now - raw;
    if (d > M_PI) d -= 2 * M_PI;
    if (d < -M_PI) d += 2 * M_PI;
    cont += d;
    raw = raw_now;
}

sim_plant::sim_plant(const char *name_, int nx_, int nu_, int nq_, int nw_)
    : name(name_), nx(nx_), nu(nu_), nq(nq_), nw(nw_), njoints(nq_), world(nullptr),
      substep_default(1e-3), substep(1e-3), noise_scale(1.0), deadband(0), input_delay(0), t(0) {
    std::call_once(ode_once, ode_init);
    // Threads other than the first need their own ODE data; harmless when already allocated.
    dAllocateODEDataForThread(dAllocateMaskAll);
    world = dWorldCreate();
    dWorldSetGravity(world, 0, 0, -9.81);
    dWorldSetAutoDisableFlag(world, 0);
    // Joint drift correction: ODE's defaults (ERP 0.2, CFM 1e-10 in double) keep the chains tight.
    std::memset(sigma, 0, sizeof sigma);
    std::memset(u_min, 0, sizeof u_min);
    std::memset(u_max, 0, sizeof u_max);
    std::memset(u_applied, 0, sizeof u_applied);
    std::memset(u_actuator, 0, sizeof u_actuator);
    std::memset(u_prev, 0, sizeof u_prev);
    std::memset(coulomb, 0, sizeof coulomb);
    gt_rng_seed(&rng, 0);
}

sim_plant::~sim_plant() {
    if (world) dWorldDestroy(world);
}

extern "C" {

void sim_plant_settings_default(sim_plant_settings *s) {
    s->substep = 0.0;
    s->noise_scale = 1.0;
    s->seed = 0;
    s->deadband = 0.0;
    for (int j = 0; j < SIM_MAX_JOINTS; ++j) s->coulomb[j] = 0.0;
    s->input_delay = 0;
}

void sim_plant_settings_real(sim_plant_settings *s) {
    s->deadband = SIM_REAL_DEADBAND_V;
    s->coulomb[0] = SIM_REAL_COULOMB_ARM;
    s->coulomb[1] = SIM_REAL_COULOMB_PENDULUM;
    s->input_delay = 0;
}

gt_status sim_plant_settings_validate(const sim_plant_settings *s) {
    if (!s) return GT_E_INVALID_ARG;
    if (!std::isfinite(s->substep) || !std::isfinite(s->noise_scale) || !std::isfinite(s->deadband))
        return GT_E_NOT_FINITE;
    if (s->substep < 0 || s->substep > 0.1 || s->noise_scale < 0) return GT_E_INVALID_ARG;
    if (s->deadband < 0 || s->deadband > 10 || (s->input_delay != 0 && s->input_delay != 1))
        return GT_E_INVALID_ARG;
    for (int j = 0; j < SIM_MAX_JOINTS; ++j) {
        if (!std::isfinite(s->coulomb[j])) return GT_E_NOT_FINITE;
        if (s->coulomb[j] < 0 || s->coulomb[j] > 0.1) return GT_E_INVALID_ARG;
    }
    return GT_OK;
}

const char *const *sim_plant_names(void) {
    static const char *const names[] = {"disk", "furuta", "cartpole", "quadcopter", nullptr};
    return names;
}

const char *const *sim_plant_variant_names(void) {
    static const char *const names[] = {kVariants[0].name, kVariants[1].name, kVariants[2].name,
                                        kVariants[3].name, nullptr};
    return names;
}

const char *sim_plant_base_name(const char *name) {
    if (!name) return nullptr;
    for (const char *const *n = sim_plant_names(); *n; ++n)
        if (!std::strcmp(name, *n)) return *n;
    for (const variant &v : kVariants)
        if (!std::strcmp(name, v.name)) return v.base;
    return nullptr;
}

gt_status sim_plant_create(const char *name, const sim_plant_settings *s, sim_plant **out) {
    if (!name || !out) return GT_E_INVALID_ARG;
    sim_plant_settings d;
    sim_plant_settings_default(&d);
    if (s) d = *s;
    const char *base = sim_plant_base_name(name), *variant_name = nullptr;
    for (const variant &v : kVariants)
        if (!std::strcmp(name, v.name)) {
            sim_plant_settings_real(&d);
            d.input_delay = v.input_delay;
            variant_name = v.name;
        }
    gt_status st = sim_plant_settings_validate(&d);
    if (st != GT_OK) return st;
    sim_plant *p = nullptr;
    if (!base) return GT_E_INVALID_ARG;
    if (!std::strcmp(base, "disk")) p = sim::make_disk();
    else if (!std::strcmp(base, "furuta")) p = sim::make_furuta();
    else if (!std::strcmp(base, "cartpole")) p = sim::make_cartpole();
    else p = sim::make_quadcopter();
    if (p->njoints == 0 && real_effects_on(&d)) {
        delete p;
        return GT_E_INVALID_ARG;
    }
    if (variant_name) p->name = variant_name;
    p->substep = d.substep > 0 ? d.substep : p->substep_default;
    p->noise_scale = d.noise_scale;
    gt_rng_seed(&p->rng, d.seed);
    p->deadband = d.deadband;
    p->input_delay = d.input_delay;
    for (int j = 0; j < p->njoints; ++j) p->coulomb[j] = d.coulomb[j];
    if (any_friction(p)) p->set_friction(p->coulomb);
    double zero[SIM_MAX_NX] = {0};
    st = sim_plant_reset(p, zero);
    if (st != GT_OK) {
        delete p;
        return st;
    }
    *out = p;
    return GT_OK;
}

void sim_plant_destroy(sim_plant *p) { delete p; }

const char *sim_plant_name(const sim_plant *p) { return p->name; }
int sim_plant_nx(const sim_plant *p) { return p->nx; }
int sim_plant_nu(const sim_plant *p) { return p->nu; }
double sim_plant_default_substep(const sim_plant *p) { return p->substep_default; }

void sim_plant_input_limits(const sim_plant *p, double *u_min, double *u_max) {
    for (int i = 0; i < p->nu; ++i) {
        if (u_min) u_min[i] = p->u_min[i];
        if (u_max) u_max[i] = p->u_max[i];
    }
}

int sim_plant_params(const sim_plant *p, const sim_param **out) { return p->params(out); }

int sim_plant_noise_std(const sim_plant *p, double *sigma) {
    for (int i = 0; i < p->nw; ++i) sigma[i] = p->sigma[i];
    return p->nw;
}

void sim_plant_seed(sim_plant *p, uint64_t seed) { gt_rng_seed(&p->rng, seed); }

gt_status sim_plant_set_noise_scale(sim_plant *p, double noise_scale) {
    if (!std::isfinite(noise_scale)) return GT_E_NOT_FINITE;
    if (noise_scale < 0) return GT_E_INVALID_ARG;
    p->noise_scale = noise_scale;
    return GT_OK;
}

gt_status sim_plant_reset(sim_plant *p, const double *x0) {
    if (!x0) return GT_E_INVALID_ARG;
    if (!finite_all(x0, p->nx)) return GT_E_NOT_FINITE;
    gt_status st = p->check_state(x0);
    if (st != GT_OK) return st;
    p->set_state(x0);
    p->t = 0;
    for (int i = 0; i < p->nu; ++i) p->u_applied[i] = p->u_actuator[i] = p->u_prev[i] = 0;
    return GT_OK;
}

gt_status sim_plant_step(sim_plant *p, const double *u, double dt) {
    if (!u) return GT_E_INVALID_ARG;
    if (!finite_all(u, p->nu)) return GT_E_NOT_FINITE;
    if (!std::isfinite(dt)) return GT_E_NOT_FINITE;
    if (dt <= 0 || dt > 1.0) return GT_E_INVALID_ARG;
    double us[SIM_MAX_NU], w[SIM_MAX_NX] = {0};
    for (int i = 0; i < p->nu; ++i) {
        us[i] = u[i] < p->u_min[i] ? p->u_min[i] : (u[i] > p->u_max[i] ? p->u_max[i] : u[i]);
        if (p->input_delay) {
            const double now = us[i];
            us[i] = p->u_prev[i];
            p->u_prev[i] = now;
        }
        p->u_applied[i] = us[i];
        if (p->deadband > 0) {
            const double m = std::fabs(us[i]) - p->deadband;
            us[i] = m > 0 ? std::copysign(m, us[i]) : 0.0;
        }
        p->u_actuator[i] = us[i];
    }
    if (p->noise_scale > 0)
        for (int i = 0; i < p->nw; ++i) w[i] = p->noise_scale * p->sigma[i] * gt_rng_normal(&p->rng);
    int n = (int)std::ceil(dt / p->substep - 1e-9);
    if (n < 1) n = 1;
    const double h = dt / n;
    for (int k = 0; k < n; ++k) {
        p->add_forces(us, w);
        dWorldStep(p->world, h);
        p->after_substep();
    }
    p->t += dt;
    double x[SIM_MAX_NX];
    p->get_state(x);
    return finite_all(x, p->nx) ? GT_OK : GT_E_NOT_FINITE;
}

void sim_plant_state(const sim_plant *p, double *x) { p->get_state(x); }
int sim_plant_is_qube(const sim_plant *p) { return p->nq > 0; }

gt_status sim_plant_qube_frame(const sim_plant *p, uint8_t *buf, size_t cap) {
    if (!p || !buf || p->nq == 0 || cap < FWI_QUBE_FRAME_LEN) return GT_E_INVALID_ARG;
    double x[SIM_MAX_NX];
    p->get_state(x);
    if (!finite_all(x, p->nx)) return GT_E_NOT_FINITE;
    // The device counts as the default Qube estimator expects (the rig's conventions).
    fwi_est_settings q;
    fwi_est_settings_qube(&q, p->nq, 1.0);
    fwi_qube_status s;
    std::memset(&s, 0, sizeof s);
    s.module_id = FWI_QUBE_MODULE_ID;
    for (int c = 0; c < p->nq; ++c) s.enc[c] = fwi_est_counts(&q, c, x[c]);
    const double counts_per_rad = FWI_QUBE_COUNTS_PER_REV / (2 * M_PI);
    s.tach = fwi_qube_tach_encode(q.ch[0].sign * q.tach_sign * x[p->nq] * counts_per_rad);
    s.status = 0;
    // Current sense (datasheet): raw = 8190 + 9828 · I, I = (V − km ω) / Rm, V at the motor.
    const double amps = (p->u_actuator[0] - sim::qube::km * x[p->nq]) / sim::qube::Rm;
    s.current_raw = (uint16_t)std::fmin(65535.0, std::fmax(0.0, std::nearbyint(8190 + 9828 * amps)));
    return fwi_qube_pack_status(&s, buf, cap) == FWI_QUBE_FRAME_LEN ? GT_OK : GT_E_INVALID_ARG;
}
void sim_plant_applied_input(const sim_plant *p, double *u) {
    for (int i = 0; i < p->nu; ++i) u[i] = p->u_applied[i];
}
double sim_plant_time(const sim_plant *p) { return p->t; }

gt_status sim_plant_linearize(sim_plant *p, const double *x_eq, const double *u_eq, double dt,
                              double *A, double *B) {
    if (!A || !B) return GT_E_INVALID_ARG;
    if (!std::isfinite(dt)) return GT_E_NOT_FINITE;
    if (dt <= 0 || dt > 1.0) return GT_E_INVALID_ARG;
    const int nx = p->nx, nu = p->nu;
    double x0[SIM_MAX_NX] = {0}, u0[SIM_MAX_NU] = {0};
    if (x_eq) std::memcpy(x0, x_eq, sizeof(double) * nx);
    if (u_eq) std::memcpy(u0, u_eq, sizeof(double) * nu);
    if (!finite_all(x0, nx) || !finite_all(u0, nu)) return GT_E_NOT_FINITE;
    gt_status st = p->check_state(x0);
    if (st != GT_OK) return st;
    const double scale = p->noise_scale, deadband = p->deadband;
    const int delay = p->input_delay;
    const bool friction = any_friction(p);
    const double no_friction[SIM_MAX_JOINTS] = {0};
    p->noise_scale = 0;
    p->deadband = 0;
    p->input_delay = 0;
    if (friction) p->set_friction(no_friction);
    double xp[SIM_MAX_NX], xm[SIM_MAX_NX], xa[SIM_MAX_NX], ua[SIM_MAX_NU];
    auto run = [&](const double *x, const double *u, double *out) -> gt_status {
        gt_status s = sim_plant_reset(p, x);
        if (s == GT_OK) s = sim_plant_step(p, u, dt);
        if (s == GT_OK) p->get_state(out);
        return s;
    };
    for (int j = 0; j < nx + nu && st == GT_OK; ++j) {
        std::memcpy(xa, x0, sizeof xa);
        std::memcpy(ua, u0, sizeof ua);
        double &v = j < nx ? xa[j] : ua[j - nx];
        const double eps = 1e-6 * std::fmax(1.0, std::fabs(v));
        const double v0 = v;
        v = v0 + eps;
        st = run(xa, ua, xp);
        v = v0 - eps;
        if (st == GT_OK) st = run(xa, ua, xm);
        for (int i = 0; i < nx && st == GT_OK; ++i) {
            const double d = (xp[i] - xm[i]) / (2 * eps);
            if (j < nx) A[i * nx + j] = d;
            else B[i * nu + (j - nx)] = d;
        }
    }
    p->noise_scale = scale;
    p->deadband = deadband;
    p->input_delay = delay;
    if (friction) p->set_friction(p->coulomb);
    gt_status s2 = sim_plant_reset(p, x0);
    return st != GT_OK ? st : s2;
}

}  // extern "C"
