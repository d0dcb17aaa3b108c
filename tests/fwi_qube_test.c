/* fwi_qube: Qube Servo 2 SPI frames against byte-exact vectors built from the documented layout. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fwi_qube.h"

static const double PI = 3.14159265358979323846;

static void test_command_frame_is_byte_exact(void **st)
{
    (void)st;
    fwi_qube_cmd c;
    memset(&c, 0, sizeof c);
    c.mode = 1;
    c.write_mask = FWI_QUBE_W_MOTOR | FWI_QUBE_W_ENABLE | FWI_QUBE_W_LED_R | FWI_QUBE_W_LED_G |
                   FWI_QUBE_W_LED_B | FWI_QUBE_W_ENC0 | FWI_QUBE_W_ENC1;
    c.led[0] = 999; c.led[1] = 0; c.led[2] = 500;
    c.enc_preset[0] = 0; c.enc_preset[1] = -1;
    c.amp_enable = 1;
    c.duty = -250; /* -25.0 % */
    const uint8_t want[17] = {
        0x01, 0x00, 0x7F,             /* mode, 0, mask */
        0x03, 0xE7, 0x00, 0x00, 0x01, 0xF4, /* LEDs 999, 0, 500 */
        0x00, 0x00, 0x00,             /* enc0 preset 0 */
        0xFF, 0xFF, 0xFF,             /* enc1 preset -1 */
        0xFF, 0x06,                   /* enable | (-250 & 0x7FFF) = 0x8000 | 0x7F06 */
    };
    uint8_t buf[17];
    assert_int_equal(fwi_qube_pack(&c, buf, sizeof buf), 17);
    assert_memory_equal(buf, want, 17);
    fwi_qube_cmd back;
    assert_int_equal(fwi_qube_unpack_cmd(buf, 17, &back), FWI_OK);
    assert_int_equal(back.duty, -250);
    assert_int_equal(back.amp_enable, 1);
    assert_int_equal(back.enc_preset[1], -1);
    assert_int_equal(back.led[2], 500);
    /* zero-output frame: amplifier enabled, motor 0 */
    c.write_mask = FWI_QUBE_W_MOTOR | FWI_QUBE_W_ENABLE; c.duty = 0;
    c.led[0] = c.led[1] = c.led[2] = 0; c.enc_preset[1] = 0;
    assert_int_equal(fwi_qube_pack(&c, buf, sizeof buf), 17);
    const uint8_t zero[17] = {0x01, 0, 0x03, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x80, 0x00};
    assert_memory_equal(buf, zero, 17);
    c.duty = 999; c.amp_enable = 0;
    assert_int_equal(fwi_qube_pack(&c, buf, sizeof buf), 17);
    assert_int_equal(buf[15], 0x03); assert_int_equal(buf[16], 0xE7);
    c.enc_preset[0] = 0x123456;
    assert_int_equal(fwi_qube_pack(&c, buf, sizeof buf), 17);
    assert_int_equal(buf[9], 0x12); assert_int_equal(buf[10], 0x34); assert_int_equal(buf[11], 0x56);
}

static void test_command_fields_out_of_range_are_refused_not_clamped(void **st)
{
    (void)st;
    fwi_qube_cmd c;
    memset(&c, 0, sizeof c);
    c.mode = 1;
    uint8_t buf[17];
    c.duty = 1000; assert_int_equal(fwi_qube_pack(&c, buf, 17), FWI_E_ARG);
    c.duty = -1000; assert_int_equal(fwi_qube_pack(&c, buf, 17), FWI_E_ARG);
    c.duty = 0; c.led[1] = 1000; assert_int_equal(fwi_qube_pack(&c, buf, 17), FWI_E_ARG);
    c.led[1] = 0; c.enc_preset[0] = 8388608; assert_int_equal(fwi_qube_pack(&c, buf, 17), FWI_E_ARG);
    c.enc_preset[0] = -8388609; assert_int_equal(fwi_qube_pack(&c, buf, 17), FWI_E_ARG);
    c.enc_preset[0] = -8388608; assert_int_equal(fwi_qube_pack(&c, buf, 17), 17);
    c.write_mask = 0x80; assert_int_equal(fwi_qube_pack(&c, buf, 17), FWI_E_ARG);
    c.write_mask = 0; c.amp_enable = 2; assert_int_equal(fwi_qube_pack(&c, buf, 17), FWI_E_ARG);
    c.amp_enable = 0; assert_int_equal(fwi_qube_pack(&c, buf, 16), FWI_E_CAPACITY);
}

static void test_status_frame_decodes_byte_exact_vector(void **st)
{
    (void)st;
    const uint8_t in[17] = {
        0x03, 0x09,       /* module id 777 */
        0x00, 0x02, 0x00, /* enc0 = 512 counts = quarter turn */
        0xFF, 0xFC, 0x00, /* enc1 = -1024 counts = -half turn */
        0x00, 0x10, 0x00, /* tach: direction clear, period 4096 ticks */
        0x05,             /* amp fault + stall error */
        0x01, 0x2C,       /* current raw 300 */
        0, 0, 0,
    };
    fwi_qube_status s;
    assert_int_equal(fwi_qube_unpack(in, 17, &s), FWI_OK);
    assert_int_equal(s.module_id, 777);
    assert_int_equal(s.enc[0], 512);
    assert_int_equal(s.enc[1], -1024);
    assert_int_equal(s.tach, 0x001000);
    assert_true(fabs(fwi_qube_tach_counts_per_s(s.tach) - 1.6e8 / 4096.0) < 1e-9);
    assert_true(s.status & FWI_QUBE_S_AMP_FAULT);
    assert_false(s.status & FWI_QUBE_S_STALL_DETECTED);
    assert_true(s.status & FWI_QUBE_S_STALL_ERROR);
    assert_int_equal(s.current_raw, 300);
    assert_true(fabs(fwi_qube_counts_to_rad(s.enc[0]) - PI / 2) < 1e-15);
    assert_true(fabs(fwi_qube_counts_to_rad(s.enc[1]) + PI) < 1e-15);
    assert_true(fabs(fwi_qube_counts_to_rad(2048) - 2 * PI) < 1e-15);
    uint8_t back[17];
    assert_int_equal(fwi_qube_pack_status(&s, back, 17), 17);
    assert_memory_equal(back, in, 17);
    /* the most negative 24-bit count */
    const uint8_t neg[17] = {0x03, 0x09, 0x80, 0x00, 0x00};
    assert_int_equal(fwi_qube_unpack(neg, 17, &s), FWI_OK);
    assert_int_equal(s.enc[0], -8388608);
}

/* The tachometer is a direction bit plus a 23-bit period in 40 MHz ticks, not a signed count. */
static void test_tachometer_worked_examples_decode_to_speed(void **st)
{
    (void)st;
    struct { uint8_t b[3]; double counts_per_s; } ex[] = {
        {{0x7F, 0xFF, 0xFF}, 0.0},     /* stopped */
        {{0x00, 0x9C, 0x40}, 4000.0},  /* T = 40000 */
        {{0x80, 0x9C, 0x40}, -4000.0}, /* the other direction */
        {{0xFF, 0xFF, 0xFF}, 0.0},     /* stopped, direction bit set */
        {{0x00, 0x00, 0x00}, 0.0},     /* T = 0: treated as stopped */
        {{0x00, 0x00, 0x01}, 1.6e8},
    };
    for (size_t i = 0; i < sizeof ex / sizeof ex[0]; i++) {
        uint8_t in[17] = {0x03, 0x09};
        memcpy(in + 8, ex[i].b, 3);
        fwi_qube_status s;
        assert_int_equal(fwi_qube_unpack(in, 17, &s), FWI_OK);
        assert_int_equal(s.tach, ((uint32_t)ex[i].b[0] << 16) | (ex[i].b[1] << 8) | ex[i].b[2]);
        assert_true(fabs(fwi_qube_tach_counts_per_s(s.tach) - ex[i].counts_per_s) < 1e-9);
        uint8_t back[17];
        assert_int_equal(fwi_qube_pack_status(&s, back, 17), 17);
        assert_memory_equal(back, in, 17);
    }
    /* 4000 counts/s = 4000 · 2π/2048 rad/s */
    assert_true(fabs(fwi_qube_tach_counts_per_s(0x009C40) * 2 * PI / 2048 - 12.271846303) < 1e-8);
}

static void test_tachometer_encode_inverts_decode_and_saturates_to_stopped(void **st)
{
    (void)st;
    assert_int_equal(fwi_qube_tach_encode(4000.0), 0x009C40);
    assert_int_equal(fwi_qube_tach_encode(-4000.0), 0x809C40);
    assert_int_equal(fwi_qube_tach_encode(0.0), 0x7FFFFF);
    assert_int_equal(fwi_qube_tach_encode(NAN), 0x7FFFFF);
    assert_int_equal(fwi_qube_tach_encode(10.0), 0x7FFFFF);   /* period beyond 23 bits */
    assert_int_equal(fwi_qube_tach_encode(-10.0), 0x7FFFFF);
    assert_int_equal(fwi_qube_tach_encode(1e12), 0x000001);   /* shortest period */
    assert_int_equal(fwi_qube_tach_encode(-1e12), 0x800001);
    /* round trip within the period's resolution: |dv/v| <= 0.5 / T */
    for (double v = 20.0; v < 2e5; v *= 1.37) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            uint32_t w = fwi_qube_tach_encode(sgn * v);
            double back = fwi_qube_tach_counts_per_s(w);
            double T = 1.6e8 / v;
            assert_true(back * sgn > 0);
            assert_true(fabs(back - sgn * v) <= v * (0.5 / T) * 1.0001 + 1e-9);
        }
    }
    fwi_qube_status s;
    memset(&s, 0, sizeof s);
    s.module_id = 777;
    s.tach = 0x1000000u; /* 25 bits: not a tachometer word */
    uint8_t buf[17];
    assert_int_equal(fwi_qube_pack_status(&s, buf, 17), FWI_E_ARG);
}

static void test_wrong_module_id_and_short_frames_are_reported(void **st)
{
    (void)st;
    uint8_t in[17] = {0x03, 0x0A};
    fwi_qube_status s;
    assert_int_equal(fwi_qube_unpack(in, 17, &s), FWI_E_MODULE);
    assert_int_equal(s.module_id, 778);
    assert_int_equal(fwi_qube_unpack(in, 16, &s), FWI_E_TRUNCATED);
    memset(in, 0xFF, 17); /* a floating MISO line reads all ones */
    assert_int_equal(fwi_qube_unpack(in, 17, &s), FWI_E_MODULE);
}

static void test_volts_to_duty_rounds_and_saturates(void **st)
{
    (void)st;
    assert_int_equal(fwi_qube_volts_to_duty(0.0, 24.0), 0);
    assert_int_equal(fwi_qube_volts_to_duty(12.0, 24.0), 500);
    assert_int_equal(fwi_qube_volts_to_duty(-6.0, 24.0), -250);
    assert_int_equal(fwi_qube_volts_to_duty(0.0121, 24.0), 1);   /* 0.504 -> 1 */
    assert_int_equal(fwi_qube_volts_to_duty(-0.0121, 24.0), -1);
    assert_int_equal(fwi_qube_volts_to_duty(30.0, 24.0), 999);
    assert_int_equal(fwi_qube_volts_to_duty(-30.0, 24.0), -999);
    assert_int_equal(fwi_qube_volts_to_duty(NAN, 24.0), 0);
    assert_int_equal(fwi_qube_volts_to_duty(5.0, 0.0), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_command_frame_is_byte_exact),
        cmocka_unit_test(test_command_fields_out_of_range_are_refused_not_clamped),
        cmocka_unit_test(test_status_frame_decodes_byte_exact_vector),
        cmocka_unit_test(test_tachometer_worked_examples_decode_to_speed),
        cmocka_unit_test(test_tachometer_encode_inverts_decode_and_saturates_to_stopped),
        cmocka_unit_test(test_wrong_module_id_and_short_frames_are_reported),
        cmocka_unit_test(test_volts_to_duty_rounds_and_saturates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
