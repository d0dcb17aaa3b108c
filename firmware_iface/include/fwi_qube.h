/* fwi_qube — Quanser Qube Servo 2 SPI device codec (SPI mode 2, 1 MHz, 17-byte full-duplex
 * frames; layout in PROTOCOL.md §7, checked against Quanser's embedded data sheet). Multi-byte fields are big-endian.
 *
 * Host → Qube (command), 17 bytes:
 *   0 mode (1 = normal)   1 0x00   2 write mask (FWI_QUBE_W_*)
 *   3-4 LED red, 5-6 LED green, 7-8 LED blue (0..999, MSB first)
 *   9-11 encoder 0 preset, 12-14 encoder 1 preset (24-bit two's complement, MSB first)
 *   15-16 motor command: bit 15 = amplifier enable, bits 14..0 = duty in 0.1 % units
 *         (-999..999) as 15-bit two's complement (our reading of "MSB bit 7 = enable, signed
 *         duty": the sign lives in bit 14)
 * Qube → host (status), 17 bytes:
 *   0-1 module id (777 for the Qube Servo 2)   2-4 encoder 0 (arm)   5-7 encoder 1 (pendulum)
 *   (24-bit two's complement counts)   8-10 tachometer word (below)
 *   11 status bits (FWI_QUBE_S_*)   12-13 motor current sense (unsigned raw)   14-16 unused
 * Encoders: 2048 counts per revolution.
 *
 * Tachometer word (24 bits): bit 23 = direction, bits 22..0 = period T in 40 MHz ticks between
 * rising edges of encoder 0's A channel (4 counts). Speed = 4 / (T · 25 ns) = 1.6e8 / T counts/s.
 * T = 0x7FFFFF (also the whole word 0xFFFFFF) and T = 0 mean stopped (speed 0).
 * Sign convention of this codec: direction bit clear → positive speed, set → negative. The
 * datasheet calls bit 23 = 0 "counter-clockwise"; which way encoder 0 counts then is not
 * verified on hardware, so fwi_est takes a tach_sign setting (default: positive tach speed =
 * encoder-0 counts increasing). Examples: 7F FF FF → 0; 00 9C 40 → +4000 counts/s;
 * 80 9C 40 → −4000 counts/s; FF FF FF → 0.
 *
 * Portable C99, no allocation, reentrant.
 */
#ifndef FWI_QUBE_H
#define FWI_QUBE_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FWI_QUBE_FRAME_LEN 17
#define FWI_QUBE_MODULE_ID 777
#define FWI_QUBE_COUNTS_PER_REV 2048
#define FWI_QUBE_DUTY_MAX 999
#define FWI_QUBE_LED_MAX 999
#define FWI_QUBE_ENC_MIN (-8388608L) /* 24-bit two's complement range */
#define FWI_QUBE_ENC_MAX 8388607L

/* Tachometer word (bytes 8-10). */
#define FWI_QUBE_TACH_DIR 0x800000u        /* direction bit (set = negative speed here) */
#define FWI_QUBE_TACH_PERIOD 0x7FFFFFu     /* period mask; this value = stopped */
#define FWI_QUBE_TACH_CLOCK_HZ 40000000.0  /* period counter clock */
#define FWI_QUBE_TACH_COUNTS_PER_PERIOD 4  /* encoder counts per A-channel period */
#define FWI_QUBE_TACH_K 1.6e8              /* counts/s = K / T */

/* Write-mask bits (byte 2). */
#define FWI_QUBE_W_MOTOR 0x01u
#define FWI_QUBE_W_ENABLE 0x02u
#define FWI_QUBE_W_LED_R 0x04u
#define FWI_QUBE_W_LED_G 0x08u
#define FWI_QUBE_W_LED_B 0x10u
#define FWI_QUBE_W_ENC0 0x20u
#define FWI_QUBE_W_ENC1 0x40u

/* Status bits (byte 11). */
#define FWI_QUBE_S_AMP_FAULT 0x01u
#define FWI_QUBE_S_STALL_DETECTED 0x02u
#define FWI_QUBE_S_STALL_ERROR 0x04u

typedef struct fwi_qube_cmd {
    uint8_t mode;          /* 1 = normal */
    uint8_t write_mask;    /* FWI_QUBE_W_* */
    uint16_t led[3];       /* R, G, B, 0..999 */
    int32_t enc_preset[2]; /* 24-bit signed counts */
    int amp_enable;        /* 0/1 */
    int16_t duty;          /* -999..999, 0.1 % units */
} fwi_qube_cmd;

typedef struct fwi_qube_status {
    uint16_t module_id;
    int32_t enc[2];        /* counts: arm, pendulum */
    uint32_t tach;         /* raw 24-bit word: direction bit | period (decode with
                              fwi_qube_tach_counts_per_s) */
    uint8_t status;        /* FWI_QUBE_S_* */
    uint16_t current_raw;
} fwi_qube_status;

/* Packs a command into buf (cap >= 17). Returns 17, or FWI_E_CAPACITY, or FWI_E_ARG when a field
 * is out of its range (duty, LED, preset, mode > 255 impossible) — nothing is clamped silently. */
FWI_NODISCARD int fwi_qube_pack(const fwi_qube_cmd *c, uint8_t *buf, size_t cap);
/* Unpacks a status frame (len >= 17). FWI_E_TRUNCATED if short, FWI_E_MODULE if the module id is
 * not 777 (s is still filled so the caller can log what answered). */
FWI_NODISCARD int fwi_qube_unpack(const uint8_t *buf, size_t len, fwi_qube_status *s);
/* Inverse of pack (for tests and a simulated Qube). Checks nothing but the length. */
FWI_NODISCARD int fwi_qube_unpack_cmd(const uint8_t *buf, size_t len, fwi_qube_cmd *c);
/* Packs a status frame (for a simulated Qube / tests). */
FWI_NODISCARD int fwi_qube_pack_status(const fwi_qube_status *s, uint8_t *buf, size_t cap);

/* Tachometer word → encoder-0 speed in counts/s (sign as in the header comment); 0 for the
 * stopped codes (period 0x7FFFFF or 0). Bits above 23 are ignored. */
double fwi_qube_tach_counts_per_s(uint32_t tach);
/* Inverse for a simulated Qube: T = round(1.6e8 / |v|) with the direction bit set for v < 0;
 * speeds whose period would not fit in 23 bits (|v| < 1.6e8 / 0x7FFFFE ≈ 19.07 counts/s),
 * v = 0 and non-finite v give the stopped word 0x7FFFFF; T >= 1 (|v| <= 1.6e8). */
uint32_t fwi_qube_tach_encode(double counts_per_s);

/* counts · 2π / 2048. */
double fwi_qube_counts_to_rad(int32_t counts);
/* Voltage to duty: round(1000 · v / v_supply), saturated to ±999; 0 for non-finite v or
 * v_supply <= 0. */
int16_t fwi_qube_volts_to_duty(double v, double v_supply);

#ifdef __cplusplus
}
#endif
#endif
