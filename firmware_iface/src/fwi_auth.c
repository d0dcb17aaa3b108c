/* fwi_auth — see fwi_auth.h for the session protocol. */
#include "fwi_auth.h"

#include <string.h>

static const uint8_t zero_nonce[FWI_NONCE_LEN];

int fwi_auth_kind(int type)
{
    switch (type) {
    case FWI_MSG_GAINS:
    case FWI_MSG_EXCITE:
    case FWI_MSG_ACK:
    case FWI_MSG_REPORT: return 1;
    case FWI_MSG_RIG_STATUS:
    case FWI_MSG_HOST_HEARTBEAT: return 2;
    default: return 0;
    }
}

/* FWI_OK when (type, len) is a signed message of its exact size. */
static int shape(uint8_t type, const uint8_t *e, size_t len)
{
    if (!e) return FWI_E_ARG;
    if (!fwi_auth_kind(type)) return FWI_E_TYPE;
    return len == (size_t)fwi_msg_size(type) ? FWI_OK : FWI_E_DECODE;
}

/* HMAC-SHA256 over label | type | nh | nr | e[0..len-32), streamed: the message is never copied. */
void fwi_auth_tag(const uint8_t *key, size_t key_len, uint8_t type,
                  const uint8_t nh[FWI_NONCE_LEN], const uint8_t nr[FWI_NONCE_LEN],
                  const uint8_t *e, size_t len, uint8_t tag[FWI_TAG_LEN])
{
    uint8_t k[FWI_SHA256_BLOCK] = {0}, pad[FWI_SHA256_BLOCK], inner[FWI_SHA256_LEN];
    fwi_sha256 s;
    if (key_len > FWI_SHA256_BLOCK) {
        fwi_sha256_init(&s); fwi_sha256_update(&s, key, key_len); fwi_sha256_final(&s, k);
    } else if (key_len) {
        memcpy(k, key, key_len);
    }
    for (int i = 0; i < FWI_SHA256_BLOCK; i++) pad[i] = k[i] ^ 0x36u;
    fwi_sha256_init(&s);
    fwi_sha256_update(&s, pad, sizeof pad);
    fwi_sha256_update(&s, FWI_AUTH_LABEL, 4);
    fwi_sha256_update(&s, &type, 1);
    fwi_sha256_update(&s, nh, FWI_NONCE_LEN);
    fwi_sha256_update(&s, nr, FWI_NONCE_LEN);
    fwi_sha256_update(&s, e, len - FWI_TAG_LEN);
    fwi_sha256_final(&s, inner);
    for (int i = 0; i < FWI_SHA256_BLOCK; i++) pad[i] = k[i] ^ 0x5cu;
    fwi_sha256_init(&s);
    fwi_sha256_update(&s, pad, sizeof pad);
    fwi_sha256_update(&s, inner, sizeof inner);
    fwi_sha256_final(&s, tag);
}

int fwi_auth_seal(uint8_t type, uint8_t *e, size_t len, const uint8_t *key, size_t key_len,
                  const uint8_t nh[FWI_NONCE_LEN], const uint8_t nr[FWI_NONCE_LEN])
{
    if (!key || key_len == 0 || key_len > FWI_HMAC_KEY_MAX || !nh || !nr) return FWI_E_ARG;
    int st = shape(type, e, len);
    if (st != FWI_OK) return st;
    if (fwi_auth_kind(type) == 2) {
        memcpy(e + len - FWI_AUTH_OFF_HN, nh, FWI_NONCE_LEN);
        memcpy(e + len - FWI_AUTH_OFF_RN, nr, FWI_NONCE_LEN);
    }
    e[len - FWI_AUTH_OFF_FLAG] = 1;
    fwi_auth_tag(key, key_len, type, nh, nr, e, len, e + len - FWI_AUTH_OFF_TAG);
    return FWI_OK;
}

int fwi_auth_check(uint8_t type, const uint8_t *e, size_t len, const uint8_t *key,
                   size_t key_len, const uint8_t nh[FWI_NONCE_LEN], const uint8_t nr[FWI_NONCE_LEN])
{
    if (!key || key_len == 0 || key_len > FWI_HMAC_KEY_MAX || !nh || !nr) return FWI_E_ARG;
    int st = shape(type, e, len);
    if (st != FWI_OK) return st;
    if (e[len - FWI_AUTH_OFF_FLAG] != 1) return FWI_E_AUTH;
    if (fwi_auth_kind(type) == 2 &&
        (memcmp(e + len - FWI_AUTH_OFF_HN, nh, FWI_NONCE_LEN) != 0 ||
         memcmp(e + len - FWI_AUTH_OFF_RN, nr, FWI_NONCE_LEN) != 0))
        return FWI_E_AUTH;
    uint8_t tag[FWI_TAG_LEN];
    fwi_auth_tag(key, key_len, type, nh, nr, e, len, tag);
    return fwi_ct_equal(tag, e + len - FWI_AUTH_OFF_TAG, FWI_TAG_LEN) ? FWI_OK : FWI_E_AUTH;
}

int fwi_auth_nonces(uint8_t type, const uint8_t *e, size_t len, uint8_t nh[FWI_NONCE_LEN],
                    uint8_t nr[FWI_NONCE_LEN])
{
    int st = shape(type, e, len);
    if (st != FWI_OK) return st;
    if (fwi_auth_kind(type) != 2) return FWI_E_TYPE;
    memcpy(nh, e + len - FWI_AUTH_OFF_HN, FWI_NONCE_LEN);
    memcpy(nr, e + len - FWI_AUTH_OFF_RN, FWI_NONCE_LEN);
    return FWI_OK;
}

/* Signs a request struct whose last fields are auth and tag (gains_t, excite_t). */
static int sign_request(int type, const void *msg, int8_t *auth, uint8_t *tag, const uint8_t *key,
                        size_t key_len, const uint8_t *nh, const uint8_t *nr)
{
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    *auth = 1;
    memset(tag, 0, FWI_TAG_LEN);
    int n = fwi_msg_encode(type, msg, buf, sizeof buf);
    if (n < 0) return n;
    int st = fwi_auth_seal((uint8_t)type, buf, (size_t)n, key, key_len, nh, nr);
    if (st != FWI_OK) return st;
    memcpy(tag, buf + n - FWI_TAG_LEN, FWI_TAG_LEN);
    return FWI_OK;
}

int fwi_auth_sign_gains(gtmsg_gains_t *g, const uint8_t *key, size_t key_len,
                        const uint8_t nh[FWI_NONCE_LEN], const uint8_t nr[FWI_NONCE_LEN])
{
    if (!g) return FWI_E_ARG;
    return sign_request(FWI_MSG_GAINS, g, &g->auth, g->tag, key, key_len, nh, nr);
}

int fwi_auth_sign_excite(gtmsg_excite_t *x, const uint8_t *key, size_t key_len,
                         const uint8_t nh[FWI_NONCE_LEN], const uint8_t nr[FWI_NONCE_LEN])
{
    if (!x) return FWI_E_ARG;
    return sign_request(FWI_MSG_EXCITE, x, &x->auth, x->tag, key, key_len, nh, nr);
}

/* ---- key block ---- */

static void put_be32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (24 - 8 * i));
}

static uint32_t get_be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

int fwi_key_block_write(int32_t rig_id, const uint8_t *key, size_t key_len,
                        uint8_t out[FWI_KEY_BLOCK_LEN])
{
    if (!out || key_len > FWI_HMAC_KEY_MAX || (key_len && !key)) return FWI_E_ARG;
    memset(out, 0, FWI_KEY_BLOCK_LEN);
    memcpy(out, FWI_KEY_BLOCK_MAGIC, 4);
    put_be32(out + 4, (uint32_t)rig_id);
    put_be32(out + 8, (uint32_t)key_len);
    if (key_len) memcpy(out + 12, key, key_len);
    put_be32(out + 76, fwi_crc32(0, out, 76));
    return FWI_OK;
}

int fwi_key_block_read(const uint8_t *in, size_t n, int32_t *rig_id,
                       uint8_t key[FWI_HMAC_KEY_MAX], size_t *key_len)
{
    if (!in || !rig_id || !key || !key_len) return FWI_E_ARG;
    if (n < FWI_KEY_BLOCK_LEN) return FWI_E_TRUNCATED;
    if (memcmp(in, FWI_KEY_BLOCK_MAGIC, 4) != 0) return FWI_E_DECODE;
    if (get_be32(in + 76) != fwi_crc32(0, in, 76)) return FWI_E_CRC;
    const uint32_t len = get_be32(in + 8);
    if (len > FWI_HMAC_KEY_MAX) return FWI_E_ARG;
    *rig_id = (int32_t)get_be32(in + 4);
    memcpy(key, in + 12, FWI_HMAC_KEY_MAX);
    *key_len = len;
    return FWI_OK;
}

int fwi_key_parse_hex(const char *text, size_t n, uint8_t key[FWI_HMAC_KEY_MAX], size_t *key_len)
{
    if (!text || !key || !key_len) return FWI_E_ARG;
    size_t k = 0;
    int hi = -1;
    for (size_t i = 0; i < n; i++) {
        const char ch = text[i];
        if (ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == '\v' || ch == '\f')
            continue;
        int v = (ch >= '0' && ch <= '9') ? ch - '0'
                : (ch >= 'a' && ch <= 'f') ? ch - 'a' + 10
                : (ch >= 'A' && ch <= 'F') ? ch - 'A' + 10 : -1;
        if (v < 0) return FWI_E_DECODE;
        if (hi < 0) {
            hi = v;
            continue;
        }
        if (k >= FWI_HMAC_KEY_MAX) return FWI_E_ARG;
        key[k++] = (uint8_t)(hi << 4 | v);
        hi = -1;
    }
    if (hi >= 0) return FWI_E_DECODE;
    if (k == 0) return FWI_E_ARG;
    *key_len = k;
    return FWI_OK;
}

/* ---- rig ---- */

int fwi_auth_rig_init(fwi_auth_rig *a, const uint8_t *key, size_t key_len,
                      const uint8_t seed[FWI_NONCE_LEN])
{
    if (!a || key_len > FWI_HMAC_KEY_MAX || (key_len && (!key || !seed))) return FWI_E_ARG;
    memset(a, 0, sizeof *a);
    if (key_len) {
        memcpy(a->key, key, key_len);
        memcpy(a->seed, seed, FWI_NONCE_LEN);
    }
    a->key_len = key_len;
    return FWI_OK;
}

/* nr = HMAC(key, "GTN1" | seed | counter BE32 | nh)[0..16): unique per (boot seed, counter). */
static void draw_nonce(fwi_auth_rig *a, const uint8_t nh[FWI_NONCE_LEN], uint8_t nr[FWI_NONCE_LEN])
{
    uint8_t in[4 + FWI_NONCE_LEN + 4 + FWI_NONCE_LEN], out[FWI_SHA256_LEN];
    const uint32_t n = ++a->counter;
    memcpy(in, FWI_AUTH_NONCE_LABEL, 4);
    memcpy(in + 4, a->seed, FWI_NONCE_LEN);
    for (int i = 0; i < 4; i++) in[4 + FWI_NONCE_LEN + i] = (uint8_t)(n >> (24 - 8 * i));
    memcpy(in + 8 + FWI_NONCE_LEN, nh, FWI_NONCE_LEN);
    fwi_hmac_sha256(a->key, a->key_len, in, sizeof in, out);
    memcpy(nr, out, FWI_NONCE_LEN);
    if (memcmp(nr, zero_nonce, FWI_NONCE_LEN) == 0) nr[0] = 1; /* zero means "unknown" */
}

static int same_pair(const fwi_auth_session *s, const uint8_t *nh, const uint8_t *nr)
{
    return s->valid && memcmp(s->nh, nh, FWI_NONCE_LEN) == 0 &&
           memcmp(s->nr, nr, FWI_NONCE_LEN) == 0;
}

int fwi_auth_rig_heartbeat(fwi_auth_rig *a, int64_t seq, const uint8_t *e, size_t len)
{
    if (!a->key_len) return FWI_AUTH_HB_LIVE;
    uint8_t nh[FWI_NONCE_LEN], nr[FWI_NONCE_LEN];
    if (fwi_auth_nonces(FWI_MSG_HOST_HEARTBEAT, e, len, nh, nr) != FWI_OK) return FWI_E_AUTH;
    /* The tag must verify under the nonces the message carries, whatever comes next. */
    if (fwi_auth_check(FWI_MSG_HOST_HEARTBEAT, e, len, a->key, a->key_len, nh, nr) != FWI_OK)
        return FWI_E_AUTH;
    if (same_pair(&a->active, nh, nr)) {
        if (seq <= a->active.hb_seq) return FWI_E_STALE;
        a->active.hb_seq = seq;
        return FWI_AUTH_HB_LIVE;
    }
    if (same_pair(&a->pending, nh, nr)) {
        a->active = a->pending;
        a->active.hb_seq = seq;
        memset(&a->pending, 0, sizeof a->pending);
        return FWI_AUTH_HB_LIVE;
    }
    /* A heartbeat of a session this rig does not have (an earlier one, or from before a reboot):
     * only a hello (rig_nonce all zero) opens a session. */
    if (memcmp(nr, zero_nonce, FWI_NONCE_LEN) != 0) return FWI_E_SESSION;
    /* The live host never says hello again under its session's nh (it restarts with a fresh
     * one): this is a replay from the active session. */
    if (a->active.valid && memcmp(a->active.nh, nh, FWI_NONCE_LEN) == 0) return FWI_E_STALE;
    /* Authentic but outside both sessions: a hello (or a replay of one: it only opens a
     * pending session that nobody without the key can confirm). */
    if (!(a->pending.valid && memcmp(a->pending.nh, nh, FWI_NONCE_LEN) == 0)) {
        memcpy(a->pending.nh, nh, FWI_NONCE_LEN);
        draw_nonce(a, nh, a->pending.nr);
        a->pending.valid = 1;
        a->pending.hb_seq = 0;
    }
    return FWI_AUTH_HB_HELLO;
}

int fwi_auth_rig_request(const fwi_auth_rig *a, uint8_t type, const uint8_t *e, size_t len)
{
    if (!a->key_len) return FWI_OK;
    if (!a->active.valid || (type != FWI_MSG_GAINS && type != FWI_MSG_EXCITE)) return FWI_E_AUTH;
    return fwi_auth_check(type, e, len, a->key, a->key_len, a->active.nh, a->active.nr) == FWI_OK
               ? FWI_OK
               : FWI_E_AUTH;
}

int fwi_auth_rig_seal(const fwi_auth_rig *a, uint8_t type, uint8_t *e, size_t len, int use_pending)
{
    if (!a->key_len || !fwi_auth_kind(type)) return 0;
    const fwi_auth_session *s = (use_pending || !a->active.valid) ? &a->pending : &a->active;
    if (!s->valid) return 0;
    return fwi_auth_seal(type, e, len, a->key, a->key_len, s->nh, s->nr) == FWI_OK;
}

/* ---- host ---- */

int fwi_auth_host_init(fwi_auth_host *h, int32_t rig_id, const uint8_t *key, size_t key_len,
                       const uint8_t nh[FWI_NONCE_LEN])
{
    if (!h || !key || key_len == 0 || key_len > FWI_HMAC_KEY_MAX || !nh) return FWI_E_ARG;
    memset(h, 0, sizeof *h);
    memcpy(h->key, key, key_len);
    h->key_len = key_len;
    h->rig_id = rig_id;
    memcpy(h->nh, nh, FWI_NONCE_LEN);
    return FWI_OK;
}

void fwi_auth_host_restart(fwi_auth_host *h, const uint8_t nh[FWI_NONCE_LEN])
{
    memcpy(h->nh, nh, FWI_NONCE_LEN);
    memset(h->nr, 0, sizeof h->nr);
    h->established = 0;
    h->last_status_seq = 0;
    h->n_restarts++;
}

int fwi_auth_host_seal(const fwi_auth_host *h, uint8_t type, uint8_t *e, size_t len)
{
    if (type != FWI_MSG_HOST_HEARTBEAT && type != FWI_MSG_GAINS && type != FWI_MSG_EXCITE)
        return FWI_E_TYPE;
    if (type != FWI_MSG_HOST_HEARTBEAT && !h->established) return FWI_E_STATE;
    return fwi_auth_seal(type, e, len, h->key, h->key_len, h->nh, h->nr);
}

static int32_t be32(const uint8_t *p) { return (int32_t)get_be32(p); }

static int64_t be64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v = (v << 8) | p[i];
    return (int64_t)v;
}

static int host_status(fwi_auth_host *h, const uint8_t *e, size_t len)
{
    uint8_t nh[FWI_NONCE_LEN], nr[FWI_NONCE_LEN];
    int st = fwi_auth_nonces(FWI_MSG_RIG_STATUS, e, len, nh, nr);
    if (st != FWI_OK) return st;
    if (e[len - FWI_AUTH_OFF_FLAG] != 1) return FWI_E_AUTH;
    if (memcmp(nh, h->nh, FWI_NONCE_LEN) != 0) return FWI_E_SESSION;
    if (fwi_auth_check(FWI_MSG_RIG_STATUS, e, len, h->key, h->key_len, nh, nr) != FWI_OK)
        return FWI_E_AUTH;
    const int64_t seq = be64(e + 12);
    if (!h->established) {
        memcpy(h->nr, nr, FWI_NONCE_LEN);
        h->established = 1;
        h->last_status_seq = seq;
        return FWI_OK;
    }
    if (memcmp(nr, h->nr, FWI_NONCE_LEN) != 0) return FWI_AUTH_RESTART;
    if (seq <= h->last_status_seq) return FWI_E_STALE;
    h->last_status_seq = seq;
    return FWI_OK;
}

int fwi_auth_host_check(fwi_auth_host *h, uint8_t type, const uint8_t *e, size_t len)
{
    if (!h || !e) return FWI_E_ARG;
    if (type != FWI_MSG_ACK && type != FWI_MSG_REPORT && type != FWI_MSG_RIG_STATUS)
        return FWI_E_TYPE;
    int st = shape(type, e, len);
    if (st != FWI_OK) return st;
    if (be32(e + 8) != h->rig_id) return FWI_E_NOT_MINE;
    if (type == FWI_MSG_RIG_STATUS) return host_status(h, e, len);
    if (!h->established) return FWI_E_AUTH;
    return fwi_auth_check(type, e, len, h->key, h->key_len, h->nh, h->nr);
}
