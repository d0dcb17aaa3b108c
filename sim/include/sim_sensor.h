/* gaintune sim — the measurement path of a simulated rig: what the controller sees of a plant.
 *
 * Qube plants ("disk", "furuta"), quantize = 1: the plant produces the Qube's 17-byte SPI read
 * frame (sim_plant_qube_frame: encoder counts, tachometer word, status, current), the sensor
 * decodes it with fwi_qube_unpack and turns counts (and, if arm_tach, the tachometer) into the
 * measured state with fwi_est — the same code, conventions and filter the rig's MCU runs
 * (fwi_est.h: θ = −c₀·2π/2048, α from counts reset hanging down, 0 = upright, rates by a
 * first-order low-pass on the differenced counts, velocity_filter_hz).
 * quantize = 0, or the other plants ("cartpole", "quadcopter"): the true state (for the Qube
 * plants a diagnostic only: no rig gives it).
 *
 * Use: sim_sensor_init once per plant; after every sim_plant_reset(x0) call sim_sensor_reset
 * (it anchors the counts and starts the rate estimates at x0's rates); once per control tick,
 * after the plant step, sim_sensor_read. A plant whose state went non-finite reads as NaN (the
 * controller aborts on it). The caller owns sim_sensor (fixed size, no allocation).
 */
#ifndef SIM_SENSOR_H
#define SIM_SENSOR_H

#include <stdint.h>

#include "fwi_est.h"
#include "fwi_qube.h"
#include "gaintune/gt_status.h"
#include "sim_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sim_sensor_settings {
    int quantize;              /* 1 = the device's sensors (default); 0 = true state */
    double velocity_filter_hz; /* fwi_est rate low-pass [Hz], default SIM_DEFAULT_VELOCITY_FILTER_HZ;
                                  0 = raw difference */
    int arm_tach;              /* 1 = the arm rate from the tachometer (default 0) */
    double tach_filter_hz;     /* low-pass on the tachometer rate [Hz], default 0 = as read */
} sim_sensor_settings;

typedef struct sim_sensor {
    int qube;                  /* 1 = the plant is a Qube: its SPI frame is read every tick */
    int quantize;              /* 1 = y from fwi_est, 0 = the true state */
    int nx;
    double dt;
    fwi_est est;
    fwi_qube_status raw;       /* the last frame read (qube only) */
    double y[SIM_MAX_NX];      /* the last measurement */
} sim_sensor;

void sim_sensor_settings_default(sim_sensor_settings *s);
/* GT_E_INVALID_ARG naming the field in *what (if non-NULL). */
GT_NODISCARD gt_status sim_sensor_settings_validate(const sim_sensor_settings *s,
                                                    const char **what);
/* For plant p ticking at dt [s] (s NULL = defaults). GT_E_INVALID_ARG for bad settings or dt. */
GT_NODISCARD gt_status sim_sensor_init(sim_sensor *ss, const sim_plant *p, double dt,
                                       const sim_sensor_settings *s);
/* After sim_plant_reset(p, x0): y = the measurement at x0 (counts of the reset plant, rates x0's). */
void sim_sensor_reset(sim_sensor *ss, const sim_plant *p, const double *x0);
/* One tick's measurement into y (nx entries; also kept in ss->y). GT_E_NOT_FINITE when the
 * plant state is non-finite (y is then NaN). */
gt_status sim_sensor_read(sim_sensor *ss, const sim_plant *p, double *y);
/* The raw readings of the last reset/read for a rig_state_t; n_enc = 0 when the plant is not
 * a Qube (its raw frame is read, and reported, also with quantize = 0). */
void sim_sensor_raw(const sim_sensor *ss, int32_t *n_enc, int32_t *enc, uint32_t *tach,
                    int32_t *status);

#ifdef __cplusplus
}
#endif
#endif
