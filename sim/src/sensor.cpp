// sim_sensor: the Qube plants' SPI frame → fwi_qube → fwi_est, the others' true state.
#include "sim_sensor.h"

#include <cmath>
#include <cstring>

#include "plant_impl.h"

extern "C" {

void sim_sensor_settings_default(sim_sensor_settings *s) {
    s->quantize = 1;
    s->velocity_filter_hz = SIM_DEFAULT_VELOCITY_FILTER_HZ;
    s->arm_tach = 0;
    s->tach_filter_hz = 0.0;
}

gt_status sim_sensor_settings_validate(const sim_sensor_settings *s, const char **what) {
    const char *w = nullptr;
    if (!s) w = "settings";
    else if (s->quantize != 0 && s->quantize != 1) w = "quantize";
    else if (!std::isfinite(s->velocity_filter_hz) || s->velocity_filter_hz < 0) w = "velocity_filter_hz";
    else if (s->arm_tach != 0 && s->arm_tach != 1) w = "arm_tach";
    else if (!std::isfinite(s->tach_filter_hz) || s->tach_filter_hz < 0) w = "tach_filter_hz";
    if (what) *what = w;
    return w ? GT_E_INVALID_ARG : GT_OK;
}

gt_status sim_sensor_init(sim_sensor *ss, const sim_plant *p, double dt, const sim_sensor_settings *s) {
    if (!ss || !p) return GT_E_INVALID_ARG;
    sim_sensor_settings d;
    sim_sensor_settings_default(&d);
    if (!s) s = &d;
    if (sim_sensor_settings_validate(s, nullptr) != GT_OK) return GT_E_INVALID_ARG;
    if (!std::isfinite(dt) || dt <= 0) return GT_E_INVALID_ARG;
    std::memset(ss, 0, sizeof *ss);
    ss->nx = p->nx;
    ss->dt = dt;
    ss->qube = sim_plant_is_qube(p);
    ss->quantize = s->quantize;
    if (ss->qube) {
        fwi_est_settings es;
        fwi_est_settings_qube(&es, p->nq, dt);
        es.velocity_filter_hz = s->velocity_filter_hz;
        es.tach_filter_hz = s->tach_filter_hz;
        if (s->arm_tach) es.ch[0].vel = FWI_EST_VEL_TACH;
        if (fwi_est_init(&ss->est, &es) != FWI_OK) return GT_E_INVALID_ARG;
    }
    return GT_OK;
}

namespace {
gt_status read_frame(sim_sensor *ss, const sim_plant *p) {
    uint8_t f[FWI_QUBE_FRAME_LEN];
    gt_status st = sim_plant_qube_frame(p, f, sizeof f);
    if (st != GT_OK) return st;
    return fwi_qube_unpack(f, sizeof f, &ss->raw) == FWI_OK ? GT_OK : GT_E_IO;
}
void set_nan(sim_sensor *ss) {
    for (int i = 0; i < ss->nx; ++i) ss->y[i] = NAN;
}
}  // namespace

void sim_sensor_reset(sim_sensor *ss, const sim_plant *p, const double *x0) {
    std::memcpy(ss->y, x0, sizeof(double) * (size_t)ss->nx);
    if (!ss->qube) return;
    if (read_frame(ss, p) != GT_OK) {
        set_nan(ss);
        return;
    }
    const int n = ss->est.s.n_ch;
    fwi_est_reset(&ss->est, ss->raw.enc, x0 + n);
    if (ss->quantize)
        for (int c = 0; c < n; ++c) ss->y[c] = fwi_est_angle(&ss->est.s, c, ss->raw.enc[c]);
}

gt_status sim_sensor_read(sim_sensor *ss, const sim_plant *p, double *y) {
    gt_status st = GT_OK;
    if (ss->qube) {
        st = read_frame(ss, p);
        if (st == GT_OK && ss->quantize)
            fwi_est_update(&ss->est, ss->raw.enc, fwi_qube_tach_counts_per_s(ss->raw.tach), ss->y);
    }
    if (st == GT_OK && !(ss->qube && ss->quantize)) {
        sim_plant_state(p, ss->y);
        for (int i = 0; i < ss->nx; ++i)
            if (!std::isfinite(ss->y[i])) st = GT_E_NOT_FINITE;
    }
    if (st != GT_OK) set_nan(ss);
    if (y) std::memcpy(y, ss->y, sizeof(double) * (size_t)ss->nx);
    return st;
}

void sim_sensor_raw(const sim_sensor *ss, int32_t *n_enc, int32_t *enc, uint32_t *tach, int32_t *status) {
    const int n = ss->qube ? ss->est.s.n_ch : 0;
    if (n_enc) *n_enc = n;
    for (int c = 0; c < n && enc; ++c) enc[c] = ss->raw.enc[c];
    if (tach) *tach = ss->qube ? ss->raw.tach : 0;
    if (status) *status = ss->qube ? ss->raw.status : 0;
}

}  // extern "C"
