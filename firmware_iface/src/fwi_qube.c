/* fwi_qube — see fwi_qube.h for the frame layout. */
#include "fwi_qube.h"

#include <math.h>
#include <string.h>

static void put24(uint8_t *p, int32_t v)
{
    uint32_t u = (uint32_t)v & 0xFFFFFFu;
    p[0] = (uint8_t)(u >> 16); p[1] = (uint8_t)(u >> 8); p[2] = (uint8_t)u;
}

static int32_t get24(const uint8_t *p)
{
    uint32_t u = ((uint32_t)p[0] << 16) | ((uint32_t)p[1] << 8) | p[2];
    return (u & 0x800000u) ? (int32_t)u - 0x1000000 : (int32_t)u;
}

int fwi_qube_pack(const fwi_qube_cmd *c, uint8_t *buf, size_t cap)
{
    if (!c || !buf) return FWI_E_ARG;
    if (cap < FWI_QUBE_FRAME_LEN) return FWI_E_CAPACITY;
    if (c->duty < -FWI_QUBE_DUTY_MAX || c->duty > FWI_QUBE_DUTY_MAX) return FWI_E_ARG;
    if (c->write_mask & 0x80u) return FWI_E_ARG;
    if (c->amp_enable != 0 && c->amp_enable != 1) return FWI_E_ARG;
    for (int i = 0; i < 3; i++) if (c->led[i] > FWI_QUBE_LED_MAX) return FWI_E_ARG;
    for (int i = 0; i < 2; i++)
        if (c->enc_preset[i] < FWI_QUBE_ENC_MIN || c->enc_preset[i] > FWI_QUBE_ENC_MAX)
            return FWI_E_ARG;
    memset(buf, 0, FWI_QUBE_FRAME_LEN);
    buf[0] = c->mode;
    buf[2] = c->write_mask;
    for (int i = 0; i < 3; i++) {
        buf[3 + 2 * i] = (uint8_t)(c->led[i] >> 8);
        buf[4 + 2 * i] = (uint8_t)c->led[i];
    }
    put24(buf + 9, c->enc_preset[0]);
    put24(buf + 12, c->enc_preset[1]);
    uint16_t m = (uint16_t)((uint16_t)c->duty & 0x7FFFu);
    if (c->amp_enable) m |= 0x8000u;
    buf[15] = (uint8_t)(m >> 8);
    buf[16] = (uint8_t)m;
    return FWI_QUBE_FRAME_LEN;
}

int fwi_qube_unpack_cmd(const uint8_t *buf, size_t len, fwi_qube_cmd *c)
{
    if (!buf || !c) return FWI_E_ARG;
    if (len < FWI_QUBE_FRAME_LEN) return FWI_E_TRUNCATED;
    memset(c, 0, sizeof *c);
    c->mode = buf[0];
    c->write_mask = buf[2];
    for (int i = 0; i < 3; i++) c->led[i] = (uint16_t)((buf[3 + 2 * i] << 8) | buf[4 + 2 * i]);
    c->enc_preset[0] = get24(buf + 9);
    c->enc_preset[1] = get24(buf + 12);
    uint16_t m = (uint16_t)((buf[15] << 8) | buf[16]);
    c->amp_enable = (m & 0x8000u) != 0;
    int32_t d = m & 0x7FFF;
    c->duty = (int16_t)((d & 0x4000) ? d - 0x8000 : d); /* 15-bit two's complement */
    return FWI_OK;
}

int fwi_qube_unpack(const uint8_t *buf, size_t len, fwi_qube_status *s)
{
    if (!buf || !s) return FWI_E_ARG;
    if (len < FWI_QUBE_FRAME_LEN) return FWI_E_TRUNCATED;
    s->module_id = (uint16_t)((buf[0] << 8) | buf[1]);
    s->enc[0] = get24(buf + 2);
    s->enc[1] = get24(buf + 5);
    s->tach = ((uint32_t)buf[8] << 16) | ((uint32_t)buf[9] << 8) | buf[10];
    s->status = buf[11];
    s->current_raw = (uint16_t)((buf[12] << 8) | buf[13]);
    return s->module_id == FWI_QUBE_MODULE_ID ? FWI_OK : FWI_E_MODULE;
}

int fwi_qube_pack_status(const fwi_qube_status *s, uint8_t *buf, size_t cap)
{
    if (!s || !buf) return FWI_E_ARG;
    if (cap < FWI_QUBE_FRAME_LEN) return FWI_E_CAPACITY;
    for (int i = 0; i < 2; i++)
        if (s->enc[i] < FWI_QUBE_ENC_MIN || s->enc[i] > FWI_QUBE_ENC_MAX) return FWI_E_ARG;
    if (s->tach > 0xFFFFFFu) return FWI_E_ARG;
    memset(buf, 0, FWI_QUBE_FRAME_LEN);
    buf[0] = (uint8_t)(s->module_id >> 8);
    buf[1] = (uint8_t)s->module_id;
    put24(buf + 2, s->enc[0]);
    put24(buf + 5, s->enc[1]);
    put24(buf + 8, (int32_t)s->tach);
    buf[11] = s->status;
    buf[12] = (uint8_t)(s->current_raw >> 8);
    buf[13] = (uint8_t)s->current_raw;
    return FWI_QUBE_FRAME_LEN;
}

double fwi_qube_counts_to_rad(int32_t counts)
{
    return (double)counts * (6.283185307179586 / FWI_QUBE_COUNTS_PER_REV);
}

int16_t fwi_qube_volts_to_duty(double v, double v_supply)
{
    if (!isfinite(v) || !(v_supply > 0.0) || !isfinite(v_supply)) return 0;
    double d = 1000.0 * v / v_supply;
    if (d > FWI_QUBE_DUTY_MAX) return FWI_QUBE_DUTY_MAX;
    if (d < -FWI_QUBE_DUTY_MAX) return -FWI_QUBE_DUTY_MAX;
    return (int16_t)(d >= 0.0 ? d + 0.5 : d - 0.5);
}

double fwi_qube_tach_counts_per_s(uint32_t tach)
{
    const uint32_t t = tach & FWI_QUBE_TACH_PERIOD;
    if (t == 0 || t == FWI_QUBE_TACH_PERIOD) return 0.0;
    const double v = FWI_QUBE_TACH_K / (double)t;
    return (tach & FWI_QUBE_TACH_DIR) ? -v : v;
}

uint32_t fwi_qube_tach_encode(double counts_per_s)
{
    if (!isfinite(counts_per_s) || counts_per_s == 0.0) return FWI_QUBE_TACH_PERIOD;
    const double a = fabs(counts_per_s);
    const double t = floor(FWI_QUBE_TACH_K / a + 0.5);
    if (t >= (double)FWI_QUBE_TACH_PERIOD) return FWI_QUBE_TACH_PERIOD;
    const uint32_t period = t < 1.0 ? 1u : (uint32_t)t;
    return counts_per_s < 0.0 ? (period | FWI_QUBE_TACH_DIR) : period;
}
