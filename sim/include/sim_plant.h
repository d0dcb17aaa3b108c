/* gaintune sim — one plant interface over four rigid-body plants built on ODE (Open Dynamics
 * Engine 0.16, double precision).
 *
 * Plants (state order, input, see sim/README.md for every parameter and its source):
 *   "disk"       Qube Servo 2 with inertia disk.  x = [θ, θ̇]              u = [V]   (motor volts)
 *   "furuta"     Qube Servo 2 rotary pendulum.    x = [θ, α, θ̇, α̇]       u = [V]   α = 0 upright
 *   "cartpole"   Gym/Barto cart-pole.             x = [z, φ, ż, φ̇]       u = [F]   (newtons) φ = 0 up
 *   "quadcopter" free rigid body, 4 rotors.       x = [p(3), v(3), φ, θ, ψ, ω_body(3)]
 *                                                 u = δω (4 rotor speeds minus hover, rad/s)
 * Each plant is ODE bodies and joints (hinge, slider; the quadcopter a free body driven by body
 * forces and torques). The motor law τ = kt(V − km θ̇)/Rm, the viscous damping and the rotor
 * thrust/drag laws are applied as joint torques/forces before every ODE sub-step. No collision.
 *
 * Stepping: sim_plant_step(u, dt) holds u (saturated to the actuator limits) over one control
 * period dt, split into n = ceil(dt / substep) fixed ODE world steps (dWorldStep) of dt/n.
 * Process noise: white, zero-order-held generalized forces, one N(0, σ_i² · noise_scale²) draw per
 * noise channel per control period from a gt_rng owned by the plant and seeded from settings.
 * Real-Qube effects (disk and Furuta only; all off by default, so the paper's plants are as
 * they were): a motor dead zone (V_eff = sign(V)·max(0, |V| − deadband) after saturation),
 * Coulomb friction on each joint (ODE's hinge motor at velocity 0 with the friction torque as its
 * dParamFMax: a constraint row solved with the step, so the joint sticks exactly while the other
 * torques stay below it and slides against ±Fc otherwise — no velocity scale, no chatter at the
 * fixed step), and an optional one-tick input delay (each step applies the previous step's
 * saturated input; 0 after a reset). sim_plant_settings_real fills the documented values
 * (sim/README.md "Real-Qube effects"); the names "disk-real", "furuta-real" (and "-real-spi":
 * with the delay) create the Qube plants with them.
 * Sensors: the Qube plants ("disk", "furuta") produce what the Qube Servo 2's SPI read frame
 * carries (sim_plant_qube_frame: module id 777, encoder 0 = arm/disk and encoder 1 = pendulum
 * counts, 2048 per turn, in the Qube's counting convention — arm counts = −θ·2048/2π, pendulum
 * counts reset hanging down, 1024 at upright, see fwi_est.h; the tachometer word of the arm rate;
 * status 0; current sense of the motor law). Turning that into a measured state is the
 * estimator's job (sim_sensor.h, fwi_est.h), not the plant's.
 * Ownership: a sim_plant owns its ODE world; create/destroy are the only calls that allocate.
 * Thread safety: one plant per thread, created on the thread that steps it (sim_plant_create
 * allocates that thread's ODE data); dInitODE2 runs once per process (guarded).
 * Arrays are caller-owned, sizes nx / nu; matrices row-major.
 */
#ifndef SIM_PLANT_H
#define SIM_PLANT_H

#include <stddef.h>
#include <stdint.h>
#include "gaintune/gt_status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_MAX_NX 12
#define SIM_MAX_NU 4
#define SIM_MAX_PARAMS 24
#define SIM_ENCODER_COUNTS_PER_REV 2048
#define SIM_DEFAULT_VELOCITY_FILTER_HZ 20.0 /* the rig estimator's rate low-pass (sim_sensor.h) */
#define SIM_MAX_JOINTS 2                  /* joints with Coulomb friction (arm/disk, pendulum) */
/* The real-Qube values of sim_plant_settings_real (sources in sim/README.md). */
#define SIM_REAL_DEADBAND_V 0.15          /* motor input dead zone [V] */
#define SIM_REAL_COULOMB_ARM 4.0e-4       /* arm / disk shaft Coulomb friction [N·m] */
#define SIM_REAL_COULOMB_PENDULUM 5.0e-5  /* pendulum joint Coulomb friction [N·m] */

typedef struct sim_plant sim_plant;

typedef struct sim_plant_settings {
    double substep;     /* upper bound on the ODE world step [s]; 0 = the plant's default */
    double noise_scale; /* multiplies the plant's nominal noise stds; 0 = deterministic [-] */
    uint64_t seed;      /* seed of the process-noise stream */
    /* Real-Qube effects (disk and furuta only; 0 = off): */
    double deadband;    /* motor input dead zone [V], in [0, 10] */
    double coulomb[SIM_MAX_JOINTS]; /* Coulomb friction per joint [N·m], in [0, 0.1]: [0] the
                                       arm (disk) shaft, [1] the pendulum (unused on the disk) */
    int input_delay;    /* 1 = each step applies the previous step's input, 0 = none */
} sim_plant_settings;

typedef struct sim_param {
    const char *name;
    double value;
    const char *unit;
} sim_param;

/* Defaults: substep 0 (plant default), noise_scale 1, seed 0, every real-Qube effect off. */
void sim_plant_settings_default(sim_plant_settings *s);
/* Sets the real-Qube effects of s to the documented values (SIM_REAL_*; input_delay 0), the
 * other fields untouched. */
void sim_plant_settings_real(sim_plant_settings *s);
/* GT_E_INVALID_ARG for substep outside [0, 0.1], noise_scale < 0, deadband outside [0, 10],
 * coulomb outside [0, 0.1] or input_delay not 0/1; GT_E_NOT_FINITE for NaN/inf. */
GT_NODISCARD gt_status sim_plant_settings_validate(const sim_plant_settings *s);

/* The paper's plants, the names sim_plant_create accepts without a variant, NULL-terminated. */
const char *const *sim_plant_names(void);
/* The real-Qube variants, NULL-terminated: "disk-real", "furuta-real" (sim_plant_settings_real)
 * and "disk-real-spi", "furuta-real-spi" (the same and input_delay = 1). */
const char *const *sim_plant_variant_names(void);
/* The paper plant a name is built on ("furuta-real" → "furuta"); NULL for an unknown name.
 * The returned string has static lifetime. */
const char *sim_plant_base_name(const char *name);

/* Creates a plant by name, at rest at x = 0. A variant takes its real-Qube fields from its
 * name, the others from s. GT_E_INVALID_ARG for an unknown name or real-Qube effects on a plant
 * that is not a Qube, settings errors as sim_plant_settings_validate; *out is untouched on
 * failure. s may be NULL (defaults). */
GT_NODISCARD gt_status sim_plant_create(const char *name, const sim_plant_settings *s, sim_plant **out);
void sim_plant_destroy(sim_plant *p);

const char *sim_plant_name(const sim_plant *p);
int sim_plant_nx(const sim_plant *p);
int sim_plant_nu(const sim_plant *p);
/* Default ODE sub-step of this plant [s] (used when settings.substep is 0). */
double sim_plant_default_substep(const sim_plant *p);
/* Actuator limits in input units (u_min, u_max, size nu). */
void sim_plant_input_limits(const sim_plant *p, double *u_min, double *u_max);
/* Nominal physical parameters; returns the count, *out points to a static-lifetime table. */
int sim_plant_params(const sim_plant *p, const sim_param **out);
/* Nominal process-noise stds, one per generalized coordinate, in N·m or N; returns count. */
int sim_plant_noise_std(const sim_plant *p, double *sigma);

/* Restarts the noise stream: seed(seed). Independent of reset, so episodes can share a stream. */
void sim_plant_seed(sim_plant *p, uint64_t seed);
/* Sets noise_scale (>= 0, finite) without recreating the plant. */
GT_NODISCARD gt_status sim_plant_set_noise_scale(sim_plant *p, double noise_scale);

/* Puts the bodies in state x0 (size nx). GT_E_NOT_FINITE for NaN/inf (state unchanged);
 * GT_E_INVALID_ARG for a quadcopter pitch with |θ| >= 90° (Euler singularity). */
GT_NODISCARD gt_status sim_plant_reset(sim_plant *p, const double *x0);
/* One control period: saturate u (size nu) to the limits, draw the noise, run the sub-steps.
 * GT_E_NOT_FINITE for non-finite u (state unchanged); GT_E_INVALID_ARG for dt <= 0 or dt > 1 s;
 * GT_E_NOT_FINITE if the simulation itself diverged (the state is then left as integrated). */
GT_NODISCARD gt_status sim_plant_step(sim_plant *p, const double *u, double dt);
/* True state (size nx) from the ODE bodies (angles unwrapped across steps). */
void sim_plant_state(const sim_plant *p, double *x);
/* 1 for the plants with the Qube's SPI frame ("disk", "furuta"), else 0. */
int sim_plant_is_qube(const sim_plant *p);
/* The Qube's 17-byte SPI read frame of the current state into buf (cap >= 17), see the header
 * comment. GT_E_INVALID_ARG if p is not a Qube plant or cap < 17; GT_E_NOT_FINITE if the state
 * is not finite (a diverged simulation: no frame). */
GT_NODISCARD gt_status sim_plant_qube_frame(const sim_plant *p, uint8_t *buf, size_t cap);
/* Input applied in the last step after saturation (size nu); with input_delay, the previous
 * step's; the dead zone is not in it (the amplifier's command). */
void sim_plant_applied_input(const sim_plant *p, double *u);
/* Simulated time since the last reset [s]. */
double sim_plant_time(const sim_plant *p);

/* Discrete A (nx×nx) and B (nx×nu) of x_{k+1} = f(x_k, u_k) over one period dt at (x_eq, u_eq)
 * (NULL = 0) by central finite differences of the ODE model, noise off, true state, and the
 * real-Qube effects off (the dead zone and Coulomb friction have no derivative at rest, and the
 * delay is not in x: this is the smooth model a design starts from).
 * Steps ±ε_j with ε_j = 1e-6 · max(1, |x_j|). The plant is left reset at x_eq. */
GT_NODISCARD gt_status sim_plant_linearize(sim_plant *p, const double *x_eq, const double *u_eq,
                                           double dt, double *A, double *B);

#ifdef __cplusplus
}
#endif
#endif
