/* [rig] key_file: the rig's pre-shared key for signed sessions (firmware_iface/fwi_auth.h).
 * The file must be a regular file that neither group nor others may read or write, holding
 * 1..64 bytes as hex digits (ASCII whitespace ignored). */
#ifndef GT_HOST_CONFIG_KEY_H
#define GT_HOST_CONFIG_KEY_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 0 with key/key_len filled, or -1 with `why` (starting with the path) saying what is wrong:
 * missing, not a regular file, accessible by group/others (with its mode), malformed. */
int config_key_read(const char *path, uint8_t key[64], size_t *key_len, char *why, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
