/* fwi_excite — the excitation signals of a system-identification experiment (excite_t), one
 * value per input per tick, deterministic from the seed and allocation-free.
 *
 * Input i (0..n_u−1) has its own stream, derived from (seed, i) with splitmix64, so inputs are
 * uncorrelated and the signal is a function of (seed, i, tick) only:
 *   FWI_EXCITE_WHITE      e = a_i · clip(g, −3, 3), g ≈ N(0, 1) as the sum of 12 uniforms − 6
 *                         (Irwin–Hall: variance 1, no log/sqrt needed on the MCU), a new draw
 *                         every hold_ticks ticks; |e| ≤ 3 a_i, std ≈ 0.997 a_i (the clip
 *                         takes 0.27 % of the draws);
 *   FWI_EXCITE_PRBS       e = ±a_i from a maximal-length 31-bit LFSR (x³¹ + x²⁸ + 1, period
 *                         2³¹ − 1 bits), one bit every hold_ticks ticks;
 *   FWI_EXCITE_MULTISINE  e = (a_i / n) Σ_{k<n} sin(2π f_k t dt + φ_ik), f_k evenly spaced in
 *                         [f_min, f_max] (f_0 = f_min when n = 1), phases φ_ik uniform from the
 *                         stream; |e| ≤ a_i. Each sinusoid advances by an exact rotation per
 *                         tick (no sin per tick: the MCU's doubles are soft-float).
 * Tick 0 is the first excitation tick.
 *
 * Footprint: sizeof(fwi_excite_gen) ≈ 1.4 kB (16 sinusoids × 4 inputs). Reentrant per object.
 */
#ifndef FWI_EXCITE_H
#define FWI_EXCITE_H

#include <stdint.h>

#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum fwi_excite_signal {
    FWI_EXCITE_WHITE = 1,
    FWI_EXCITE_PRBS = 2,
    FWI_EXCITE_MULTISINE = 3
} fwi_excite_signal;

#define FWI_EXCITE_MAX_SINES 16
#define FWI_EXCITE_WHITE_CLIP 3.0 /* white noise is clipped at ± this many std */

typedef struct fwi_excite_gen {
    int signal, n_u;
    int32_t hold, left;                  /* ticks per value, ticks left of the current value */
    double amp[FWI_MAX_NU];
    double cur[FWI_MAX_NU];              /* white / PRBS: the value being held */
    uint64_t rng[FWI_MAX_NU];            /* splitmix64 states */
    uint32_t lfsr[FWI_MAX_NU];           /* PRBS registers (never 0) */
    int n_sines;
    double rc[FWI_EXCITE_MAX_SINES], rs[FWI_EXCITE_MAX_SINES]; /* cos, sin of 2π f_k dt */
    double c[FWI_MAX_NU][FWI_EXCITE_MAX_SINES], s[FWI_MAX_NU][FWI_EXCITE_MAX_SINES];
} fwi_excite_gen;

/* Sets up the generator for message e (signal fields as checked by fwi_excite_check) at tick
 * period dt [s]. FWI_E_ARG for a NULL argument, an unknown signal, hold < 1 or a bad
 * multisine band (the generator is then left outputting zeros). */
FWI_NODISCARD int fwi_excite_gen_init(fwi_excite_gen *g, const gtmsg_excite_t *e, double dt);
/* The next tick's excitation into out (n_u entries). */
void fwi_excite_gen_next(fwi_excite_gen *g, double *out);

#ifdef __cplusplus
}
#endif
#endif
