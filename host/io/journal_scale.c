/* The journal's C record (journal.h): the posterior scale c the tuner's K domain used.
 *   GTJ1 C c=<%.17g> source=calibrated|fixed|not-calibratable coverage=<%.17g or nan> *CRC
 * Once per journal; a resume compares it with the c it recomputes (daemon_resume.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "journal_internal.h"

const char *journal_scale_source_name(journal_scale_source s) {
    switch (s) {
    case JOURNAL_SCALE_NOT_CALIBRATABLE: return "not-calibratable";
    case JOURNAL_SCALE_CALIBRATED: return "calibrated";
    case JOURNAL_SCALE_FIXED: return "fixed";
    case JOURNAL_SCALE_SOURCE_COUNT: break;
    }
    return "unknown";
}

static int parse_double(const char *body, const char *key, double *out) {
    char tmp[64];
    if (jn_get_str(body, key, tmp, sizeof tmp)) return -1;
    char *end;
    *out = strtod(tmp, &end);
    return *end ? -1 : 0;
}

int journal_append_scale(journal *j, const journal_scale *sc, char *err, size_t errcap) {
    static lbuf b;
    if (j->scale.present) { jn_seterr(err, errcap, "%s: the posterior scale is journaled already", j->path); return -1; }
    if (!(isfinite(sc->c) && sc->c > 0) || sc->source < 0 || sc->source >= JOURNAL_SCALE_SOURCE_COUNT) {
        jn_seterr(err, errcap, "%s: bad posterior scale record (c=%g)", j->path, sc->c);
        return -1;
    }
    b.n = 0; b.overflow = 0;
    jn_put(&b, MAGIC "C c=%.17g source=%s coverage=%.17g", sc->c,
           journal_scale_source_name(sc->source), sc->coverage);
    if (jn_emit(j, &b, err, errcap)) return -1;
    j->scale = *sc;
    j->scale.present = 1;
    return 0;
}

int journal_parse_scale(reader *r, const char *body, long off) {
    journal *j = r->j;
    journal_scale *y = &j->scale;
    char src[24];
    double c, cov;
    if (parse_double(body, "c", &c) || parse_double(body, "coverage", &cov) ||
        jn_get_str(body, "source", src, sizeof src) || !(isfinite(c) && c > 0))
        return MALFORMED;
    int k = 0;
    while (k < JOURNAL_SCALE_SOURCE_COUNT && strcmp(src, journal_scale_source_name(k))) ++k;
    if (k == JOURNAL_SCALE_SOURCE_COUNT) return MALFORMED;
    if (y->present) {
        jn_seterr(r->err, r->errcap, "%s: byte %ld: a second posterior scale record", r->path, off);
        return -1;
    }
    y->present = 1;
    y->source = (journal_scale_source)k;
    y->c = c;
    y->coverage = cov;
    return 0;
}
