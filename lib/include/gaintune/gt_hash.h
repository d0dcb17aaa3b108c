/* gaintune — 64-bit FNV-1a, the one hash of the project's fingerprints (config, tuner, journal).
 * Chainable: gt_fnv1a64(gt_fnv1a64(GT_FNV1A64_BASIS, a, na), b, nb) hashes a then b. Not a
 * cryptographic hash; p may be NULL only when n is 0. */
#ifndef GT_HASH_H
#define GT_HASH_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GT_FNV1A64_BASIS 1469598103934665603ULL

uint64_t gt_fnv1a64(uint64_t h, const void *p, size_t n);

#ifdef __cplusplus
}
#endif
#endif
