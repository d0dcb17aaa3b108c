/* fwi_hmac: SHA-256 (FIPS 180-4 examples), HMAC-SHA256 (RFC 4231 test cases 1-7), gains tags. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_hmac.h"

static void hex(const char *s, uint8_t *out)
{
    for (size_t i = 0; s[2 * i]; i++) {
        unsigned v;
        char b[3] = {s[2 * i], s[2 * i + 1], 0};
        v = (unsigned)strtoul(b, NULL, 16);
        out[i] = (uint8_t)v;
    }
}

static void sha(const void *m, size_t n, uint8_t out[32])
{
    fwi_sha256 s;
    fwi_sha256_init(&s);
    fwi_sha256_update(&s, m, n);
    fwi_sha256_final(&s, out);
}

static void test_sha256_matches_the_fips_examples(void **st)
{
    (void)st;
    uint8_t got[32], want[32];
    sha("", 0, got);
    hex("e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855", want);
    assert_memory_equal(got, want, 32);
    sha("abc", 3, got);
    hex("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", want);
    assert_memory_equal(got, want, 32);
    const char *m448 = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    sha(m448, strlen(m448), got);
    hex("248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1", want);
    assert_memory_equal(got, want, 32);
    /* one million 'a', fed in uneven chunks */
    static uint8_t a[1000];
    memset(a, 'a', sizeof a);
    fwi_sha256 s;
    fwi_sha256_init(&s);
    size_t left = 1000000, c = 1;
    while (left) {
        size_t k = c < left ? c : left;
        fwi_sha256_update(&s, a, k);
        left -= k;
        c = c % 987 + 13; /* <= 999: stays inside a[] */
    }
    fwi_sha256_final(&s, got);
    hex("cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0", want);
    assert_memory_equal(got, want, 32);
}

static void test_sha256_padding_boundaries_agree_between_chunkings(void **st)
{
    (void)st;
    uint8_t m[200];
    for (int i = 0; i < 200; i++) m[i] = (uint8_t)(i * 7 + 3);
    for (size_t n = 50; n < 140; n++) { /* 55, 56, 63, 64, 119, 120 are the edge cases */
        uint8_t one[32], two[32];
        sha(m, n, one);
        fwi_sha256 s;
        fwi_sha256_init(&s);
        for (size_t i = 0; i < n; i++) fwi_sha256_update(&s, m + i, 1);
        fwi_sha256_final(&s, two);
        assert_memory_equal(one, two, 32);
    }
}

static void test_hmac_sha256_passes_rfc4231_test_cases(void **st)
{
    (void)st;
    static uint8_t k3[20], d3[50], k4[25], d4[50], k6[131];
    memset(k3, 0xaa, 20); memset(d3, 0xdd, 50);
    for (int i = 0; i < 25; i++) k4[i] = (uint8_t)(i + 1);
    memset(d4, 0xcd, 50); memset(k6, 0xaa, 131);
    uint8_t k1[20], k5[20];
    memset(k1, 0x0b, 20); memset(k5, 0x0c, 20);
    const char *d7 = "This is a test using a larger than block-size key and a larger than block-size "
                     "data. The key needs to be hashed before being used by the HMAC algorithm.";
    const char *d6 = "Test Using Larger Than Block-Size Key - Hash Key First";
    struct { const uint8_t *k; size_t kl; const uint8_t *d; size_t dl; const char *mac; size_t ml; }
        tc[] = {
            {k1, 20, (const uint8_t *)"Hi There", 8,
             "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7", 32},
            {(const uint8_t *)"Jefe", 4, (const uint8_t *)"what do ya want for nothing?", 28,
             "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843", 32},
            {k3, 20, d3, 50, "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe", 32},
            {k4, 25, d4, 50, "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b", 32},
            {k5, 20, (const uint8_t *)"Test With Truncation", 20, "a3b6167473100ee06e0c796c2955552b",
             16},
            {k6, 131, (const uint8_t *)d6, strlen(d6),
             "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54", 32},
            {k6, 131, (const uint8_t *)d7, strlen(d7),
             "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2", 32},
        };
    for (size_t i = 0; i < sizeof tc / sizeof tc[0]; i++) {
        uint8_t got[32], want[32];
        fwi_hmac_sha256(tc[i].k, tc[i].kl, tc[i].d, tc[i].dl, got);
        hex(tc[i].mac, want);
        assert_memory_equal(got, want, tc[i].ml);
    }
}

static void test_constant_time_compare(void **st)
{
    (void)st;
    uint8_t a[32] = {0}, b[32] = {0};
    assert_true(fwi_ct_equal(a, b, 32));
    b[31] = 1;
    assert_false(fwi_ct_equal(a, b, 32));
    assert_true(fwi_ct_equal(a, b, 31));
    assert_true(fwi_ct_equal(a, b, 0));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sha256_matches_the_fips_examples),
        cmocka_unit_test(test_sha256_padding_boundaries_agree_between_chunkings),
        cmocka_unit_test(test_hmac_sha256_passes_rfc4231_test_cases),
        cmocka_unit_test(test_constant_time_compare),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
