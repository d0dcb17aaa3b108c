/* journal: fsync'd checksummed records, torn-tail recovery, refusal of foreign journals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/journal.h"

static journal J; /* large: static storage */
static char path[256];
static const journal_header H = {0x1234abcd5678ef01ULL, 4, 1, 4, "k-pca-dda"};

static int setup(void **s) {
    (void)s;
    snprintf(path, sizeof path, "/tmp/gt_journal_test_%d.j", (int)getpid());
    unlink(path);
    return 0;
}
static int teardown(void **s) {
    (void)s;
    journal_close(&J);
    unlink(path);
    return 0;
}

static journal_eval make_eval(uint32_t n, journal_status st) {
    journal_eval e;
    memset(&e, 0, sizeof e);
    e.eval = n;
    e.seq = 100 + n;
    e.status = st;
    e.dim = 4; e.ntheta = 4; e.nx = 4; e.nu = 1;
    for (int i = 0; i < 4; ++i) {
        e.z[i] = 0.1 * n + i / 3.0;
        e.theta[i] = -1.0 / (n + i + 1);
        e.K[i] = 1e-3 * n - i * 3.14159265358979;
    }
    e.J = st == JOURNAL_OK ? 1.0 / 7.0 * n : NAN;
    e.cost = st == JOURNAL_OK ? e.J : 42.0;
    e.p_unstable = 0.125;
    e.steps = st == JOURNAL_OK ? 250 : st == JOURNAL_ABORTED ? 17 : -1;
    for (int i = 0; i < 4; ++i) e.x_final[i] = 0.5 * n - i / 7.0;
    snprintf(e.reason, sizeof e.reason, "%s", st == JOURNAL_OK ? "none" : "state-limit");
    return e;
}

static long fsize(const char *p) { struct stat st; return stat(p, &st) ? -1 : (long)st.st_size; }

static char *slurp(const char *p, long *n) {
    FILE *f = fopen(p, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    *n = ftell(f);
    rewind(f);
    char *b = malloc((size_t)*n + 1);
    assert_int_equal(fread(b, 1, (size_t)*n, f), (size_t)*n);
    b[*n] = 0;
    fclose(f);
    return b;
}

static void test_crc32_matches_the_ieee_check_value(void **s) {
    (void)s;
    assert_int_equal(journal_crc32("123456789", 9), 0xCBF43926u);
}

static void test_records_round_trip_exactly(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_domain d = {0, "init", 4, {-1, -2, -3, -4}, {1, 2, 3, 4.5}};
    assert_int_equal(journal_append_domain(&J, &d, err, sizeof err), 0);
    double z[4] = {0.1, 0.2, 0.3, 1.0 / 3.0};
    for (uint32_t n = 1; n <= 3; ++n) {
        assert_int_equal(journal_append_intent(&J, 100 + n, z, 4, err, sizeof err), 0);
        journal_eval e = make_eval(n, n == 2 ? JOURNAL_ABORTED : JOURNAL_OK);
        assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
        assert_true(isnan(J.evals[n - 1].cost)); /* not told yet */
        assert_int_equal(journal_append_told(&J, n, e.cost, err, sizeof err), 0);
    }
    assert_int_equal(journal_append_end(&J, "done", -1, err, sizeof err), 0);
    journal_close(&J);
    static journal R;
    if (journal_read(&R, path, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(R.n_evals, 3);
    assert_int_equal(R.h.fingerprint == H.fingerprint, 1);
    for (uint32_t n = 1; n <= 3; ++n) {
        journal_eval e = make_eval(n, n == 2 ? JOURNAL_ABORTED : JOURNAL_OK);
        const journal_eval *r = &R.evals[n - 1];
        assert_int_equal(r->eval, n);
        assert_int_equal(r->seq, e.seq);
        assert_int_equal(r->status, e.status);
        assert_memory_equal(r->z, e.z, sizeof(double) * 4);
        assert_memory_equal(r->theta, e.theta, sizeof(double) * 4);
        assert_memory_equal(r->K, e.K, sizeof(double) * 4);
        assert_true(r->cost == e.cost);
        assert_true(isnan(e.J) ? isnan(r->J) : r->J == e.J);
        assert_int_equal(r->steps, e.steps);
        assert_memory_equal(r->x_final, e.x_final, sizeof(double) * 4);
        assert_string_equal(r->reason, e.reason);
    }
    assert_int_equal(R.n_domain, 1);
    assert_true(R.domain[0].hi[3] == 4.5);
    assert_int_equal(R.ended, 1);
    assert_int_equal(R.pending, 0);
    assert_int_equal(R.last_seq, 103);
    assert_int_equal(journal_best(&R), 0);
}

/* An outcome is journaled before the tuner is told: E without T reads back with cost NAN and
 * takes its T later (also after a reopen); a T twice, for a missing E or not finite is refused,
 * and an E of a journal from before T records (cost= in it) still reads. */
static void test_outcome_then_told_cost_in_two_records(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_eval e = make_eval(1, JOURNAL_ABORTED);
    assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
    assert_int_equal(journal_append_told(&J, 2, 1.0, err, sizeof err), -1);
    assert_non_null(strstr(err, "has no E record"));
    assert_int_equal(journal_append_told(&J, 1, NAN, err, sizeof err), -1);
    journal_close(&J);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    assert_int_equal(J.n_evals, 1);
    assert_true(isnan(J.evals[0].cost));
    assert_int_equal(J.evals[0].steps, 17);
    assert_int_equal(journal_best(&J), -1); /* an abort is never the best */
    assert_int_equal(journal_append_told(&J, 1, 42.0, err, sizeof err), 0);
    assert_int_equal(journal_append_told(&J, 1, 42.0, err, sizeof err), -1);
    assert_non_null(strstr(err, "was told already"));
    journal_close(&J);
    static journal R;
    if (journal_read(&R, path, err, sizeof err)) fail_msg("%s", err);
    assert_true(R.evals[0].cost == 42.0);
    /* the E record of an older journal: cost in it, no steps */
    unlink(path);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    const char *lines[] = {
        "GTJ1 H v=1 fp=1234abcd5678ef01 nx=4 nu=1 dim=4 method=k-pca-dda",
        "GTJ1 E eval=1 seq=3 status=ok reason=none J=2.5 cost=2.5 p_unstable=0 z=0,0,0,0 "
        "theta=1,2,3,4 K=1,2,3,4",
    };
    for (int i = 0; i < 2; ++i) fprintf(f, "%s *%08X\n", lines[i], journal_crc32(lines[i], strlen(lines[i])));
    fclose(f);
    if (journal_read(&R, path, err, sizeof err)) fail_msg("%s", err);
    assert_true(R.evals[0].cost == 2.5 && R.evals[0].steps == -1);
    assert_int_equal(journal_best(&R), 0);
}

/* journal_read_each: every record once, in file order, after it is applied (its kind, offset,
 * length and fields as written); a torn tail is not passed; a bad record stops it with the offset. */
typedef struct seen {
    char kinds[32];
    long offset[32], length[32];
    int n, evals_at_e[32];
    char fields[32][160];
} seen;

static void on_record(void *user, const journal *j, const journal_record *rec) {
    seen *v = user;
    if (v->n >= 32) return;
    v->kinds[v->n] = rec->kind;
    v->offset[v->n] = rec->offset;
    v->length[v->n] = rec->length;
    v->evals_at_e[v->n] = j->n_evals;
    snprintf(v->fields[v->n], sizeof v->fields[0], "%s", rec->fields);
    v->n++;
}

static void test_read_each_passes_every_record_in_file_order(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_domain d = {0, "init", 4, {-1, -2, -3, -4}, {1, 2, 3, 4}};
    assert_int_equal(journal_append_domain(&J, &d, err, sizeof err), 0);
    double z[4] = {0.5, 0.25, 0, -1};
    for (uint32_t n = 1; n <= 2; ++n) {
        assert_int_equal(journal_append_intent(&J, 100 + n, z, 4, err, sizeof err), 0);
        journal_eval e = make_eval(n, JOURNAL_OK);
        assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
    }
    assert_int_equal(journal_append_end(&J, "done", -1, err, sizeof err), 0);
    journal_close(&J);
    long n;
    char *text = slurp(path, &n);
    FILE *f = fopen(path, "ab");
    fputs("GTJ1 E eval=3 se", f); /* a torn tail */
    fclose(f);
    static journal R;
    static seen v;
    memset(&v, 0, sizeof v);
    if (journal_read_each(&R, path, on_record, &v, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(v.n, 7);
    assert_memory_equal(v.kinds, "HDIEIEX", 7);
    assert_int_equal(v.evals_at_e[3], 1); /* called after the record is applied */
    assert_int_equal(v.evals_at_e[5], 2);
    long off = 0;
    for (int i = 0; i < v.n; ++i) { /* contiguous records covering the good part of the file */
        assert_int_equal(v.offset[i], off);
        assert_int_equal(strncmp(text + off, "GTJ1 ", 5), 0);
        assert_int_equal(text[off + 5], v.kinds[i]);
        assert_int_equal(strncmp(text + off + 7, v.fields[i], strlen(v.fields[i])), 0);
        assert_null(strchr(v.fields[i], '*')); /* checksum removed */
        off += v.length[i];
    }
    assert_int_equal(off, n);
    assert_string_equal(v.fields[6], "evaluations=2 reason=done");
    assert_int_equal(strncmp(v.fields[3], "eval=1 seq=101 status=ok ", 25), 0);
    free(text);

    /* a corrupted record with good ones after it: an error naming the file and its offset */
    text = slurp(path, &n);
    text[v.offset[3] + 9] ^= 1;
    f = fopen(path, "wb");
    fwrite(text, 1, (size_t)n, f);
    fclose(f);
    free(text);
    memset(&v, 0, sizeof v);
    assert_int_equal(journal_read_each(&R, path, on_record, &v, err, sizeof err), -1);
    char want[64];
    snprintf(want, sizeof want, ": byte %ld: checksum mismatch", v.offset[2] + v.length[2]);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, want));
    assert_int_equal(v.n, 3); /* the records before it were passed */
}

static void test_intent_without_evaluation_is_pending_after_reopen(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    double z[4] = {1, 2, 3, 4};
    journal_eval e = make_eval(1, JOURNAL_OK);
    assert_int_equal(journal_append_intent(&J, 7, z, 4, err, sizeof err), 0);
    e.seq = 7;
    assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
    assert_int_equal(journal_append_intent(&J, 8, z, 4, err, sizeof err), 0);
    journal_close(&J);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    assert_int_equal(J.n_evals, 1);
    assert_int_equal(J.pending, 1);
    assert_int_equal(J.pending_seq, 8);
    assert_int_equal(J.last_seq, 8);
    assert_memory_equal(J.pending_z, z, sizeof z);
}

/* Several rigs: asked in order, told in completion order, each once; the order survives a reopen. */
static void test_several_rigs_tell_out_of_order_and_reopen_keeps_the_order(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_eval e1 = make_eval(1, JOURNAL_OK), e2 = make_eval(2, JOURNAL_OK), e3 = make_eval(3, JOURNAL_OK);
    assert_int_equal(journal_append_intent_rig(&J, 1, 5, 101, e1.z, 4, err, sizeof err), 0);
    e1.rig = 5;
    assert_int_equal(journal_append_eval(&J, &e1, err, sizeof err), 0);
    assert_int_equal(journal_append_intent_rig(&J, 2, 5, 102, e2.z, 4, err, sizeof err), 0);
    assert_int_equal(journal_append_intent_rig(&J, 3, 6, 103, e3.z, 4, err, sizeof err), 0);
    e3.rig = 6;
    assert_int_equal(journal_append_eval(&J, &e3, err, sizeof err), 0); /* 3 completes before 2 */
    assert_int_equal(journal_append_eval(&J, &e3, err, sizeof err), -1);
    assert_non_null(strstr(err, "counted twice"));
    journal_eval e5 = make_eval(5, JOURNAL_OK);
    assert_int_equal(journal_append_eval(&J, &e5, err, sizeof err), -1); /* 4 was never asked */
    assert_non_null(strstr(err, "skips an evaluation"));
    double z4[4] = {4, 4, 4, 4};
    assert_int_equal(journal_append_intent_rig(&J, 4, 6, 104, z4, 4, err, sizeof err), 0);
    journal_close(&J);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    assert_int_equal(J.n_evals, 2);
    assert_int_equal(J.n_asked, 4);
    assert_true(J.evals[0].eval == 1 && J.evals[1].eval == 3);
    assert_true(J.evals[0].rig == 5 && J.evals[1].rig == 6);
    assert_true(J.asked_after[1] == 0 && J.asked_after[2] == 1 && J.asked_after[3] == 1 && J.asked_after[4] == 2);
    assert_int_equal(J.n_open, 2); /* 2 on rig 5, 4 on rig 6 */
    int saw2 = 0, saw4 = 0;
    for (int i = 0; i < J.n_open; ++i) {
        saw2 |= J.open[i].eval == 2 && J.open[i].rig == 5 && J.open[i].seq == 102;
        saw4 |= J.open[i].eval == 4 && J.open[i].rig == 6 && !memcmp(J.open[i].z, z4, sizeof z4);
    }
    assert_true(saw2 && saw4);
    /* evaluation 2 re-queued to rig 6 with a new sequence, then told */
    assert_int_equal(journal_append_intent_rig(&J, 2, 6, 105, e2.z, 4, err, sizeof err), 0);
    e2.rig = 6;
    e2.seq = 105;
    assert_int_equal(journal_append_eval(&J, &e2, err, sizeof err), 0);
    assert_int_equal(J.n_open, 1);
    assert_int_equal(J.last_seq, 105);
}

/* Q and R records: a re-queue is checked against the open evaluation and its rig, read back in
 * place, and a wrong one (twice, another rig, not in flight) is refused live and on reopen. */
static void test_requeue_and_rig_records_are_checked_and_read_back(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_eval e1 = make_eval(1, JOURNAL_OK), e2 = make_eval(2, JOURNAL_OK);
    assert_int_equal(journal_append_intent_rig(&J, 1, 5, 101, e1.z, 4, err, sizeof err), 0);
    e1.rig = 5;
    assert_int_equal(journal_append_eval(&J, &e1, err, sizeof err), 0);
    assert_int_equal(journal_append_intent_rig(&J, 2, 5, 102, e2.z, 4, err, sizeof err), 0);
    assert_int_equal(journal_append_requeue(&J, 2, 6, "silent", err, sizeof err), -1);
    assert_non_null(strstr(err, "another rig"));
    assert_int_equal(journal_append_requeue(&J, 3, 5, "silent", err, sizeof err), -1);
    assert_non_null(strstr(err, "not in flight"));
    assert_int_equal(journal_append_rig(&J, 5, 1, "silent", err, sizeof err), 0);
    assert_int_equal(journal_append_requeue(&J, 2, 5, "silent", err, sizeof err), 0);
    assert_int_equal(journal_append_requeue(&J, 2, 5, "silent", err, sizeof err), -1);
    assert_non_null(strstr(err, "twice"));
    assert_int_equal(journal_append_rig(&J, 5, 1, "silent", err, sizeof err), -1);
    assert_int_equal(journal_append_rig(&J, 6, 0, "heard", err, sizeof err), -1);
    assert_int_equal(journal_append_requeue(&J, 2, 5, "has blank", err, sizeof err), -1);
    journal_close(&J);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    assert_int_equal(J.n_rig_events, 2);
    assert_int_equal(J.rig_events_total, 2);
    assert_true(J.rig_events[0].kind == JOURNAL_RIG_OUT && J.rig_events[0].rig == 5);
    const journal_rig_event *q = &J.rig_events[1];
    assert_true(q->kind == JOURNAL_REQUEUE && q->eval == 2 && q->rig == 5 && q->seq == 102);
    assert_int_equal(q->after_evals, 1);
    assert_string_equal(q->reason, "silent");
    assert_true(journal_rig_is_out(&J, 5) && !journal_rig_is_out(&J, 6));
    assert_int_equal(J.n_open, 1);
    assert_int_equal(J.open[0].queued, 1);
    /* the re-queued evaluation is sent to rig 6 and told; rig 5 comes back */
    assert_int_equal(journal_append_intent_rig(&J, 2, 6, 103, e2.z, 4, err, sizeof err), 0);
    assert_int_equal(J.open[0].queued, 0);
    e2.rig = 6;
    e2.seq = 103;
    assert_int_equal(journal_append_eval(&J, &e2, err, sizeof err), 0);
    assert_int_equal(journal_append_rig(&J, 5, 0, "heard", err, sizeof err), 0);
    journal_close(&J);
    assert_int_equal(journal_read(&J, path, err, sizeof err), 0);
    assert_int_equal(J.n_evals, 2);
    assert_int_equal(J.n_rig_events, 3);
    assert_false(journal_rig_is_out(&J, 5));
    /* a Q naming an evaluation that is not in flight, as a file would hold it, is refused */
    FILE *f = fopen(path, "a");
    const char *body = "GTJ1 Q eval=2 seq=103 from_rig=6 reason=silent";
    fprintf(f, "%s *%08X\n", body, (unsigned)journal_crc32(body, strlen(body)));
    fclose(f);
    assert_int_equal(journal_read(&J, path, err, sizeof err), -1);
    assert_non_null(strstr(err, "not in flight"));
}

static void test_scale_record_round_trips_once_and_a_second_is_refused(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    assert_false(J.scale.present);
    journal_scale bad = {0, JOURNAL_SCALE_CALIBRATED, 0.0, NAN};
    assert_int_equal(journal_append_scale(&J, &bad, err, sizeof err), -1);
    journal_scale sc = {0, JOURNAL_SCALE_CALIBRATED, 11.404512345678901, 0.79213};
    assert_int_equal(journal_append_scale(&J, &sc, err, sizeof err), 0);
    assert_int_equal(journal_append_scale(&J, &sc, err, sizeof err), -1);
    assert_non_null(strstr(err, "journaled already"));
    journal_close(&J);
    assert_int_equal(journal_read(&J, path, err, sizeof err), 0);
    assert_true(J.scale.present && J.scale.source == JOURNAL_SCALE_CALIBRATED);
    assert_true(J.scale.c == sc.c && J.scale.coverage == sc.coverage); /* %.17g: exact */
    /* not calibrated: coverage nan; a second C record, as a file would hold it, is refused */
    unlink(path);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_scale nc = {0, JOURNAL_SCALE_NOT_CALIBRATABLE, 1.0, NAN};
    assert_int_equal(journal_append_scale(&J, &nc, err, sizeof err), 0);
    journal_close(&J);
    assert_int_equal(journal_read(&J, path, err, sizeof err), 0);
    assert_true(J.scale.c == 1.0 && isnan(J.scale.coverage));
    assert_string_equal(journal_scale_source_name(J.scale.source), "not-calibratable");
    FILE *f = fopen(path, "a");
    const char *body = "GTJ1 C c=2 source=fixed coverage=nan";
    fprintf(f, "%s *%08X\n", body, (unsigned)journal_crc32(body, strlen(body)));
    fclose(f);
    assert_int_equal(journal_read(&J, path, err, sizeof err), -1);
    assert_non_null(strstr(err, "a second posterior scale record"));
}

static void test_torn_last_record_is_dropped_at_every_cut_point(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    for (uint32_t n = 1; n <= 2; ++n) {
        journal_eval e = make_eval(n, JOURNAL_OK);
        assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
    }
    long before = fsize(path);
    journal_eval e3 = make_eval(3, JOURNAL_OK);
    assert_int_equal(journal_append_eval(&J, &e3, err, sizeof err), 0);
    journal_close(&J);
    long full = fsize(path), n;
    char *whole = slurp(path, &n);
    /* every cut inside the third record: it is never half-counted */
    for (long cut = before + 1; cut < full; cut += 7) {
        FILE *f = fopen(path, "wb");
        fwrite(whole, 1, (size_t)cut, f);
        fclose(f);
        if (journal_open(&J, path, &H, err, sizeof err)) fail_msg("cut %ld: %s", cut, err);
        assert_int_equal(J.n_evals, 2);
        assert_int_equal(J.dropped_bytes, cut - before);
        assert_int_equal(fsize(path), before);
        /* the session goes on and the file is whole again */
        assert_int_equal(journal_append_eval(&J, &e3, err, sizeof err), 0);
        journal_close(&J);
        static journal R;
        assert_int_equal(journal_read(&R, path, err, sizeof err), 0);
        assert_int_equal(R.n_evals, 3);
    }
    /* a flipped byte in the last record (complete line) is a torn write too */
    FILE *f = fopen(path, "wb");
    whole[full - 20] ^= 0x01;
    fwrite(whole, 1, (size_t)full, f);
    fclose(f);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    assert_int_equal(J.n_evals, 2);
    free(whole);
}

static void test_corrupt_record_followed_by_good_ones_is_refused_with_offset(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    long off2 = 0;
    for (uint32_t n = 1; n <= 3; ++n) {
        if (n == 2) off2 = fsize(path);
        journal_eval e = make_eval(n, JOURNAL_OK);
        assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
    }
    journal_close(&J);
    long n;
    char *b = slurp(path, &n);
    b[off2 + 30] = (b[off2 + 30] == '1') ? '2' : '1';
    FILE *f = fopen(path, "wb");
    fwrite(b, 1, (size_t)n, f);
    fclose(f);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), -1);
    char want[64];
    snprintf(want, sizeof want, "byte %ld: checksum mismatch", off2);
    if (!strstr(err, want)) fail_msg("'%s' lacks '%s'", err, want);
    long n2;
    char *b2 = slurp(path, &n2);
    assert_int_equal(n2, n);
    assert_memory_equal(b, b2, (size_t)n); /* never rewritten */
    free(b);
    free(b2);
}

static void test_journal_of_another_config_is_refused_and_left_intact(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_eval e = make_eval(1, JOURNAL_OK);
    assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
    journal_close(&J);
    long n;
    char *b = slurp(path, &n);
    journal_header other = H;
    other.fingerprint ^= 1;
    assert_int_equal(journal_open(&J, path, &other, err, sizeof err), -1);
    assert_non_null(strstr(err, "different config"));
    assert_non_null(strstr(err, "refusing"));
    other = H;
    other.dim = 3;
    assert_int_equal(journal_open(&J, path, &other, err, sizeof err), -1);
    long n2;
    char *b2 = slurp(path, &n2);
    assert_int_equal(n, n2);
    assert_memory_equal(b, b2, (size_t)n);
    free(b);
    free(b2);
}

static void test_foreign_file_and_bad_appends_are_refused(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    FILE *f = fopen(path, "w");
    fputs("hello world\nthis is not a journal\n", f);
    fclose(f);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), -1);
    assert_non_null(strstr(err, "byte 0"));
    unlink(path);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_eval e = make_eval(2, JOURNAL_OK); /* skips evaluation 1 */
    assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "out of order"));
    e = make_eval(1, JOURNAL_OK);
    snprintf(e.reason, sizeof e.reason, "has blank");
    assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), -1);
    assert_int_equal(J.n_evals, 0);
    e = make_eval(1, JOURNAL_OK);
    e.dim = 5;
    assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), -1);
    assert_int_equal(J.n_evals, 0);
}

/* V records: written and read back exactly, counted in last_seq; a second one of a sequence, one
 * of an evaluation that did not complete, of the nominal gain without a completed N record, or
 * with another status are refused (state unchanged); a V after the X record re-opens the
 * session; the X record's hard= reads back, and a journal without it or without V records
 * reads as before. */
static void test_confirmation_records_round_trip_and_are_checked(void **s) {
    (void)s;
    char err[JOURNAL_ERR_MAX];
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    for (uint32_t n = 1; n <= 3; ++n) {
        journal_eval e = make_eval(n, n == 2 ? JOURNAL_ABORTED : JOURNAL_OK);
        assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
        assert_int_equal(journal_append_told(&J, n, e.cost, err, sizeof err), 0);
    }
    assert_int_equal(journal_append_end(&J, "done", -1, err, sizeof err), 0);
    assert_int_equal(J.end_hard, -1);
    journal_confirm v = {3, 200, JOURNAL_OK, "none", 1.0 / 3.0, 250, 0};
    assert_int_equal(journal_append_confirm(&J, &v, err, sizeof err), 0);
    assert_false(J.ended);
    assert_int_equal(J.last_seq, 200);
    journal_confirm a = {1, 201, JOURNAL_ABORTED, "state-limit", 12.5, 17, 2};
    assert_int_equal(journal_append_confirm(&J, &a, err, sizeof err), 0);
    const journal_confirm bad[] = {
        {1, 200, JOURNAL_OK, "none", 1, 250, 0},          /* its sequence again */
        {2, 202, JOURNAL_OK, "none", 1, 250, 0},          /* evaluation 2 aborted */
        {4, 202, JOURNAL_OK, "none", 1, 250, 0},          /* no evaluation 4 */
        {0, 202, JOURNAL_OK, "none", 1, 250, 0},          /* no N record */
        {1, 202, JOURNAL_REJECTED_PRECHECK, "x", 1, 0, 0}, /* never a confirmation's status */
        {1, 0, JOURNAL_OK, "none", 1, 250, 0},            /* no sequence */
        {1, 202, JOURNAL_OK, "two words", 1, 250, 0},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        err[0] = 0;
        assert_int_equal(journal_append_confirm(&J, &bad[i], err, sizeof err), -1);
        assert_non_null(strstr(err, "confirmation episode"));
        assert_int_equal(J.n_confirm, 2);
    }
    assert_int_equal(journal_append_end(&J, "done", 3, err, sizeof err), 0);
    journal_close(&J);
    static journal R;
    if (journal_read(&R, path, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(R.n_confirm, 2);
    assert_true(R.confirm[0].eval == 3 && R.confirm[0].seq == 200 && R.confirm[0].status == JOURNAL_OK &&
                R.confirm[0].J == 1.0 / 3.0 && R.confirm[0].steps == 250 && R.confirm[0].rig == 0);
    assert_string_equal(R.confirm[1].reason, "state-limit");
    assert_true(R.confirm[1].rig == 2 && R.confirm[1].J == 12.5 && R.confirm[1].steps == 17);
    assert_int_equal(R.last_seq, 201);
    assert_true(R.ended && R.end_hard == 3);
    /* an old journal (no V, an X without hard=) reads as before */
    unlink(path);
    assert_int_equal(journal_open(&J, path, &H, err, sizeof err), 0);
    journal_eval e = make_eval(1, JOURNAL_OK);
    assert_int_equal(journal_append_eval(&J, &e, err, sizeof err), 0);
    assert_int_equal(journal_append_end(&J, "done", -1, err, sizeof err), 0);
    journal_close(&J);
    if (journal_read(&R, path, err, sizeof err)) fail_msg("%s", err);
    assert_true(R.n_confirm == 0 && R.ended && R.end_hard == -1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc32_matches_the_ieee_check_value),
        cmocka_unit_test_setup_teardown(test_records_round_trip_exactly, setup, teardown),
        cmocka_unit_test_setup_teardown(test_outcome_then_told_cost_in_two_records, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_each_passes_every_record_in_file_order, setup, teardown),
        cmocka_unit_test_setup_teardown(test_intent_without_evaluation_is_pending_after_reopen, setup, teardown),
        cmocka_unit_test_setup_teardown(test_several_rigs_tell_out_of_order_and_reopen_keeps_the_order, setup, teardown),
        cmocka_unit_test_setup_teardown(test_requeue_and_rig_records_are_checked_and_read_back, setup, teardown),
        cmocka_unit_test_setup_teardown(test_scale_record_round_trips_once_and_a_second_is_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_confirmation_records_round_trip_and_are_checked, setup, teardown),
        cmocka_unit_test_setup_teardown(test_torn_last_record_is_dropped_at_every_cut_point, setup, teardown),
        cmocka_unit_test_setup_teardown(test_corrupt_record_followed_by_good_ones_is_refused_with_offset, setup, teardown),
        cmocka_unit_test_setup_teardown(test_journal_of_another_config_is_refused_and_left_intact, setup, teardown),
        cmocka_unit_test_setup_teardown(test_foreign_file_and_bad_appends_are_refused, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
