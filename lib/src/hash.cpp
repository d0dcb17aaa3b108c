// 64-bit FNV-1a (contract in gt_hash.h).
#include "gaintune/gt_hash.h"

extern "C" uint64_t gt_fnv1a64(uint64_t h, const void *p, size_t n) {
    const unsigned char *b = static_cast<const unsigned char *>(p);
    for (size_t i = 0; i < n; ++i) {
        h ^= b[i];
        h *= 1099511628211ULL;
    }
    return h;
}
