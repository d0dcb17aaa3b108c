#!/usr/bin/env bash
# End-to-end: gaintune lqr | sysid | domain on the built binary, including the refusals
# (malformed CSV named by file:line:col, unstabilisable systems). TAP output.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
G=${GAINTUNE:-build/bin/gaintune}
D=tests/data
T=$(mktemp -d /tmp/gt_sys_control.XXXXXX)
trap 'rm -rf "$T"' EXIT

# max relative difference between two numeric CSV files of the same shape
reldiff() {
  paste -d, "$1" "$2" | awk -F, '{ h = NF / 2; for (i = 1; i <= h; i++) { d = $i - $(i + h); if (d < 0) d = -d;
      s = $(i + h); if (s < 0) s = -s; if (s > m) m = s; if (d > e) e = d } }
      END { if (NR == 0) print 1; else print (m > 0 ? e / m : e) }'
}
# expect a failure whose stderr is one line containing $2
fails_with() {
  local name=$1 want=$2; shift 2
  "$@" >"$T/out" 2>"$T/err"; local rc=$?
  local lines; lines=$(wc -l <"$T/err")
  if [ $rc -ne 0 ] && [ "$lines" -eq 1 ] && grep -qF -- "$want" "$T/err"; then ok "$name"
  else bad "$name" "rc=$rc, stderr lines=$lines, want '$want'" "stderr: $(head -c 300 "$T/err")"; fi
}

# simulate x+ = A x + B u + sigma e (u ~ N(0,1)) for E episodes of L steps, blank line between
simulate() { # nx nu E L sigma seed "A row-major" "B row-major" [const_u2]
  awk -v nx="$1" -v nu="$2" -v E="$3" -v L="$4" -v sg="$5" -v seed="$6" -v As="$7" -v Bs="$8" -v cu="${9:-}" '
    function gauss() { return sqrt(-2 * log(1 - rand())) * cos(6.283185307179586 * rand()) }
    BEGIN { srand(seed); split(As, A, " "); split(Bs, B, " ");
      for (e = 0; e < E; e++) {
        if (e > 0) print "";
        for (i = 1; i <= nx; i++) x[i] = gauss();
        for (t = 0; t < L; t++) {
          for (j = 1; j <= nu; j++) u[j] = gauss();
          if (cu != "") u[2] = cu;
          line = ""; for (i = 1; i <= nx; i++) line = line sprintf("%.17g,", x[i]);
          for (j = 1; j <= nu; j++) line = line sprintf("%.17g%s", u[j], j < nu ? "," : "");
          print line;
          for (i = 1; i <= nx; i++) { v = sg * gauss();
            for (k = 1; k <= nx; k++) v += A[(i - 1) * nx + k] * x[k];
            for (j = 1; j <= nu; j++) v += B[(i - 1) * nu + j] * u[j];
            y[i] = v }
          for (i = 1; i <= nx; i++) x[i] = y[i] } } }'
}

[ -x "$G" ] || { bad "$G is built"; finish; }

# --- lqr against SciPy ---------------------------------------------------------------------
for s in singular_A stable_4x2 unstable_12x4 quad_hover_12x4_marginal; do
  if "$G" lqr --A $D/lqr_${s}_A.csv --B $D/lqr_${s}_B.csv --Q $D/lqr_${s}_Q.csv --R $D/lqr_${s}_R.csv \
       >"$T/K.csv" 2>"$T/err"; then
    e=$(reldiff "$T/K.csv" $D/lqr_${s}_K.csv)
    rows=$(wc -l <"$T/K.csv"); want=$(wc -l <$D/lqr_${s}_K.csv)
    if awk -v e="$e" 'BEGIN { exit !(e < 1e-8) }' && [ "$rows" -eq "$want" ]; then ok "lqr $s matches scipy (rel err $e)"
    else bad "lqr $s matches scipy" "rel err $e, rows $rows want $want"; fi
  else bad "lqr $s exits 0" "$(cat "$T/err")"; fi
done
printf '1.5,0\n0,0.5\n' >"$T/A.csv"; printf '0\n1\n' >"$T/B.csv"; printf '1,0\n0,1\n' >"$T/Q.csv"; printf '1\n' >"$T/R.csv"
fails_with "lqr refuses an unstabilisable system" "not stabilisable" \
  "$G" lqr --A "$T/A.csv" --B "$T/B.csv" --Q "$T/Q.csv" --R "$T/R.csv"
[ ! -s "$T/out" ] && ok "lqr prints no K for an unstabilisable system" || bad "lqr prints no K for an unstabilisable system"
printf '1,0,0,0\n0,1,0,0\n0,0,-1,0\n0,0,0,1\n' >"$T/Q4n.csv"
fails_with "lqr refuses an indefinite Q" "Q is not positive semidefinite" \
  "$G" lqr --A $D/lqr_stable_4x2_A.csv --B $D/lqr_stable_4x2_B.csv --Q "$T/Q4n.csv" --R $D/lqr_stable_4x2_R.csv
printf '1,0\n0,-1\n' >"$T/Qn.csv"
fails_with "lqr names a shape mismatch" "Q ($T/Qn.csv) is 2 x 2, expected 4 x 4" \
  "$G" lqr --A $D/lqr_stable_4x2_A.csv --B $D/lqr_stable_4x2_B.csv --Q "$T/Qn.csv" --R $D/lqr_stable_4x2_R.csv
printf '1.5,0\n0,zero\n' >"$T/Abad.csv"
fails_with "lqr names a non-numeric field" "$T/Abad.csv:2:3: field 2 is not a number: 'zero'" \
  "$G" lqr --A "$T/Abad.csv" --B "$T/B.csv" --Q "$T/Q.csv" --R "$T/R.csv"
printf '1.5,0\n0\n' >"$T/Acol.csv"
fails_with "lqr names a wrong column count" "$T/Acol.csv:2:2: expected 2 columns, found 1" \
  "$G" lqr --A "$T/Acol.csv" --B "$T/B.csv" --Q "$T/Q.csv" --R "$T/R.csv"
: >"$T/empty.csv"
fails_with "lqr names an empty file" "$T/empty.csv:1:1: empty file" \
  "$G" lqr --A "$T/A.csv" --B "$T/B.csv" --Q "$T/empty.csv" --R "$T/R.csv"
fails_with "lqr names a missing option" "missing --R" "$G" lqr --A "$T/A.csv" --B "$T/B.csv" --Q "$T/Q.csv"
fails_with "lqr names a missing file" "$T/nope.csv: cannot open" \
  "$G" lqr --A "$T/nope.csv" --B "$T/B.csv" --Q "$T/Q.csv" --R "$T/R.csv"

# --- sysid ------------------------------------------------------------------------------------
A3="0.9 0.2 0 -0.1 0.8 0.3 0.05 0 0.7"; B3="1 0 0.5 -0.4 0 0.8"
simulate 3 2 4 300 0.05 7 "$A3" "$B3" >"$T/log.csv"
if "$G" sysid --csv "$T/log.csv" --nx 3 --nu 2 --out "$T/model.txt" >"$T/AB.csv" 2>"$T/err"; then
  printf '0.9,0.2,0,1,0\n-0.1,0.8,0.3,0.5,-0.4\n0.05,0,0.7,0,0.8\n' >"$T/AB_true.csv"
  e=$(paste -d, "$T/AB.csv" "$T/AB_true.csv" | awk -F, '{ for (i = 1; i <= 5; i++) { d = $i - $(i + 5); if (d < 0) d = -d; if (d > m) m = d } } END { print m + 0 }')
  shape=$(awk -F, '{ print NF }' "$T/AB.csv" | sort -u | tr '\n' ' ')
  if [ "$(wc -l <"$T/AB.csv")" -eq 3 ] && [ "$shape" = "5 " ] && awk -v e="$e" 'BEGIN { exit !(e < 0.02) }'; then
    ok "sysid prints the MAP [A B] (3 x 5, max error $e)"
  else bad "sysid prints the MAP [A B]" "error $e, shape $shape"; fi
  check_cmd "sysid --out writes a model file" grep -q '^gaintune-mniw 1' "$T/model.txt"
else bad "sysid exits 0" "$(cat "$T/err")"; bad "sysid --out writes a model file"; fi
# episodes: joining the blank-separated episodes into one changes the estimate (a spanning transition)
grep -v '^$' "$T/log.csv" >"$T/joined.csv"
"$G" sysid --csv "$T/joined.csv" --nx 3 --nu 2 >"$T/ABj.csv" 2>/dev/null
if ! cmp -s "$T/AB.csv" "$T/ABj.csv"; then ok "a blank line starts a new episode"; else bad "a blank line starts a new episode"; fi
printf '1,2,3,4,5\n1,2,x3,4,5\n' >"$T/bad.csv"
fails_with "sysid names a non-numeric field" "$T/bad.csv:2:5: field 3 is not a number" \
  "$G" sysid --csv "$T/bad.csv" --nx 3 --nu 2
printf '1,2,3,4,5\n1,2,3,4\n' >"$T/bad.csv"
fails_with "sysid names a wrong column count" "$T/bad.csv:2:8: expected 5 columns (nx + nu), found 4" \
  "$G" sysid --csv "$T/bad.csv" --nx 3 --nu 2
fails_with "sysid names an empty file" "$T/empty.csv:1:1: empty file" "$G" sysid --csv "$T/empty.csv" --nx 3 --nu 2
head -3 "$T/log.csv" >"$T/short.csv"
fails_with "sysid refuses too few transitions" "too little data: 2 transitions for 5 regressors" \
  "$G" sysid --csv "$T/short.csv" --nx 3 --nu 2
simulate 3 2 2 200 0.05 8 "$A3" "$B3" 1.25 >"$T/const.csv"
fails_with "sysid refuses a constant input" "input u_2 is constant" "$G" sysid --csv "$T/const.csv" --nx 3 --nu 2
fails_with "sysid checks --nx" "--nx must be an integer in 1..12" "$G" sysid --csv "$T/log.csv" --nx 13 --nu 2

# --- domain -----------------------------------------------------------------------------------
printf '1,0,0\n0,1,0\n0,0,1\n' >"$T/Q3.csv"; printf '1,0\n0,1\n' >"$T/R2.csv"
dom() { "$G" domain --model "$T/model.txt" --Q "$T/Q3.csv" --R "$T/R2.csv" --samples 300 "$@"; }
if dom --kind pca --beta 0.5 --seed 3 >"$T/pca.txt" 2>"$T/err" && dom --kind indep --beta 0.5 --seed 3 >"$T/ind.txt" 2>>"$T/err"; then
  get() { awk -F, -v k="$2" '$1 == k { print $2 }' "$1"; }
  vp=$(get "$T/pca.txt" log10_volume); vi=$(get "$T/ind.txt" log10_volume)
  if awk -v a="$vp" -v b="$vi" 'BEGIN { exit !(a <= b) }'; then ok "PCA log10 volume $vp <= independence $vi"
  else bad "PCA volume <= independence volume" "pca $vp indep $vi"; fi
  [ "$(get "$T/pca.txt" D)" = 6 ] && [ "$(get "$T/pca.txt" d)" = 6 ] && ok "domain reports D = d = 6" || bad "domain reports D = d = 6"
  nc=$(awk -F, '$1 == "center" { print NF - 1 }' "$T/pca.txt"); na=$(grep -c '^axis,' "$T/pca.txt")
  [ "$nc" = 6 ] && [ "$na" = 6 ] && ok "domain prints the centre and 6 axes" || bad "domain prints the centre and 6 axes" "center $nc axes $na"
  acc=$(get "$T/pca.txt" accepted); rej=$(get "$T/pca.txt" rejected)
  [ $((acc + rej)) -eq 300 ] && ok "accepted + rejected = samples ($acc + $rej)" || bad "accepted + rejected = samples"
  dom --kind pca --beta 0.5 --seed 3 >"$T/pca2.txt" 2>/dev/null; dom --kind pca --beta 0.5 --seed 4 >"$T/pca3.txt" 2>/dev/null
  cmp -s "$T/pca.txt" "$T/pca2.txt" && ! cmp -s "$T/pca.txt" "$T/pca3.txt" && ok "domain is reproducible from --seed" || bad "domain is reproducible from --seed"
  # the box's centre is the LQR of the MAP model within the sampling spread
  awk -F, 'NR <= 3 { for (i = 1; i <= 3; i++) a[NR, i] = $i; b[NR, 1] = $4; b[NR, 2] = $5 }
      END { for (i = 1; i <= 3; i++) { printf "%.17g,%.17g,%.17g\n", a[i,1], a[i,2], a[i,3] > A; printf "%.17g,%.17g\n", b[i,1], b[i,2] > B } }' \
      A="$T/Amap.csv" B="$T/Bmap.csv" "$T/AB.csv"
  "$G" lqr --A "$T/Amap.csv" --B "$T/Bmap.csv" --Q "$T/Q3.csv" --R "$T/R2.csv" | tr '\n' ',' | sed 's/,$/\n/' >"$T/Kmap.csv"
  z=$(paste -d, "$T/Kmap.csv" <(awk -F, '$1 == "mean" { sub(/^mean,/, ""); print }' "$T/pca.txt") \
          <(awk -F, '$1 == "std" { sub(/^std,/, ""); print }' "$T/pca.txt") |
      awk -F, '{ for (i = 1; i <= 6; i++) { d = ($i - $(i + 6)) / $(i + 12); if (d < 0) d = -d; if (d > m) m = d } } END { print m }')
  awk -v z="$z" 'BEGIN { exit !(z < 0.5) }' && ok "mu_K is near the MAP LQR gain ($z sigma)" || bad "mu_K is near the MAP LQR gain" "$z sigma"
else for i in 1 2 3 4 5 6; do bad "domain runs" "$(cat "$T/err")"; done; fi
fails_with "domain checks --kind" "--kind must be indep or pca" dom --kind box --beta 0.5
# a posterior concentrated on an unstabilisable model: every sample is refused
cat >"$T/unstab.txt" <<'EOF'
gaintune-mniw 1
nx 2
nu 1
transitions 1000
nu_N 1004
M 2 3
1.5 0 0
0 0.5 1
V 3 3
1e-12 0 0
0 1e-12 0
0 0 1e-12
Psi 2 2
1e-9 0
0 1e-9
end
EOF
printf '1,0\n0,1\n' >"$T/Q2.csv"; printf '1\n' >"$T/R1.csv"
fails_with "domain reports an unstabilisable posterior with its counts" "only 0 of 50 samples gave a gain (rejected: not stabilisable 50)" \
  "$G" domain --model "$T/unstab.txt" --kind pca --beta 1 --samples 50 --Q "$T/Q2.csv" --R "$T/R1.csv"
sed 's/^0 1e-12 0$/0 1e-12/' "$T/unstab.txt" >"$T/broken.txt"
fails_with "domain names the bad line of a model file" "$T/broken.txt:11: block V row 2: expected 3 numbers" \
  "$G" domain --model "$T/broken.txt" --kind pca --beta 1 --samples 50 --Q "$T/Q2.csv" --R "$T/R1.csv"
fails_with "domain checks the weights' shape" "Q ($T/Q3.csv) is 3 x 3, expected 2 x 2" \
  "$G" domain --model "$T/unstab.txt" --kind pca --beta 1 --samples 50 --Q "$T/Q3.csv" --R "$T/R1.csv"

# --- 12 x 4 end to end ---------------------------------------------------------------------------
A12=$(awk 'BEGIN { srand(5); for (i = 0; i < 12; i++) for (j = 0; j < 12; j++) printf "%.6f ", (i == j ? 0.97 : 0) + (rand() - 0.5) * 0.06 }')
B12=$(awk 'BEGIN { srand(6); for (i = 0; i < 48; i++) printf "%.6f ", rand() - 0.5 }')
simulate 12 4 5 200 0.01 9 "$A12" "$B12" >"$T/log12.csv"
awk 'BEGIN { for (i = 0; i < 12; i++) { for (j = 0; j < 12; j++) printf "%s%s", (i == j ? 1 : 0), (j < 11 ? "," : "\n") } }' >"$T/Q12.csv"
printf '1,0,0,0\n0,1,0,0\n0,0,1,0\n0,0,0,1\n' >"$T/R4.csv"
if "$G" sysid --csv "$T/log12.csv" --nx 12 --nu 4 --out "$T/model12.txt" >/dev/null 2>"$T/err" &&
   "$G" domain --model "$T/model12.txt" --kind pca --beta 0.5 --samples 500 --Q "$T/Q12.csv" --R "$T/R4.csv" --time >"$T/pca12.txt" 2>"$T/time"; then
  d=$(awk -F, '$1 == "d" { print $2 }' "$T/pca12.txt")
  [ "$d" = 48 ] && ok "12 x 4 sysid -> PCA domain with 48 axes ($(cat "$T/time"))" || bad "12 x 4 PCA domain has 48 axes" "d = $d"
else bad "12 x 4 sysid -> domain" "$(cat "$T/err")"; fi

# --- sysid straight from an LCM log of rig_state_t (gaintune-sim --record) -------------------------
SIM=${GAINTUNE_SIM:-build/bin/gaintune-sim}
if [ -x "$SIM" ]; then
  "$SIM" --system disk --no-quantize --record "$T/disk.lcm" >/dev/null 2>&1
  "$SIM" --system disk --linearize --dt 0.01 | tr -s '\n' ',' >"$T/disk_true"
  if "$G" sysid --log "$T/disk.lcm" --nx 2 --nu 1 >"$T/disk_map" 2>"$T/err"; then
    # true [A B] flattened: A11 A12 A21 A22 B1 B2; MAP rows: A11 A12 B1 / A21 A22 B2
    worst=$(awk -F, 'NR == FNR { for (i = 1; i <= NF; i++) t[i] = $i; next }
                     { r = FNR; m[r, 1] = $1; m[r, 2] = $2; m[r, 3] = $3 }
                     END { e[1] = m[1,1] - t[1]; e[2] = m[1,2] - t[2]; e[3] = m[2,1] - t[3];
                           e[4] = m[2,2] - t[4]; e[5] = m[1,3] - t[5]; e[6] = m[2,3] - t[6];
                           w = 0; for (i = 1; i <= 6; i++) { a = e[i] < 0 ? -e[i] : e[i];
                           s = t[i] < 0 ? -t[i] : t[i]; if (s < 1) s = 1; if (a / s > w) w = a / s }
                           printf "%.4f", w }' "$T/disk_true" "$T/disk_map")
    awk -v w="$worst" 'BEGIN { exit !(w < 0.02) }' && ok "sysid --log on a recorded disk log recovers the ODE linearisation (worst rel. error $worst)" \
      || bad "sysid --log recovers the disk linearisation" "worst relative error $worst" "$(cat "$T/disk_map")"
  else bad "sysid --log on a recorded disk log" "$(cat "$T/err")"; fi
  fails_with "sysid --log names a file that is not an LCM log and the byte" "byte 0: not an LCM log" \
    "$G" sysid --log "$D/lqr_quad_hover_12x4_marginal_A.csv" --nx 2 --nu 1
  fails_with "sysid --log refuses dimensions other than the log's" "n_x = 2, n_u = 1" \
    "$G" sysid --log "$T/disk.lcm" --nx 4 --nu 1
  fails_with "sysid takes one source, not two" "exactly one of --csv" \
    "$G" sysid --log "$T/disk.lcm" --csv "$T/disk.lcm" --nx 2 --nu 1
  # gaintuned's [sysid] options on the command line
  "$G" sysid --log "$T/disk.lcm" --nx 2 --nu 1 --state-window 0.5,100 >/dev/null 2>"$T/err"; rc=$?
  outside=$(sed -n 's/.*; \([0-9]*\) transitions outside the state window).*/\1/p' "$T/err")
  [ "$rc" -ne 0 ] && [ "${outside:-0}" -gt 0 ] && grep -q "the state window skipped some" "$T/err" &&
    ok "sysid --state-window skips the transitions outside it ($outside) and says so when too few remain" ||
    bad "sysid --state-window" "rc=$rc" "$(cat "$T/err")"
  fails_with "sysid --state-window takes one number per state" "--state-window needs 2 numbers" \
    "$G" sysid --log "$T/disk.lcm" --nx 2 --nu 1 --state-window 1,2,3
  fails_with "sysid --dt must be a period > 0" "--dt must be > 0" \
    "$G" sysid --log "$T/disk.lcm" --nx 2 --nu 1 --dt -0.01
  fails_with "sysid --rig-id reads that rig only" " of other rigs)" \
    "$G" sysid --log "$T/disk.lcm" --nx 2 --nu 1 --rig-id 7
  fails_with "sysid --dt is an option of --log, not --csv" "are options of --log" \
    "$G" sysid --csv "$T/log.csv" --nx 3 --nu 2 --dt 0.01
  printf '[rig]\nnx = 2\nbogus = 1\n' > "$T/bad.ini"
  fails_with "sysid --config names the config's fault by file and line" "bad.ini:3: unknown key [rig] bogus" \
    "$G" sysid --config "$T/bad.ini"
fi

finish
