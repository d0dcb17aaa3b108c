#!/usr/bin/env bash
# The Qube studies' system ID from the rig's sensors (`gaintune bench furuta|disk --identify`):
# the rig's excitation experiment through the simulated Qube (encoders, 20 Hz velocity filter)
# within the Furuta's 5.7 s budget, velocities rebuilt offline — the MAP LQR completes the task
# and [A B] is within 10 % of the linearisation — while the same logs at face value (the filtered
# velocities as logged) miss; then a tiny Furuta study end to end.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BUILD:-build}/bin
T=$(mktemp -d /tmp/gaintune-sys-study-furuta-XXXXXX)
trap 'rm -rf "$T"' EXIT
G="$BIN/gaintune"

# column medians of an --identify CSV: completes (sum), median error, max seconds
summ() {
  local c e s k
  c=$(tail -n +2 "$1" | awk -F, '{ c += $4 } END { print c + 0 }')
  k=$(tail -n +2 "$1" | wc -l)
  e=$(tail -n +2 "$1" | cut -d, -f5 | sort -g | awk '{ v[NR] = $1 } END { if (NR == 0) print "nan";
      else if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }')
  s=$(tail -n +2 "$1" | cut -d, -f2 | sort -g | tail -1)
  echo "${c:-0} ${e:-nan} ${s:-nan} ${k:-0}"
}

if "$G" bench furuta --identify --runs 8 --seed 5 --out "$T/f.csv" > "$T/f.out" 2>&1; then
  read -r c e s k <<< "$(summ "$T/f.csv")"
  [ "$k" -eq 8 ] && [ "$c" -ge 7 ] && awk -v e="$e" 'BEGIN { exit !(e < 0.10) }' \
    && ok "furuta, encoder logs rebuilt: MAP LQR completes $c/8, median error $e < 0.10" \
    || bad "furuta, encoder logs rebuilt: completes $c/8, median error $e"
  awk -v s="$s" 'BEGIN { exit !(s > 0 && s <= 5.7 + 1e-9) }' && ok "furuta experiment data ${s} s <= 5.7 s" \
    || bad "furuta experiment data ${s} s > 5.7 s"
  grep -q "the rig's experiment, rig sensors" "$T/f.out" && ok "the default is the rig's experiment with its sensors" \
    || bad "default experiment not the rig's with sensors: $(head -1 "$T/f.out")"
else
  bad "bench furuta --identify ran ($(head -c 300 "$T/f.out"))"
fi
"$G" bench furuta --identify --runs 8 --seed 5 --face-value --out "$T/ff.csv" > /dev/null 2>&1
read -r c e s k <<< "$(summ "$T/ff.csv")"
awk -v e="$e" 'BEGIN { exit !(e > 0.10) }' && [ "$c" -lt 7 ] \
  && ok "furuta, the same logs at face value miss: completes $c/8, median error $e" \
  || bad "face value did not fail: completes $c/8, median error $e"

"$G" bench disk --identify --runs 4 --seed 5 --out "$T/d.csv" > /dev/null 2>&1
read -r c e s k <<< "$(summ "$T/d.csv")"
[ "$c" -eq 4 ] && awk -v e="$e" 'BEGIN { exit !(e < 0.02) }' \
  && ok "disk, encoder log rebuilt: completes $c/4, median error $e < 0.02" || bad "disk rebuilt: $c/4, $e"
"$G" bench disk --identify --runs 4 --seed 5 --face-value --out "$T/df.csv" > /dev/null 2>&1
read -r c e s k <<< "$(summ "$T/df.csv")"
awk -v e="$e" 'BEGIN { exit !(e > 0.10) }' && ok "disk at face value misses: median error $e > 0.10" \
  || bad "disk face value did not fail: $e"

"$G" bench cartpole --identify --runs 1 --experiment rig > /dev/null 2> "$T/e1"; rc=$?
[ $rc -ne 0 ] && grep -q "cartpole has no rig experiment" "$T/e1" && ok "a plant without a rig experiment is refused by name" \
  || bad "rig experiment for cartpole not refused ($(head -c 200 "$T/e1"))"

if "$G" bench furuta --runs 2 --iters 4 --seed 5 --methods k-pca-dda --quiet -j 2 --out "$T/s.csv" 2> "$T/err"; then
  rows=$(tail -n +2 "$T/s.csv" | wc -l)
  [ "$rows" -eq 8 ] && awk -F, 'NR>1 && !($4 > -1 && $4 < 1e6) { bad=1 } END { exit bad }' "$T/s.csv" \
    && ok "a 2-run x 4-iteration Furuta study gives 8 finite values" || bad "study rows: $rows"
else
  bad "a tiny Furuta study completes ($(head -c 300 "$T/err"))"
fi
finish
