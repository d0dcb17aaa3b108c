/* PROTOCOL.md §5.1's vectors, read from the document, against the code that verifies them: every
 * message decodes as its type and its tag is fwi_auth_tag's; a rig (fwi_auth_rig, the boot seed of
 * the rig-nonce vector) takes the hello, derives the documented rig nonce, takes the heartbeat in
 * the session and then the gains and the excite; a host (fwi_auth_host) takes the hello answer,
 * the status in the session, the ack and the report; the rig signs a periodic status as §5 says
 * (the active session, else the pending one). Any flipped byte is refused. §2's excitation
 * example equals fwi_excite's output. The document is read
 * at FWI_PROTOCOL_MD, default firmware_iface/PROTOCOL.md (the tests run from the top folder). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fwi.h"

#define MAXV 16
#define MAXB 1024

typedef struct vec {
    char title[128];
    uint8_t key[64], seed[16], nh[16], nr[16], msg[MAXB], tag[32];
    size_t key_len, msg_len;
    int type, has_seed;
} vec;

static vec V[MAXV];
static int NV;

static int hexval(int c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

/* Appends the hex digits of s to out; returns the new length or (size_t)-1 on a bad digit. */
static size_t unhex(const char *s, uint8_t *out, size_t n, size_t cap)
{
    int hi = -1;
    for (; *s && *s != '\n'; s++) {
        if (*s == ' ') continue;
        const int v = hexval(*s);
        if (v < 0 || n >= cap) return (size_t)-1;
        if (hi < 0) { hi = v; continue; }
        out[n++] = (uint8_t)(hi << 4 | v);
        hi = -1;
    }
    return hi < 0 ? n : (size_t)-1;
}

/* Parses the block between the vectors markers: "name: hex" lines, continuations indented. */
static int load(void)
{
    const char *path = getenv("FWI_PROTOCOL_MD");
    FILE *f = fopen(path ? path : "firmware_iface/PROTOCOL.md", "r");
    if (!f) return -1;
    char line[512];
    int in = 0;
    vec *v = NULL;
    uint8_t *cont = NULL;
    size_t *cont_len = NULL, cont_cap = 0;
    NV = 0;
    while (fgets(line, sizeof line, f)) {
        if (!strncmp(line, "<!-- vectors:begin", 18)) { in = 1; continue; }
        if (!strncmp(line, "<!-- vectors:end", 16)) break;
        if (!in || line[0] == '`') continue;
        if (line[0] == '\n') { v = NULL; cont = NULL; continue; }
        if (!strncmp(line, "  ", 2) && cont) {
            *cont_len = unhex(line, cont, *cont_len, cont_cap);
            if (*cont_len == (size_t)-1) { fclose(f); return -1; }
            continue;
        }
        cont = NULL;
        char *colon = strchr(line, ':');
        if (!colon) continue;
        *colon = 0;
        const char *val = colon + 2;
        if (!strcmp(line, "vector")) {
            if (NV == MAXV) { fclose(f); return -1; }
            v = &V[NV++];
            memset(v, 0, sizeof *v);
            v->type = -1;
            snprintf(v->title, sizeof v->title, "%.*s", (int)strcspn(val, "\n"), val);
            continue;
        }
        if (!v) continue;
        size_t n = 0;
        if (!strcmp(line, "type")) v->type = (int)strtol(val, NULL, 16);
        else if (!strcmp(line, "key")) { n = unhex(val, v->key, 0, sizeof v->key); v->key_len = n; }
        else if (!strcmp(line, "seed")) { n = unhex(val, v->seed, 0, 16); v->has_seed = n == 16; }
        else if (!strcmp(line, "host_nonce")) n = unhex(val, v->nh, 0, 16);
        else if (!strcmp(line, "rig_nonce")) n = unhex(val, v->nr, 0, 16);
        else if (!strcmp(line, "tag")) n = unhex(val, v->tag, 0, 32);
        else if (!strcmp(line, "message")) {
            v->msg_len = unhex(val, v->msg, 0, MAXB);
            n = v->msg_len;
            cont = v->msg; cont_len = &v->msg_len; cont_cap = MAXB;
        }
        if (n == (size_t)-1) { fclose(f); return -1; }
    }
    fclose(f);
    return NV;
}

static const vec *find(const char *title_start)
{
    for (int i = 0; i < NV; i++)
        if (!strncmp(V[i].title, title_start, strlen(title_start))) return &V[i];
    fail_msg("PROTOCOL.md §5.1 has no vector '%s'", title_start);
    return NULL;
}

static int setup(void **state)
{
    (void)state;
    if (load() > 0) return 0;
    const char *path = getenv("FWI_PROTOCOL_MD");
    print_error("cannot read the vector block of %s\n", path ? path : "firmware_iface/PROTOCOL.md");
    return -1;
}

static void test_the_document_holds_a_vector_for_every_signed_type_and_session_step(void **state)
{
    (void)state;
    assert_int_equal(NV, 9);
    const vec *n = find("rig nonce");
    assert_true(n->has_seed);
    const char *msgs[] = {"hello (", "hello answer", "heartbeat in the session", "gains",
                          "ack", "report", "excite", "status in the session"};
    const int types[] = {FWI_MSG_HOST_HEARTBEAT, FWI_MSG_RIG_STATUS, FWI_MSG_HOST_HEARTBEAT,
                         FWI_MSG_GAINS, FWI_MSG_ACK, FWI_MSG_REPORT, FWI_MSG_EXCITE,
                         FWI_MSG_RIG_STATUS};
    for (size_t i = 0; i < sizeof types / sizeof *types; i++)
        assert_int_equal(find(msgs[i])->type, types[i]);
}

static void test_every_message_decodes_as_its_type_and_carries_the_codes_tag(void **state)
{
    (void)state;
    for (int i = 0; i < NV; i++) {
        const vec *v = &V[i];
        if (v->type < 0) continue;
        uint8_t any[FWI_PAYLOAD_MAX];
        assert_int_equal(v->msg_len, (size_t)fwi_msg_size(v->type));
        assert_int_equal(fwi_msg_decode(v->type, v->msg, v->msg_len, any), FWI_OK);
        uint8_t tag[32];
        fwi_auth_tag(v->key, v->key_len, (uint8_t)v->type, v->nh, v->nr, v->msg, v->msg_len, tag);
        assert_memory_equal(tag, v->tag, 32);
        assert_memory_equal(v->msg + v->msg_len - 32, v->tag, 32);
        assert_int_equal(fwi_auth_check((uint8_t)v->type, v->msg, v->msg_len, v->key, v->key_len,
                                        v->nh, v->nr), FWI_OK);
    }
    gtmsg_excite_t x;
    const vec *e = find("excite");
    assert_int_equal(fwi_msg_decode(FWI_MSG_EXCITE, e->msg, e->msg_len, &x), FWI_OK);
    assert_int_equal(x.rig_id, 7);
    assert_int_equal(x.seq, 2);
    assert_int_equal(x.signal, FWI_EXCITE_WHITE);
    assert_int_equal(x.seed, 12345);
    assert_int_equal(x.duration, 285);
    assert_true(x.auth == 1);
    gtmsg_rig_status_t s;
    const vec *st = find("status in the session");
    assert_int_equal(fwi_msg_decode(FWI_MSG_RIG_STATUS, st->msg, st->msg_len, &s), FWI_OK);
    assert_int_equal(s.seq, 2);
    assert_int_equal(s.mode, FWI_MODE_IDLE);
    assert_int_equal(s.last_seq, 2);
}

/* A copy of v's message with one byte flipped. */
static void flipped(const vec *v, size_t at, uint8_t *out)
{
    memcpy(out, v->msg, v->msg_len);
    out[at % v->msg_len] ^= 0x01;
}

static void test_a_rig_takes_the_documents_hello_heartbeat_gains_and_excite(void **state)
{
    (void)state;
    const vec *n = find("rig nonce"), *hello = find("hello ("), *hb = find("heartbeat in the");
    const vec *g = find("gains"), *x = find("excite");
    fwi_auth_rig rig;
    assert_int_equal(fwi_auth_rig_init(&rig, n->key, n->key_len, n->seed), FWI_OK);
    /* requests before the session is active are refused */
    assert_int_equal(fwi_auth_rig_request(&rig, FWI_MSG_GAINS, g->msg, g->msg_len), FWI_E_AUTH);
    assert_int_equal(fwi_auth_rig_heartbeat(&rig, 1, hello->msg, hello->msg_len), FWI_AUTH_HB_HELLO);
    assert_memory_equal(rig.pending.nr, n->nr, 16);
    assert_int_equal(fwi_auth_rig_request(&rig, FWI_MSG_EXCITE, x->msg, x->msg_len), FWI_E_AUTH);
    assert_int_equal(fwi_auth_rig_heartbeat(&rig, 2, hb->msg, hb->msg_len), FWI_AUTH_HB_LIVE);
    assert_int_equal(fwi_auth_rig_request(&rig, FWI_MSG_GAINS, g->msg, g->msg_len), FWI_OK);
    assert_int_equal(fwi_auth_rig_request(&rig, FWI_MSG_EXCITE, x->msg, x->msg_len), FWI_OK);
    /* the same heartbeat again is a replay: the seq was taken in this session */
    assert_int_equal(fwi_auth_rig_heartbeat(&rig, 2, hb->msg, hb->msg_len), FWI_E_STALE);
    uint8_t b[MAXB];
    for (size_t at = 0; at < x->msg_len; at += 37) {
        flipped(x, at, b);
        assert_int_not_equal(fwi_auth_rig_request(&rig, FWI_MSG_EXCITE, b, x->msg_len), FWI_OK);
    }
    for (size_t at = 0; at < g->msg_len; at += 41) {
        flipped(g, at, b);
        assert_int_not_equal(fwi_auth_rig_request(&rig, FWI_MSG_GAINS, b, g->msg_len), FWI_OK);
    }
    /* the cost budget (payload bytes 520..527) is covered by the tag like every field */
    gtmsg_gains_t gd;
    assert_int_equal(fwi_msg_decode(FWI_MSG_GAINS, g->msg, g->msg_len, &gd), FWI_OK);
    assert_true(gd.cost_budget == 3000.0 && gd.horizon == 2500);
    for (size_t at = 520; at < 528; at++) {
        flipped(g, at, b);
        assert_int_not_equal(fwi_auth_rig_request(&rig, FWI_MSG_GAINS, b, g->msg_len), FWI_OK);
    }
}

static void test_a_host_takes_the_documents_statuses_ack_and_report(void **state)
{
    (void)state;
    const vec *ans = find("hello answer"), *in = find("status in the session");
    const vec *a = find("ack"), *r = find("report");
    fwi_auth_host h;
    assert_int_equal(fwi_auth_host_init(&h, 7, ans->key, ans->key_len, ans->nh), FWI_OK);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_ACK, a->msg, a->msg_len), FWI_E_AUTH);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_RIG_STATUS, ans->msg, ans->msg_len), FWI_OK);
    assert_true(h.established);
    assert_memory_equal(h.nr, ans->nr, 16);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_RIG_STATUS, in->msg, in->msg_len), FWI_OK);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_RIG_STATUS, in->msg, in->msg_len), FWI_E_STALE);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_ACK, a->msg, a->msg_len), FWI_OK);
    assert_int_equal(fwi_auth_host_check(&h, FWI_MSG_REPORT, r->msg, r->msg_len), FWI_OK);
    uint8_t b[MAXB];
    for (size_t at = 0; at < in->msg_len; at += 13) {
        fwi_auth_host h2;
        assert_int_equal(fwi_auth_host_init(&h2, 7, in->key, in->key_len, in->nh), FWI_OK);
        flipped(in, at, b);
        assert_int_not_equal(fwi_auth_host_check(&h2, FWI_MSG_RIG_STATUS, b, in->msg_len), FWI_OK);
    }
}

/* The rig's periodic status (fwi_ctrl: fwi_auth_rig_seal with use_pending 0): under the pending
 * session while no session is active, under the active one once confirmed, and under the active
 * one while a newer hello waits for its confirmation. */
static void test_the_rig_signs_periodic_statuses_under_the_session_section_5_names(void **state)
{
    (void)state;
    const vec *n = find("rig nonce"), *hello = find("hello ("), *hb = find("heartbeat in the");
    const vec *in = find("status in the session");
    fwi_auth_rig rig;
    assert_int_equal(fwi_auth_rig_init(&rig, n->key, n->key_len, n->seed), FWI_OK);
    uint8_t e[MAXB];
    memcpy(e, in->msg, in->msg_len);
    memset(e + in->msg_len - 65, 0, 65); /* nonces, auth and tag as an unsigned status */
    assert_int_equal(fwi_auth_rig_seal(&rig, FWI_MSG_RIG_STATUS, e, in->msg_len, 0), 0);
    assert_int_equal(fwi_auth_rig_heartbeat(&rig, 1, hello->msg, hello->msg_len), FWI_AUTH_HB_HELLO);
    assert_int_equal(fwi_auth_rig_seal(&rig, FWI_MSG_RIG_STATUS, e, in->msg_len, 0), 1);
    assert_memory_equal(e, in->msg, in->msg_len); /* pending (Nh, Nr): the document's bytes */
    assert_int_equal(fwi_auth_rig_heartbeat(&rig, 2, hb->msg, hb->msg_len), FWI_AUTH_HB_LIVE);
    memset(e + in->msg_len - 65, 0, 65);
    assert_int_equal(fwi_auth_rig_seal(&rig, FWI_MSG_RIG_STATUS, e, in->msg_len, 0), 1);
    assert_memory_equal(e, in->msg, in->msg_len); /* active (Nh, Nr) */
    /* a second host says hello: periodic statuses stay under the active session */
    uint8_t nh2[16] = {0x42}, zero[16] = {0}, h2[MAXB];
    memcpy(h2, hello->msg, hello->msg_len);
    assert_int_equal(fwi_auth_seal(FWI_MSG_HOST_HEARTBEAT, h2, hello->msg_len, n->key, n->key_len,
                                   nh2, zero), FWI_OK);
    assert_int_equal(fwi_auth_rig_heartbeat(&rig, 1, h2, hello->msg_len), FWI_AUTH_HB_HELLO);
    memset(e + in->msg_len - 65, 0, 65);
    assert_int_equal(fwi_auth_rig_seal(&rig, FWI_MSG_RIG_STATUS, e, in->msg_len, 0), 1);
    assert_memory_equal(e, in->msg, in->msg_len);
    memset(e + in->msg_len - 65, 0, 65);
    assert_int_equal(fwi_auth_rig_seal(&rig, FWI_MSG_RIG_STATUS, e, in->msg_len, 1), 1);
    assert_memory_equal(e + in->msg_len - 65, nh2, 16); /* the hello answer: the new pending one */
}

/* §2's excitation example: "SIGNAL INPUT: e_0 ... e_7" lines between the excite-example markers. */
static void test_the_excitation_example_is_what_fwi_excite_generates(void **state)
{
    (void)state;
    const char *path = getenv("FWI_PROTOCOL_MD");
    FILE *f = fopen(path ? path : "firmware_iface/PROTOCOL.md", "r");
    assert_non_null(f);
    char line[512];
    int in = 0, rows = 0;
    while (fgets(line, sizeof line, f)) {
        if (!strncmp(line, "<!-- excite-example:begin", 25)) { in = 1; continue; }
        if (!strncmp(line, "<!-- excite-example:end", 23)) break;
        if (!in || line[0] == '`') continue;
        char name[16];
        int input, used;
        assert_int_equal(sscanf(line, "%15s %d:%n", name, &input, &used), 2);
        const int sig = !strcmp(name, "white") ? FWI_EXCITE_WHITE
                        : !strcmp(name, "prbs") ? FWI_EXCITE_PRBS
                        : !strcmp(name, "multisine") ? FWI_EXCITE_MULTISINE : 0;
        assert_true(sig != 0 && input >= 0 && input < 2);
        gtmsg_excite_t e;
        memset(&e, 0, sizeof e);
        e.n_u = 2; e.signal = sig; e.amplitude[0] = 2.0; e.amplitude[1] = 1.0; e.seed = 12345;
        e.hold_ticks = 1; e.n_sines = 3; e.f_min_hz = 0.5; e.f_max_hz = 2.5;
        fwi_excite_gen g;
        assert_int_equal(fwi_excite_gen_init(&g, &e, 0.004), FWI_OK);
        const char *p = line + used;
        for (int t = 0; t < 8; t++) {
            char *end;
            const double want = strtod(p, &end);
            assert_true(end != p);
            p = end;
            double out[FWI_MAX_NU];
            fwi_excite_gen_next(&g, out);
            if (fabs(out[input] - want) > 1e-9 * (1.0 + fabs(want)))
                fail_msg("%s input %d tick %d: fwi_excite %.12g, PROTOCOL.md %.12g", name, input,
                         t, out[input], want);
        }
        rows++;
    }
    fclose(f);
    assert_int_equal(rows, 6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_document_holds_a_vector_for_every_signed_type_and_session_step),
        cmocka_unit_test(test_every_message_decodes_as_its_type_and_carries_the_codes_tag),
        cmocka_unit_test(test_a_rig_takes_the_documents_hello_heartbeat_gains_and_excite),
        cmocka_unit_test(test_a_host_takes_the_documents_statuses_ack_and_report),
        cmocka_unit_test(test_the_rig_signs_periodic_statuses_under_the_session_section_5_names),
        cmocka_unit_test(test_the_excitation_example_is_what_fwi_excite_generates),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
