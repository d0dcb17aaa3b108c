/* fwi_hmac — SHA-256 (FIPS 180-4) and HMAC-SHA256 (RFC 2104; test vectors RFC 4231), the
 * primitives of the message tags (fwi_auth.h says what is signed).
 *
 * Portable C99, no allocation; contexts live on the caller's stack.
 */
#ifndef FWI_HMAC_H
#define FWI_HMAC_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FWI_SHA256_LEN 32
#define FWI_SHA256_BLOCK 64
#define FWI_HMAC_KEY_MAX 64

typedef struct fwi_sha256 {
    uint32_t h[8];
    uint64_t n_bytes;
    uint8_t block[64];
    size_t fill;
} fwi_sha256;

void fwi_sha256_init(fwi_sha256 *s);
void fwi_sha256_update(fwi_sha256 *s, const void *data, size_t len);
void fwi_sha256_final(fwi_sha256 *s, uint8_t out[FWI_SHA256_LEN]);

/* HMAC-SHA256 of msg with a key of any length (keys longer than 64 bytes are hashed first). */
void fwi_hmac_sha256(const uint8_t *key, size_t key_len, const uint8_t *msg, size_t len,
                     uint8_t out[FWI_SHA256_LEN]);

/* Constant-time comparison: 1 when the n bytes are equal. */
int fwi_ct_equal(const uint8_t *a, const uint8_t *b, size_t n);

#ifdef __cplusplus
}
#endif
#endif
