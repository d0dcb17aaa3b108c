/* The studies' system-ID experiment (host/bench/bench_identify.cpp): the experiment of a run as
 * gaintuned would get it from a rig, its options, and `gaintune bench PLANT --identify`, the
 * identification measurement on its own.
 * Errors: nonzero with *err naming the step.
 */
#ifndef GT_HOST_BENCH_EXPERIMENT_H
#define GT_HOST_BENCH_EXPERIMENT_H

#include <stdint.h>

#include <string>

#include "gaintune/gt_calib.h"
#include "gaintune/gt_sysid.h"
#include "sim_record.h"
#include "sim_task.h"

/* Which experiment a run records, and through which sensors. */
struct bench_experiment {
    int quantize = 1;                                   /* 0: true states (the diagnostic) */
    sim_record_experiment kind = SIM_RECORD_RANDOM_INPUT; /* bench sets the plant's default */
    double amplitude = 0;                               /* rig experiment std; 0 = the plant's */
    int signal = 0, hold = 0;                           /* rig experiment; 0 = the plant's */
    int face_value = 0;                                 /* 1: the log's states as logged, never
                                                           rebuilt (the old path, a diagnostic) */
};

/* The experiment options of the bench (--no-quantize, --face-value, --experiment rig|random,
 * --amplitude A, --signal white|prbs, --hold N): a is the option, v the next argument (NULL if
 * none). Returns 0 when a is not one of them, the arguments used (1 or 2), or −1 for a bad or
 * missing value. */
int bench_experiment_option(const char *a, const char *v, bench_experiment *x);

/* The first u64 of the stream (a << 20) ^ b of seed: every seed of run a. */
uint64_t bench_mix(uint64_t seed, uint64_t a, uint64_t b);
/* s as a whole base-10 integer in [lo, hi] into *out; false (and *out untouched) otherwise. */
bool bench_parse_long(const char *s, long lo, long hi, long *out);

/* The plant's experiment (sim_record, seed) written as an LCM log, read back into id as gaintuned
 * reads its system-ID log (study_identify_log_calib: encoder logs with velocities rebuilt,
 * true-state logs at face value). id initialised and empty. The log also fills cal (may be
 * NULL: the calibration's data, io/rig_log_calib.h) and sets *calibratable (may be NULL) to 1;
 * *seconds (may be NULL) gets the data recorded. 0, or 1 with *err. */
int bench_run_experiment(const sim_task &task, uint64_t seed, const bench_experiment &x,
                         gt_sysid *id, gt_calib *cal, int *calibratable, double *seconds,
                         std::string *err);

/* `gaintune bench PLANT --identify`: per run r of seed S, the experiment of the study's run r,
 * the MAP model against the plant's linearisation (sim_task_linearize, = `gaintune-sim
 * --linearize --dt DT`) and whether the MAP LQR completes the task on the run's evaluation
 * seed. Prints the summary; out (may be NULL) gets one row per run. 0, 1 on a failed run or
 * write, 2 on bad arguments. */
int bench_identify(const char *plant, long runs, long seed, const bench_experiment &x,
                   const char *out);

#endif
