/* gaintune-rig's command line and rig-side configuration (prefix rig_args_): everything the
 * program is told, turned into the loop's settings (rig_loop.h) and the device options
 * (rig_dev.h). Usage text: rig_args_usage. The rig-side config file (--config, INI; examples in
 * configs/rig_*.ini, every key in docs/RIG.md) describes a real plant: which task it is, its
 * input and state limits, the balance gain, the estimator's signs; command-line options
 * override it. Without a file the task's own values (sim/sim_task.h) are used and the balance
 * gain is the model's LQR. */
#ifndef GT_RIG_ARGS_H
#define GT_RIG_ARGS_H

#include <stdint.h>

#include "rig/rig_dev.h"
#include "rig/rig_loop.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RIG_ARGS_ERR_CAP 512
#define RIG_ARGS_DEFAULT_HOMING_TIMEOUT_US 20000000u /* 20 s: a swing-up, catch and arm ramp */
#define RIG_ARGS_DEFAULT_ARM_RAMP 1.0                /* rad/s: the Furuta arm reference to x0 */

typedef struct rig_args {
    const char *device;        /* --device URL */
    const char *link;          /* --link URL */
    const char *config;        /* --config RIG.ini (NULL = none) */
    const char *key_file;      /* --key-file KEY (hex, mode 600): signed sessions */
    int rt;                    /* 1: mlockall + SCHED_FIFO when the loop is paced (--no-rt: 0) */
    int priority;              /* SCHED_FIFO priority, default 80 */
    int guard;                 /* 1: a guard process resets the device if the loop dies */
    rig_loop_settings loop;    /* filled by rig_args_parse */
    rig_dev_options dev;
    char plant[16];            /* the task */
    int has_balance_file;
} rig_args;

extern const char rig_args_usage[];

/* Parses argv, reads --config and --key-file, derives the task's controller configuration.
 * 0 = run; 1 = --help was printed; -1 with err (one line naming the argument or FILE:LINE). */
int rig_args_parse(int argc, char **argv, rig_args *a, char *err);

#ifdef __cplusplus
}
#endif
#endif
