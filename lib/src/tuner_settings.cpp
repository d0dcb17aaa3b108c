// gt_tuner's settings (defaults, the named table, validation) and names (contract in gt_tuner.h).
#include <cctype>
#include <cerrno>
#include <climits>
#include <cstddef>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "tuner_internal.hpp"

namespace {

const char *const NAMES[GT_TUNER_METHOD_COUNT] = {"k-pca-dda", "k-pca", "k-indep-dda", "k-indep",
                                                  "vanilla", "vd", "ubq", "rembo", "ab", "qr"};
// Further accepted spellings (the daemon config's historical names).
struct Alias {
    const char *name;
    gt_tuner_method method;
};
const Alias ALIASES[] = {{"k-ind-dda", GT_TUNER_K_INDEP_DDA}, {"k-ind", GT_TUNER_K_INDEP}};
const char *const METHOD_LIST =
    "k-pca-dda, k-pca, k-indep-dda (k-ind-dda), k-indep (k-ind), vanilla, vd, ubq, rembo, remboN, ab, qr";

const char *const REASON_NAMES[GT_TUNER_REASON_COUNT] = {
    "none", "dlqr-failed", "z-outside-domain", "K-not-finite", "K-above-k_abs_max",
    "predicted-unstable", "predicted-hard"};

bool same_name(const char *a, const char *b) {
    for (; *a && *b; ++a, ++b)
        if (std::tolower((unsigned char)*a) != std::tolower((unsigned char)*b)) return false;
    return *a == *b;
}

// The named settings: one entry per field (vanilla_half aside), its range and the sentence that
// names it when a value is outside (the fields of adapt: gt_bo's own rules, gt_bo_adapt_validate).
// gt_tuner_settings_set, _get and _validate all read it.
enum Kind { REAL, INT, SWITCH, U64, ENUM, METHOD };
struct EnumName {
    const char *name;
    int value;
};
const EnumName SCALES[] = {{"std", GT_KDOMAIN_SCALE_STD}, {"eigenvalue", GT_KDOMAIN_SCALE_EIGENVALUE}, {nullptr, 0}};
const EnumName BASES[] = {{"pca", GT_KDOMAIN_PCA}, {"indep", GT_KDOMAIN_INDEP}, {nullptr, 0}};
const EnumName ABORTS[] = {{"penalty", GT_TUNER_ABORT_PENALTY}, {"extrapolate", GT_TUNER_ABORT_EXTRAPOLATE}, {nullptr, 0}};
const EnumName UCBS[] = {{"constant", GT_BO_UCB_CONSTANT}, {"srinivas", GT_BO_UCB_SRINIVAS}, {nullptr, 0}};

constexpr double INF = HUGE_VAL;
struct Entry {
    const char *name;
    Kind kind;
    size_t off;
    double lo, hi;          // REAL, INT: the range
    bool lo_open, hi_open;  // REAL: lo < v (else lo <= v), v < hi (else v <= hi)
    bool inf_ok;            // REAL: +inf is a value (k_abs_max: no bound)
    const EnumName *names;  // ENUM
    const char *rule;       // why, when the value breaks the rule (a field of adapt: when the text
                            // is not of its kind; its range is gt_bo_adapt_validate's)
};

#define OFF(f) offsetof(gt_tuner_settings, f)
const Entry TABLE[] = {
    {"method", METHOD, OFF(method), 0, 0, false, false, false, nullptr, "method is not a gt_tuner_method"},
    {"beta", REAL, OFF(beta), 0, INF, true, true, false, nullptr, "beta must be > 0 and finite"},
    {"scale", ENUM, OFF(scale), 0, 0, false, false, false, SCALES, "scale must be std or eigenvalue"},
    {"model_samples", INT, OFF(model_samples), 2, GT_MAX_K_SAMPLES, false, false, false, nullptr, "model_samples must be in 2..GT_MAX_K_SAMPLES"},
    {"base_domain", ENUM, OFF(base_domain), 0, 0, false, false, false, BASES, "base_domain must be pca or indep"},
    {"rembo_dim", INT, OFF(rembo_dim), 1, GT_MAX_DIM, false, false, false, nullptr, "rembo_dim must be in 1..GT_MAX_DIM"},
    {"ab_beta", REAL, OFF(ab_beta), -INF, INF, true, true, false, nullptr, "ab_beta must be finite"},
    {"qr_decades", REAL, OFF(qr_decades), -INF, INF, true, true, false, nullptr, "qr_decades must be finite"},
    {"vanilla_rel", REAL, OFF(vanilla_rel), 0, INF, true, true, false, nullptr, "vanilla_rel must be > 0 and finite"},
    {"k_abs_max", REAL, OFF(k_abs_max), 0, INF, true, false, true, nullptr, "k_abs_max must be > 0 (inf = no bound)"},
    {"precheck", SWITCH, OFF(precheck), 0, 1, false, false, false, nullptr, "precheck must be 0 or 1"},
    {"precheck_threshold", REAL, OFF(precheck_threshold), 0, 1, false, false, false, nullptr, "precheck_threshold must be in [0, 1]"},
    {"precheck_hard", SWITCH, OFF(precheck_hard), 0, 1, false, false, false, nullptr, "precheck_hard must be 0 or 1"},
    {"precheck_samples", INT, OFF(precheck_samples), 1, GT_TUNER_MAX_PRECHECK_SAMPLES, false, false, false, nullptr, "precheck_samples must be in 1..GT_TUNER_MAX_PRECHECK_SAMPLES"},
    {"precheck_filter_hz", REAL, OFF(precheck_filter_hz), 0, INF, false, true, false, nullptr, "precheck_filter_hz must be >= 0 and finite"},
    {"precheck_dt", REAL, OFF(precheck_dt), 0, INF, false, true, false, nullptr, "precheck_dt must be >= 0 and finite"},
    {"penalty", REAL, OFF(penalty), 0, INF, false, true, false, nullptr, "penalty must be > 0, or 0 (initial: the initial policy's cost)"},
    {"abort_cost", ENUM, OFF(abort_cost), 0, 0, false, false, false, ABORTS, "abort_cost must be penalty or extrapolate"},
    {"penalty_floor", REAL, OFF(penalty_floor), 0, INF, false, true, false, nullptr, "penalty_floor must be >= 0 and finite"},
    {"cost_budget", REAL, OFF(cost_budget), 0, INF, false, true, false, nullptr, "cost_budget must be >= 0 and finite (0: no budget)"},
    {"posterior_scale", REAL, OFF(posterior_scale), 0, INF, false, true, false, nullptr, "posterior_scale must be >= 0 and finite (0: calibrate)"},
    {"calib_folds", INT, OFF(calib.folds), 2, GT_CALIB_MAX_FOLDS, false, false, false, nullptr, "calib_folds must be in 2..GT_CALIB_MAX_FOLDS"},
    {"calib_horizon", INT, OFF(calib.horizon), 1, GT_CALIB_MAX_HORIZON, false, false, false, nullptr, "calib_horizon must be in 1..GT_CALIB_MAX_HORIZON"},
    {"calib_coverage", REAL, OFF(calib.coverage), 0, 1, true, true, false, nullptr, "calib_coverage must lie in (0, 1)"},
    {"calib_marginal", SWITCH, OFF(calib.marginal), 0, 1, false, false, false, nullptr, "calib_marginal must be 0 or 1"},
    {"shrink_penalty", SWITCH, OFF(shrink_penalty), 0, 1, false, false, false, nullptr, "shrink_penalty must be 0 or 1"},
    {"risk_max", REAL, OFF(risk_max), 0, 1, false, true, false, nullptr, "risk_max must lie in [0, 1)"},
    {"ucb_schedule", ENUM, OFF(adapt.ucb_schedule), 0, 0, false, false, false, UCBS, "ucb_schedule takes constant or srinivas"},
    {"ucb_beta", REAL, OFF(adapt.ucb_beta), 0, 0, false, false, false, nullptr, "ucb_beta takes a number"},
    {"refit_every", INT, OFF(adapt.refit_every), 0, 0, false, false, false, nullptr, "refit_every takes an integer"},
    {"refit_full_every", INT, OFF(adapt.refit_full_every), 0, 0, false, false, false, nullptr, "refit_full_every takes an integer"},
    {"dda_gamma", REAL, OFF(adapt.dda_gamma), 0, 0, false, false, false, nullptr, "dda_gamma takes a number"},
    {"dda_cap", REAL, OFF(adapt.dda_cap), 0, 0, false, false, false, nullptr, "dda_cap takes a number"},
    {"vd_period", INT, OFF(adapt.vd_period), 0, 0, false, false, false, nullptr, "vd_period takes an integer"},
    {"flat_rel", REAL, OFF(adapt.flat_rel), 0, 0, false, false, false, nullptr, "flat_rel takes a number"},
    {"flat_window", INT, OFF(adapt.flat_window), 0, 0, false, false, false, nullptr, "flat_window takes an integer"},
    {"flat_frac", REAL, OFF(adapt.flat_frac), 0, 0, false, false, false, nullptr, "flat_frac takes a number"},
    {"flat_accel", REAL, OFF(adapt.flat_accel), 0, 0, false, false, false, nullptr, "flat_accel takes a number"},
    {"flat_dim_norm", SWITCH, OFF(adapt.flat_dim_norm), 0, 0, false, false, false, nullptr, "flat_dim_norm takes 0 or 1"},
    {"flat_gp", SWITCH, OFF(adapt.flat_gp), 0, 0, false, false, false, nullptr, "flat_gp takes 0 or 1"},
    {"flat_gp_kappa", REAL, OFF(adapt.flat_gp_kappa), 0, 0, false, false, false, nullptr, "flat_gp_kappa takes a number"},
    {"flat_gp_frac", REAL, OFF(adapt.flat_gp_frac), 0, 0, false, false, false, nullptr, "flat_gp_frac takes a number"},
    {"shrink_fails", INT, OFF(adapt.shrink_fails), 0, 0, false, false, false, nullptr, "shrink_fails takes an integer"},
    {"shrink_rel", REAL, OFF(adapt.shrink_rel), 0, 0, false, false, false, nullptr, "shrink_rel takes a number"},
    {"shrink_frac", REAL, OFF(adapt.shrink_frac), 0, 0, false, false, false, nullptr, "shrink_frac takes a number"},
    {"shrink_min", REAL, OFF(adapt.shrink_min), 0, 0, false, false, false, nullptr, "shrink_min takes a number"},
    {"gp_ls_sqrt_dim", SWITCH, OFF(adapt.gp_ls_sqrt_dim), 0, 0, false, false, false, nullptr, "gp_ls_sqrt_dim takes 0 or 1"},
    {"seed", U64, OFF(seed), 0, 0, false, false, false, nullptr, "seed must be an unsigned 64-bit integer"},
};
#undef OFF
constexpr int NTABLE = (int)(sizeof TABLE / sizeof TABLE[0]);

const Entry *find(const char *name) {
    if (!name) return nullptr;
    for (const Entry &e : TABLE)
        if (!std::strcmp(e.name, name)) return &e;
    return nullptr;
}

double &real_at(gt_tuner_settings *s, const Entry &e) { return *reinterpret_cast<double *>(reinterpret_cast<char *>(s) + e.off); }
int &int_at(gt_tuner_settings *s, const Entry &e) { return *reinterpret_cast<int *>(reinterpret_cast<char *>(s) + e.off); }
uint64_t &u64_at(gt_tuner_settings *s, const Entry &e) { return *reinterpret_cast<uint64_t *>(reinterpret_cast<char *>(s) + e.off); }
static_assert(sizeof(gt_tuner_method) == sizeof(int) && sizeof(gt_kdomain_scale) == sizeof(int) &&
              sizeof(gt_kdomain_kind) == sizeof(int) && sizeof(gt_tuner_abort_cost) == sizeof(int) &&
              sizeof(gt_bo_ucb_schedule) == sizeof(int), "enum settings are read as int");

// GT_OK, GT_E_NOT_FINITE (a NaN or a forbidden infinity) or GT_E_INVALID_ARG (outside the rule),
// with *why the rule.
gt_status check(const gt_tuner_settings *cs, const Entry &e, const char **why) {
    gt_tuner_settings *s = const_cast<gt_tuner_settings *>(cs);
    *why = e.rule;
    const size_t at = e.off - offsetof(gt_tuner_settings, adapt);
    if (e.off >= offsetof(gt_tuner_settings, adapt) && at < sizeof(gt_bo_adapt)) {
        // a field of adapt, judged alone: the defaults with this field as in s
        gt_bo_adapt a;
        gt_bo_adapt_default(&a);
        std::memcpy(reinterpret_cast<char *>(&a) + at, reinterpret_cast<const char *>(&s->adapt) + at,
                    e.kind == REAL ? sizeof(double) : sizeof(int));
        return gt_bo_adapt_validate(&a, why);
    }
    switch (e.kind) {
    case REAL: {
        const double v = real_at(s, e);
        if (std::isnan(v) || (std::isinf(v) && !(e.inf_ok && v > 0))) return GT_E_NOT_FINITE;
        const bool lo_ok = e.lo_open ? v > e.lo : v >= e.lo, hi_ok = std::isinf(v) || (e.hi_open ? v < e.hi : v <= e.hi);
        return lo_ok && hi_ok ? GT_OK : GT_E_INVALID_ARG;
    }
    case INT: case SWITCH: {
        const int v = int_at(s, e);
        return v >= e.lo && v <= e.hi ? GT_OK : GT_E_INVALID_ARG;
    }
    case ENUM: {
        const int v = int_at(s, e);
        for (const EnumName *n = e.names; n->name; ++n)
            if (n->value == v) return GT_OK;
        return GT_E_INVALID_ARG;
    }
    case METHOD: {
        const int v = int_at(s, e);
        return v >= 0 && v < GT_TUNER_METHOD_COUNT ? GT_OK : GT_E_INVALID_ARG;
    }
    case U64: return GT_OK;
    }
    return GT_E_INVALID_ARG;
}

// Parses text into e's field of s; false when it is not a value of e's kind.
bool parse(gt_tuner_settings *s, const Entry &e, const char *v) {
    char *end;
    errno = 0;
    switch (e.kind) {
    case REAL: {
        if (e.off == offsetof(gt_tuner_settings, penalty) && !std::strcmp(v, "initial")) { real_at(s, e) = 0; return true; }
        const double x = std::strtod(v, &end);
        if (end == v || *end || (errno && std::isfinite(x))) return false;
        real_at(s, e) = x;
        return true;
    }
    case INT: {
        const long x = std::strtol(v, &end, 10);
        if (end == v || *end || errno || x < INT_MIN || x > INT_MAX) return false;
        int_at(s, e) = (int)x;
        return true;
    }
    case SWITCH: {
        static const char *const yes[] = {"1", "true", "yes", "on"}, *const no[] = {"0", "false", "no", "off"};
        for (int i = 0; i < 4; ++i) {
            if (same_name(v, yes[i])) { int_at(s, e) = 1; return true; }
            if (same_name(v, no[i])) { int_at(s, e) = 0; return true; }
        }
        return false;
    }
    case U64: {
        if (*v == '-') return false;
        const unsigned long long x = std::strtoull(v, &end, 0);
        if (end == v || *end || errno) return false;
        u64_at(s, e) = (uint64_t)x;
        return true;
    }
    case ENUM:
        for (const EnumName *n = e.names; n->name; ++n)
            if (same_name(v, n->name)) { int_at(s, e) = n->value; return true; }
        return false;
    case METHOD:
        return gt_tuner_method_parse(v, &s->method, &s->rembo_dim) == 0;
    }
    return false;
}

}  // namespace

extern "C" {

void gt_tuner_settings_default(gt_tuner_settings *s) {
    std::memset(s, 0, sizeof *s);
    s->method = GT_TUNER_K_PCA_DDA;
    s->beta = GT_TUNER_DEFAULT_BETA;
    s->scale = GT_KDOMAIN_SCALE_STD;
    s->model_samples = GT_TUNER_DEFAULT_MODEL_SAMPLES;
    s->base_domain = GT_KDOMAIN_PCA;
    s->rembo_dim = GT_TUNER_DEFAULT_REMBO_DIM;
    s->vanilla_rel = GT_TUNER_DEFAULT_VANILLA_REL;
    s->k_abs_max = GT_TUNER_DEFAULT_K_ABS_MAX;
    s->precheck = 1;
    s->precheck_threshold = GT_TUNER_DEFAULT_PRECHECK_THRESHOLD;
    s->precheck_samples = GT_TUNER_DEFAULT_PRECHECK_SAMPLES;
    s->precheck_hard = GT_TUNER_DEFAULT_PRECHECK_HARD;
    s->abort_cost = GT_TUNER_ABORT_PENALTY;
    gt_calib_settings_default(&s->calib);
    s->shrink_penalty = 1;
    s->risk_max = GT_TUNER_DEFAULT_RISK_MAX;
    s->cost_budget = GT_TUNER_DEFAULT_COST_BUDGET;
    gt_bo_adapt_default(&s->adapt);
    s->seed = 1;
}

void gt_tuner_settings_paper(gt_tuner_settings *s) {
    s->posterior_scale = 1;
    s->beta = GT_TUNER_PAPER_BETA;
    s->adapt.flat_rel = 0;
    s->adapt.flat_accel = 1;
    s->adapt.flat_gp = 0;
    s->adapt.shrink_fails = 0;
    s->risk_max = 0;
    s->adapt.gp_ls_sqrt_dim = 0;
}

gt_status gt_tuner_settings_validate(const gt_tuner_settings *s, const char **why) {
    const char *w = nullptr;
    gt_status st = GT_OK;
    if (!s) w = "settings is NULL", st = GT_E_INVALID_ARG;
    for (int i = 0; i < NTABLE && !w; ++i) {
        const char *rule;
        if ((st = check(s, TABLE[i], &rule)) != GT_OK) w = rule;
    }
    for (int i = 0; i < GT_KDOMAIN_MAX_D && !w; ++i)
        if (!(s->vanilla_half[i] >= 0) || !std::isfinite(s->vanilla_half[i]))
            w = "vanilla_half entries must be finite and >= 0", st = GT_E_INVALID_ARG;
    if (!w && s->precheck_filter_hz > 0 && !(s->precheck_dt > 0))
        w = "precheck_dt must be > 0 when precheck_filter_hz > 0", st = GT_E_INVALID_ARG;
    const char *cw = nullptr;
    if (!w && gt_calib_settings_validate(&s->calib, &cw) != GT_OK)
        w = "calib settings are invalid (gt_calib_settings_validate)", st = GT_E_INVALID_ARG;
    if (why) *why = w;
    return w ? st : GT_OK;
}

gt_status gt_tuner_settings_set(gt_tuner_settings *s, const char *name, const char *value,
                                const char **why) {
    const Entry *e = find(name);
    const char *w = nullptr;
    gt_tuner_settings t;
    if (!s || !value) w = "settings or value is NULL";
    else if (!e) w = "unknown setting";
    else {
        t = *s;
        const char *rule = nullptr;
        if (!parse(&t, *e, value)) w = e->rule;
        else if (check(&t, *e, &rule) != GT_OK) w = rule;
    }
    if (why) *why = w;
    if (w) return GT_E_INVALID_ARG;
    *s = t;
    return GT_OK;
}

int gt_tuner_settings_get(const gt_tuner_settings *cs, const char *name, char *buf, size_t cap) {
    const Entry *e = find(name);
    if (!e || !cs) return -1;
    gt_tuner_settings *s = const_cast<gt_tuner_settings *>(cs);
    const char *text = nullptr;
    char num[64];
    switch (e->kind) {
    case REAL: std::snprintf(num, sizeof num, "%.17g", real_at(s, *e)); break;
    case INT: case SWITCH: std::snprintf(num, sizeof num, "%d", int_at(s, *e)); break;
    case U64: std::snprintf(num, sizeof num, "%llu", (unsigned long long)u64_at(s, *e)); break;
    case ENUM:
        text = "unknown";
        for (const EnumName *n = e->names; n->name; ++n)
            if (n->value == int_at(s, *e)) text = n->name;
        break;
    case METHOD: text = gt_tuner_method_name(s->method); break;
    }
    return std::snprintf(buf, cap, "%s", text ? text : num);
}

const char *gt_tuner_settings_name(int i) { return i >= 0 && i < NTABLE ? TABLE[i].name : nullptr; }


const char *gt_tuner_method_name(gt_tuner_method m) {
    return (m >= 0 && m < GT_TUNER_METHOD_COUNT) ? NAMES[m] : "unknown";
}

int gt_tuner_method_parse(const char *name, gt_tuner_method *m, int *rembo_dim) {
    if (!name || !m) return -1;
    for (int i = 0; i < GT_TUNER_METHOD_COUNT; ++i)
        if (same_name(name, NAMES[i])) { *m = (gt_tuner_method)i; return 0; }
    for (const Alias &a : ALIASES)
        if (same_name(name, a.name)) { *m = a.method; return 0; }
    if (!std::strncmp(name, "rembo", 5) && name[5]) {
        char *end;
        long v = std::strtol(name + 5, &end, 10);
        if (*end || v < 1 || v > GT_MAX_DIM) return -1;
        *m = GT_TUNER_REMBO;
        if (rembo_dim) *rembo_dim = (int)v;
        return 0;
    }
    return -1;
}

const char *gt_tuner_method_list(void) { return METHOD_LIST; }

const char *gt_tuner_reason_name(gt_tuner_reason r) {
    return (r >= 0 && r < GT_TUNER_REASON_COUNT) ? REASON_NAMES[r] : "unknown";
}

const char *gt_tuner_verdict_name(gt_tuner_verdict v) {
    switch (v) {
    case GT_TUNER_RUN: return "run";
    case GT_TUNER_REJECT_INFEASIBLE: return "rejected: infeasible";
    case GT_TUNER_REJECT_INVALID: return "rejected: invalid gains";
    case GT_TUNER_REJECT_PRECHECK: return "rejected: predicted unstable";
    }
    return "unknown";
}

}  // extern "C"
