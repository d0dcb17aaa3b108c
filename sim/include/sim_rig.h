/* gaintune sim — the simulated rig: firmware_iface's own controller (fwi_ctrl, unchanged) + an
 * ODE plant + a transport, standing in for the Qube (or any plant of sim_plant.h).
 *
 * One tick (sim_rig_tick):
 *   1. every pending host message is taken from transport.poll and given to fwi_ctrl_on_message;
 *   2. y = the measurement (sim_sensor.h: for the Qube plants the SPI frame decoded with
 *      fwi_qube and turned into the state by fwi_est, as on the MCU); u = fwi_ctrl_step(y, now_us);
 *   3. the plant is stepped with u over the task's dt (simulated time) and the sensor read.
 * Homing, one of (sim_rig_settings.homing):
 *   SIM_RIG_HOMING_TELEPORT (default) — fwi_ctrl's teleport hook: the plant is put exactly at
 *     the episode's x0 and its noise stream reseeded (stream (seed, gains seq) of the rig's seed,
 *     or the seed given to sim_rig_episode); that tick is running tick 0, as in fwi_ctrl.h. So
 *     an episode through the rig gives exactly sim_task_rollout's numbers (tests/sim_rig_test.cpp
 *     checks it bit for bit). The studies use this.
 *   SIM_RIG_HOMING_PHYSICAL — what a real rig does: no hook, fwi_ctrl's physical homing
 *     (fwi_home.h) brings the plant to x0 through the same sensor path and holds it there
 *     between episodes; the plant starts where a real one does: the Furuta pendulum hanging
 *     down at rest (x = [0, π, 0, 0]), the disk at rest at 0. Furuta: energy swing-up with the
 *     fwi_home defaults (ω0 from the plant's Lp and g; up to the amplifier's ±15 V, the
 *     episode keeping the task's ±10 V), catch at FWI_HOME_DEFAULT_CATCH_ANGLE, balance with
 *     the nominal LQR while the arm reference ramps to x0 at arm_ramp, settle within 2° and
 *     0.5 rad/s for 25 ticks; disk: the position loop with the nominal LQR, settle within
 *     0.05 rad and 0.5 rad/s for 10 ticks. Both hold between episodes (hold). The plant's
 *     noise stream runs on from the rig's seed (a real plant's noise knows no episodes);
 *     sim_rig_episode / sim_rig_excite reseed it with their seed as they send the request, so
 *     homing and episode are reproducible together. Qube plants only.
 *
 * The controller's clock (now_us, used by the watchdog, status period and rig_state t_us):
 *   SIM_RIG_CLOCK_SIM  — simulated time, tick · dt (in-process episodes, tests; deterministic);
 *   SIM_RIG_CLOCK_WALL — the monotonic wall clock since creation (a rig on a link: host heartbeats
 *                        are wall-clock events, so the watchdog must judge them in wall time).
 * Pacing in sim_rig_run: with realtime = 1 every tick waits for its wall-clock slot; otherwise
 * ticks run as fast as they can while an episode is homing/running and at wall-clock rate when
 * idle (nothing to compute faster for, and the idle plant then moves in real time).
 *
 * Transport: messages, not bytes on a wire — one message = (type, LCM payload, len), the shape
 * fwi_ctrl sends and takes (the link adds and strips its framing, e.g. fwi_frame / ISO-TP / LCM
 * channels).
 * Ownership: a rig owns its plant and controller; create/destroy are the only allocating calls.
 * One thread per rig.
 */
#ifndef SIM_RIG_H
#define SIM_RIG_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_ctrl.h"
#include "gaintune/gt_status.h"
#include "sim_plant.h"
#include "sim_sensor.h"
#include "sim_task.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_RIG_DETAIL_CAP 160

typedef enum sim_rig_clock { SIM_RIG_CLOCK_SIM = 0, SIM_RIG_CLOCK_WALL = 1 } sim_rig_clock;
typedef enum sim_rig_homing {
    SIM_RIG_HOMING_TELEPORT = 0,
    SIM_RIG_HOMING_PHYSICAL = 1
} sim_rig_homing;

/* Physical homing defaults (sim_rig_settings_default). */
#define SIM_RIG_DEFAULT_ARM_RAMP 1.0             /* rad/s: the Furuta arm reference to x0 */
#define SIM_RIG_DEFAULT_HOMING_TIMEOUT_US 20000000u /* 20 s */

typedef struct sim_rig_transport {
    /* Rig → host: one message (fwi_msg_type, its LCM payload of len bytes); 0 = sent. */
    int (*send)(void *user, uint8_t type, const uint8_t *payload, size_t len);
    /* Host → rig: take the next pending message: its type into *type, its payload (at most cap
     * bytes, cap >= FWI_PAYLOAD_MAX) into payload and its length into *len. Returns 1 when a
     * message was taken, 0 when nothing is pending, negative on a link error. May be NULL. */
    int (*poll)(void *user, uint8_t *type, uint8_t *payload, size_t cap, size_t *len);
    void *user;
} sim_rig_transport;

typedef struct sim_rig_settings {
    int32_t rig_id;                /* default 1 */
    uint64_t seed;                 /* default 0; episode noise = stream (seed, gains seq) */
    double noise_scale;            /* default 1 */
    int quantize;                  /* default 1: the Qube's SPI frame + fwi_est (sim_sensor.h);
                                      0 = true state (diagnostic) */
    double velocity_filter_hz;     /* fwi_est rate low-pass, default SIM_DEFAULT_VELOCITY_FILTER_HZ */
    int arm_tach;                  /* 1 = the arm rate from the Qube's tachometer; default 0 */
    sim_rig_clock clock;           /* default SIM_RIG_CLOCK_SIM */
    uint32_t heartbeat_timeout_us; /* fwi watchdog; default 0 (off) — turn on for a link */
    uint32_t state_decimation;     /* rig_state every N ticks; default 1; 0 = never */
    uint32_t status_period_us;     /* rig_status period; default FWI_CTRL_DEFAULT_STATUS_PERIOD_US */
    uint32_t report_repeat_us;     /* unacknowledged report repeat; default
                                      FWI_CTRL_DEFAULT_REPORT_REPEAT_US; 0 = never */
    int realtime;                  /* default 0 */
    uint8_t key[FWI_HMAC_KEY_MAX]; /* the rig's key (signed sessions, fwi_auth.h); for a rig on
                                      a link only: sim_rig_episode sends unsigned gains */
    size_t key_len;                /* default 0 = no authentication */
    uint8_t nonce_seed[FWI_NONCE_LEN]; /* with a key: fresh for every run (e.g. getrandom) */
    sim_rig_homing homing;         /* default SIM_RIG_HOMING_TELEPORT (see above) */
    /* physical homing only: */
    int hold;                      /* hold between episodes; default 1 */
    double swing_u_max;            /* Furuta swing-up |u|; default 0 = the plant's input limit
                                      (the Qube amplifier's ±15 V, sim_plant_input_limits) */
    double swing_gain;             /* default FWI_HOME_DEFAULT_SWING_GAIN */
    double arm_ramp;               /* rad/s, default SIM_RIG_DEFAULT_ARM_RAMP (> 0) */
    uint32_t homing_timeout_us;    /* default SIM_RIG_DEFAULT_HOMING_TIMEOUT_US */
} sim_rig_settings;

typedef struct sim_rig sim_rig;

void sim_rig_settings_default(sim_rig_settings *s);
/* GT_E_INVALID_ARG naming the field in *what (if non-NULL). */
GT_NODISCARD gt_status sim_rig_settings_validate(const sim_rig_settings *s, const char **what);

/* Builds the task's plant, computes the nominal LQR (the controller's safe controller K_safe)
 * and initialises fwi_ctrl with the task's n_x, n_u, dt, Q, R, input and state limits.
 * transport may be NULL (in-process episodes only). detail (≥ SIM_RIG_DETAIL_CAP, may be NULL)
 * gets one line on failure. */
GT_NODISCARD gt_status sim_rig_create(const char *system, const sim_rig_settings *s,
                                      const sim_rig_transport *transport, sim_rig **out,
                                      char *detail);
void sim_rig_destroy(sim_rig *r);

const sim_task *sim_rig_task(const sim_rig *r);
sim_plant *sim_rig_plant(sim_rig *r);
const fwi_ctrl *sim_rig_ctrl(const sim_rig *r);
/* The nominal LQR (nu×nx row-major) the rig holds as its safe controller. */
const double *sim_rig_nominal_K(const sim_rig *r);
/* Controller clock now [µs] (see the header comment). */
uint64_t sim_rig_now_us(const sim_rig *r);

/* The link's decoder rejected input (fwi_status of fwi_frame_decode / ISO-TP): counted under
 * its cause in the controller's rig_status (fwi_ctrl_link_error). */
void sim_rig_link_error(sim_rig *r, int fwi_status);

/* One tick (above). GT_E_IO if poll reports a link error (the tick still runs). */
GT_NODISCARD gt_status sim_rig_tick(sim_rig *r);
/* Ticks until *stop becomes non-zero (checked every tick; stop may be NULL) or max_ticks ticks
 * (< 0 = no limit), paced as in the header comment. Returns GT_E_IO at once when the transport
 * reports a link error. */
GT_NODISCARD gt_status sim_rig_run(sim_rig *r, int64_t max_ticks, volatile int *stop);

/* One episode in process: encodes a gains_t (next seq, x0 and horizon of the task, K nu×nx),
 * hands it to fwi_ctrl_on_message (as a link would), ticks until the controller's report and
 * returns it. The plant noise stream of the episode is seed(seed). Messages the controller
 * sends are also forwarded to the transport if there is one. GT_E_INVALID_ARG if the controller
 * rejects the gains (reason in *detail), GT_E_NOT_FINITE for non-finite K (rejected before
 * sending). */
GT_NODISCARD gt_status sim_rig_episode(sim_rig *r, const double *K, uint64_t seed,
                                       sim_episode_result *out, char *detail);
/* The same with the gains' cost_budget (fwi_ctrl.h: the episode stops with COST_BUDGET once J
 * passes it; ≤ 0 or +inf = none; sim_rig_episode sends the task's, 0). */
GT_NODISCARD gt_status sim_rig_episode_budget(sim_rig *r, const double *K, uint64_t seed,
                                              double cost_budget, sim_episode_result *out,
                                              char *detail);

/* Fills e for this rig (fwi_excite_fill with the controller's configuration: rig id, n_x, n_u,
 * white noise, +inf experiment limits, no gain; amplitude and duration still to set). */
void sim_rig_excite_fill(const sim_rig *r, gtmsg_excite_t *e);
/* One excitation experiment in process, as sim_rig_episode does a gains episode: e->seq = 0
 * takes the rig's next seq (written back); the message is checked (fwi_excite_check: a refusal
 * is GT_E_INVALID_ARG with the reason in *detail), handed to fwi_ctrl_on_message, and the rig
 * ticks until the controller's report (*out). Every tick of the experiment is streamed as a
 * rig_state_t (raw counts, measured state, applied input, experiment_id) to the transport, if
 * there is one. Plant noise stream of the experiment: seed(seed). */
GT_NODISCARD gt_status sim_rig_excite(sim_rig *r, gtmsg_excite_t *e, uint64_t seed,
                                      gtmsg_report_t *out, char *detail);

#ifdef __cplusplus
}
#endif
#endif
