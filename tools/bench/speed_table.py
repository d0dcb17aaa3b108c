"""The per-iteration table of `gaintune bench speed` output (host/bench/bench_bo.cpp).

The output holds several tables: first the speed table, under the title line
`bench speed: CPU ms per BO iteration ...` and a header line `d n ms_med ms_mean naive_med ...`,
then the batch table (`batch: ...`, header `d n q singles ...`) and optionally the regret check.
Rows of different tables can begin with the same two numbers (a batch row `48 100 4 ...`), so
rows are read only between the speed table's header and the first line that is not one of its
rows, and the value is taken from the column named in the header, never by position.
"""
import re

TITLE = "bench speed:"
COLUMN = "ms_med"


class SpeedTableError(ValueError):
    pass


def parse(text, column=COLUMN):
    """{(d, n): (value of `column`, the row's text)} from the speed table of `text`.

    Raises SpeedTableError naming what is missing: the title line, the header, the column, or
    a row with fewer fields than the header."""
    lines = text.splitlines()
    start = next((i for i, l in enumerate(lines) if l.startswith(TITLE)), None)
    if start is None:
        raise SpeedTableError("no '%s' title line in the gaintune output" % TITLE)
    if start + 1 >= len(lines):
        raise SpeedTableError("the '%s' table has no header line" % TITLE)
    header = lines[start + 1].split()
    if header[:2] != ["d", "n"]:
        raise SpeedTableError("the '%s' table's header does not begin with 'd n': %r"
                              % (TITLE, lines[start + 1]))
    if column not in header:
        raise SpeedTableError("the '%s' table has no column '%s' (header: %s)"
                              % (TITLE, column, " ".join(header)))
    col = header.index(column)
    rows = {}
    for line in lines[start + 2:]:
        if not re.match(r"\s*\d+\s+\d+\s", line):
            break
        f = line.split()
        if len(f) != len(header):
            raise SpeedTableError("row %r has %d fields, the header %d" % (line, len(f), len(header)))
        rows[(int(f[0]), int(f[1]))] = (float(f[col]), line)
    if not rows:
        raise SpeedTableError("the '%s' table has no rows" % TITLE)
    return rows


def describe(d, n, rows, column=COLUMN):
    """(value, text naming the row used) for size (d, n), or (None, why there is none)."""
    if (d, n) not in rows:
        have = ", ".join("d=%d n=%d" % k for k in sorted(rows))
        return None, "no speed-table row for d=%d n=%d (rows: %s)" % (d, n, have)
    v, line = rows[(d, n)]
    return v, "speed-table row d=%d n=%d, column %s: '%s'" % (d, n, column, " ".join(line.split()))
