/* fwi-tool — host-side helper of firmware_iface (not part of any rig image).
 *
 *   fwi-tool vectors                       print PROTOCOL.md §5's test vectors, computed here
 *   fwi-tool tag TYPE KEY NH NR MESSAGE    the tag of MESSAGE (all hex) under the nonces
 *   fwi-tool keyblock RIG_ID KEY_FILE OUT  write the rig's 80-byte flash key block
 *
 * KEY_FILE holds the key as hex (2..128 digits; whitespace ignored) and must not be readable
 * by group or others. Exit status 0 on success, 2 on a usage or input error (message on stderr).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fwi.h"

static int fail(const char *fmt, const char *arg)
{
    fprintf(stderr, "fwi-tool: ");
    fprintf(stderr, fmt, arg);
    fputc('\n', stderr);
    return 2;
}

/* Hex text (whitespace ignored) into out; returns bytes or -1. */
static int unhex(const char *s, uint8_t *out, size_t cap)
{
    size_t n = 0;
    int hi = -1;
    for (; *s; s++) {
        if (*s == ' ' || *s == '\n' || *s == '\t' || *s == '\r') continue;
        int v = (*s >= '0' && *s <= '9') ? *s - '0'
                : (*s >= 'a' && *s <= 'f') ? *s - 'a' + 10
                : (*s >= 'A' && *s <= 'F') ? *s - 'A' + 10 : -1;
        if (v < 0) return -1;
        if (hi < 0) {
            hi = v;
            continue;
        }
        if (n >= cap) return -1;
        out[n++] = (uint8_t)(hi << 4 | v);
        hi = -1;
    }
    return hi < 0 ? (int)n : -1;
}

/* "name: hex", wrapped at 32 bytes per line, continuation lines indented by two spaces. */
static void field(const char *name, const uint8_t *p, size_t n)
{
    printf("%s:", name);
    for (size_t i = 0; i < n; i++) {
        if (i % 32 == 0) printf(i ? "\n  " : " ");
        printf("%02x", p[i]);
    }
    printf("\n");
}

static const uint8_t V_KEY[] = "gaintune test key, rig 7";
#define V_KEYLEN (sizeof V_KEY - 1)

static void vector(const char *title, const char *fields, uint8_t type, const void *msg,
                   const uint8_t *nh, const uint8_t *nr)
{
    uint8_t e[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, msg, e, sizeof e);
    if (n < 0 || fwi_auth_seal(type, e, (size_t)n, V_KEY, V_KEYLEN, nh, nr) != FWI_OK) {
        fprintf(stderr, "fwi-tool: cannot build vector %s\n", title);
        exit(1);
    }
    printf("vector: %s\n", title);
    printf("fields: %s\n", fields);
    printf("type: %02x\n", type);
    field("key", V_KEY, V_KEYLEN);
    field("host_nonce", nh, FWI_NONCE_LEN);
    field("rig_nonce", nr, FWI_NONCE_LEN);
    field("message", e, (size_t)n);
    field("tag", e + n - FWI_TAG_LEN, FWI_TAG_LEN);
    printf("\n");
}

static int cmd_vectors(void)
{
    uint8_t nh[FWI_NONCE_LEN], seed[FWI_NONCE_LEN], zero[FWI_NONCE_LEN] = {0};
    for (int i = 0; i < FWI_NONCE_LEN; i++) {
        nh[i] = (uint8_t)i;
        seed[i] = (uint8_t)(0xA0 + i);
    }
    fwi_auth_rig rig;
    if (fwi_auth_rig_init(&rig, V_KEY, V_KEYLEN, seed) != FWI_OK) return 1;
    /* the rig's first nonce, derived as fwi_auth.c does (any fresh nonce is conformant) */
    uint8_t in[4 + 16 + 4 + 16], mac[32];
    memcpy(in, "GTN1", 4);
    memcpy(in + 4, seed, 16);
    memset(in + 20, 0, 4);
    in[23] = 1;
    memcpy(in + 24, nh, 16);
    fwi_hmac_sha256(V_KEY, V_KEYLEN, in, sizeof in, mac);
    const uint8_t *nr = mac;
    { /* the rig's own derivation must agree: answer a hello and compare its pending nonce */
        gtmsg_host_heartbeat_t h0;
        memset(&h0, 0, sizeof h0);
        h0.rig_id = 7; h0.seq = 1;
        uint8_t e[128];
        int n = fwi_msg_encode(FWI_MSG_HOST_HEARTBEAT, &h0, e, sizeof e);
        if (n < 0 ||
            fwi_auth_seal(FWI_MSG_HOST_HEARTBEAT, e, (size_t)n, V_KEY, V_KEYLEN, nh, zero) ||
            fwi_auth_rig_heartbeat(&rig, 1, e, (size_t)n) != FWI_AUTH_HB_HELLO ||
            memcmp(rig.pending.nr, nr, FWI_NONCE_LEN) != 0) {
            fprintf(stderr, "fwi-tool: the rig nonce derivation disagrees with fwi_auth\n");
            return 1;
        }
    }
    printf("vector: rig nonce (HMAC-SHA256(key, \"GTN1\" | seed | counter | host_nonce), "
           "first 16 bytes)\n");
    field("key", V_KEY, V_KEYLEN);
    field("seed", seed, FWI_NONCE_LEN);
    printf("counter: 00000001\n");
    field("host_nonce", nh, FWI_NONCE_LEN);
    field("rig_nonce", nr, FWI_NONCE_LEN);
    printf("\n");

    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = 7; hb.seq = 1; hb.host_time_us = 1000000;
    vector("hello (host_heartbeat_t, rig_nonce unknown)",
           "rig_id 7, seq 1, host_time_us 1000000, report_ack_seq 0",
           FWI_MSG_HOST_HEARTBEAT, &hb, nh, zero);
    gtmsg_rig_status_t rs;
    memset(&rs, 0, sizeof rs);
    rs.rig_id = 7; rs.seq = 1; rs.tick = 0; rs.t_us = 5000; rs.mode = FWI_MODE_SAFE;
    rs.heartbeat_age_us = -1;
    vector("hello answer (rig_status_t)",
           "rig_id 7, seq 1, tick 0, t_us 5000, mode 3, heartbeat_age_us -1, all else 0",
           FWI_MSG_RIG_STATUS, &rs, nh, nr);
    hb.seq = 2; hb.host_time_us = 1100000; hb.report_ack_seq = 41;
    vector("heartbeat in the session (host_heartbeat_t)",
           "rig_id 7, seq 2, host_time_us 1100000, report_ack_seq 41",
           FWI_MSG_HOST_HEARTBEAT, &hb, nh, nr);
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = 7; g.seq = 1; g.episode_id = 42; g.n_x = 4; g.n_u = 1;
    g.K[0][0] = -1.0; g.K[0][1] = 25.0; g.K[0][2] = -1.5; g.K[0][3] = 2.0; g.x0[1] = 0.125;
    g.horizon = 2500; g.cost_budget = 3000.0;
    vector("gains (gains_t)",
           "rig_id 7, seq 1, episode_id 42, n_x 4, n_u 1, K[0][0..3] = -1, 25, -1.5, 2, "
           "x0[1] = 0.125, horizon 2500, cost_budget 3000, all else 0",
           FWI_MSG_GAINS, &g, nh, nr);
    gtmsg_ack_t a;
    memset(&a, 0, sizeof a);
    a.rig_id = 7; a.seq = 1; a.episode_id = 42; a.accepted = 1; a.reason = 0; a.tick = 120;
    vector("ack (ack_t)", "rig_id 7, seq 1, episode_id 42, accepted true, reason 0, tick 120",
           FWI_MSG_ACK, &a, nh, nr);
    gtmsg_report_t r;
    memset(&r, 0, sizeof r);
    r.rig_id = 7; r.seq = 1; r.episode_id = 42; r.cost = 1234.5; r.steps = 2500; r.n_x = 4;
    r.x_final[0] = 0.25; r.tick_start = 131; r.tick_end = 2631; r.homing_ticks = 11;
    vector("report (report_t)",
           "rig_id 7, seq 1, episode_id 42, cost 1234.5, steps 2500, abort_reason 0, n_x 4, "
           "x_final[0] = 0.25, tick_start 131, tick_end 2631, homing_ticks 11, repeat 0, "
           "all else 0",
           FWI_MSG_REPORT, &r, nh, nr);
    gtmsg_excite_t x;
    memset(&x, 0, sizeof x);
    x.rig_id = 7; x.seq = 2; x.experiment_id = 43; x.n_x = 4; x.n_u = 1;
    x.signal = FWI_EXCITE_WHITE; x.amplitude[0] = 2.0; x.seed = 12345; x.hold_ticks = 1;
    x.duration = 285;
    x.x_limit[0] = 3.0; x.x_limit[1] = 0.5; x.x_limit[2] = 100.0; x.x_limit[3] = 100.0;
    x.has_gain = 1;
    x.K[0][0] = -1.0; x.K[0][1] = 25.0; x.K[0][2] = -1.5; x.K[0][3] = 2.0;
    vector("excite (excite_t)",
           "rig_id 7, seq 2, experiment_id 43, n_x 4, n_u 1, signal 1 (white), amplitude[0] = 2, "
           "seed 12345, hold_ticks 1, duration 285, x_limit[0..3] = 3, 0.5, 100, 100, "
           "has_gain true, K[0][0..3] = -1, 25, -1.5, 2, all else 0",
           FWI_MSG_EXCITE, &x, nh, nr);
    rs.seq = 2; rs.tick = 50; rs.t_us = 105000; rs.mode = FWI_MODE_IDLE;
    rs.heartbeat_age_us = 4000; rs.last_seq = 2;
    vector("status in the session (rig_status_t)",
           "rig_id 7, seq 2, tick 50, t_us 105000, mode 0, last_seq 2, heartbeat_age_us 4000, "
           "all else 0",
           FWI_MSG_RIG_STATUS, &rs, nh, nr);
    return 0;
}

static int cmd_tag(char **argv)
{
    uint8_t key[256], nh[FWI_NONCE_LEN], nr[FWI_NONCE_LEN], e[FWI_PAYLOAD_MAX], tag[32];
    unsigned type;
    if (sscanf(argv[0], "%x", &type) != 1 || !fwi_auth_kind((int)type))
        return fail("tag: '%s' is not a signed type byte (hex)", argv[0]);
    int kl = unhex(argv[1], key, sizeof key);
    if (kl < 1) return fail("tag: bad key hex '%s'", argv[1]);
    if (unhex(argv[2], nh, sizeof nh) != FWI_NONCE_LEN)
        return fail("tag: bad host nonce '%s'", argv[2]);
    if (unhex(argv[3], nr, sizeof nr) != FWI_NONCE_LEN)
        return fail("tag: bad rig nonce '%s'", argv[3]);
    int n = unhex(argv[4], e, sizeof e);
    if (n != fwi_msg_size((int)type))
        return fail("tag: message is not the type's size (type %s)", argv[0]);
    fwi_auth_tag(key, (size_t)kl, (uint8_t)type, nh, nr, e, (size_t)n, tag);
    for (int i = 0; i < 32; i++) printf("%02x", tag[i]);
    printf("\n");
    return 0;
}

static int cmd_keyblock(char **argv)
{
    char *end;
    long rig = strtol(argv[0], &end, 10);
    if (*end || rig < 0 || rig > FWI_CAN_RIG_ID_MAX)
        return fail("keyblock: bad rig id '%s' (0..127)", argv[0]);
    struct stat st;
    if (stat(argv[1], &st) != 0) return fail("keyblock: cannot stat key file %s", argv[1]);
    if (st.st_mode & 077)
        return fail("keyblock: key file %s is readable by group or others (chmod 600 it)", argv[1]);
    FILE *f = fopen(argv[1], "r");
    if (!f) return fail("keyblock: cannot open key file %s", argv[1]);
    char text[512];
    size_t tn = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[tn] = 0;
    uint8_t key[FWI_HMAC_KEY_MAX], block[FWI_KEY_BLOCK_LEN];
    size_t kl = 0;
    if (tn >= sizeof text - 1 || fwi_key_parse_hex(text, tn, key, &kl) != FWI_OK)
        return fail("keyblock: key file %s must hold 1..64 bytes as hex digits", argv[1]);
    if (fwi_key_block_write((int32_t)rig, key, kl, block) != FWI_OK) return 1;
    f = fopen(argv[2], "wb");
    if (!f) return fail("keyblock: cannot create %s", argv[2]);
    int ok = fwrite(block, 1, sizeof block, f) == sizeof block;
    ok &= fclose(f) == 0;
    if (!ok) return fail("keyblock: cannot write %s", argv[2]);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 2 && !strcmp(argv[1], "vectors")) return cmd_vectors();
    if (argc == 7 && !strcmp(argv[1], "tag")) return cmd_tag(argv + 2);
    if (argc == 5 && !strcmp(argv[1], "keyblock")) return cmd_keyblock(argv + 2);
    fprintf(stderr, "usage: fwi-tool vectors\n"
                    "       fwi-tool tag TYPE KEY NH NR MESSAGE   (hex)\n"
                    "       fwi-tool keyblock RIG_ID KEY_FILE OUT.bin\n");
    return 2;
}
