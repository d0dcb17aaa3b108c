#include "config.h"

#include <ini.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include "config_key.h"

#define DEF_LINK "lcm://udpm://239.255.76.67:7667?ttl=0"
#define DEF_HORIZON 2500
#define DEF_EVALUATIONS 20
#define DEF_ACK_TIMEOUT_MS 500
#define DEF_REPORT_TIMEOUT_MS 30000
#define DEF_RETRIES 3
#define DEF_HOMING_RETRIES 3
#define DEF_JOURNAL "gaintune.journal"
#define DEF_STATUS_CHANNEL "GT_TUNER_STATUS"

void config_default(config *c) {
    memset(c, 0, sizeof *c);
    snprintf(c->link, sizeof c->link, "%s", DEF_LINK);
    c->rig_id = 1;
    c->horizon = DEF_HORIZON;
    c->lqr_cost = NAN;
    config_excite_default(c);
    for (int i = 0; i < GT_MAX_NX; ++i) c->state_window[i] = c->task_x_limit[i] = INFINITY;
    for (int i = 0; i < GT_MAX_NU; ++i) c->task_u_limit[i] = INFINITY;
    c->evaluations = DEF_EVALUATIONS;
    c->confirm_top = CONFIG_DEFAULT_CONFIRM_TOP;
    c->confirm_episodes = CONFIG_DEFAULT_CONFIRM_EPISODES;
    gt_tuner_settings_default(&c->tuner); /* one set of defaults for gaintuned and the studies */
    c->ack_timeout_ms = DEF_ACK_TIMEOUT_MS;
    c->report_timeout_ms = DEF_REPORT_TIMEOUT_MS;
    c->retries = DEF_RETRIES;
    c->homing_retries = DEF_HOMING_RETRIES;
    snprintf(c->journal, sizeof c->journal, "%s", DEF_JOURNAL);
    snprintf(c->status_channel, sizeof c->status_channel, "%s", DEF_STATUS_CHANNEL);
}

/* ---- parsing state ------------------------------------------------------------------------ */

enum kind { K_STR, K_INT, K_U32, K_U64, K_DBL, K_BOOL, K_MAT, K_IDS };

typedef struct key {
    const char *section, *name;
    enum kind kind;
    size_t off;
} key;

#define F(field) offsetof(config, field)
static const key keys[] = {
    {"rig", "link", K_STR, F(link)},
    {"rig", "rig_id", K_U32, F(rig_id)},
    {"rig", "rig_ids", K_IDS, F(rig_ids)},
    {"rig", "rig_links", K_STR, F(rig_links)},
    {"rig", "key_file", K_STR, F(key_file)},
    {"rig", "key_dir", K_STR, F(key_dir)},
    {"rig", "nx", K_INT, F(nx)},
    {"rig", "nu", K_INT, F(nu)},
    {"rig", "x0", K_MAT, F(x0)},
    {"rig", "horizon", K_INT, F(horizon)},
    {"rig", "homing_retries", K_INT, F(homing_retries)},
    {"task", "Q", K_MAT, F(Q)},
    {"task", "R", K_MAT, F(R)},
    {"task", "lqr_cost", K_DBL, F(lqr_cost)},
    {"task", "x_limit", K_MAT, F(task_x_limit)},
    {"task", "u_limit", K_MAT, F(task_u_limit)},
    {"sysid", "log", K_STR, F(sysid_log)},
    {"sysid", "record", K_BOOL, F(record)},
    {"sysid", "signal", K_STR, F(excite_signal_name)},
    {"sysid", "amplitude", K_MAT, F(excite_amplitude)},
    {"sysid", "seed", K_U64, F(excite_seed)},
    {"sysid", "experiments", K_INT, F(experiments)},
    {"sysid", "ticks", K_INT, F(excite_ticks)},
    {"sysid", "hold_ticks", K_INT, F(excite_hold)},
    {"sysid", "sines", K_INT, F(excite_sines)},
    {"sysid", "f_min_hz", K_DBL, F(excite_f_min_hz)},
    {"sysid", "f_max_hz", K_DBL, F(excite_f_max_hz)},
    {"sysid", "x0", K_MAT, F(excite_x0)},
    {"sysid", "x_limit", K_MAT, F(excite_limit)},
    {"sysid", "gain", K_STR, F(excite_gain_file)},
    {"sysid", "dt", K_DBL, F(sysid_dt)},
    {"sysid", "state_window", K_MAT, F(state_window)},
    {"tuner", "evaluations", K_INT, F(evaluations)},
    {"tuner", "confirm_top", K_INT, F(confirm_top)},
    {"tuner", "confirm_episodes", K_INT, F(confirm_episodes)},
    {"safety", "ack_timeout_ms", K_INT, F(ack_timeout_ms)},
    {"safety", "report_timeout_ms", K_INT, F(report_timeout_ms)},
    {"safety", "retries", K_INT, F(retries)},
    {"journal", "path", K_STR, F(journal)},
    {"output", "best_k", K_STR, F(best_k)},
    {"output", "plot", K_STR, F(plot)},
    {"output", "status_channel", K_STR, F(status_channel)},
    {"output", "status_url", K_STR, F(status_url)},
};
#undef F
#define NKEYS (sizeof keys / sizeof keys[0])

/* The tuner's settings: [tuner] NAME for every gt_tuner_settings_set name, and the earlier
 * names the shipped configs and the tests use. */
#define MAX_TUNER_KEYS 96
typedef struct tuner_alias { const char *section, *name, *setting; } tuner_alias;
static const tuner_alias aliases[] = {
    {"tuner", "gamma", "dda_gamma"},
    {"sysid", "model_samples", "model_samples"},
    {"precheck", "enabled", "precheck"},
    {"precheck", "threshold", "precheck_threshold"},
    {"precheck", "samples", "precheck_samples"},
};
#define NALIASES (sizeof aliases / sizeof aliases[0])

/* Index of the named tuner setting, or -1. */
static int tuner_index(const char *name) {
    for (int i = 0; gt_tuner_settings_name(i); ++i)
        if (!strcmp(gt_tuner_settings_name(i), name)) return i;
    return -1;
}

/* A matrix value as read: rows of numbers, checked against nx/nu after the whole file. */
#define MAT_CAP (GT_MAX_NX * GT_MAX_NX)
typedef struct mat {
    double v[MAT_CAP];
    int rows, cols, n; /* cols = entries per row (-1 ragged) */
} mat;

typedef struct pstate {
    config c;
    const char *name;   /* file name in messages */
    int line;           /* current line (the reader counts) */
    int key_line[NKEYS];
    int last_key;       /* index of the key of the previous handler call, for continuation */
    mat m[9];           /* x0, Q, R, state_window, [sysid] amplitude, x0, x_limit, [task]
                           x_limit, u_limit */
    int too_long_line;
    int rembo_dim_of_method; /* N of "method = remboN"; 0 = not given that way */
    int rembo_dim_key;       /* the value of a [tuner] rembo_dim key */
    int tuner_line[MAX_TUNER_KEYS]; /* line of each tuner setting, by gt_tuner_settings_name index */
    char err[CONFIG_ERR_MAX];
    int failed;
    /* reader source */
    FILE *f;
    const char *s;
} pstate;

static void fail(pstate *p, int line, const char *fmt, ...) {
    if (p->failed) return; /* the first error is the one to fix */
    p->failed = 1;
    int n = line > 0 ? snprintf(p->err, sizeof p->err, "%s:%d: ", p->name, line)
                     : snprintf(p->err, sizeof p->err, "%s: ", p->name);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->err + n, sizeof p->err - (size_t)n, fmt, ap);
    va_end(ap);
}

static int mat_index(const key *k) {
    if (!strcmp(k->section, "task") && strcmp(k->name, "Q") && strcmp(k->name, "R"))
        return !strcmp(k->name, "x_limit") ? 7 : 8;
    if (!strcmp(k->section, "sysid") && strcmp(k->name, "state_window"))
        return !strcmp(k->name, "amplitude") ? 4 : !strcmp(k->name, "x0") ? 5 : 6;
    if (!strcmp(k->name, "x0")) return 0;
    if (!strcmp(k->name, "Q")) return 1;
    if (!strcmp(k->name, "state_window")) return 3;
    return 2;
}

/* Append rows "[a, b] [c d]" (optionally inside one outer pair of brackets) to m. */
static int parse_rows(pstate *p, mat *m, const char *v, const char *what) {
    const char *s = v;
    int depth = 0, row_open = 0, in_row = 0;
    /* An outer bracket pair is recognised by "[[" (blanks allowed). */
    const char *t = s;
    while (*t == ' ' || *t == '\t') ++t;
    int outer = 0;
    if (*t == '[') {
        const char *u = t + 1;
        while (*u == ' ' || *u == '\t') ++u;
        if (*u == '[') outer = 1;
    }
    if (!*t) { fail(p, p->line, "%s has no value", what); return -1; }
    /* a bare list "1, 2, 3" is one row */
    int bare = (*t != '[');
    if (bare) { row_open = 1; in_row = 0; }
    for (; *s; ) {
        char ch = *s;
        if (ch == ' ' || ch == '\t' || ch == ',') { ++s; continue; }
        if (ch == '[') {
            ++depth;
            if (outer && depth == 1) { ++s; continue; }
            if (row_open || depth > 1 + outer) {
                fail(p, p->line, "%s: unexpected '[' (rows are [a, b, ...] lists)", what);
                return -1;
            }
            row_open = 1; in_row = 0; ++s; continue;
        }
        if (ch == ']') {
            if (depth == 0 || bare) { fail(p, p->line, "%s: unbalanced ']'", what); return -1; }
            --depth;
            if (outer && depth == 0) { ++s; continue; }
            if (!row_open) { fail(p, p->line, "%s: unbalanced ']'", what); return -1; }
            if (in_row == 0) { fail(p, p->line, "%s: empty row", what); return -1; }
            if (m->rows == 0 || m->cols == in_row) m->cols = in_row; else m->cols = -1;
            m->rows++;
            row_open = 0; ++s; continue;
        }
        if (!row_open) { fail(p, p->line, "%s: number outside a [row]", what); return -1; }
        char *end;
        errno = 0;
        double x = strtod(s, &end);
        if (end == s) { fail(p, p->line, "%s: '%.20s' is not a number", what, s); return -1; }
        if (!isfinite(x)) { fail(p, p->line, "%s: %.*s is not finite", what, (int)(end - s), s); return -1; }
        if (m->n >= MAT_CAP) { fail(p, p->line, "%s: more than %d entries", what, MAT_CAP); return -1; }
        m->v[m->n++] = x;
        ++in_row;
        s = end;
    }
    if (bare) {
        if (in_row == 0) { fail(p, p->line, "%s has no value", what); return -1; }
        if (m->rows == 0 || m->cols == in_row) m->cols = in_row; else m->cols = -1;
        m->rows++;
        return 0;
    }
    if (row_open || depth != 0) { fail(p, p->line, "%s: unclosed '['", what); return -1; }
    return 0;
}

static int parse_bool(const char *v, int *out) {
    static const char *const yes[] = {"1", "true", "yes", "on"};
    static const char *const no[] = {"0", "false", "no", "off"};
    for (int i = 0; i < 4; ++i) {
        if (!strcasecmp(v, yes[i])) { *out = 1; return 0; }
        if (!strcasecmp(v, no[i])) { *out = 0; return 0; }
    }
    return -1;
}

static int store_value(pstate *p, const key *k, const char *value);

/* A tuner setting (ti: its gt_tuner_settings_name index) as [section] name = value. */
static int store_tuner(pstate *p, int ti, const char *section, const char *name, const char *value) {
    const char *setting = gt_tuner_settings_name(ti);
    p->last_key = -1;
    if (ti < 0 || ti >= MAX_TUNER_KEYS) {
        fail(p, p->line, "[%s] %s: more tuner settings than config.c tracks", section, name);
        return 0;
    }
    if (p->tuner_line[ti]) {
        fail(p, p->line, "[%s] %s given twice (first on line %d%s%s)", section, name, p->tuner_line[ti],
             strcmp(setting, name) ? " as " : "", strcmp(setting, name) ? setting : "");
        return 0;
    }
    p->tuner_line[ti] = p->line;
    if (!value[0]) {
        fail(p, p->line, "missing value for [%s] %s", section, name);
        return 0;
    }
    const char *why = NULL;
    if (gt_tuner_settings_set(&p->c.tuner, setting, value, &why) != GT_OK) {
        if (!strcmp(setting, "method"))
            fail(p, p->line, "[%s] %s = '%s' is not one of %s", section, name, value, gt_tuner_method_list());
        else if (strcmp(setting, name))
            fail(p, p->line, "[%s] %s: %s (got '%s')", section, name, why, value);
        else
            fail(p, p->line, "[%s] %s (got '%s')", section, why, value);
        return 0;
    }
    if (!strcmp(setting, "method")) {
        gt_tuner_method m;
        int rd = 0;
        if (!gt_tuner_method_parse(value, &m, &rd) && rd > 0) p->rembo_dim_of_method = rd;
    }
    if (!strcmp(setting, "rembo_dim")) p->rembo_dim_key = p->c.tuner.rembo_dim;
    return 1;
}

static int handler(void *user, const char *section, const char *name, const char *value) {
    pstate *p = user;
    if (p->failed) return 1;
    for (size_t a = 0; a < NALIASES; ++a)
        if (!strcmp(aliases[a].section, section) && !strcmp(aliases[a].name, name))
            return store_tuner(p, tuner_index(aliases[a].setting), section, name, value);
    if (!strcmp(section, "tuner") && strcmp(name, "evaluations") && strncmp(name, "confirm_", 8)) {
        int ti = tuner_index(name);
        if (ti >= 0) return store_tuner(p, ti, section, name, value);
    }
    size_t i;
    for (i = 0; i < NKEYS; ++i)
        if (!strcmp(keys[i].section, section) && !strcmp(keys[i].name, name)) break;
    if (i == NKEYS) {
        if (!section[0]) fail(p, p->line, "key '%s' outside any [section]", name);
        else fail(p, p->line, "unknown key [%s] %s", section, name);
        return 0;
    }
    const key *k = &keys[i];
    int continuation = ((int)i == p->last_key);
    p->last_key = (int)i;
    if (continuation && k->kind != K_MAT) {
        fail(p, p->line, "[%s] %s given twice (or an indented line continues it)", section, name);
        return 0;
    }
    if (p->key_line[i] && !continuation) {
        fail(p, p->line, "[%s] %s given twice (first on line %d)", section, name, p->key_line[i]);
        return 0;
    }
    if (!continuation) p->key_line[i] = p->line;
    if (!value[0]) {
        fail(p, p->line, "missing value for [%s] %s", section, name);
        return 0;
    }
    return store_value(p, k, value);
}

/* Parses value as key k's kind into the config. 1 = stored (inih: go on), 0 = failed. */
static int store_value(pstate *p, const key *k, const char *value) {
    const char *section = k->section, *name = k->name;
    char *dst = (char *)&p->c + k->off;
    char *end;
    switch (k->kind) {
    case K_IDS: /* 1..GT_MAX_PENDING distinct ids, separated by commas or blanks */
        for (const char *v = value + strspn(value, ", \t"); *v; v = end + strspn(end, ", \t")) {
            errno = 0;
            unsigned long long x = strtoull(v, &end, 10);
            int dup = 0;
            for (int i = 0; i < p->c.n_rigs; ++i) dup |= p->c.rig_ids[i] == x;
            if (errno || end == v || x > 0x7fffffffULL || p->c.n_rigs >= GT_MAX_PENDING || dup) {
                fail(p, p->line, "[rig] rig_ids needs 1..%d distinct ids in 0..2147483647, "
                     "separated by commas", GT_MAX_PENDING);
                return 0;
            }
            p->c.rig_ids[p->c.n_rigs++] = (uint32_t)x;
        }
        break;
    case K_STR:
        if (strlen(value) >= CONFIG_STR_MAX) {
            fail(p, p->line, "[%s] %s is longer than %d characters", section, name,
                 CONFIG_STR_MAX - 1);
            return 0;
        }
        snprintf(dst, CONFIG_STR_MAX, "%s", value);
        break;
    case K_INT: case K_U32: case K_U64: {
        errno = 0;
        if (value[0] == '-' && k->kind != K_INT) goto bad_number;
        long long x = (k->kind == K_U64) ? (long long)strtoull(value, &end, 0)
                                         : strtoll(value, &end, 0);
        if (errno || *end || end == value) goto bad_number;
        if (k->kind == K_INT) {
            if (x < -2147483647LL || x > 2147483647LL) goto bad_number;
            *(int *)dst = (int)x;
        } else if (k->kind == K_U32) {
            if (x < 0 || x > 0xffffffffLL) goto bad_number;
            *(uint32_t *)dst = (uint32_t)x;
        } else {
            *(uint64_t *)dst = strtoull(value, NULL, 0);
        }
        break;
    }
    case K_DBL: {
        errno = 0;
        double x = strtod(value, &end);
        if (errno || *end || end == value || !isfinite(x)) goto bad_number;
        *(double *)dst = x;
        break;
    }
    case K_BOOL:
        if (parse_bool(value, (int *)dst)) {
            fail(p, p->line, "[%s] %s = '%s' is not a boolean (true/false)", section, name, value);
            return 0;
        }
        break;
    case K_MAT: {
        char what[64];
        snprintf(what, sizeof what, "[%s] %s", section, name);
        if (parse_rows(p, &p->m[mat_index(k)], value, what)) return 0;
        break;
    }
    }
    return 1;
bad_number:
    fail(p, p->line, "[%s] %s = '%s' is not a valid number", section, name, value);
    return 0;
}

/* fgets-style reader that counts lines and catches lines inih would silently truncate. */
static char *reader(char *str, int num, void *stream) {
    pstate *p = stream;
    char *r;
    if (p->f) {
        r = fgets(str, num, p->f);
    } else {
        if (!*p->s) return NULL;
        const char *nl = strchr(p->s, '\n');
        size_t len = nl ? (size_t)(nl - p->s) + 1 : strlen(p->s);
        if (len > (size_t)num - 1) len = (size_t)num - 1;
        memcpy(str, p->s, len);
        str[len] = 0;
        p->s += len;
        r = str;
    }
    if (!r) return NULL;
    size_t n = strlen(str);
    int complete = (n > 0 && str[n - 1] == '\n') || (p->f ? feof(p->f) : !*p->s);
    if (!complete || n == 0) {
        /* consume the rest of this physical line so the next read starts a new one */
        if (!complete) {
            if (!p->too_long_line) p->too_long_line = p->line + 1;
            fail(p, p->line + 1,
                 "line longer than %d characters (continue a matrix on indented lines)",
                 num - 2);
            if (p->f) {
                int ch;
                while ((ch = fgetc(p->f)) != EOF && ch != '\n') {}
            } else {
                while (*p->s && *p->s != '\n') ++p->s;
                if (*p->s) ++p->s;
            }
        }
    }
    p->line++;
    /* a handler call for a key other than the last ends a continuation */
    return r;
}

static int check_mat(pstate *p, int ki, const mat *m, int rows, int cols, double *dst,
                     const char *what) {
    int line = p->key_line[ki];
    if (!line) return 0;
    if (m->cols < 0) { fail(p, line, "%s has rows of different lengths", what); return -1; }
    if (m->rows != rows || m->cols != cols) {
        fail(p, line, "%s is %d x %d, expected %d x %d (from nx = %d, nu = %d)", what, m->rows,
             m->cols, rows, cols, p->c.nx, p->c.nu);
        return -1;
    }
    memcpy(dst, m->v, sizeof(double) * (size_t)(rows * cols));
    return 0;
}

static int key_idx(const char *section, const char *name) {
    for (size_t i = 0; i < NKEYS; ++i)
        if (!strcmp(keys[i].section, section) && !strcmp(keys[i].name, name)) return (int)i;
    return -1;
}

#define KL(s, n) p->key_line[key_idx(s, n)]

/* [rig] key_file, read at load (config_key.h). */
static void load_key(pstate *p) {
    char why[CONFIG_ERR_MAX - 64];
    if (config_key_read(p->c.key_file, p->c.key, &p->c.key_len, why, sizeof why))
        fail(p, KL("rig", "key_file"), "[rig] key_file %s", why);
}

static void validate_ranges(pstate *p);

/* [rig] key_dir: refuses key_file beside it, reads DIR/rig<ID>.key for every rig id into
 * rig_keys / rig_key_lens, and makes the first the session's key (key, key_len; key_file names
 * its file). 0, or -1 with `why` saying what is wrong (without the "[rig] key_dir"). */
static int key_dir_load(config *c, char *why, size_t cap) {
    if (c->key_file[0]) {
        snprintf(why, cap, "and key_file: set one of them");
        return -1;
    }
    if (config_key_dir_read(c->key_dir, c->rig_ids, c->n_rigs, c->rig_keys, c->rig_key_lens, why, cap))
        return -1;
    memcpy(c->key, c->rig_keys[0], sizeof c->key);
    c->key_len = c->rig_key_lens[0];
    if (snprintf(c->key_file, sizeof c->key_file, "%s/rig%u.key", c->key_dir, c->rig_ids[0]) >=
        (int)sizeof c->key_file)
        snprintf(c->key_file, sizeof c->key_file, "[rig] key_dir");
    return 0;
}

/* [rig] rig_links: one link URL per rig id; [rig] link becomes its first. */
static void rig_links_first(config *c) {
    if (!c->rig_links[0]) return;
    const char *w = c->rig_links + strspn(c->rig_links, " \t,");
    snprintf(c->link, sizeof c->link, "%.*s", (int)strcspn(w, " \t,"), w);
}

/* [sysid] amplitude (one entry for every input, or nu), x0 and x_limit (nx). */
static int check_excite_mats(pstate *p) {
    config *c = &p->c;
    const mat *a = &p->m[4];
    if (KL("sysid", "amplitude") && a->rows == 1 && a->cols == 1) {
        for (int i = 0; i < c->nu; ++i) c->excite_amplitude[i] = a->v[0];
    } else if (check_mat(p, key_idx("sysid", "amplitude"), a, 1, c->nu, c->excite_amplitude,
                         "[sysid] amplitude")) {
        return -1;
    }
    if (!KL("sysid", "x0")) memcpy(c->excite_x0, c->x0, sizeof c->excite_x0); /* the task's */
    return check_mat(p, key_idx("sysid", "x0"), &p->m[5], 1, c->nx, c->excite_x0, "[sysid] x0") ||
           check_mat(p, key_idx("sysid", "x_limit"), &p->m[6], 1, c->nx, c->excite_limit,
                     "[sysid] x_limit");
}

/* Sizes, matrices (shape, symmetry, signs), then the ranges. */
static void validate(pstate *p) {
    config *c = &p->c;
    if (!KL("rig", "nx")) { fail(p, 0, "missing key [rig] nx"); return; }
    if (!KL("rig", "nu")) { fail(p, 0, "missing key [rig] nu"); return; }
    if (c->nx < 1 || c->nx > GT_MAX_NX) {
        fail(p, KL("rig", "nx"), "[rig] nx = %d outside 1..%d", c->nx, GT_MAX_NX);
        return;
    }
    if (c->nu < 1 || c->nu > GT_MAX_NU) {
        fail(p, KL("rig", "nu"), "[rig] nu = %d outside 1..%d", c->nu, GT_MAX_NU);
        return;
    }
    if (!KL("task", "Q")) { fail(p, 0, "missing key [task] Q"); return; }
    if (!KL("task", "R")) { fail(p, 0, "missing key [task] R"); return; }
    if (!KL("rig", "x0")) { fail(p, 0, "missing key [rig] x0"); return; }
    if (check_mat(p, key_idx("rig", "x0"), &p->m[0], 1, c->nx, c->x0, "[rig] x0")) return;
    if (check_mat(p, key_idx("task", "Q"), &p->m[1], c->nx, c->nx, c->Q, "[task] Q")) return;
    if (check_mat(p, key_idx("task", "R"), &p->m[2], c->nu, c->nu, c->R, "[task] R")) return;
    if (check_mat(p, key_idx("sysid", "state_window"), &p->m[3], 1, c->nx, c->state_window,
                  "[sysid] state_window"))
        return;
    if (check_excite_mats(p)) return;
    if (check_mat(p, key_idx("task", "x_limit"), &p->m[7], 1, c->nx, c->task_x_limit,
                  "[task] x_limit") ||
        check_mat(p, key_idx("task", "u_limit"), &p->m[8], 1, c->nu, c->task_u_limit,
                  "[task] u_limit"))
        return;
    for (int i = 0; i < c->nx; ++i)
        if (!(c->task_x_limit[i] > 0) || !(fabs(c->x0[i]) < c->task_x_limit[i])) {
            fail(p, KL("task", "x_limit"), "[task] x_limit entries must be > 0 and hold [rig] x0 "
                 "(state %d: limit %g, x0 %g)", i + 1, c->task_x_limit[i], c->x0[i]);
            return;
        }
    for (int i = 0; i < c->nu; ++i)
        if (!(c->task_u_limit[i] > 0)) {
            fail(p, KL("task", "u_limit"), "[task] u_limit entries must be > 0 (input %d: %g)",
                 i + 1, c->task_u_limit[i]);
            return;
        }
    for (int i = 0; i < c->nx; ++i)
        if (!(c->state_window[i] > 0)) {
            fail(p, KL("sysid", "state_window"), "[sysid] state_window entries must be > 0");
            return;
        }
    for (int i = 0; i < c->nx; ++i)
        for (int j = 0; j < i; ++j)
            if (c->Q[i * c->nx + j] != c->Q[j * c->nx + i]) {
                fail(p, KL("task", "Q"), "[task] Q is not symmetric (entry %d,%d)", i + 1, j + 1);
                return;
            }
    for (int i = 0; i < c->nx; ++i)
        if (c->Q[i * c->nx + i] < 0) {
            fail(p, KL("task", "Q"), "[task] Q has a negative diagonal entry");
            return;
        }
    for (int i = 0; i < c->nu; ++i) {
        if (c->R[i * c->nu + i] <= 0) {
            fail(p, KL("task", "R"), "[task] R needs a positive diagonal");
            return;
        }
        for (int j = 0; j < i; ++j)
            if (c->R[i * c->nu + j] != c->R[j * c->nu + i]) {
                fail(p, KL("task", "R"), "[task] R is not symmetric");
                return;
            }
    }
    validate_ranges(p);
}

/* Every scalar key within its range (the first one out names its line). */
static void validate_ranges(pstate *p) {
    config *c = &p->c;
#define RANGE(cond, s, n, ...) \
    do { if (!(cond)) { fail(p, KL(s, n), __VA_ARGS__); return; } } while (0)
    RANGE(c->horizon > 0, "rig", "horizon", "[rig] horizon must be > 0 steps");
    RANGE(!KL("rig", "rig_ids") || c->n_rigs >= 1, "rig", "rig_ids", "[rig] rig_ids is empty");
    if (c->n_rigs == 0) c->rig_ids[c->n_rigs++] = c->rig_id;
    c->rig_id = c->rig_ids[0];
    rig_links_first(c);
    RANGE(strstr(c->link, "://") != NULL,
          "rig", "link", "[rig] link '%s' is not a URL (lcm://, serial://, can://, loop://, ...)", c->link);
    RANGE(!KL("task", "lqr_cost") || c->lqr_cost > 0, "task", "lqr_cost",
          "[task] lqr_cost must be > 0");
    char why[CONFIG_ERR_MAX - 64];
    RANGE(c->sysid_dt >= 0, "sysid", "dt", "[sysid] dt must be >= 0 (0 = from the log's clock)");
    c->excite_gain_line = KL("sysid", "gain");
    const char *bad = config_excite_check(c, why, sizeof why);
    if (bad) { fail(p, KL("sysid", bad), "%s", why); return; }
    if (!c->sysid_log[0]) { fail(p, 0, "missing key [sysid] log"); return; }
    RANGE(c->evaluations >= 1 && c->evaluations <= GT_MAX_OBS, "tuner", "evaluations",
          "[tuner] evaluations must be in 1..%d", GT_MAX_OBS);
    RANGE(c->confirm_top >= 0 && c->confirm_top <= CONFIG_CONFIRM_TOP_MAX, "tuner", "confirm_top",
          "[tuner] confirm_top must be in 0..%d (0 = no confirmation)", CONFIG_CONFIRM_TOP_MAX);
    RANGE(c->confirm_episodes >= 0 && c->confirm_episodes <= CONFIG_CONFIRM_EPISODES_MAX, "tuner",
          "confirm_episodes", "[tuner] confirm_episodes must be in 0..%d (0 = no confirmation)",
          CONFIG_CONFIRM_EPISODES_MAX);
    const int rd = tuner_index("rembo_dim");
    if (p->rembo_dim_of_method) {
        if (p->tuner_line[rd] && p->rembo_dim_key != p->rembo_dim_of_method) {
            fail(p, p->tuner_line[rd], "[tuner] rembo_dim = %d contradicts method = rembo%d",
                 p->rembo_dim_key, p->rembo_dim_of_method);
            return;
        }
        c->tuner.rembo_dim = p->rembo_dim_of_method;
    }
    const char *twhy = NULL; /* the rules between settings (each key was checked when read) */
    if (gt_tuner_settings_validate(&c->tuner, &twhy) != GT_OK) {
        fail(p, 0, "[tuner] %s", twhy);
        return;
    }
    RANGE(c->ack_timeout_ms > 0, "safety", "ack_timeout_ms", "[safety] ack_timeout_ms must be > 0");
    RANGE(c->report_timeout_ms > 0, "safety", "report_timeout_ms",
          "[safety] report_timeout_ms must be > 0");
    RANGE(c->retries >= 0 && c->retries <= 100, "safety", "retries",
          "[safety] retries must be in 0..100");
    RANGE(c->homing_retries >= 0 && c->homing_retries <= 100, "rig", "homing_retries",
          "[rig] homing_retries must be in 0..100");
    RANGE(c->journal[0], "journal", "path", "[journal] path is empty");
#undef RANGE
    if (c->key_file[0]) load_key(p);
    char kwhy[CONFIG_ERR_MAX - 64];
    if (c->key_dir[0] && !p->failed && key_dir_load(c, kwhy, sizeof kwhy))
        fail(p, KL("rig", "key_dir"), "[rig] key_dir %s", kwhy);
}

static int run(config *out, pstate *p, char *err, size_t errcap) {
    p->last_key = -1;
    int rc = ini_parse_stream(reader, p, handler, p);
    if (!p->failed && rc > 0) fail(p, rc, "not a key = value line or [section]");
    if (!p->failed) validate(p);
    if (p->failed) {
        snprintf(err, errcap, "%s", p->err);
        return -1;
    }
    *out = p->c;
    return 0;
}

int config_load(config *c, const char *file, char *err, size_t errcap) {
    static pstate p; /* large (matrices); the daemon loads one config at a time */
    memset(&p, 0, sizeof p);
    config_default(&p.c);
    p.name = file;
    if (strlen(file) >= CONFIG_STR_MAX) {
        snprintf(err, errcap, "%s: path too long", file);
        return -1;
    }
    snprintf(p.c.path, sizeof p.c.path, "%s", file);
    p.f = fopen(file, "r");
    if (!p.f) {
        snprintf(err, errcap, "%s: cannot open: %s", file, strerror(errno));
        return -1;
    }
    int rc = run(c, &p, err, errcap);
    fclose(p.f);
    return rc;
}

int config_load_string(config *c, const char *text, const char *name, char *err, size_t errcap) {
    static pstate p;
    memset(&p, 0, sizeof p);
    config_default(&p.c);
    p.name = name;
    snprintf(p.c.path, sizeof p.c.path, "%s", name);
    p.s = text;
    return run(c, &p, err, errcap);
}
