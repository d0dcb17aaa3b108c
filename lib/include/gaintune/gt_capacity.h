/* gaintune — compile-time capacities.
 *
 * Every workspace in lib/ is sized from these constants and allocated once at init; nothing
 * allocates after that (tests/alloc_test.c proves it). Override any of them with -D at build
 * time; footprints scale as stated per workspace in the module headers.
 */
#ifndef GT_CAPACITY_H
#define GT_CAPACITY_H

#ifndef GT_MAX_DIM
#define GT_MAX_DIM 64        /* BO parameters (48 gains for the quadcopter) */
#endif
#ifndef GT_MAX_OBS
#define GT_MAX_OBS 256       /* BO observations kept in the GP */
#endif
#ifndef GT_MAX_NX
#define GT_MAX_NX 12         /* plant states */
#endif
#ifndef GT_MAX_NU
#define GT_MAX_NU 4          /* plant inputs */
#endif
#ifndef GT_MAX_K_SAMPLES
#define GT_MAX_K_SAMPLES 2000 /* model samples drawn for domain selection */
#endif
#ifndef GT_MAX_STARTS
#define GT_MAX_STARTS 64     /* multi-start points of the bounded optimiser */
#endif
#ifndef GT_MAX_PENDING
#define GT_MAX_PENDING 8     /* BO points in flight at once (pending + suggested in one batch) */
#endif

#endif
