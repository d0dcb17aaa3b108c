/* gaintune journal JOURNAL — the records of a gaintuned journal, checked, one line each.
 *
 * Reads through journal_read_each (host/io/journal.h): every record's checksum, fields and order
 * are checked as gaintuned checks them on resume, and each is printed as its kind letter and its
 * fields, "E eval=3 seq=8 status=ok ... K=-3.5,36.1,-1.7,2.25", in file order (the kinds and
 * fields are the journal's; docs/DAEMON.md "Journal format"). A bad file is an error naming the
 * file and the byte offset of the record; a torn last record (a killed writer) is skipped with a
 * note on stderr, as gaintuned drops it on resume.
 */
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "io/journal.h"

typedef struct dump {
    FILE *out;
    long end; /* where the last good record ends */
} dump;

static void print_record(void *user, const journal *j, const journal_record *rec) {
    (void)j;
    dump *d = user;
    fprintf(d->out, "%c%s%s\n", rec->kind, rec->fields[0] ? " " : "", rec->fields);
    d->end = rec->offset + rec->length;
}

int gt_cmd_journal(int argc, char **argv) {
    if (argc != 2 || argv[1][0] == '-') {
        const int help = argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"));
        fprintf(help ? stdout : stderr,
                "usage: gaintune journal JOURNAL\n"
                "  prints every record of a gaintuned journal, checked (checksum, fields, order),\n"
                "  one line each: its kind (H S C N I E T D V Q R X) and its key=value fields\n");
        return help ? 0 : 2;
    }
    const char *path = argv[1];
    static journal j; /* ≈ 400 KB */
    dump d = {stdout, 0};
    char err[JOURNAL_ERR_MAX];
    if (journal_read_each(&j, path, print_record, &d, err, sizeof err)) {
        fprintf(stderr, "gaintune journal: %s\n", err);
        return 1;
    }
    struct stat st;
    if (!stat(path, &st) && st.st_size > d.end)
        fprintf(stderr, "gaintune journal: %s: byte %ld: torn last record (%ld bytes) skipped\n",
                path, d.end, (long)st.st_size - d.end);
    return fflush(stdout) ? 1 : 0;
}
