/* fwi_hmac — SHA-256 (FIPS 180-4), HMAC-SHA256 (RFC 2104; test vectors RFC 4231) and the
 * authentication of gains messages.
 *
 * Gains tag (PROTOCOL.md §5): with E = the LCM encoding of the gains_t (fingerprint included) with
 * auth = true, tag = HMAC-SHA256(key, E[0 .. len(E) - 32)), i.e. over every encoded byte except
 * the tag field itself (tag is the last field, so its 32 bytes are the last 32 of E). The key
 * is pre-shared per rig, 1..64 bytes. Verification compares in constant time. excite_t is
 * signed the same way (its tag is its last field too).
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

/* Sets g->auth = 1 and g->tag to the tag of g under key (host side). FWI_E_ARG for a NULL or
 * empty key. */
FWI_NODISCARD int fwi_gains_sign(gtmsg_gains_t *g, const uint8_t *key, size_t key_len);
/* Checks an encoded gains payload (exactly fwi_msg_size(FWI_MSG_GAINS) bytes) against key:
 * FWI_OK when the tag verifies, FWI_E_CRC when it does not, FWI_E_ARG / FWI_E_DECODE for bad
 * arguments or length. Does not look at the auth flag. */
FWI_NODISCARD int fwi_gains_verify(const uint8_t *payload, size_t len, const uint8_t *key,
                                   size_t key_len);

/* The same for excite_t (fwi_msg_size(FWI_MSG_EXCITE) bytes for verify). */
FWI_NODISCARD int fwi_excite_sign(gtmsg_excite_t *e, const uint8_t *key, size_t key_len);
FWI_NODISCARD int fwi_excite_verify(const uint8_t *payload, size_t len, const uint8_t *key,
                                    size_t key_len);

#ifdef __cplusplus
}
#endif
#endif
