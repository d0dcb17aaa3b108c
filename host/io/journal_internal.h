/* journal.c's record writer and field reader, shared with journal_rig.c (the Q and R records of
 * several rigs). Not part of the journal's interface. */
#ifndef GT_HOST_JOURNAL_INTERNAL_H
#define GT_HOST_JOURNAL_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "journal.h"

#define MAGIC "GTJ1 "
#define LINE_MAX_BYTES 16384 /* an E record of 64 + 192 + 48 doubles fits in ~8 KB */
#define MALFORMED 1          /* a record parser's "the fields do not parse" */

typedef struct lbuf { char s[LINE_MAX_BYTES]; size_t n; int overflow; } lbuf;

typedef struct reader {
    journal *j;
    const char *path;
    char *err;
    size_t errcap;
    journal_record_fn fn; /* journal_read_each's callback, or NULL */
    void *user;
} reader;

void jn_seterr(char *err, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
void jn_put(lbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Appends " *CRC\n", writes and fsyncs b. 0 or -1 with err. */
int jn_emit(journal *j, lbuf *b, char *err, size_t errcap);
int jn_get_str(const char *line, const char *key, char *out, size_t cap);
int jn_get_u(const char *line, const char *key, uint64_t *out);
int jn_reason_ok(const char *r);

/* journal_rig.c: a Q or R record body (type t) read back: 0, MALFORMED, or -1 with r->err. */
int journal_parse_rig_record(reader *r, char t, const char *body, long off);

/* journal_scale.c: a C record body read back: 0, MALFORMED, or -1 with r->err. */
int journal_parse_scale(reader *r, const char *body, long off);

/* journal_confirm.c: a V record body read back: 0, MALFORMED, or -1 with r->err. */
int journal_parse_confirm(reader *r, const char *body, long off);
/* The status named s, or -1. */
int jn_status_of(const char *s);

#endif
