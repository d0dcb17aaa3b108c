/* gaintune sim — the tuning tasks of the paper on the ODE plants: initial state, horizon,
 * control period, quadratic cost, input and state limits, and the nominal LQR on the true
 * dynamics linearised at the target (x = 0, u = 0) by finite differences of the ODE model.
 *
 * Episode semantics (identical to firmware_iface's fwi_ctrl, so sim_task_rollout and an episode
 * run through the firmware controller give the same numbers; a test checks it):
 *   reset the plant to x0 and its noise stream to seed; for t = 0 .. H−1:
 *     y_t = the measured state (sim_sensor: the Qube's SPI frame through fwi_qube and fwi_est
 *           for the Qube plants, read after each step; tick 0 uses x0 itself);
 *     J so far > cost_budget (fwi_cost_budget_passed: a budget > 0 and finite) → abort
 *     COST_BUDGET; y_t non-finite → abort BAD_MEASUREMENT; y_t outside [x_min, x_max] → abort
 *     STATE_LIMIT (the aborted tick adds no cost);
 *     u_t = sat(−K y_t) to [u_min, u_max];  J += y_tᵀ Q y_t + u_tᵀ R u_t  (per tick, no dt);
 *     plant step with u_t over dt.
 *   steps = ticks that added cost (H when completed), x_final = y at the last tick seen.
 * The values of every task are recorded, with their reasons, in sim/README.md.
 */
#ifndef SIM_TASK_H
#define SIM_TASK_H

#include <stdint.h>
#include "gaintune/gt_status.h"
#include "sim_plant.h"
#include "sim_sensor.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_TASK_NAME_CAP 16

typedef struct sim_task {
    char name[SIM_TASK_NAME_CAP]; /* = the plant's name */
    int nx, nu;
    double dt;                   /* control period [s] */
    int horizon;                 /* running ticks H */
    double substep;              /* ODE world step bound used by the task's plant [s] */
    double x0[SIM_MAX_NX];       /* initial state */
    double Q[SIM_MAX_NX * SIM_MAX_NX]; /* nx×nx row-major, symmetric ⪰ 0 */
    double R[SIM_MAX_NU * SIM_MAX_NU]; /* nu×nu row-major, symmetric ≻ 0 */
    double u_min[SIM_MAX_NU], u_max[SIM_MAX_NU]; /* episode input limits (the Qube plants: ±10 V
                                                    inside their ±15 V amplifier range) */
    double x_min[SIM_MAX_NX], x_max[SIM_MAX_NX]; /* abort limits on the observed state */
    double cost_budget;          /* the gains message's cost_budget: stop once J passes it;
                                    0 (sim_task_get) = none, as ≤ 0 and +inf */
} sim_task;

typedef struct sim_episode_result {
    double cost;                 /* J over the ticks run */
    int steps;                   /* ticks that added cost */
    int abort_reason;            /* fwi_reason numbering: 0 none, 13 state limit, 17 bad
                                    measurement, 24 cost budget */
    double x_final[SIM_MAX_NX];
} sim_episode_result;

/* An episode's samples as the controller saw them (sim_task_rollout_traced): row k of x
 * (cap × nx) the measured state y_k of tick k and row k of u (cap × nu) the input applied after
 * it, for every tick that added cost, then the last measurement seen (x_final; its u row is 0)
 * when it is finite; n = the rows written (≤ steps + 1, ≤ cap). The caller owns x and u. */
typedef struct sim_episode_trace {
    double *x, *u;
    int cap;
    int n;
} sim_episode_trace;

/* Names accepted by sim_task_get (the plant names), NULL-terminated. */
const char *const *sim_task_names(void);
/* Fills *out with the task of that plant (a real-Qube variant, sim_plant_variant_names, gets
 * its plant's task under its own name); GT_E_INVALID_ARG for an unknown name. */
GT_NODISCARD gt_status sim_task_get(const char *name, sim_task *out);
/* Creates the task's plant (its substep; noise_scale and seed from s, NULL = defaults). */
GT_NODISCARD gt_status sim_task_make_plant(const sim_task *t, const sim_plant_settings *s,
                                           sim_plant **out);
/* Discrete A (nx×nx), B (nx×nu) at the target over dt (sim_plant_linearize). */
GT_NODISCARD gt_status sim_task_linearize(const sim_task *t, sim_plant *p, double *A, double *B);
/* Nominal LQR: K (nu×nx) = gt_dlqr(A, B, Q, R) of the linearisation above. On failure K is
 * untouched; *detail (if non-NULL, ≥ 160 chars) gets gt_dlqr's message. */
GT_NODISCARD gt_status sim_task_nominal_lqr(const sim_task *t, sim_plant *p, double *K,
                                            char *detail);
/* One episode with u = sat(−K y) (see the header comment), noise stream seeded with seed,
 * measured with the default sensor (sim_sensor_settings_default: the rig's encoders).
 * GT_E_NOT_FINITE for non-finite K; GT_E_DIMENSION if the plant is not the task's. */
GT_NODISCARD gt_status sim_task_rollout(const sim_task *t, sim_plant *p, const double *K,
                                        uint64_t seed, sim_episode_result *out);
/* The same with sensor settings ss (NULL = defaults); GT_E_INVALID_ARG for invalid ss. */
GT_NODISCARD gt_status sim_task_rollout_sensed(const sim_task *t, sim_plant *p, const double *K,
                                               uint64_t seed, const sim_sensor_settings *ss,
                                               sim_episode_result *out);
/* The same, and the episode's samples into tr (NULL = none; the episode is the same either
 * way). GT_E_INVALID_ARG for a trace without storage. */
GT_NODISCARD gt_status sim_task_rollout_traced(const sim_task *t, sim_plant *p, const double *K,
                                               uint64_t seed, const sim_sensor_settings *ss,
                                               sim_episode_result *out, sim_episode_trace *tr);

#ifdef __cplusplus
}
#endif
#endif
