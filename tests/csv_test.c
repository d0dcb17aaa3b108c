/* host/csv: numeric CSV reading and errors that name file, line and column. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "io/csv.h"

static char path[64];

static void write_file(const char *text) {
    strcpy(path, "/tmp/gt_csv_test_XXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fputs(text, f);
    fclose(f);
}

static int read_m(const char *text, double *m, int *r, int *c, char *err) {
    write_file(text);
    int rc = gt_csv_read_matrix(path, m, 12, 12, r, c, err, GT_CSV_ERR_CAP);
    remove(path);
    return rc;
}

static void expect_error(const char *text, const char *want) {
    double m[144];
    int r, c;
    char err[GT_CSV_ERR_CAP] = "";
    assert_int_equal(read_m(text, m, &r, &c, err), -1);
    char full[128];
    snprintf(full, sizeof full, "%s:%s", path, want);
    if (!strstr(err, full)) print_error("got '%s', want '%s'\n", err, full);
    assert_non_null(strstr(err, full));
    assert_null(strchr(err, '\n'));
}

static void test_matrix_with_spaces_comments_and_crlf_is_read(void **state) {
    (void)state;
    double m[144];
    int r, c;
    char err[GT_CSV_ERR_CAP];
    assert_int_equal(read_m("# A matrix\n 1, 2.5 ,-3e-2\r\n4,5,6\n\n", m, &r, &c, err), 0);
    assert_int_equal(r, 2);
    assert_int_equal(c, 3);
    const double want[6] = {1, 2.5, -3e-2, 4, 5, 6};
    assert_memory_equal(m, want, sizeof want);
}

static void test_full_precision_round_trips(void **state) {
    (void)state;
    double m[144];
    int r, c;
    char err[GT_CSV_ERR_CAP], text[128];
    const double v = 0.1 + 0.2, w = -1.2345678901234567e-300;
    snprintf(text, sizeof text, "%.17g,%.17g\n", v, w);
    assert_int_equal(read_m(text, m, &r, &c, err), 0);
    assert_true(m[0] == v && m[1] == w);
}

static void test_malformed_files_name_line_and_column(void **state) {
    (void)state;
    expect_error("1,2,3\n4,abc,6\n", "2:3: field 2 is not a number: 'abc'");
    expect_error("1,2,3\n4,5\n", "2:4: expected 3 columns, found 2");
    expect_error("1,2,3\n4,5,6,7\n", "2:7: expected 3 columns, found 4");
    expect_error("1,,3\n", "1:3: empty field 2");
    expect_error("1,2,\n", "1:5: empty field 3");
    expect_error("", "1:1: empty file");
    expect_error("# only a comment\n\n", "2:1: empty file");
    expect_error("1,nan\n", "1:3: field 2 is not a finite number");
    expect_error("1,2 3\n", "1:3: field 2 is not a number");
    expect_error("1,2\n\n3,4\n", "2:1: blank line inside a matrix");
    expect_error("1e999\n", "1:1: field 1 is not a finite number");
}

static void test_streaming_reader_counts_blank_lines_as_breaks(void **state) {
    (void)state;
    write_file("1,2\n3,4\n\n\n5,6\n# c\n7,8\n");
    gt_csv_reader r;
    char err[GT_CSV_ERR_CAP];
    assert_int_equal(gt_csv_open(&r, path, err, sizeof err), 0);
    double v[4];
    int n, b;
    const int want_b[4] = {0, 0, 2, 0};
    for (int i = 0; i < 4; ++i) {
        assert_int_equal(gt_csv_next(&r, v, 4, &n, &b, err, sizeof err), 1);
        assert_int_equal(n, 2);
        assert_int_equal(b, want_b[i]);
        assert_true(v[0] == 2 * i + 1 && v[1] == 2 * i + 2);
    }
    assert_int_equal(gt_csv_next(&r, v, 4, &n, &b, err, sizeof err), 0);
    gt_csv_close(&r);
    remove(path);
    assert_int_equal(gt_csv_open(&r, path, err, sizeof err), -1);
    assert_non_null(strstr(err, "cannot open"));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matrix_with_spaces_comments_and_crlf_is_read),
        cmocka_unit_test(test_full_precision_round_trips),
        cmocka_unit_test(test_malformed_files_name_line_and_column),
        cmocka_unit_test(test_streaming_reader_counts_blank_lines_as_breaks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
