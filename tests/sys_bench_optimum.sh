#!/usr/bin/env bash
# `gaintune bench optimum` and the real-Qube study variants end to end: the one result line of
# the direct search on disk-real (a K_star no worse than the nominal LQR beyond 3 standard errors on the same fresh seeds,
# the same line twice), a refused budget, and a tiny furuta-real study with the fraction table
# of --eta-star.
set -u
BIN=${BUILD:-build}/bin
T=$(mktemp -d /tmp/gaintune-sys-optimum-XXXXXX)
trap 'rm -rf "$T"' EXIT
n=0; fail=0
ok() { n=$((n+1)); echo "ok $n - $1"; }
no() { n=$((n+1)); echo "not ok $n - $1"; fail=1; }
G="$BIN/gaintune"

val() { sed -n "s/.*\b$1=\([^ ]*\).*/\1/p" "$2"; }

if "$G" bench optimum disk-real --seed 3 --budget 3000 --starts 3 > "$T/o1" 2> "$T/o1.err" &&
   "$G" bench optimum disk-real --seed 3 --budget 3000 --starts 3 -j 2 > "$T/o2" 2> "$T/o2.err"; then
  js=$(val J_star "$T/o1"); jl=$(val J_lqr "$T/o1"); e=$(val eta_star "$T/o1"); se=$(val eta_star_se "$T/o1")
  k=$(val K_star "$T/o1" | tr ',' '\n' | wc -l)
  if [ -n "$js" ] && [ -n "$jl" ] && [ "$k" -eq 2 ] &&
     awk -v js="$js" -v jl="$jl" -v e="$e" -v se="$se" 'BEGIN { exit !(e <= 3 * se && se >= 0 &&
       (e - (js - jl) / jl) ^ 2 < 1e-8) }'; then
    ok "optimum disk-real: J_star=$js against J_lqr=$jl, eta_star=$e (se $se), K_star of 2 gains"
  else
    no "optimum disk-real line: $(cat "$T/o1")"
  fi
  cmp -s "$T/o1" "$T/o2" && ok "optimum: -j 2 prints the line of -j 1" || no "optimum: -j 2 differs: $(cat "$T/o2")"
else
  no "optimum disk-real failed: $(cat "$T/o1.err" "$T/o2.err" 2>/dev/null | tail -3)"
  n=$((n+1)); echo "not ok $n - optimum -j 2 (not run)"
fi

if "$G" bench optimum furuta --budget 100 > "$T/o3" 2> "$T/o3.err"; then
  no "optimum accepted a budget of 100"
else
  grep -q "budget 100 is below" "$T/o3.err" && ok "optimum refuses a budget below its stages" \
    || no "optimum budget error unclear: $(cat "$T/o3.err")"
fi

if "$G" bench furuta-real --runs 2 --iters 10 --seed 5 --methods k-pca-dda --eta-star -0.1 -j 1 \
     --out "$T/s.csv" > "$T/s.out" 2> "$T/s.err"; then
  rows=$(tail -n +2 "$T/s.csv" | wc -l)
  grep -q "fraction of the attainable improvement" "$T/s.out" && grep -qE "^k-pca-dda +[-+][0-9]" <(sed -n '/fraction/,$p' "$T/s.out") &&
    [ "$rows" -eq 20 ] && ok "furuta-real study: 2 runs x 10 evaluations and the fraction table" \
    || no "furuta-real study output: $(cat "$T/s.out")"
else
  no "furuta-real study failed: $(tail -3 "$T/s.err")"
fi
"$G" bench furuta --runs 1 --iters 2 --eta-star 0.1 > /dev/null 2>&1 && no "--eta-star 0.1 accepted" \
  || ok "--eta-star must be negative"

echo "# $n checks"
exit $fail
