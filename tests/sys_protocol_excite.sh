#!/usr/bin/env bash
# PROTOCOL.md §2's excitation rule is enough to build the signals: a Python implementation written
# from the rule's text alone (splitmix64, the stream started from one splitmix64 output, the
# PRBS register from the stream's first draw, the LFSR's bit order, the multisine phases after
# that draw) reproduces the document's example, which fwi_vectors_test checks against
# fwi_excite.c. A literal misreading (seeding the stream with s0 itself instead of one splitmix64
# output) is shown to miss it, so the check can fail.
# The Python part prints one `ok|bad<TAB>NAME` line per check; tests/lib.sh reports them.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 - firmware_iface/PROTOCOL.md > "$tmp/checks" 2> "$tmp/py.err" <<'PY'
import math, sys

text = open(sys.argv[1]).read()
blk = text.split("<!-- excite-example:begin -->")[1].split("<!-- excite-example:end -->")[0]
doc = {}
for line in blk.splitlines():
    if ":" not in line or line.startswith("`"):
        continue
    head, vals = line.split(":")
    name, i = head.split()
    doc[(name, int(i))] = [float(v) for v in vals.split()]

M = (1 << 64) - 1
def nxt(st):
    st[0] = (st[0] + 0x9E3779B97F4A7C15) & M
    z = st[0]
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
    return z ^ (z >> 31)

def uniform(st):
    return (nxt(st) >> 11) * 2.0 ** -53

def stream(seed, i, literal=False):
    s0 = [(seed & M) ^ ((0xD1B54A32D192ED03 * (i + 1)) & M)]
    st = s0 if literal else [nxt(s0)]
    r = nxt(st) & 0x7FFFFFFF
    return st, (r or 1)

def signal(name, seed, i, a, T, literal=False):
    st, r = stream(seed, i, literal)
    out = []
    if name == "white":
        for _ in range(T):
            v = -6.0
            for _ in range(12):
                v += uniform(st)
            out.append(a * max(-3.0, min(3.0, v)))
    elif name == "prbs":
        for _ in range(T):
            b = ((r >> 30) ^ (r >> 27)) & 1
            r = ((r << 1) | b) & 0x7FFFFFFF
            out.append(a if b else -a)
    else:
        n, f0, f1, dt = 3, 0.5, 2.5, 0.004
        f = [f0 + k * (f1 - f0) / (n - 1) for k in range(n)]
        ph = [2 * math.pi * uniform(st) for _ in range(n)]
        out = [a / n * sum(math.sin(ph[k] + t * 2 * math.pi * f[k] * dt) for k in range(n))
               for t in range(T)]
    return out

def close(x, y):
    return all(abs(p - q) <= 1e-9 * (1 + abs(q)) for p, q in zip(x, y)) and len(x) == len(y)

def ok(cond, what):
    print("%s\t%s" % ("ok" if cond else "bad", what))

ok(len(doc) == 6, "the example has 6 rows (found %d)" % len(doc))
amp = {0: 2.0, 1: 1.0}
for (name, i), want in sorted(doc.items()):
    ok(close(signal(name, 12345, i, amp[i], len(want)), want),
       "Python from the rule reproduces %s input %d" % (name, i))
ok(not close(signal("white", 12345, 0, 2.0, 8, literal=True), doc[("white", 0)]),
   "a stream seeded with s0 itself (not one splitmix64 output) misses the example")
PY
rc=$?
while IFS=$'\t' read -r verdict what; do
  if [ "$verdict" = ok ]; then ok "$what"; else bad "$what"; fi
done < "$tmp/checks"
check "the Python checks ran to the end (exit $rc)" '[ "$rc" -eq 0 ]'
[ "$rc" -eq 0 ] || sed 's/^/#   /' "$tmp/py.err" | tail -20
finish
