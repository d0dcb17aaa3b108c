#!/usr/bin/env bash
# A tiny cart-pole study end to end through `gaintune bench cartpole` (sim_record log → rig_log →
# sysid → domain selection → tuner → episodes): rows, determinism, -j independence, stats, errors.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BUILD:-build}/bin
T=$(mktemp -d /tmp/gaintune-sys-study-XXXXXX)
trap 'rm -rf "$T"' EXIT

args=(bench cartpole --runs 3 --iters 6 --seed 5 --methods k-pca-dda,qr --quiet)
if "$BIN/gaintune" "${args[@]}" -j 2 --out "$T/a.csv" --stats "$T/s.csv" 2>"$T/err"; then
  ok "a 3-run x 6-iteration study completes"
else
  bad "a 3-run x 6-iteration study completes ($(head -c 300 "$T/err"))"
fi
rows=$(tail -n +2 "$T/a.csv" | wc -l)
[ "$(head -1 "$T/a.csv")" = "method,run,iter,value" ] && [ "$rows" -eq 36 ] \
  && ok "header and 2 methods x 3 runs x 6 iterations rows" || bad "header and 36 rows (got $rows)"
awk -F, 'NR>1 && !($4 > -1 && $4 < 1e6) { bad=1 } END { exit bad }' "$T/a.csv" \
  && ok "every value is a finite eta > -1" || bad "a value is not a finite eta > -1"
# the first value is the same for both methods (both start from the MAP LQR of the same log)
awk -F, 'NR>1 && $3==1 { v[$2]=v[$2]" "$4 } END { for (r in v) { split(v[r], a, " "); if (a[1] != a[2]) exit 1 } }' "$T/a.csv" \
  && ok "every method of a run starts from the same MAP LQR" || bad "iteration 1 differs between methods"
"$BIN/gaintune" "${args[@]}" -j 1 --out "$T/b.csv" 2>/dev/null
cmp -s "$T/a.csv" "$T/b.csv" && ok "the same seed gives the same CSV with -j 1 and -j 2" || bad "-j changes the result"
awk -F, 'NR>1 && ($3 != 1 || $4 != 6 || $5 + $7 + $8 + $9 != 6) { bad=1 } END { exit bad }' "$T/s.csv" \
  && ok "stats: every run ok, 6 evaluations = rollouts + rejections" || bad "stats rows inconsistent"
"$BIN/gaintune" bench cartpole --runs 1 --iters 2 --methods k-nope --quiet 2>"$T/e1"; rc=$?
[ $rc -ne 0 ] && grep -q "unknown method 'k-nope'" "$T/e1" && ok "an unknown method is refused by name" || bad "unknown method not refused"
"$BIN/gaintune" bench cartpole --runs 1 --iters 2 --set beta=-1 --quiet 2>"$T/e2"; rc=$?
[ $rc -ne 0 ] && grep -q "beta" "$T/e2" && ok "an invalid setting is refused naming it" || bad "invalid setting not refused"
finish
