/* gaintune host tools — a small CSV reader for numeric files (A.csv, logs, weights).
 *
 * Format: one record per line, fields separated by ',', each field a finite decimal number
 * (strtod syntax; surrounding spaces/tabs allowed; NaN and infinities refused). A line that is
 * empty (or only spaces) is a *blank line*: callers may give it a meaning (the sysid log uses it
 * as an episode break). A line whose first non-space character is '#' is a comment. CRLF is
 * accepted. Every error message starts "FILE:LINE:COL: " (1-based; COL is the character column
 * where the bad field starts or where a missing field was expected) and fits one line.
 * Memory: the streaming reader holds one line (getline's buffer); the matrix reader takes a
 * caller array.
 */
#ifndef GT_HOST_CSV_H
#define GT_HOST_CSV_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GT_CSV_ERR_CAP 256

typedef struct gt_csv_reader {
    FILE *f;
    const char *path;
    long line;        /* number of the line last read */
    char *buf;        /* getline buffer */
    size_t cap;
    long rows;        /* data rows returned so far */
} gt_csv_reader;

/* Open path; 0 on success, -1 with err "FILE: cannot open: reason". */
int gt_csv_open(gt_csv_reader *r, const char *path, char *err, size_t errcap);
/* Next data row into vals (at most cap fields). Returns 1 (row read; *n fields,
 * *blanks_before = blank lines since the previous data row or the file start), 0 at end of
 * file, -1 on error (err names file, line, column: non-numeric or empty field, more than cap
 * fields). blanks_before may be NULL. */
int gt_csv_next(gt_csv_reader *r, double *vals, int cap, int *n, int *blanks_before, char *err,
                size_t errcap);
void gt_csv_close(gt_csv_reader *r);
/* 1-based column where field number `field` (1-based) of the reader's last line starts, or the
 * line's end if it has fewer fields: for "expected N columns, found M" errors. */
long gt_csv_field_column(const gt_csv_reader *r, int field);

/* Read a whole matrix (no blank lines inside, every row the same number of columns) into out
 * (row-major, at most max_rows × max_cols). 0 on success with *rows, *cols; -1 with err for an
 * empty file, a wrong column count, a blank line between rows, too many rows or columns, or a
 * bad field. */
int gt_csv_read_matrix(const char *path, double *out, int max_rows, int max_cols, int *rows,
                       int *cols, char *err, size_t errcap);

#ifdef __cplusplus
}
#endif
#endif
