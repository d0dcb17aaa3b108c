/* fwi_auth — signed sessions between one host and one rig (PROTOCOL.md §5).
 *
 * Every authenticated message ends with `boolean auth; byte tag[32]` (gains, excite, ack,
 * report, rig_status, host_heartbeat; rig_state is not signed). With E = the message's LCM encoding
 * (fingerprint included, auth = 1, the nonce fields filled where the type has them):
 *
 *   tag = HMAC-SHA256(key, "GTA1" | type (1) | host_nonce (16) | rig_nonce (16) | E[0 .. len-32))
 *
 * E holds the rig id at bytes 8..11 and the message's sequence number at bytes 12..19 for every
 * signed type, so a tag binds session, rig, type and sequence. A session is the nonce pair: the
 * host draws host_nonce at every session start; the rig answers with rig_nonce, derived from a
 * per-boot seed (HMAC(key, "GTN1" | seed | counter | host_nonce), first 16 bytes).
 *
 *   host: heartbeat (host_nonce = Nh, rig_nonce = 0, tagged)            "hello"
 *   rig:  rig_status (host_nonce = Nh, rig_nonce = Nr, tagged)           pending session (Nh, Nr)
 *   host: heartbeats and gains under (Nh, Nr); the first heartbeat that verifies under the
 *         pending pair makes it the rig's active session and feeds the watchdog.
 *
 * Rig rules: a heartbeat feeds the watchdog only when its tag verifies under the active or the
 * pending session and (active session) its seq exceeds the last one taken. A hello (rig_nonce
 * all zero, tag verifying under (Nh, 0)) opens a pending session for its Nh (kept if Nh is
 * already pending; refused as stale if Nh is the active session's) and is answered by an
 * immediate status; it never feeds the watchdog. Any other heartbeat is refused: no tag or a
 * wrong one (FWI_E_AUTH), a session the rig does not have (FWI_E_SESSION), a used seq
 * (FWI_E_STALE). Requests (gains, excite) verify under the active session only.
 * Host rules: a status with its own Nh and a tag that verifies teaches it Nr; a later verified
 * status with its Nh but another Nr means: start again with a fresh Nh; so does a second
 * without a verified status (the rig rebooted and lost the session). Anything signed under
 * another Nh is from another session and never verifies.
 *
 * Nonces come from the caller: the host from its OS random source, the rig from a per-boot seed
 * (hardware RNG, or a boot counter kept in flash with the device id) — a seed repeated across
 * boots lets a recorded session replay. Keys are 1..64 bytes, copied into the objects.
 * Portable C99, no allocation; verification compares in constant time.
 */
#ifndef FWI_AUTH_H
#define FWI_AUTH_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_hmac.h"
#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FWI_NONCE_LEN 16
#define FWI_AUTH_LABEL "GTA1"      /* MAC domain label, 4 ASCII bytes */
#define FWI_AUTH_NONCE_LABEL "GTN1" /* rig nonce derivation label */
/* Offsets from the END of an encoded message of the trailer fields. */
#define FWI_AUTH_OFF_TAG FWI_TAG_LEN                 /* tag = E[len - 32 .. len) */
#define FWI_AUTH_OFF_FLAG (FWI_TAG_LEN + 1)          /* auth byte = E[len - 33] */
#define FWI_AUTH_OFF_RN (FWI_TAG_LEN + 1 + FWI_NONCE_LEN)     /* rig_nonce (status, heartbeat) */
#define FWI_AUTH_OFF_HN (FWI_TAG_LEN + 1 + 2 * FWI_NONCE_LEN) /* host_nonce (status, heartbeat) */

/* 1 when the type carries the auth trailer (gains, excite, ack, report, rig_status, heartbeat);
 * 2 when it also carries the nonce fields (rig_status, host_heartbeat); 0 otherwise. */
int fwi_auth_kind(int type);

/* The tag of an encoded message E[0..len) of `type` under the nonce pair (len = the type's
 * size; the last 32 bytes, the tag itself, are not read). */
void fwi_auth_tag(const uint8_t *key, size_t key_len, uint8_t type,
                  const uint8_t nh[FWI_NONCE_LEN], const uint8_t nr[FWI_NONCE_LEN],
                  const uint8_t *e, size_t len, uint8_t tag[FWI_TAG_LEN]);
/* Signs an encoded message in place: writes the nonces (types of kind 2), auth = 1 and the tag.
 * FWI_E_ARG (NULL, empty key), FWI_E_TYPE (type not signed), FWI_E_DECODE (len not the type's). */
FWI_NODISCARD int fwi_auth_seal(uint8_t type, uint8_t *e, size_t len, const uint8_t *key,
                                size_t key_len, const uint8_t nh[FWI_NONCE_LEN],
                                const uint8_t nr[FWI_NONCE_LEN]);
/* Checks an encoded message against the pair: FWI_OK, or FWI_E_AUTH (auth byte not 1, tag
 * wrong), FWI_E_ARG, FWI_E_TYPE, FWI_E_DECODE as fwi_auth_seal. Types of kind 2 must also carry
 * exactly nh and nr in their nonce fields. */
FWI_NODISCARD int fwi_auth_check(uint8_t type, const uint8_t *e, size_t len, const uint8_t *key,
                                 size_t key_len, const uint8_t nh[FWI_NONCE_LEN],
                                 const uint8_t nr[FWI_NONCE_LEN]);
/* Reads the nonce fields of an encoded status or heartbeat (kind 2); FWI_E_TYPE / FWI_E_DECODE. */
FWI_NODISCARD int fwi_auth_nonces(uint8_t type, const uint8_t *e, size_t len,
                                  uint8_t nh[FWI_NONCE_LEN], uint8_t nr[FWI_NONCE_LEN]);

/* Signs a request (host side): sets auth = 1 and the tag under the pair. FWI_E_ARG for a NULL
 * argument or a bad key. */
FWI_NODISCARD int fwi_auth_sign_gains(gtmsg_gains_t *g, const uint8_t *key, size_t key_len,
                                      const uint8_t nh[FWI_NONCE_LEN],
                                      const uint8_t nr[FWI_NONCE_LEN]);
FWI_NODISCARD int fwi_auth_sign_excite(gtmsg_excite_t *x, const uint8_t *key, size_t key_len,
                                       const uint8_t nh[FWI_NONCE_LEN],
                                       const uint8_t nr[FWI_NONCE_LEN]);

/* ---- the rig's key block: the key lives in flash, written per rig, never in the image ----
 * 80 bytes, integers BE: magic "GTK1" (4) | rig_id (4) | key_len (4, 0..64; 0 = no
 * authentication) | key (64, zero-padded) | CRC-32/IEEE of the 76 bytes before it (4).
 * Written by `fwi-tool keyblock` (firmware_iface/README.md), read by fw/main.c at start. */
#define FWI_KEY_BLOCK_LEN 80
#define FWI_KEY_BLOCK_MAGIC "GTK1"
/* FWI_E_ARG for key_len > 64 or a NULL argument. */
FWI_NODISCARD int fwi_key_block_write(int32_t rig_id, const uint8_t *key, size_t key_len,
                                      uint8_t out[FWI_KEY_BLOCK_LEN]);
/* FWI_OK with the fields, or FWI_E_TRUNCATED (n < 80), FWI_E_DECODE (magic: e.g. erased flash),
 * FWI_E_CRC, FWI_E_ARG (key_len > 64). */
FWI_NODISCARD int fwi_key_block_read(const uint8_t *in, size_t n, int32_t *rig_id,
                                     uint8_t key[FWI_HMAC_KEY_MAX], size_t *key_len);

/* A key file's text: 1..64 bytes as hex digits (2..128), ASCII whitespace anywhere ignored.
 * FWI_OK with the key, FWI_E_DECODE for a non-hex character or an odd digit count, FWI_E_ARG
 * for no byte or more than 64. */
FWI_NODISCARD int fwi_key_parse_hex(const char *text, size_t n, uint8_t key[FWI_HMAC_KEY_MAX],
                                    size_t *key_len);

/* ---- rig side ---- */
typedef struct fwi_auth_session {
    uint8_t nh[FWI_NONCE_LEN], nr[FWI_NONCE_LEN];
    int valid;
    int64_t hb_seq;            /* last heartbeat seq taken in this session */
} fwi_auth_session;

typedef struct fwi_auth_rig {
    uint8_t key[FWI_HMAC_KEY_MAX];
    size_t key_len;            /* 0 = authentication off: every call is a no-op / accepts */
    uint8_t seed[FWI_NONCE_LEN];
    uint32_t counter;          /* rig nonces drawn since init */
    fwi_auth_session active, pending;
} fwi_auth_rig;

/* key_len 0 turns authentication off. FWI_E_ARG for key_len > 64 or a NULL key/seed with a key. */
FWI_NODISCARD int fwi_auth_rig_init(fwi_auth_rig *a, const uint8_t *key, size_t key_len,
                                    const uint8_t seed[FWI_NONCE_LEN]);
/* What a heartbeat does, given its decoded seq and its encoded payload: */
#define FWI_AUTH_HB_LIVE 0   /* verified in a session: feed the watchdog */
#define FWI_AUTH_HB_HELLO 1  /* authentic, outside the sessions: pending session made, send a
                                status now (fwi_auth_rig_seal with use_pending = 1) */
/* ... or FWI_E_AUTH (no tag / tag wrong), FWI_E_SESSION (not a session of this rig),
 * FWI_E_STALE (seq not above the session's last, or a hello of the active session). */
int fwi_auth_rig_heartbeat(fwi_auth_rig *a, int64_t seq, const uint8_t *e, size_t len);
/* A request payload (gains_t or excite_t): FWI_OK when its tag verifies under the active
 * session, else FWI_E_AUTH. */
int fwi_auth_rig_request(const fwi_auth_rig *a, uint8_t type, const uint8_t *e, size_t len);
/* Signs an outgoing encoded message in place when the type is signed and authentication is
 * on: under the active session, or the pending one when use_pending (or when there is no
 * active session). With no session the message leaves unsigned (auth = 0). Returns 1 when
 * signed, 0 when not. */
int fwi_auth_rig_seal(const fwi_auth_rig *a, uint8_t type, uint8_t *e, size_t len, int use_pending);

/* ---- host side ---- */
typedef struct fwi_auth_host {
    uint8_t key[FWI_HMAC_KEY_MAX];
    size_t key_len;
    int32_t rig_id;
    uint8_t nh[FWI_NONCE_LEN], nr[FWI_NONCE_LEN];
    int established;           /* nr known (a status with our nh verified) */
    int64_t last_status_seq;   /* highest rig_status seq taken in this session */
    uint32_t n_restarts;       /* sessions started after the first */
} fwi_auth_host;

/* Starts the first session with host nonce nh (16 fresh random bytes). FWI_E_ARG for a bad key. */
FWI_NODISCARD int fwi_auth_host_init(fwi_auth_host *h, int32_t rig_id, const uint8_t *key,
                                     size_t key_len, const uint8_t nh[FWI_NONCE_LEN]);
/* Starts a new session (fresh nh): forgets nr; statuses of the old session stop verifying. */
void fwi_auth_host_restart(fwi_auth_host *h, const uint8_t nh[FWI_NONCE_LEN]);
/* Signs an outgoing heartbeat (always: a hello while not established), gains or excite
 * (FWI_E_STATE while not established). Same errors as fwi_auth_seal. */
FWI_NODISCARD int fwi_auth_host_seal(const fwi_auth_host *h, uint8_t type, uint8_t *e, size_t len);
/* Checks an incoming rig -> host message (encoded payload):
 *   FWI_OK: verified (a status may have established the session: see h->established);
 *   FWI_AUTH_RESTART (1): a verified status of our nh with another rig nonce: call
 *     fwi_auth_host_restart with a fresh nonce (the rig rebooted or the message is replayed);
 *   FWI_E_NOT_MINE: another rig's id; FWI_E_SESSION: signed under another host nonce (an
 *   earlier session or another host); FWI_E_AUTH: unsigned, wrong tag, or not established yet;
 *   FWI_E_STALE: a status seq not above the last taken; FWI_E_TYPE for unsigned types
 *   (rig_state), FWI_E_DECODE for a wrong length. */
#define FWI_AUTH_RESTART 1
int fwi_auth_host_check(fwi_auth_host *h, uint8_t type, const uint8_t *e, size_t len);

#ifdef __cplusplus
}
#endif
#endif
