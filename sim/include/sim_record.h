/* gaintune sim — the random-input experiments that system identification reads, written as an
 * LCM event log (lcm-logger's format, lcm/eventlog.h) of firmware_iface rig-state messages.
 *
 * Experiments (the paper's; values in sim/README.md "Recorded experiments"):
 *   disk        1 run, 5 s, from [0, 0]: input N(0, 4²) V per tick, saturated to ±10 V;
 *   furuta      5 runs from upright x = 0: input N(0, 3²) V per tick, until |α| > 30°
 *               (or 10 s);
 *   cartpole    5 runs, pole upright at rest, cart at z0 ∈ U[−1, 1] m, ż0 ∈ U[−1, 1] m/s (drawn
 *               per run): input N(0, 3²) N per tick, until |φ| > 30° (or 10 s);
 *   quadcopter  1 run, 50 s, from hover at 0: 10 waypoints, one per 5 s, drawn uniformly from
 *               [−1, 1]³ m × [−90°, 90°] yaw; a reference walks to the current waypoint at
 *               ≤ 0.5 m/s per axis and ≤ 0.5 rad/s in yaw; u = −K_LQR e + N(0, 20²) rad/s per rotor,
 *               saturated to the rotor limits, e = y − x_ref with the position and velocity
 *               errors rotated into the yaw frame (Rz(−ψ)), since K_LQR is designed at ψ = 0.
 * Each at the task's control period dt, with the plant's process noise and sensors.
 *
 * The rig's experiment (experiment = SIM_RECORD_RIG_EXCITE; disk and furuta only): the
 * excitation episodes (excite_t) a rig runs when the host asks for a system-ID log, through the
 * simulated rig (sim_rig_excite: fwi_ctrl, the Qube's SPI frame and fwi_est), from x0 = 0,
 * white input dithering around the task's nominal LQR, u = sat(−K_nom x̂ + e) — the gain a rig
 * ships with, since a balancing pendulum cannot be excited for long without one — with the
 * rig's state limits:
 *   furuta      5 runs × 285 ticks (1.14 s each, 5.7 s in all: the paper's data budget),
 *               e white, std 3 V, each value held 5 ticks (20 ms);
 *   disk        1 run × 500 ticks (5 s), e white, std 4 V, a new value every tick.
 * (Values measured in sim/README.md "The rig's experiment".) sim_record_rig_experiment_of
 * gives them per plant, the one definition: gaintuned's Furuta configs that record state the
 * same values, and tests/daemon_experiment_test.c reads them through the daemon's parser and
 * fails on any difference. amplitude, signal and hold_ticks (> 0) replace these for sim_record.
 * The log then holds every message the rig sent — rig_state every tick
 * with experiment_id = the run, 1, 2, …, and each run's ack and report — as gaintuned records
 * it from a rig; timestamps are the rig's simulated clock.
 *
 * Log format of the random-input experiments (one event per control tick, nothing else in the
 * file):
 *   channel   "GT_RIG_STATE" (fwi_channel(FWI_MSG_RIG_STATE));
 *   data      the LCM encoding of gtmsg_rig_state_t (fingerprint first) with
 *               rig_id      settings.rig_id,
 *               active_seq  the run number, 1, 2, … (an episode boundary = a change of it),
 *               tick        the tick within the run, from 0 (restarts at every run),
 *               t_us        tick · dt in µs (simulated time within the run),
 *               mode        FWI_MODE_RUNNING,
 *               n_x, n_u    the plant's,
 *               x           the observed state at the tick (as the firmware measures it),
 *               u           the input applied from this tick to the next (after saturation);
 *                           the last tick of a run has u = 0 and nothing was applied after it;
 *               n_enc, enc, tach, sensor_status
 *                           the Qube plants' raw SPI readings behind x (n_enc = 0 otherwise);
 *               experiment_id 0 (these runs are not excite_t experiments);
 *   eventnum  0, 1, 2, … over the file; timestamp: simulated µs since the first run started
 *             (runs follow each other back to back).
 * So (x_t, u_t) → x_{t+1} pairs are consecutive events with the same active_seq.
 */
#ifndef SIM_RECORD_H
#define SIM_RECORD_H

#include <stdint.h>
#include "gaintune/gt_status.h"
#include "sim_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sim_record_experiment {
    SIM_RECORD_RANDOM_INPUT = 0, /* the paper's random-input experiments (default) */
    SIM_RECORD_RIG_EXCITE = 1    /* the rig's excitation episodes (disk, furuta) */
} sim_record_experiment;

typedef struct sim_record_settings {
    sim_record_experiment experiment; /* default SIM_RECORD_RANDOM_INPUT */
    double amplitude;     /* SIM_RECORD_RIG_EXCITE: white std / PRBS level; 0 (default) = the
                             plant's */
    int signal;           /* SIM_RECORD_RIG_EXCITE: FWI_EXCITE_WHITE or _PRBS; 0 (default) = the
                             plant's */
    int hold_ticks;       /* SIM_RECORD_RIG_EXCITE: ticks per excitation value; 0 (default) = the
                             plant's */
    uint64_t seed;        /* inputs, waypoints and process noise; default 0 */
    double noise_scale;   /* plant process noise scale; default 1 */
    int quantize;         /* Qube encoders; default 1 */
    double velocity_filter_hz; /* encoder velocity low-pass; default SIM_DEFAULT_VELOCITY_FILTER_HZ */
    int arm_tach;         /* 1 = the arm rate from the Qube's tachometer; default 0 */
    int32_t rig_id;       /* default 1 */
    const char *csv_path; /* also write the ticks as CSV (NULL, the default = no): one row
                             x_1..x_nx,u_1..u_nu per tick, a blank line between runs — the
                             format `gaintune sysid --csv` reads */
} sim_record_settings;

typedef struct sim_record_info {
    int runs;             /* runs written */
    int64_t events;       /* events (ticks) written; the rig's experiment: rig_state events */
    double seconds;       /* simulated seconds recorded */
} sim_record_info;

void sim_record_settings_default(sim_record_settings *s);

/* The rig's experiment of a plant (above): what the rig is asked for, run by run. */
typedef struct sim_record_rig_experiment {
    int runs;                    /* experiments, each homed to x0 and run for ticks */
    int ticks;                   /* excitation ticks of each run */
    int signal;                  /* FWI_EXCITE_WHITE (or _PRBS) */
    double amplitude;            /* white std / PRBS level, every input, in its unit */
    int hold_ticks;              /* ticks each excitation value is held */
    double x0[SIM_MAX_NX];       /* the start state of every run (the rig homes there) */
    double x_limit[SIM_MAX_NX];  /* experiment stop bounds; +inf = only the rig's own limits */
    int closed_loop;             /* 1: u = sat(-K_nom x + e) around the task's nominal LQR */
    int nx;                      /* entries of x0 and x_limit used: the plant's */
} sim_record_rig_experiment;

/* The rig's experiment of system (a plant name; variants take their base plant's): GT_OK with
 * *x filled, or GT_E_INVALID_ARG for a plant without one (detail, >= 160 chars, says so). */
GT_NODISCARD gt_status sim_record_rig_experiment_of(const char *system,
                                                    sim_record_rig_experiment *x, char *detail);

/* Runs the system's experiment and writes the log to path (created/truncated).
 * GT_E_INVALID_ARG for an unknown system or bad settings (the rig's experiment for a plant
 * that has none, or a run the rig refused), GT_E_IO if the file cannot be written
 * (detail, ≥ 160 chars, names the path). info may be NULL. */
GT_NODISCARD gt_status sim_record(const char *system, const char *path,
                                  const sim_record_settings *s, sim_record_info *info,
                                  char *detail);

#ifdef __cplusplus
}
#endif
#endif
