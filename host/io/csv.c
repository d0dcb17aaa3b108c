#include "csv.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int gt_csv_open(gt_csv_reader *r, const char *path, char *err, size_t errcap) {
    memset(r, 0, sizeof *r);
    r->path = path;
    r->f = fopen(path, "r");
    if (!r->f) {
        snprintf(err, errcap, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

void gt_csv_close(gt_csv_reader *r) {
    if (r->f) fclose(r->f);
    free(r->buf);
    r->f = NULL;
    r->buf = NULL;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/* Show at most 24 characters of a bad field, up to the next comma. */
static void field_text(const char *p, char *out, size_t cap) {
    size_t k = 0;
    while (p[k] && p[k] != ',' && p[k] != '\n' && p[k] != '\r' && k + 1 < cap && k < 24) {
        out[k] = p[k];
        ++k;
    }
    out[k] = '\0';
}

int gt_csv_next(gt_csv_reader *r, double *vals, int cap, int *n, int *blanks_before, char *err,
                size_t errcap) {
    int blanks = 0;
    for (;;) {
        errno = 0;
        ssize_t len = getline(&r->buf, &r->cap, r->f);
        if (len < 0) {
            if (ferror(r->f)) {
                snprintf(err, errcap, "%s:%ld: read error: %s", r->path, r->line + 1, strerror(errno));
                return -1;
            }
            return 0;
        }
        r->line++;
        const char *s = r->buf;
        if ((size_t)len != strlen(s)) {
            snprintf(err, errcap, "%s:%ld:%zu: NUL byte in a text file", r->path, r->line,
                     strlen(s) + 1);
            return -1;
        }
        const char *p = s;
        while (*p == ' ' || *p == '\t') ++p;
        if (*p == '\0' || *p == '\n' || *p == '\r') {
            ++blanks;
            continue;
        }
        if (*p == '#') continue;
        int k = 0;
        p = s;
        for (;;) {
            while (*p == ' ' || *p == '\t') ++p;
            long col = (long)(p - s) + 1;
            if (*p == ',' || *p == '\0' || *p == '\n' || *p == '\r') {
                snprintf(err, errcap, "%s:%ld:%ld: empty field %d", r->path, r->line, col, k + 1);
                return -1;
            }
            if (k == cap) {
                snprintf(err, errcap, "%s:%ld:%ld: too many columns (more than %d)", r->path, r->line,
                         col, cap);
                return -1;
            }
            char *end;
            double v = strtod(p, &end);
            const char *q = end;
            while (*q == ' ' || *q == '\t') ++q;
            if (end == p || (*q != ',' && !(*q == '\0' || is_space(*q)))) {
                char t[32];
                field_text(p, t, sizeof t);
                snprintf(err, errcap, "%s:%ld:%ld: field %d is not a number: '%s'", r->path, r->line,
                         col, k + 1, t);
                return -1;
            }
            if (!isfinite(v)) {
                char t[32];
                field_text(p, t, sizeof t);
                snprintf(err, errcap, "%s:%ld:%ld: field %d is not a finite number: '%s'", r->path,
                         r->line, col, k + 1, t);
                return -1;
            }
            vals[k++] = v;
            p = q;
            if (*p == ',') {
                ++p;
                continue;
            }
            while (is_space(*p)) ++p;
            if (*p != '\0') {
                snprintf(err, errcap, "%s:%ld:%ld: unexpected character", r->path, r->line,
                         (long)(p - s) + 1);
                return -1;
            }
            break;
        }
        *n = k;
        if (blanks_before) *blanks_before = blanks;
        r->rows++;
        return 1;
    }
}

long gt_csv_field_column(const gt_csv_reader *r, int field) {
    const char *s = r->buf, *p = s;
    if (!s) return 1;
    int f = 1;
    while (*p && *p != '\n' && *p != '\r' && f < field) {
        if (*p == ',') ++f;
        ++p;
    }
    if (f < field) return (long)(p - s) + 1;
    while (*p == ' ' || *p == '\t') ++p;
    return (long)(p - s) + 1;
}

int gt_csv_read_matrix(const char *path, double *out, int max_rows, int max_cols, int *rows,
                       int *cols, char *err, size_t errcap) {
    gt_csv_reader r;
    if (gt_csv_open(&r, path, err, errcap) != 0) return -1;
    int nr = 0, nc = -1, rc = 0;
    double row[65];
    const int cap = 64; /* read wider rows than allowed, to name the offending column */
    for (;;) {
        int n = 0, blanks = 0;
        int got = gt_csv_next(&r, row, cap, &n, &blanks, err, errcap);
        if (got < 0) { rc = -1; break; }
        if (got == 0) break;
        if (nr > 0 && blanks > 0) {
            snprintf(err, errcap, "%s:%ld:1: blank line inside a matrix", path, r.line - 1);
            rc = -1;
            break;
        }
        if (nc < 0) nc = n;
        if (n != nc) {
            /* column of field nc+1 (too many) or the line's end (too few) */
            snprintf(err, errcap, "%s:%ld:%ld: expected %d columns, found %d", path, r.line,
                     gt_csv_field_column(&r, nc + 1), nc, n);
            rc = -1;
            break;
        }
        if (n > max_cols) {
            snprintf(err, errcap, "%s:%ld:1: %d columns, at most %d allowed", path, r.line, n, max_cols);
            rc = -1;
            break;
        }
        if (nr == max_rows) {
            snprintf(err, errcap, "%s:%ld:1: more than %d rows", path, r.line, max_rows);
            rc = -1;
            break;
        }
        memcpy(out + (size_t)nr * nc, row, sizeof(double) * n);
        ++nr;
    }
    if (rc == 0 && nr == 0) {
        snprintf(err, errcap, "%s:%ld:1: empty file (no numeric rows)", path, r.line > 0 ? r.line : 1);
        rc = -1;
    }
    gt_csv_close(&r);
    if (rc == 0) {
        *rows = nr;
        *cols = nc;
    }
    return rc;
}
