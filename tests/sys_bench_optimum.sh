#!/usr/bin/env bash
# `gaintune bench optimum` and the real-Qube study variants end to end: the one result line of
# the direct search on disk-real (a K_star no worse than the nominal LQR beyond 3 standard
# errors on the same fresh seeds, the same line twice), a refused budget, and a tiny furuta-real
# study with the fraction table of --eta-star, its --eval-episodes, --evaluated and --confirmed.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BUILD:-build}/bin
T=$(mktemp -d /tmp/gaintune-sys-optimum-XXXXXX)
trap 'rm -rf "$T"' EXIT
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
    bad "optimum disk-real line" "$(cat "$T/o1")"
  fi
  if cmp -s "$T/o1" "$T/o2"; then ok "optimum: -j 2 prints the line of -j 1"
  else bad "optimum: -j 2 differs" "$(cat "$T/o2")"; fi
else
  bad "optimum disk-real failed" "$(cat "$T/o1.err" "$T/o2.err" 2>/dev/null | tail -3)"
  bad "optimum -j 2 (not run)"
fi

if "$G" bench optimum furuta --budget 100 > "$T/o3" 2> "$T/o3.err"; then
  bad "optimum accepted a budget of 100"
else
  if grep -q "budget 100 is below" "$T/o3.err"; then ok "optimum refuses a budget below its stages"
  else bad "optimum budget error unclear" "$(cat "$T/o3.err")"; fi
fi

if "$G" bench furuta-real --runs 2 --iters 10 --seed 5 --methods k-pca-dda --eta-star -0.1 -j 1 \
     --out "$T/s.csv" > "$T/s.out" 2> "$T/s.err"; then
  rows=$(tail -n +2 "$T/s.csv" | wc -l)
  if grep -q "fraction of the attainable improvement" "$T/s.out" &&
     grep -qE "^k-pca-dda +[-+][0-9]" <(sed -n '/fraction/,$p' "$T/s.out") && [ "$rows" -eq 20 ]; then
    ok "furuta-real study: 2 runs x 10 evaluations and the fraction table"
  else
    bad "furuta-real study output ($rows rows)" "$(cat "$T/s.out")"
  fi
else
  bad "furuta-real study failed" "$(tail -3 "$T/s.err")"
fi
# --eval-episodes: 1 is the default measure, bit for bit; 4 averages the best-so-far gain and the
# nominal LQR over 4 evaluation seeds, which changes the values but not the tuning (the same
# evaluations, the same hard count: the tuner's reference stays J_LQR on the run's seed).
if "$G" bench furuta-real --runs 2 --iters 10 --seed 5 --methods k-pca-dda --eta-star -0.1 -j 1 --quiet \
     --eval-episodes 1 --out "$T/e1.csv" --stats "$T/e1.st" --evals "$T/e1.ev" 2> "$T/e1.err" &&
   "$G" bench furuta-real --runs 2 --iters 10 --seed 5 --methods k-pca-dda --eta-star -0.1 -j 1 \
     --eval-episodes 4 --out "$T/e4.csv" --evals "$T/e4.ev" --evaluated "$T/e4.best" --confirmed "$T/e4.conf" > "$T/e4.out" 2> "$T/e4.err"; then
  if cmp -s "$T/s.csv" "$T/e1.csv"; then ok "--eval-episodes 1 gives the default values"
  else bad "--eval-episodes 1 differs from the default" "$(diff "$T/s.csv" "$T/e1.csv" | head -4)"; fi
  if cmp -s "$T/e1.ev" "$T/e4.ev" && ! cmp -s "$T/e1.csv" "$T/e4.csv" &&
     grep -q "eta_t over 4 evaluation episodes" "$T/e4.out"; then
    ok "--eval-episodes 4: the same evaluations, other values"
  else
    bad "--eval-episodes 4 changed the tuning or not the values" "$(diff "$T/e1.ev" "$T/e4.ev" | head -4)"
  fi
  # --evaluated: the best of every gain that completed, measured as the best-so-far is; the
  # tuner's choice is one of them, so it is never better, and the best can only improve.
  if [ "$(wc -l < "$T/e4.best")" -eq "$(wc -l < "$T/e4.csv")" ] &&
     awk -F, 'NR == FNR { if (FNR > 1) v[$1 FS $2 FS $3] = $4; next }
       FNR > 1 { k = $1 FS $2 FS $3; if ($4 > v[k] + 1e-12) exit 1
                 p = $1 FS $2; if (p in last && $4 > last[p] + 1e-12) exit 1; last[p] = $4 }' \
       "$T/e4.csv" "$T/e4.best" && grep -qE "^k-pca-dda/evaluated +[-+][0-9]" "$T/e4.out"; then
    ok "--evaluated: never above the best-so-far's eta, never rising, and its fraction row"
  else
    bad "--evaluated rows" "$(paste -d' ' "$T/e4.csv" "$T/e4.best" | head -6)"
  fi
  # --confirmed: gaintuned's pick is the nominal (eta 0) or one of the evaluated gains, so never
  # below the better of the two.
  if [ "$(wc -l < "$T/e4.conf")" -eq "$(wc -l < "$T/e4.csv")" ] &&
     awk -F, 'NR == FNR { if (FNR > 1) v[$1 FS $2 FS $3] = $4; next }
       FNR > 1 { k = $1 FS $2 FS $3; m = v[k] < 0 ? v[k] : 0; if (!($4 + 0 >= m - 1e-12)) exit 1 }' \
       "$T/e4.best" "$T/e4.conf" && grep -qE "^k-pca-dda/confirmed +[-+][0-9]" "$T/e4.out"; then
    ok "--confirmed: never below the best evaluated or the nominal, and its fraction row"
  else
    bad "--confirmed rows" "$(paste -d' ' "$T/e4.best" "$T/e4.conf" | head -6)"
  fi
else
  bad "--eval-episodes studies failed" "$(tail -3 "$T/e1.err" "$T/e4.err")"
  bad "--eval-episodes 4 (not run)"
  bad "--evaluated (not run)"
  bad "--confirmed (not run)"
fi
for c in 0,3 2 2,0 2,3x; do
  if "$G" bench furuta --runs 1 --iters 2 --confirm "$c" --confirmed "$T/x.csv" > /dev/null 2>&1; then
    bad "--confirm $c accepted"
  else
    ok "--confirm $c refused"
  fi
done
if "$G" bench furuta --runs 1 --iters 2 --eval-episodes 0 > /dev/null 2>&1; then
  bad "--eval-episodes 0 accepted"
else
  ok "--eval-episodes must be at least 1"
fi
if "$G" bench furuta --runs 1 --iters 2 --eta-star 0.1 > /dev/null 2>&1; then
  bad "--eta-star must be negative (0.1 accepted)"
else
  ok "--eta-star must be negative"
fi
finish
