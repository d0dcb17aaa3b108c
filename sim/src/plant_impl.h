// Internal: the C++ base every ODE plant derives from. Not part of the public include folder.
#ifndef SIM_PLANT_IMPL_H
#define SIM_PLANT_IMPL_H

#include <ode/ode.h>
#include "gaintune/gt_rng.h"
#include "sim_plant.h"

struct sim_plant {
    sim_plant(const char *name, int nx, int nu, int nq, int nw);
    virtual ~sim_plant();
    sim_plant(const sim_plant &) = delete;
    sim_plant &operator=(const sim_plant &) = delete;

    // Pose the bodies at x (already validated). Must also reset unwrapping baselines.
    virtual void set_state(const double *x) = 0;
    virtual void get_state(double *x) const = 0;
    // Add actuator and noise forces for one sub-step (ODE clears accumulators every step); u is
    // what reaches the actuator (after the delay and the dead zone).
    virtual void add_forces(const double *u, const double *w) = 0;
    // Coulomb friction torque per joint (size njoints) as ODE joint motors at velocity 0.
    virtual void set_friction(const double *) {}
    // Called after each dWorldStep (unwrap angles, ...).
    virtual void after_substep() {}
    virtual int params(const sim_param **out) const = 0;
    virtual gt_status check_state(const double *) const { return GT_OK; }

    const char *name;
    int nx, nu;
    int nq;         // Qube encoders: leading state entries that are their angles, rates at
                    // [nq, 2nq) (0 = not a Qube plant)
    int nw;         // noise channels
    int njoints;    // joints that take Coulomb friction (0 = no real-Qube effects)
    dWorldID world;
    double substep_default;
    double substep;
    double noise_scale;
    gt_rng rng;
    double sigma[SIM_MAX_NX];
    double u_min[SIM_MAX_NU], u_max[SIM_MAX_NU];
    double u_applied[SIM_MAX_NU];  // saturated input applied over the last step
    double u_actuator[SIM_MAX_NU]; // the same after the dead zone (what the motor sees)
    double u_prev[SIM_MAX_NU];     // input_delay: the command waiting for the next step
    double deadband;               // real-Qube effects (sim_plant_settings)
    double coulomb[SIM_MAX_JOINTS];
    int input_delay;
    double t;
};

namespace sim {
sim_plant *make_disk();
sim_plant *make_furuta();
sim_plant *make_cartpole();
sim_plant *make_quadcopter();

// Continuous angle from a wrapped joint angle: tracks the last raw reading.
struct unwrapper {
    double cont = 0, raw = 0;
    void set(double value, double raw_now) { cont = value; raw = raw_now; }
    void update(double raw_now);
};
}  // namespace sim

#endif
