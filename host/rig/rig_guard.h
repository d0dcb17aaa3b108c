/* gaintune-rig's guard (prefix rig_guard_): a small parent process that outlives the control
 * loop and makes the device safe when the loop ends for any reason, kill -9 included.
 * rig_guard_start forks. The child (the control process) returns 0 and runs the rig; it gets
 * SIGTERM if the guard dies (PR_SET_PDEATHSIG), so it stops safely itself. The guard forwards
 * SIGINT/SIGTERM/SIGHUP to the child, waits for it, then calls the device's guard_reset (open
 * the device again, 0 V, amplifier off, the reset frame), says what it did on stderr and exits
 * with the child's status (128 + signal for a killed child). */
#ifndef GT_RIG_GUARD_H
#define GT_RIG_GUARD_H

#include "rig/rig_dev.h"

#ifdef __cplusplus
extern "C" {
#endif

/* 0 in the control process; -1 with err if fork failed. Never returns in the guard. */
int rig_guard_start(const rig_dev_ops *ops, const char *rest, const rig_dev_options *o,
                    const char *url, char *err);

#ifdef __cplusplus
}
#endif
#endif
