/* gaintune-rig's control loop (prefix rig_loop_): firmware_iface's controller (fwi_ctrl, the
 * estimator fwi_est) between a device (rig_dev.h) and a link to gaintuned (link/link.h).
 *
 * One tick:
 *   1. wait for the tick: the device's own clock when it is paced (HIL task), else an absolute
 *      CLOCK_MONOTONIC slot (clock_nanosleep TIMER_ABSTIME, next = previous + dt); a simulated
 *      device without `realtime` runs its homing/running/exciting ticks back to back and its
 *      idle ticks at wall-clock rate;
 *   2. every pending host message → fwi_ctrl_on_message, the link's decoder errors → the
 *      controller's counters;
 *   3. read the device; counts (and the tachometer) → fwi_est → x (the device's state where it
 *      gives one); the status bits go to the controller in raw.status: any of them set
 *      (amplifier fault, stall detected, stall error) aborts an episode in progress with its own
 *      reason (AMP_FAULT, STALL_DETECTED, STALL_ERROR) in its report, and the loop then stops
 *      with RIG_EXIT_FAULT naming the bit;
 *   4. u = fwi_ctrl_step_raw(x, raw counts); write u with the amplifier enabled while the
 *      controller actuates (HOMING, RUNNING, EXCITING, and a non-zero hold or safe output in
 *      IDLE/SAFE; else 0 V, amplifier off), the LEDs showing the mode;
 *   5. the loop's overruns and worst wake-up latency → fwi_ctrl_set_loop_stats (rig_status_t).
 * Homing: with teleport (simulated devices only) the controller's teleport hook puts the plant
 * at x0 and re-anchors the estimator; otherwise the controller homes the plant itself
 * (fwi_home.h: swing-up, position loop, hold between episodes).
 * Every exit path leaves the device safe (0 V, amplifier off, rig_dev stop).
 * Memory: create allocates the loop once; ticks allocate nothing (the link's LCM receive path
 * aside). One thread. */
#ifndef GT_RIG_LOOP_H
#define GT_RIG_LOOP_H

#include <signal.h>
#include <stdint.h>

#include "fwi_ctrl.h"
#include "fwi_est.h"
#include "link/link.h"
#include "rig/rig_dev.h"
#include "rig/rig_rt.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rig_loop_settings {
    fwi_ctrl_config ctrl;   /* the controller's configuration (validated by fwi_ctrl_init) */
    fwi_est_settings est;   /* the estimator, for devices with encoders */
    int teleport;           /* 1: home by the device's teleport (simulated devices only) */
    int realtime;           /* simulated devices: every tick in its wall-clock slot */
    double duration_s;      /* > 0: stop after this wall-clock time, never inside an episode */
} rig_loop_settings;

typedef enum rig_exit {
    RIG_EXIT_SIGNAL = 0,      /* *stop was set (SIGINT, SIGTERM) */
    RIG_EXIT_DURATION = 1,
    RIG_EXIT_HOST_CLOSED = 2, /* the host closed the link: the session is over */
    RIG_EXIT_LINK = 3,        /* the link failed */
    RIG_EXIT_DEVICE = 4,      /* a device call failed */
    RIG_EXIT_FAULT = 5        /* the device reported a fault (status bits) */
} rig_exit;

typedef struct rig_loop_counters {
    uint64_t ticks;
    uint32_t homings;         /* episodes and experiments that homed */
    uint32_t teleports;
    uint32_t swingups;        /* homings that swung the pendulum up from below */
    double homing_s_total;    /* wall-clock time spent homing */
    double homing_s_max;
    uint64_t send_errors;
    uint64_t tx_dropped;      /* messages dropped: the sender's ring was full */
    uint32_t fault_status;    /* RIG_DEV_S_* of the fault that stopped the loop */
} rig_loop_counters;

typedef struct rig_loop rig_loop;

/* NULL with err (RIG_DEV_ERR_CAP) when the settings or the device do not fit. The loop uses dev
 * and l (both stay the caller's). */
rig_loop *rig_loop_create(const rig_loop_settings *s, rig_dev *dev, link_t *l, char *err);
/* Runs until *stop or an exit condition; returns the rig_exit, the reason in
 * rig_loop_detail. The device is left safe. */
rig_exit rig_loop_run(rig_loop *lp, volatile sig_atomic_t *stop);
const char *rig_loop_detail(const rig_loop *lp);
const rig_rt_stats *rig_loop_timing(const rig_loop *lp);
const rig_loop_counters *rig_loop_get_counters(const rig_loop *lp);
const fwi_ctrl *rig_loop_ctrl(const rig_loop *lp);
void rig_loop_destroy(rig_loop *lp);

/* One-word name of a device status bit (the first set): "amplifier_fault", ... */
const char *rig_loop_fault_name(uint32_t status);

#ifdef __cplusplus
}
#endif
#endif
