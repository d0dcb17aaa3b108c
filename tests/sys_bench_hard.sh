#!/usr/bin/env bash
# `gaintune bench PLANT --stats --evals`: the hard-episode count of every run equals what its
# per-evaluation rows say (aborted or budget, or ok with J > 3 J_lqr), the rows agree with the
# stats' rollouts, aborts and rejections, and the new flags leave the values CSV byte-identical;
# --set cost_budget stops dear episodes with status budget.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BUILD:-build}/bin
T=$(mktemp -d /tmp/gaintune-sys-hard-XXXXXX)
trap 'rm -rf "$T"' EXIT

# cartpole: aborts and completed episodes above 3 J_lqr (no cost budget, which would stop
# those); disk: vanilla's pre-check rejections.
for p in cartpole disk; do
  args=(bench $p --runs 3 --iters 15 --seed 5 -j 1 --quiet --set cost_budget=0)
  "$BIN/gaintune" "${args[@]}" --out "$T/$p.plain.csv" 2>"$T/err" \
    && "$BIN/gaintune" "${args[@]}" --out "$T/$p.csv" --stats "$T/$p.stats.csv" --evals "$T/$p.evals.csv" 2>>"$T/err" \
    && ok "$p: the study runs with and without --stats/--evals" || bad "$p: the study fails" "$(head -c 300 "$T/err")"
  cmp -s "$T/$p.plain.csv" "$T/$p.csv" && ok "$p: the values CSV is byte-identical with --stats and --evals" \
    || bad "$p: --stats/--evals change the values CSV"
  [ "$(head -1 "$T/$p.evals.csv")" = "method,run,iter,status,J,J_lqr,p_unstable,p_hard,steps" ] \
    && [ "$(head -1 "$T/$p.stats.csv" | awk -F, '{ print $NF }')" = hard ] \
    && ok "$p: the evals header, and hard as the stats' last column" || bad "$p: headers" "$(head -1 "$T/$p.evals.csv")"
  # per (method, run): from the evals rows, rows, ok, aborted, budget, rejected, hard; against
  # the stats row (evaluations $4, rollouts $5, aborted $6, rejections $7..$9, hard $NF).
  awk -F, -v out="$T/$p.cmp" '
    FNR == 1 { next }
    NR == FNR { k = $1 "," $2; rows[k]++; if ($3 != rows[k]) seq[k] = 1
                if ($4 == "ok") nok[k]++; else if ($4 == "aborted") nab[k]++; else if ($4 == "budget") nbu[k]++
                else if ($4 == "rejected") { nre[k]++; if ($5 != "nan") rejj[k] = 1 } else badst[k] = 1
                if ($4 == "aborted" || $4 == "budget" || ($4 == "ok" && $5 > 3 * $6)) h[k]++
                if ($4 == "ok" && $5 > 3 * $6) hj++
                next }
    { k = $1 "," $2; seen[k] = 1
      e = rows[k] + 0 == $4 && !seq[k] && !badst[k] && !rejj[k]
      e = e && nok[k] + nab[k] + nbu[k] == $5 && nab[k] + nbu[k] == $6 && nre[k] + 0 == $7 + $8 + $9
      if (!e || h[k] + 0 != $NF) { print "mismatch " k ": evals rows " rows[k] " hard " h[k] + 0 " stats " $0 > out; bad = 1 }
      tot += $NF }
    END { for (k in rows) if (!seen[k]) { print "no stats row for " k > out; bad = 1 }
          print "hard " tot + 0 " above3 " hj + 0 > out; exit bad }' "$T/$p.evals.csv" "$T/$p.stats.csv" \
    && ok "$p: per run, hard = the evals rows aborted/budget or J > 3 J_lqr; rows match the stats" \
    || bad "$p: hard or evals rows disagree with the stats" "$(head -5 "$T/$p.cmp")"
done
# The checks above must have something to count: the cartpole study has aborted episodes and
# completed ones above 3 J_lqr; the disk's vanilla rejections carry the pre-check's P[unstable].
read -r _ hard _ above3 < <(tail -1 "$T/cartpole.cmp")
grep -q ',aborted,' "$T/cartpole.evals.csv" && [ "${hard:-0}" -gt 0 ] && [ "${above3:-0}" -gt 0 ] \
  && ok "cartpole: $hard hard episodes, aborted ones and $above3 completed above 3 J_lqr" \
  || bad "cartpole: nothing hard to count (hard ${hard:-?}, above 3 J_lqr ${above3:-?})"
awk -F, '$4 == "rejected" { n++; if (!($7 > 0.5 || $8 > 0.5)) bad = 1 } END { exit bad || n == 0 }' "$T/disk.evals.csv" \
  && ok "disk: rejected rows carry a pre-check P[unstable] or P[hard] above the 0.5 threshold" \
  || bad "disk: rejected rows without the pre-check's P[unstable]"
# Without a pre-check p_unstable is nan.
"$BIN/gaintune" bench cartpole --runs 1 --iters 4 --seed 5 --methods k-pca-dda --set precheck=0 -j 1 --quiet \
  --evals "$T/np.csv" 2>/dev/null
[ "$(tail -n +2 "$T/np.csv" | cut -d, -f7 | sort -u)" = nan ] && ok "precheck=0: p_unstable is nan" \
  || bad "precheck=0: p_unstable is not nan" "$(head -3 "$T/np.csv")"
# The summary's table agrees with the stats' hard column.
"$BIN/gaintune" bench cartpole --runs 3 --iters 15 --seed 5 --methods qr -j 1 --stats "$T/q.stats.csv" >"$T/q.txt" 2>/dev/null
want=$(awk -F, 'NR > 1 { s += $NF; a += $NF >= 1; if ($NF > m) m = $NF } END { printf "%.3f %d %g", s / (NR - 1), a, m }' "$T/q.stats.csv")
got=$(awk '/^hard episodes/ { f = 1; next } f && $1 == "qr" { print $2, $3, $4 }' "$T/q.txt")
[ -n "$got" ] && [ "$got" = "$want" ] && ok "summary: mean, runs >= 1 and max hard per run ($got)" \
  || bad "summary's hard table differs from the stats" "got '$got' want '$want'"
# --set cost_budget=F: 3 is the default (byte-identical values); F = 2 stops dear episodes after
# the initial policy with status budget, each above 2 J_lqr and short of the horizon (200 ticks).
args=(bench disk --runs 10 --iters 15 --seed 5 --methods k-pca-dda -j 1 --quiet)
"$BIN/gaintune" "${args[@]}" --out "$T/b.plain.csv" 2>/dev/null
"$BIN/gaintune" "${args[@]}" --set cost_budget=3 --out "$T/b.three.csv" 2>/dev/null
cmp -s "$T/b.plain.csv" "$T/b.three.csv" && ok "cost_budget=3 is the default: the values CSV is byte-identical" \
  || bad "cost_budget=3 is not the default"
"$BIN/gaintune" "${args[@]}" --set cost_budget=2 --out "$T/b.csv" --evals "$T/b.evals.csv" --stats "$T/b.stats.csv" 2>/dev/null
nb=$(awk -F, '$4 == "budget"' "$T/b.evals.csv" | wc -l)
awk -F, 'NR > 1 && $4 == "budget" { if (!($5 > 2 * $6) || !($9 < 200) || $3 == 1) bad = 1 } END { exit bad }' "$T/b.evals.csv" \
  && [ "$nb" -gt 0 ] && ok "cost_budget=2: $nb episodes stopped (status budget), each above 2 J_lqr, short of the horizon, never the initial policy" \
  || bad "cost_budget=2: budget rows wrong or none ($nb)" "$(grep budget "$T/b.evals.csv" | head -3)"
awk -F, 'NR == FNR { if (FNR > 1 && ($4 == "aborted" || $4 == "budget" || ($4 == "ok" && $5 > 3 * $6))) h++; next }
         FNR > 1 { s += $NF } END { exit h != s }' "$T/b.evals.csv" "$T/b.stats.csv" \
  && ok "cost_budget=2: budget stops count as hard episodes in the stats" || bad "cost_budget=2: hard count disagrees"
"$BIN/gaintune" bench disk --help >"$T/help" 2>&1; rc=$?
[ $rc -eq 0 ] && grep -q "none counts" "$T/help" && grep -q -- "--evals" "$T/help" \
  && ok "--help says which rejections count as episodes" || bad "--help lacks the hard-episode definition"
finish
