#!/usr/bin/env bash
# tools/bench/speed_table.py, the reader `make bench GPYOPT=1` (tools/bench/gpyopt_compare.py)
# takes gaintune's time from: on a captured `gaintune bench speed --dims 4,48 --max-n 100` output
# (tests/data/bench_speed_4_48.txt) it reads the speed table's ms_med column, never the batch
# table's row `48 100 4 ...` below it, and names the row it used; broken outputs are refused with
# what is missing. When gaintune is built, a short live run (--dims 3 --max-n 10) parses too, so
# a change of the table's layout fails here. GPyOpt and numpy are not needed.
# The Python part prints one `ok|bad|skip<TAB>NAME` line per check; tests/lib.sh reports them.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
bin=${GAINTUNE:-${BUILD:-build}/bin/gaintune}
live=
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
if [ -x "$bin" ]; then
  "$bin" bench speed --dims 3 --max-n 10 > "$tmp/live.txt" 2>&1 && live=$tmp/live.txt
fi
LIVE=$live python3 - > "$tmp/checks" 2> "$tmp/py.err" <<'PY'
import os, sys
sys.path.insert(0, "tools/bench")
import speed_table as st

def ok(cond, what):
    print("%s\t%s" % ("ok" if cond else "bad", what.replace("\n", " ")))

text = open("tests/data/bench_speed_4_48.txt").read()
rows = st.parse(text)
ok(sorted(rows) == [(4, 10), (4, 30), (4, 100), (48, 10), (48, 30), (48, 100)],
   "the speed table's six rows are read, and no batch row (%s)" % sorted(rows))
v, used = st.describe(48, 100, rows)
ok(v == 20.035, "d=48 n=100 takes ms_med 20.035 from the speed table, not q = 4 (got %r)" % v)
ok("d=48 n=100" in used and "ms_med" in used and "20.035" in used and "187.138" in used,
   "the output names the row and the column it used: %s" % used)
v, _ = st.describe(4, 30, rows)
ok(v == 1.288, "d=4 n=30 takes ms_med 1.288 (got %r)" % v)
v, why = st.describe(4, 200, rows)
ok(v is None and "no speed-table row for d=4 n=200" in why, "a size the table lacks is named: %s" % why)
v, _ = st.describe(48, 100, st.parse(text, column="naive_med"))
ok(v == 187.138, "another column is read by its header name (naive_med 187.138, got %r)" % v)

def refused(t, words, what):
    try:
        st.parse(t)
    except st.SpeedTableError as e:
        ok(all(w in str(e) for w in words), "%s: %s" % (what, e))
        return
    ok(False, "%s: accepted" % what)

batch_only = "\n".join(l for l in text.splitlines() if not l.startswith("bench speed:"))
refused(batch_only, ["no 'bench speed:' title line"], "an output with only the batch table is refused")
lines = text.splitlines()
refused("\n".join([lines[0], lines[1].replace("ms_med", "ms_x")] + lines[2:]),
        ["no column 'ms_med'"], "a header without ms_med is refused")
refused("\n".join(lines[:3] + [lines[3].rsplit(None, 1)[0]] + lines[4:]),
        ["fields"], "a short row is refused")
refused("\n".join(lines[:2] + lines[8:]), ["no rows"], "a speed table without rows is refused")

live = os.environ.get("LIVE")
if live:
    r = st.parse(open(live).read())
    ok(sorted(r) == [(3, 10)] and r[(3, 10)][0] > 0,
       "a live `gaintune bench speed --dims 3 --max-n 10` parses (%s)" % sorted(r))
else:
    print("skip\tgaintune not built: no live run")
PY
rc=$?
while IFS=$'\t' read -r verdict what; do
  case $verdict in
    ok) ok "$what" ;;
    skip) skip "$what" ;;
    *) bad "$what" ;;
  esac
done < "$tmp/checks"
check "the Python checks ran to the end (exit $rc)" '[ "$rc" -eq 0 ]'
[ "$rc" -eq 0 ] || sed 's/^/#   /' "$tmp/py.err" | tail -20
finish
