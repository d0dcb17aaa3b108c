#include "journal.h"
#include "journal_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>


static const char *const status_names[JOURNAL_STATUS_COUNT] = {
    "ok", "aborted", "rejected-rig", "rejected-precheck", "rejected-invalid",
};

const char *journal_status_name(journal_status s) {
    return (s >= 0 && s < JOURNAL_STATUS_COUNT) ? status_names[s] : "?";
}

int jn_status_of(const char *s) {
    for (int k = 0; k < JOURNAL_STATUS_COUNT; ++k)
        if (!strcmp(s, status_names[k])) return k;
    return -1;
}

uint32_t journal_crc32(const void *data, size_t n) {
    const unsigned char *p = data;
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

void jn_seterr(char *err, size_t cap, const char *fmt, ...) {
    if (!err || !cap) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, cap, fmt, ap);
    va_end(ap);
}

/* ---- writing ------------------------------------------------------------------------------ */

void jn_put(lbuf *b, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(b->s + b->n, sizeof b->s - b->n, fmt, ap);
    va_end(ap);
    if (k < 0 || (size_t)k >= sizeof b->s - b->n) { b->overflow = 1; return; }
    b->n += (size_t)k;
}

static void put_vec(lbuf *b, const char *key, const double *v, int n) {
    jn_put(b, " %s=", key);
    if (n == 0) jn_put(b, "-");
    for (int i = 0; i < n; ++i) jn_put(b, "%s%.17g", i ? "," : "", v[i]);
}

int jn_emit(journal *j, lbuf *b, char *err, size_t errcap) {
    if (j->fd < 0) { jn_seterr(err, errcap, "%s: journal not open for writing", j->path); return -1; }
    uint32_t crc = journal_crc32(b->s, b->n);
    jn_put(b, " *%08" PRIX32 "\n", crc);
    if (b->overflow) { jn_seterr(err, errcap, "%s: record too long", j->path); return -1; }
    size_t off = 0;
    while (off < b->n) {
        ssize_t w = write(j->fd, b->s + off, b->n - off);
        if (w < 0 && errno == EINTR) continue; /* a signal must not tear our own record */
        if (w <= 0) {
            jn_seterr(err, errcap, "%s: write: %s", j->path, strerror(errno));
            return -1;
        }
        off += (size_t)w;
    }
    while (fsync(j->fd) != 0) {
        if (errno == EINTR) continue;
        jn_seterr(err, errcap, "%s: fsync: %s", j->path, strerror(errno));
        return -1;
    }
    return 0;
}

static void header_line(lbuf *b, const journal_header *h) {
    b->n = 0; b->overflow = 0;
    jn_put(b, MAGIC "H v=1 fp=%016" PRIx64 " nx=%d nu=%d dim=%d method=%s", h->fingerprint, h->nx,
        h->nu, h->dim, h->method);
}

/* The ordering rules of I and E records (journal.h); NULL when `eval` may be recorded. */
static const char *order_error(const journal *j, uint64_t eval, int is_eval) {
    if (eval < 1 || eval > (uint64_t)j->n_asked + 1 || eval > GT_MAX_OBS) return "skips an evaluation (a lost record)";
    if (j->told[eval]) return "is counted twice";
    if (!is_eval && eval <= (uint64_t)j->n_asked) {
        int open = 0;
        for (int i = 0; i < j->n_open; ++i) open |= j->open[i].eval == eval;
        if (!open) return "has an intent after it was asked without one";
    }
    if (!is_eval && eval == (uint64_t)j->n_asked + 1 && j->n_open >= GT_MAX_PENDING) return "opens more than GT_MAX_PENDING evaluations";
    return NULL;
}

static void note_asked(journal *j, uint32_t eval) {
    if (eval == (uint32_t)j->n_asked + 1) {
        j->n_asked = (int)eval;
        j->asked_after[eval] = j->n_evals;
    }
}

static void note_intent(journal *j, uint32_t eval, uint32_t rig, uint32_t seq, const double *z) {
    note_asked(j, eval);
    int i = 0;
    while (i < j->n_open && j->open[i].eval != eval) ++i;
    if (i == j->n_open) j->n_open++;
    j->open[i].eval = eval;
    j->open[i].seq = seq;
    j->open[i].rig = rig;
    j->open[i].queued = 0;
    memcpy(j->open[i].z, z, sizeof(double) * (size_t)j->h.dim);
    j->pending = 1;
    j->pending_seq = seq;
    memcpy(j->pending_z, z, sizeof(double) * (size_t)j->h.dim);
    if (seq > j->last_seq) j->last_seq = seq;
}

static void note_eval(journal *j, journal_eval *e) {
    note_asked(j, e->eval);
    e->asked_after = j->asked_after[e->eval];
    j->told[e->eval] = 1;
    for (int i = 0; i < j->n_open; ++i)
        if (j->open[i].eval == e->eval) {
            j->open[i] = j->open[--j->n_open];
            break;
        }
    j->pending = j->n_open > 0;
    if (e->seq > j->last_seq) j->last_seq = e->seq;
    j->n_evals++;
}

int journal_append_intent(journal *j, uint32_t seq, const double *z, int dim, char *err,
                          size_t errcap) {
    return journal_append_intent_rig(j, (uint32_t)j->n_evals + 1, 0, seq, z, dim, err, errcap);
}

int journal_append_intent_rig(journal *j, uint32_t eval, uint32_t rig, uint32_t seq,
                              const double *z, int dim, char *err, size_t errcap) {
    static lbuf b;
    if (dim != j->h.dim) { jn_seterr(err, errcap, "%s: intent z has %d entries, journal dim %d", j->path, dim, j->h.dim); return -1; }
    const char *why = order_error(j, eval, 0);
    if (why) { jn_seterr(err, errcap, "%s: intent for evaluation %u out of order: it %s", j->path, eval, why); return -1; }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "I eval=%" PRIu32 " seq=%" PRIu32, eval, seq);
    if (rig) jn_put(&b, " rig=%" PRIu32, rig);
    put_vec(&b, "z", z, dim);
    if (jn_emit(j, &b, err, errcap)) return -1;
    note_intent(j, eval, rig, seq, z);
    return 0;
}

int jn_reason_ok(const char *r) {
    if (!r[0]) return 0;
    for (const char *p = r; *p; ++p)
        if (*p == ' ' || *p == '\t' || *p == '\n' || *p == '*' || *p == '=') return 0;
    return 1;
}

int journal_append_eval(journal *j, const journal_eval *e, char *err, size_t errcap) {
    static lbuf b;
    if (j->n_evals >= GT_MAX_OBS) { jn_seterr(err, errcap, "%s: journal full (%d evaluations)", j->path, GT_MAX_OBS); return -1; }
    const char *why = order_error(j, e->eval, 1);
    if (why) {
        jn_seterr(err, errcap, "%s: evaluation %u out of order: it %s (%d asked, %d told)", j->path, e->eval, why, j->n_asked, j->n_evals);
        return -1;
    }
    if (e->dim != j->h.dim || e->nx != j->h.nx || e->nu != j->h.nu || e->ntheta < 0 ||
        e->ntheta > JOURNAL_THETA_MAX) {
        jn_seterr(err, errcap, "%s: evaluation dimensions differ from the header", j->path);
        return -1;
    }
    if (!jn_reason_ok(e->reason) || e->status < 0 || e->status >= JOURNAL_STATUS_COUNT) {
        jn_seterr(err, errcap, "%s: bad status or reason '%s' (no blanks allowed)", j->path, e->reason);
        return -1;
    }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "E eval=%" PRIu32 " seq=%" PRIu32 " status=%s reason=%s J=%.17g "
        "p_unstable=%.17g", e->eval, e->seq, status_names[e->status], e->reason, e->J,
        e->p_unstable);
    if (e->rig) jn_put(&b, " rig=%" PRIu32, e->rig);
    if (e->steps >= 0) {
        jn_put(&b, " steps=%d", e->steps);
        put_vec(&b, "xf", e->x_final, e->nx);
    }
    put_vec(&b, "z", e->z, e->dim);
    put_vec(&b, "theta", e->theta, e->ntheta);
    put_vec(&b, "K", e->K, e->nx * e->nu);
    if (jn_emit(j, &b, err, errcap)) return -1;
    j->evals[j->n_evals] = *e;
    j->evals[j->n_evals].cost = NAN;
    if (e->steps < 0) j->evals[j->n_evals].steps = -1;
    note_eval(j, &j->evals[j->n_evals]);
    return 0;
}

int journal_append_nominal(journal *j, const journal_nominal *n, char *err, size_t errcap) {
    static lbuf b;
    if (j->nominal.present) { jn_seterr(err, errcap, "%s: a second nominal-gain record", j->path); return -1; }
    if (!jn_reason_ok(n->reason) || (n->status != JOURNAL_OK && n->status != JOURNAL_ABORTED &&
                                     n->status != JOURNAL_REJECTED_RIG)) {
        jn_seterr(err, errcap, "%s: bad nominal-gain status or reason '%s'", j->path, n->reason);
        return -1;
    }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "N seq=%" PRIu32 " status=%s reason=%s J=%.17g steps=%d", n->seq,
           status_names[n->status], n->reason, n->J, n->steps);
    put_vec(&b, "xf", n->x_final, n->steps >= 0 ? j->h.nx : 0);
    put_vec(&b, "K", n->K, j->h.nx * j->h.nu);
    if (jn_emit(j, &b, err, errcap)) return -1;
    j->nominal = *n;
    j->nominal.present = 1;
    if (n->seq > j->last_seq) j->last_seq = n->seq;
    return 0;
}

int journal_find_eval(const journal *j, uint32_t eval) {
    for (int i = j->n_evals - 1; i >= 0; --i)
        if (j->evals[i].eval == eval) return i;
    return -1;
}

/* NULL when evaluation `eval` may get a T record of `cost`. */
static const char *told_error(const journal *j, uint64_t eval, double cost, int *at) {
    *at = eval <= UINT32_MAX ? journal_find_eval(j, (uint32_t)eval) : -1;
    if (*at < 0) return "has no E record";
    if (!isnan(j->evals[*at].cost)) return "was told already";
    if (!isfinite(cost)) return "has a cost that is not finite";
    return NULL;
}

int journal_append_told(journal *j, uint32_t eval, double cost, char *err, size_t errcap) {
    static lbuf b;
    int at;
    const char *why = told_error(j, eval, cost, &at);
    if (why) { jn_seterr(err, errcap, "%s: told cost of evaluation %u: it %s", j->path, eval, why); return -1; }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "T eval=%" PRIu32 " cost=%.17g", eval, cost);
    if (jn_emit(j, &b, err, errcap)) return -1;
    j->evals[at].cost = cost;
    return 0;
}

int journal_append_domain(journal *j, const journal_domain *d, char *err, size_t errcap) {
    static lbuf b;
    if (j->n_domain >= JOURNAL_MAX_DOMAIN_EVENTS) { jn_seterr(err, errcap, "%s: too many domain events", j->path); return -1; }
    if (d->dim != j->h.dim || !jn_reason_ok(d->kind)) { jn_seterr(err, errcap, "%s: bad domain event", j->path); return -1; }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "D eval=%" PRIu32 " kind=%s", d->eval, d->kind);
    put_vec(&b, "lo", d->lo, d->dim);
    put_vec(&b, "hi", d->hi, d->dim);
    if (jn_emit(j, &b, err, errcap)) return -1;
    j->domain[j->n_domain++] = *d;
    return 0;
}

int journal_append_end(journal *j, const char *reason, int hard, char *err, size_t errcap) {
    static lbuf b;
    if (!jn_reason_ok(reason) || strlen(reason) >= JOURNAL_REASON_MAX) { jn_seterr(err, errcap, "%s: bad end reason", j->path); return -1; }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "X evaluations=%d reason=%s", j->n_evals, reason);
    if (hard >= 0) jn_put(&b, " hard=%d", hard);
    if (jn_emit(j, &b, err, errcap)) return -1;
    j->ended = 1;
    j->end_hard = hard >= 0 ? hard : -1;
    snprintf(j->end_reason, sizeof j->end_reason, "%s", reason);
    return 0;
}

int journal_append_sysid(journal *j, const journal_sysid *r, char *err, size_t errcap) {
    static lbuf b;
    if (j->sysid.present) { jn_seterr(err, errcap, "%s: the system-ID log is journaled already", j->path); return -1; }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "S recorded=%d experiments=%d seq_first=%" PRIu32 " seq_last=%" PRIu32
        " samples=%ld bytes=%ld fnv=%016" PRIx64, r->recorded ? 1 : 0, r->experiments,
        r->seq_first, r->seq_last, r->samples, r->bytes, r->checksum);
    if (jn_emit(j, &b, err, errcap)) return -1;
    j->sysid = *r;
    j->sysid.present = 1;
    if (r->seq_last > j->last_seq) j->last_seq = r->seq_last;
    return 0;
}

/* ---- reading ------------------------------------------------------------------------------ */

/* Field lookup in a record's body: " key=value" up to the next blank. */
static const char *field(const char *line, const char *key, size_t *len) {
    size_t kl = strlen(key);
    for (const char *p = line; (p = strchr(p, ' ')) != NULL; ++p) {
        if (!strncmp(p + 1, key, kl) && p[1 + kl] == '=') {
            const char *v = p + 2 + kl;
            *len = strcspn(v, " ");
            return v;
        }
    }
    return NULL;
}

int jn_get_str(const char *line, const char *key, char *out, size_t cap) {
    size_t n;
    const char *v = field(line, key, &n);
    if (!v || n == 0 || n >= cap) return -1;
    memcpy(out, v, n);
    out[n] = 0;
    return 0;
}

static int get_num(const char *line, const char *key, double *out) {
    char tmp[64];
    if (jn_get_str(line, key, tmp, sizeof tmp)) return -1;
    char *end;
    *out = strtod(tmp, &end);
    return *end ? -1 : 0;
}

int jn_get_u(const char *line, const char *key, uint64_t *out) {
    char tmp[64];
    if (jn_get_str(line, key, tmp, sizeof tmp)) return -1;
    char *end;
    errno = 0;
    *out = strtoull(tmp, &end, 10);
    return (*end || errno || tmp[0] == '-') ? -1 : 0;
}

static int get_vec(const char *line, const char *key, double *out, int cap, int *n) {
    size_t len;
    const char *v = field(line, key, &len);
    if (!v || len == 0) return -1;
    *n = 0;
    if (len == 1 && v[0] == '-') return 0;
    const char *p = v, *e = v + len;
    while (p < e) {
        if (*n >= cap) return -1;
        char *end;
        out[(*n)++] = strtod(p, &end);
        if (end == p || end > e) return -1;
        p = end;
        if (p < e) {
            if (*p != ',') return -1;
            ++p;
        }
    }
    return 0;
}


static int parse_header(reader *r, const char *body) {
    journal *j = r->j;
    char fp[32];
    uint64_t nx, nu, dim, v;
    if (jn_get_str(body, "fp", fp, sizeof fp) || jn_get_u(body, "nx", &nx) || jn_get_u(body, "nu", &nu) ||
        jn_get_u(body, "dim", &dim) || jn_get_str(body, "method", j->h.method, sizeof j->h.method) ||
        jn_get_u(body, "v", &v) || v != 1 || nx < 1 || nx > GT_MAX_NX || nu < 1 ||
        nu > GT_MAX_NU || dim < 1 || dim > GT_MAX_DIM)
        return MALFORMED;
    j->h.fingerprint = strtoull(fp, NULL, 16);
    j->h.nx = (int)nx; j->h.nu = (int)nu; j->h.dim = (int)dim;
    return 0;
}

static int parse_intent(reader *r, const char *body, long off) {
    journal *j = r->j;
    uint64_t ev, seq, rig = 0;
    int n;
    static double z[GT_MAX_DIM];
    if (jn_get_u(body, "eval", &ev) || jn_get_u(body, "seq", &seq) ||
        get_vec(body, "z", z, GT_MAX_DIM, &n) || n != j->h.dim)
        return MALFORMED;
    if (strstr(body, " rig=") && (jn_get_u(body, "rig", &rig) || rig > UINT32_MAX)) return MALFORMED;
    const char *why = order_error(j, ev, 0);
    if (why) {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: intent for evaluation %" PRIu64 " after %d "
               "evaluations: it %s", r->path, off, ev, j->n_evals, why);
        return -1;
    }
    note_intent(j, (uint32_t)ev, (uint32_t)rig, (uint32_t)seq, z);
    return 0;
}

static int parse_eval(reader *r, const char *body, long off) {
    journal *j = r->j;
    if (j->n_evals >= GT_MAX_OBS) return MALFORMED;
    journal_eval *e = &j->evals[j->n_evals];
    uint64_t ev, seq;
    char st[32];
    int nk;
    if (jn_get_u(body, "eval", &ev) || jn_get_u(body, "seq", &seq) ||
        jn_get_str(body, "status", st, sizeof st) ||
        jn_get_str(body, "reason", e->reason, sizeof e->reason) || get_num(body, "J", &e->J) ||
        get_num(body, "p_unstable", &e->p_unstable) ||
        get_vec(body, "z", e->z, GT_MAX_DIM, &e->dim) ||
        get_vec(body, "theta", e->theta, JOURNAL_THETA_MAX, &e->ntheta) ||
        get_vec(body, "K", e->K, JOURNAL_KMAX, &nk))
        return MALFORMED;
    int s;
    for (s = 0; s < JOURNAL_STATUS_COUNT; ++s)
        if (!strcmp(st, status_names[s])) break;
    if (s == JOURNAL_STATUS_COUNT || e->dim != j->h.dim || nk != j->h.nx * j->h.nu)
        return MALFORMED;
    /* a cost= in the E record itself: a journal written before T records */
    e->cost = NAN;
    if (strstr(body, " cost=") && (get_num(body, "cost", &e->cost) || !isfinite(e->cost)))
        return MALFORMED;
    e->steps = -1;
    if (strstr(body, " steps=")) {
        uint64_t st;
        int nf;
        if (jn_get_u(body, "steps", &st) || st > INT32_MAX ||
            get_vec(body, "xf", e->x_final, GT_MAX_NX, &nf) || nf != j->h.nx)
            return MALFORMED;
        e->steps = (int)st;
    }
    uint64_t rig = 0;
    if (strstr(body, " rig=") && (jn_get_u(body, "rig", &rig) || rig > UINT32_MAX)) return MALFORMED;
    const char *why = order_error(j, ev, 1);
    if (why) {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: evaluation %" PRIu64 " after %d (counted "
               "twice or lost): it %s", r->path, off, ev, j->n_evals, why);
        return -1;
    }
    e->eval = (uint32_t)ev;
    e->seq = (uint32_t)seq;
    e->status = (journal_status)s;
    e->nx = j->h.nx;
    e->nu = j->h.nu;
    e->rig = (uint32_t)rig;
    note_eval(j, e);
    return 0;
}

static int parse_told(reader *r, const char *body, long off) {
    uint64_t ev;
    double cost;
    if (jn_get_u(body, "eval", &ev) || get_num(body, "cost", &cost)) return MALFORMED;
    int at;
    const char *why = told_error(r->j, ev, cost, &at);
    if (why) {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: told cost of evaluation %" PRIu64 ": it %s",
                  r->path, off, ev, why);
        return -1;
    }
    r->j->evals[at].cost = cost;
    return 0;
}

static int parse_nominal(reader *r, const char *body) {
    journal *j = r->j;
    journal_nominal *n = &j->nominal;
    uint64_t seq;
    char st[32], steps[32];
    int nf, nk;
    if (n->present || jn_get_u(body, "seq", &seq) || seq > UINT32_MAX ||
        jn_get_str(body, "status", st, sizeof st) ||
        jn_get_str(body, "reason", n->reason, sizeof n->reason) || get_num(body, "J", &n->J) ||
        jn_get_str(body, "steps", steps, sizeof steps) ||
        get_vec(body, "xf", n->x_final, GT_MAX_NX, &nf) ||
        get_vec(body, "K", n->K, JOURNAL_KMAX, &nk) || nk != j->h.nx * j->h.nu)
        return MALFORMED;
    int s;
    for (s = 0; s < JOURNAL_STATUS_COUNT; ++s)
        if (!strcmp(st, status_names[s])) break;
    if (s == JOURNAL_STATUS_COUNT) return MALFORMED;
    n->status = (journal_status)s;
    n->steps = atoi(steps);
    if (n->steps >= 0 && nf != j->h.nx) return MALFORMED;
    n->seq = (uint32_t)seq;
    n->present = 1;
    if (n->seq > j->last_seq) j->last_seq = n->seq;
    return 0;
}

static int parse_domain(reader *r, const char *body) {
    journal *j = r->j;
    if (j->n_domain >= JOURNAL_MAX_DOMAIN_EVENTS) return MALFORMED;
    journal_domain *d = &j->domain[j->n_domain];
    uint64_t u;
    int nl, nh;
    if (jn_get_u(body, "eval", &u) || jn_get_str(body, "kind", d->kind, sizeof d->kind) ||
        get_vec(body, "lo", d->lo, GT_MAX_DIM, &nl) ||
        get_vec(body, "hi", d->hi, GT_MAX_DIM, &nh) || nl != j->h.dim || nh != nl)
        return MALFORMED;
    d->eval = (uint32_t)u;
    d->dim = nl;
    j->n_domain++;
    return 0;
}

static int parse_sysid(reader *r, const char *body) {
    journal *j = r->j;
    journal_sysid *y = &j->sysid;
    uint64_t rec, ex, a, b, n, by;
    char fnv[32];
    if (y->present || jn_get_u(body, "recorded", &rec) || jn_get_u(body, "experiments", &ex) ||
        jn_get_u(body, "seq_first", &a) || jn_get_u(body, "seq_last", &b) ||
        jn_get_u(body, "samples", &n) || jn_get_u(body, "bytes", &by) ||
        jn_get_str(body, "fnv", fnv, sizeof fnv) || rec > 1 || a > UINT32_MAX || b > UINT32_MAX)
        return MALFORMED;
    y->present = 1;
    y->recorded = (int)rec;
    y->experiments = (int)ex;
    y->seq_first = (uint32_t)a;
    y->seq_last = (uint32_t)b;
    y->samples = (long)n;
    y->bytes = (long)by;
    y->checksum = strtoull(fnv, NULL, 16);
    if (y->seq_last > j->last_seq) j->last_seq = y->seq_last;
    return 0;
}

static int parse_record(reader *r, const char *body, long off, int first) {
    journal *j = r->j;
    if (strncmp(body, MAGIC, 5) || !body[5] || body[6] != ' ') {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: not a gaintune journal record", r->path, off);
        return -1;
    }
    char t = body[5];
    if (first != (t == 'H')) {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: %s", r->path, off,
               first ? "first record is not a header (not a gaintune journal?)" : "second header");
        return -1;
    }
    int rc = MALFORMED;
    switch (t) {
    case 'H': rc = parse_header(r, body); break;
    case 'I': rc = parse_intent(r, body, off); break;
    case 'E': rc = parse_eval(r, body, off); break;
    case 'T': rc = parse_told(r, body, off); break;
    case 'N': rc = parse_nominal(r, body); break;
    case 'D': rc = parse_domain(r, body); break;
    case 'Q': case 'R': rc = journal_parse_rig_record(r, t, body, off); break;
    case 'S': rc = parse_sysid(r, body); break;
    case 'C': rc = journal_parse_scale(r, body, off); break;
    case 'V': rc = journal_parse_confirm(r, body, off); break;
    case 'X': {
        uint64_t hard = 0;
        if (jn_get_str(body, "reason", j->end_reason, sizeof j->end_reason)) break;
        if (strstr(body, " hard=") && (jn_get_u(body, "hard", &hard) || hard > INT32_MAX)) break;
        j->end_hard = strstr(body, " hard=") ? (int)hard : -1;
        j->ended = 1;
        rc = 0;
        break;
    }
    default: break;
    }
    if (rc == MALFORMED)
        jn_seterr(r->err, r->errcap, "%s: byte %ld: malformed '%c' record", r->path, off, t);
    return rc ? -1 : 0;
}

/* Scan the file. *good_end = offset after the last good record. A torn tail is reported via
 * *torn = 1 (not an error). */
static int scan(journal *j, FILE *f, const char *path, long *good_end, int *torn, char *err,
                size_t errcap, journal_record_fn fn, void *user) {
    static char line[LINE_MAX_BYTES + 2];
    reader r = {j, path, err, errcap, fn, user};
    long off = 0;
    int first = 1;
    *torn = 0;
    *good_end = 0;
    long bad_off = -1;
    char bad_why[96] = "";
    for (;;) {
        if (!fgets(line, sizeof line, f)) break;
        size_t n = strlen(line);
        long this_off = off;
        off += (long)n;
        if (bad_off >= 0) {
            /* something follows a bad record: not a torn write */
            jn_seterr(err, errcap, "%s: byte %ld: %s (and records follow it: not a torn write; "
                   "refusing)", path, bad_off, bad_why);
            return -1;
        }
        int complete = n > 0 && line[n - 1] == '\n';
        if (!complete) {
            if (n >= sizeof line - 1) {
                jn_seterr(err, errcap, "%s: byte %ld: record longer than %d bytes", path, this_off,
                       LINE_MAX_BYTES);
                return -1;
            }
            bad_off = this_off;
            snprintf(bad_why, sizeof bad_why, "incomplete record");
            continue;
        }
        line[--n] = 0;
        char *star = strrchr(line, '*');
        char *end = NULL;
        unsigned long crc = 0;
        if (star && star > line && star[-1] == ' ') crc = strtoul(star + 1, &end, 16);
        if (!star || !end || *end || end != star + 9 ||
            journal_crc32(line, (size_t)(star - 1 - line)) != (uint32_t)crc) {
            bad_off = this_off;
            snprintf(bad_why, sizeof bad_why, "checksum mismatch");
            continue;
        }
        star[-1] = 0;
        if (parse_record(&r, line, this_off, first)) return -1;
        first = 0;
        *good_end = off;
        if (r.fn) {
            const journal_record rec = {line[5], this_off, (long)n + 1, line[6] ? line + 7 : ""};
            r.fn(r.user, j, &rec);
        }
    }
    if (ferror(f)) { jn_seterr(err, errcap, "%s: read: %s", path, strerror(errno)); return -1; }
    if (bad_off >= 0) *torn = 1;
    if (first && *good_end == 0 && bad_off >= 0 && bad_off == 0) {
        /* only a torn header: treated as an empty journal by journal_open */
    }
    return 0;
}

static void reset(journal *j, const char *path) {
    memset(j, 0, sizeof *j);
    j->fd = -1;
    j->end_hard = -1;
    snprintf(j->path, sizeof j->path, "%s", path);
}

int journal_read(journal *j, const char *path, char *err, size_t errcap) {
    return journal_read_each(j, path, NULL, NULL, err, errcap);
}

int journal_read_each(journal *j, const char *path, journal_record_fn fn, void *user, char *err,
                      size_t errcap) {
    reset(j, path);
    FILE *f = fopen(path, "r");
    if (!f) { jn_seterr(err, errcap, "%s: cannot open: %s", path, strerror(errno)); return -1; }
    long good_end;
    int torn;
    int rc = scan(j, f, path, &good_end, &torn, err, errcap, fn, user);
    fclose(f);
    if (rc) return -1;
    if (good_end == 0) { jn_seterr(err, errcap, "%s: empty journal (no header)", path); return -1; }
    return 0;
}

int journal_open(journal *j, const char *path, const journal_header *h, char *err,
                 size_t errcap) {
    reset(j, path);
    if (strlen(path) >= sizeof j->path) { jn_seterr(err, errcap, "%s: path too long", path); return -1; }
    int fd = open(path, O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) { jn_seterr(err, errcap, "%s: cannot open: %s", path, strerror(errno)); return -1; }
    FILE *f = fdopen(dup(fd), "r");
    if (!f) { close(fd); jn_seterr(err, errcap, "%s: %s", path, strerror(errno)); return -1; }
    long good_end;
    int torn;
    int rc = scan(j, f, path, &good_end, &torn, err, errcap, NULL, NULL);
    fclose(f);
    if (rc) { close(fd); return -1; }
    if (good_end > 0) {
        if (j->h.fingerprint != h->fingerprint || j->h.nx != h->nx || j->h.nu != h->nu ||
            j->h.dim != h->dim || strcmp(j->h.method, h->method)) {
            jn_seterr(err, errcap, "%s: written by a different config (fingerprint %016" PRIx64
                   " nx=%d nu=%d dim=%d method=%s; this config: %016" PRIx64 " nx=%d nu=%d "
                   "dim=%d method=%s); refusing to resume: move it away or set [journal] path",
                   path, j->h.fingerprint, j->h.nx, j->h.nu, j->h.dim, j->h.method,
                   h->fingerprint, h->nx, h->nu, h->dim, h->method);
            close(fd);
            return -1;
        }
    }
    struct stat st;
    if (fstat(fd, &st)) { close(fd); jn_seterr(err, errcap, "%s: %s", path, strerror(errno)); return -1; }
    if (st.st_size > good_end) {
        /* the torn write of a killed process: drop it so the next record starts a fresh line */
        j->dropped_bytes = (long)st.st_size - good_end;
        if (ftruncate(fd, good_end) || fsync(fd)) {
            jn_seterr(err, errcap, "%s: cannot drop torn record: %s", path, strerror(errno));
            close(fd);
            return -1;
        }
    }
    j->fd = fd;
    if (good_end == 0) {
        static lbuf b;
        j->h = *h;
        header_line(&b, h);
        if (jn_emit(j, &b, err, errcap)) { close(fd); j->fd = -1; return -1; }
        /* make the new directory entry durable too */
        char dir[256];
        snprintf(dir, sizeof dir, "%s", path);
        char *slash = strrchr(dir, '/');
        if (slash) *slash = 0; else snprintf(dir, sizeof dir, ".");
        int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (dfd >= 0) { (void)fsync(dfd); close(dfd); }
    }
    return 0;
}

void journal_close(journal *j) {
    if (j->fd >= 0) close(j->fd);
    j->fd = -1;
}

int journal_best(const journal *j) {
    int best = -1;
    for (int i = 0; i < j->n_evals; ++i)
        if (j->evals[i].status == JOURNAL_OK && (best < 0 || j->evals[i].J < j->evals[best].J))
            best = i;
    return best;
}
