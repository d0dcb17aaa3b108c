// The search space of each method and the pre-check models (contract in tuner_internal.hpp).
#include <cmath>
#include <cstdio>
#include <cstring>

#include "gaintune/gt_rng.h"
#include "tuner_internal.hpp"

namespace gt_tuner_detail {

uint64_t stream_seed(uint64_t seed, uint64_t stream) {
    gt_rng r;
    gt_rng_seed_stream(&r, seed, stream);
    return gt_rng_u64(&r);
}

// K methods (k-*, vd, ubq, rembo): domain selection, then the box of the method.
gt_status bo_of_kdomain(gt_tuner *t, const gt_sysid_post *post, const double *Q, const double *R,
                        gt_bo_settings *b, Msg &buf) {
    const gt_tuner_settings *s = &t->s;
    const gt_tuner_method m = s->method;
    gt_status st;
    gt_kdomain_settings ks;
    gt_kdomain_settings_default(&ks);
    ks.n_samples = s->model_samples;
    ks.beta = s->beta * t->post_scale;  // half-widths × c
    ks.scale = s->scale;
    ks.seed = stream_seed(s->seed, STREAM_KDOMAIN);
    st = gt_kdomain_build_from_posterior(&t->kd, post, Q, R, &ks);
    if (st != GT_OK) {
        std::snprintf(buf, sizeof buf, "domain selection: %.200s", t->kd.message);
        return st;
    }
    t->kd_built = true;
    gt_kdomain_kind kind = (m == GT_TUNER_K_INDEP || m == GT_TUNER_K_INDEP_DDA) ? GT_KDOMAIN_INDEP
                         : (m == GT_TUNER_K_PCA || m == GT_TUNER_K_PCA_DDA)     ? GT_KDOMAIN_PCA
                                                                                : s->base_domain;
    t->box = gt_kdomain_get(&t->kd, kind);
    const int db = t->box->d;
    if (db < 1) {
        std::snprintf(buf, sizeof buf, "domain selection left no direction with spread");
        return GT_E_DATA;
    }
    if (m == GT_TUNER_REMBO) {
        int d = s->rembo_dim;
        if (d > db) d = db;  // an embedding larger than the space is the space
        gt_bo_settings_default(b, d);
        b->domain = GT_BO_REMBO;
        b->param_dim = db;
        double zm[GT_MAX_DIM];
        gt_kdomain_box_project(t->box, t->Kmap, zm);
        for (int i = 0; i < db; ++i) {
            double h = t->box->half[i];
            t->rembo_c[i] = zm[i] < -h ? -h : zm[i] > h ? h : zm[i];
            b->map_c[i] = t->rembo_c[i];
            b->rembo_half[i] = h;
        }
        return GT_OK;
    }
    const int d = db;
    gt_bo_settings_default(b, d);
    b->domain = (m == GT_TUNER_K_PCA_DDA || m == GT_TUNER_K_INDEP_DDA) ? GT_BO_DDA
              : m == GT_TUNER_VD                                        ? GT_BO_VD
              : m == GT_TUNER_UBQ                                       ? GT_BO_UBQ
                                                                        : GT_BO_VANILLA;
    for (int i = 0; i < d; ++i) {
        b->lo[i] = -t->box->half[i];
        b->hi[i] = t->box->half[i];
    }
    b->map = GT_BO_MAP_AFFINE;
    b->param_dim = t->D;
    std::memcpy(b->map_c, t->box->center, sizeof(double) * t->D);
    std::memcpy(b->map_T, t->box->T, sizeof(double) * t->D * d);
    return GT_OK;
}

// vanilla: the K entries in a hand-set (or relative) box around K_MAP.
gt_status bo_of_vanilla(gt_tuner *t, gt_bo_settings *b, Msg &buf) {
    const gt_tuner_settings *s = &t->s;
    const int d = t->D;
    if (d > GT_MAX_DIM) {
        std::snprintf(buf, sizeof buf, "vanilla: %d gains exceed GT_MAX_DIM", d);
        return GT_E_DIMENSION;
    }
    gt_bo_settings_default(b, d);
    b->domain = GT_BO_VANILLA;
    bool hand = false;
    for (int i = 0; i < d; ++i) hand |= s->vanilla_half[i] > 0;
    double kmax = 0;
    for (int i = 0; i < d; ++i) kmax = std::fmax(kmax, std::fabs(t->Kmap[i]));
    for (int i = 0; i < d; ++i) {
        double h = hand ? s->vanilla_half[i] : s->vanilla_rel * std::fabs(t->Kmap[i]);
        if (!(h > 0)) h = hand ? 1e-3 * (kmax > 0 ? kmax : 1) : s->vanilla_rel * 1e-3 * (kmax > 0 ? kmax : 1);
        b->lo[i] = t->Kmap[i] - h;
        b->hi[i] = t->Kmap[i] + h;
    }
    return GT_OK;
}

// AB and QR: gt_policy's parameterisation and its default box.
gt_status bo_of_policy(gt_tuner *t, const gt_sysid_post *post, const double *A, const double *B,
                       const double *Q, const double *R, gt_bo_settings *b, Msg &buf) {
    const gt_tuner_settings *s = &t->s;
    const gt_tuner_method m = s->method;
    gt_status st = m == GT_TUNER_AB ? gt_policy_init_ab(&t->pol, post, Q, R, s->ab_beta, nullptr)
                                    : gt_policy_init_qr(&t->pol, t->nx, t->nu, A, B, Q, R,
                                                        s->qr_decades, nullptr);
    if (st != GT_OK) {
        std::snprintf(buf, sizeof buf, "%s parameterisation: %s", gt_tuner_method_name(m), gt_strerror(st));
        return st;
    }
    const int d = gt_policy_dim(&t->pol);
    if (d > GT_MAX_DIM) {
        std::snprintf(buf, sizeof buf, "%s: %d parameters exceed GT_MAX_DIM = %d", gt_tuner_method_name(m), d, GT_MAX_DIM);
        return GT_E_DIMENSION;
    }
    gt_bo_settings_default(b, d);
    b->domain = GT_BO_VANILLA;
    gt_policy_default_box(&t->pol, b->lo, b->hi);
    return GT_OK;
}

// The tuner's adaptation settings go to gt_bo whole, whatever the method (shrink on failures on
// DDA boxes only: fixed boxes stay fixed).
void bo_apply_settings(const gt_tuner_settings *s, gt_bo_settings *b) {
    b->adapt = s->adapt;
    if (b->domain != GT_BO_DDA) b->adapt.shrink_fails = 0;
    b->seed = stream_seed(s->seed, STREAM_BO);
}

// The pre-check models, drawn once from their own rng stream.
void draw_precheck_models(gt_tuner *t, const gt_sysid_post *post) {
    t->npre = t->s.precheck ? t->s.precheck_samples : 0;
    if (!t->npre) return;
    gt_rng r;
    gt_rng_seed_stream(&r, t->s.seed, STREAM_PRECHECK);
    for (int i = 0; i < t->npre; ++i) gt_sysid_sample(post, &r, t->preA[i], t->preB[i], nullptr);
}

namespace {

// Largest pre-check P[ρ ≥ 1] over the face centres z = ±h_i e_i of the box [−h, h] (affine).
double face_risk(const gt_tuner *t, const gt_bo_settings *b, const double *h) {
    const int d = b->dim, D = b->param_dim;
    double worst = 0, K[GT_MAX_DIM];
    for (int i = 0; i < d; ++i)
        for (int sg = -1; sg <= 1; sg += 2) {
            for (int j = 0; j < D; ++j) K[j] = b->map_c[j] + b->map_T[j * d + i] * sg * h[i];
            worst = std::fmax(worst, gt_tuner_unstable_fraction(t, K));
        }
    return worst;
}

}  // namespace

void cut_by_risk(gt_tuner *t, gt_bo_settings *b) {
    const gt_tuner_settings *s = &t->s;
    if (!(s->risk_max > 0) || t->npre == 0 || b->map != GT_BO_MAP_AFFINE || b->domain != GT_BO_DDA) return;
    const int d = b->dim;
    double h[GT_MAX_DIM];
    for (int i = 0; i < d; ++i) h[i] = 0.5 * (b->hi[i] - b->lo[i]);  // the box is [−h, h]
    // Floor: shrink_min of the box, or the paper's box (β = GT_TUNER_PAPER_BETA, c = 1) when
    // the calibrated box is wider than β / shrink_min of it.
    const double floor = std::fmin(s->adapt.shrink_min, GT_TUNER_PAPER_BETA / (s->beta * t->post_scale));
    double f = 1, risk = face_risk(t, b, h);
    t->risk_initial = risk;
    while (risk > s->risk_max && f > floor) {
        f = std::fmax(0.8 * f, floor);
        for (int i = 0; i < d; ++i) h[i] = f * 0.5 * (b->hi[i] - b->lo[i]);
        risk = face_risk(t, b, h);
    }
    if (f < 1)
        for (int i = 0; i < d; ++i) {
            const double c = 0.5 * (b->lo[i] + b->hi[i]);
            b->lo[i] = c - h[i];
            b->hi[i] = c + h[i];
        }
    t->box_cut = f;
    b->adapt.shrink_min = std::fmin(1.0, s->adapt.shrink_min / f);  // the floor stays that of the uncut box
}

}  // namespace gt_tuner_detail
