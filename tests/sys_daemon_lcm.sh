#!/usr/bin/env bash
# Sim-in-the-loop: a whole tuning session over real LCM on loopback — gaintune-rig
# --device sim:furuta (the Qube Furuta, encoders and the firmware's estimator) is the rig,
# gaintuned the tuner: it runs the closed-loop excitation on the rig through the link ([sysid]
# record = true), records the rig_state_t stream into the system-ID log, identifies from it and
# tunes. Also `make run` (with --run): the full 20-evaluation session of configs/furuta_lcm.ini
# on the project's default URL, the rig homing physically (the pendulum starts hanging), outputs
# left in build/run/; it prints the rig's line and the final line again at the end.
#
# Test mode: a private port (no other run on this machine hears it), 6 evaluations, a temp dir;
# checks the recording (every experiment, the log replays through lcm-logplayer), the final
# line, the journal (every evaluation once, increasing sequences above the experiments'), the
# best-K CSV and the PNG, and that both processes stop cleanly (SIGTERM to the rig, exit 0).
# The test teleports (--homing teleport): faster, and bit-exact episodes.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
# Diagnostic only: GT_REC_FLAGS=--no-quantize records the log beforehand from true states
# (`gaintune-sim --record`), which no real rig can give; by default gaintuned records it.
REC_FLAGS=${GT_REC_FLAGS:-}
SIM_FLAGS=${GT_SIM_FLAGS:-}
MODE=test
[ "${1:-}" = "--run" ] && MODE=run
t0=$(date +%s.%N)

if [ "$MODE" = run ]; then
  OUT=build/run
  mkdir -p "$OUT"
  CFG=$OUT/furuta_lcm.ini
  cp configs/furuta_lcm.ini "$CFG"
  URL="udpm://239.255.76.67:7667?ttl=0"
  LOG=$OUT/furuta_sysid.lcm
  JOURNAL=$OUT/furuta.journal
  PNG=$OUT/furuta_convergence.png
  BESTK=$OUT/furuta_best_K.csv
  KNOM=$OUT/furuta_K_nominal.csv
  EVALS=20
  # a fresh session every time: an old journal would be resumed (or refused after a change)
  rm -f "$JOURNAL" "$PNG" "$BESTK" "$LOG"
else
  OUT=$(mktemp -d /tmp/gt_sys_daemon_lcm.XXXXXX)
  trap 'rm -rf "$OUT"' EXIT
  PORT=$(private_port)
  URL=$(lcm_url "$PORT")
  LOG=$OUT/sysid.lcm
  JOURNAL=$OUT/j.journal
  PNG=$OUT/conv.png
  BESTK=$OUT/best.csv
  KNOM=$OUT/K_nominal.csv
  EVALS=${GT_SYS_EVALS:-6}
  CFG=$OUT/furuta.ini
  sed -e "s#^link = .*#link = lcm://$URL#" \
      -e "s#^log = .*#log = $LOG#" \
      -e "s#^path = .*#path = $JOURNAL#" \
      -e "s#^plot = .*#plot = $PNG#" \
      -e "s#^best_k = .*#best_k = $BESTK#" -e "s#^gain = .*#gain = $KNOM#" \
      -e "s#^status_url = .*#status_url = $URL#" \
      -e "s#^evaluations = .*#evaluations = $EVALS#" -e "s#^horizon = .*#horizon = ${GT_SYS_HORIZON:-250}#" \
      configs/furuta_lcm.ini > "$CFG"
fi


for b in gaintune-sim gaintune-rig gaintuned gaintune; do
  [ -x "$BIN/$b" ] || { bad "$BIN/$b not built"; finish; }
done

# 1. the dither gain of the closed-loop excitation: the rig's balance controller (the nominal
# LQR of the true linearisation; on a Qube, the balance gain it already runs)
"$BIN/gaintune-sim" --system furuta $SIM_FLAGS --lqr > "$KNOM"
if [ -n "$REC_FLAGS" ] && [ ! -s "$LOG" ]; then
  echo "# diagnostic: recording the system-ID log beforehand with gaintune-sim --record $REC_FLAGS"
  "$BIN/gaintune-sim" --system furuta $REC_FLAGS --record "$LOG" > "$OUT/record.out" 2>&1
  check "gaintune-sim --record wrote an LCM log" '[ -s "$LOG" ]'
fi

# eta's reference, as on a Qube: no [task] lqr_cost, so gaintuned measures the rig's balance gain
# (the nominal LQR, [sysid] gain) as evaluation 0 and confirms it with the best's candidates.
# For the reader, one episode of it through the firmware controller (encoders, estimator):
JLQR=$("$BIN/gaintune-sim" --system furuta $SIM_FLAGS --episode --gains "$KNOM" | sed -n 's/^cost=\([^ ]*\) .*/\1/p')
[ "$MODE" = run ] && [ -n "${JLQR:-}" ] && echo "# J_LQR (one episode of the nominal LQR on the simulated plant, teleported) = $JLQR"

# 2. the rig, 3. the tuner
# make run homes physically as on hardware (the pendulum starts hanging: swing-up, catch, arm
# to x0, hold between episodes); the test teleports, for speed and bit-exact episodes
RIG_HOMING="--homing teleport"; [ "$MODE" = run ] && RIG_HOMING="--homing physical"
RELAY=""
if [ -n "${GT_RUN_RELAY:-}" ]; then
  # Optional: the rig behind a fault-free gaintune-relay, the simulator on a pty (the serial
  # path a real Qube with a USB-serial controller takes), bridged onto LCM.
  "$BIN/gaintune-rig" --device sim:furuta $RIG_HOMING $SIM_FLAGS --link "pty://$OUT/rig.pty" --realtime > "$OUT/sim.out" 2>&1 &
  SIM=$!
  for _ in $(seq 50); do [ -e "$OUT/rig.pty" ] && break; sleep 0.1; done
  "$BIN/gaintune-relay" --from "lcm://$URL" --to "serial://$OUT/rig.pty?baud=115200" > "$OUT/relay.out" 2>&1 &
  RELAY=$!
  echo "# rig: gaintune-rig on $OUT/rig.pty behind gaintune-relay on lcm://$URL"
else
  "$BIN/gaintune-rig" --device sim:furuta $RIG_HOMING $SIM_FLAGS --link "lcm://$URL" --realtime > "$OUT/sim.out" 2>&1 &
  SIM=$!
fi
# a monitor on the same LCM URL sees the tuner status (and lcm-spy would)
MON=""
if [ -x "$BIN/gaintune-linkcat" ]; then
  "$BIN/gaintune-linkcat" --url "lcm://$URL" --role monitor --recv --print > "$OUT/monitor.out" 2>&1 &
  MON=$!
fi
if [ "$MODE" = test ]; then
  # gaintune record captures the rig_state_t stream of a rig from the link into an LCM log
  rec=$("$BIN/gaintune" record --link "lcm://$URL" --out "$OUT/rec.lcm" --samples 50 2>&1)
  check "gaintune record: $rec" '[[ "$rec" =~ ^recorded\ 50\ rig_state_t ]] && [ -s "$OUT/rec.lcm" ] && [ ! -e "$OUT/rec.lcm.part" ]'
fi
DAEMON_ARGS=(--config "$CFG")
if [ "$MODE" = run ]; then
  # 20 evaluations, the nominal gain and 9 confirmation episodes of 5 s, each homed physically
  timeout 330 "$BIN/gaintuned" "${DAEMON_ARGS[@]}" | tee "$OUT/gaintuned.out"
  rc=${PIPESTATUS[0]}
else
  timeout 240 "$BIN/gaintuned" "${DAEMON_ARGS[@]}" > "$OUT/gaintuned.out" 2> "$OUT/gaintuned.err"
  rc=$?
fi
if [ -n "$RELAY" ]; then kill -TERM "$RELAY" 2>/dev/null; wait "$RELAY"; relay_rc=$?; fi
kill -TERM "$SIM" 2>/dev/null
wait "$SIM"; sim_rc=$?
if [ "$MODE" = run ]; then  # the rig's line (reset, homing, loop timing), then the final line again
  grep "^gaintune-rig: rig " "$OUT/sim.out" | tail -1 | sed 's/^gaintune-rig: //'
  tail -n 1 "$OUT/gaintuned.out"
fi
[ -n "$MON" ] && { kill -TERM "$MON" 2>/dev/null; wait "$MON" 2>/dev/null; }

check "gaintuned exit status 0 (got $rc)" '[ "$rc" -eq 0 ]'
if [ -z "$REC_FLAGS" ]; then
  NEXP=$(sed -n 's/^experiments = //p' "$CFG")
  check "gaintuned ran all $NEXP experiments on the rig through the link and recorded them" \
    '[ "$(grep -c "^excite [0-9]*/$NEXP seq=" "$OUT/gaintuned.out")" -eq "$NEXP" ] && [ -s "$LOG" ] && [ ! -e "$LOG.part" ]'
  check "the journal names the recorded log (S record, recorded=1)" \
    'journal_dump "$JOURNAL" | grep -q "^S recorded=1 experiments=$NEXP "'
  # the encoder log (velocities rebuilt) is calibrated: c printed and journaled, the same value
  C=$(journal_dump "$JOURNAL" | sed -n 's/^C c=\([^ ]*\) source=calibrated .*/\1/p')
  check "the posterior scale calibrated on the recorded log, printed and journaled (c=${C:-?})" \
    '[ -n "$C" ] && grep -q "^posterior scale c=$(printf %.6g "$C") (calibrated), coverage " "$OUT/gaintuned.out"'
  SLAST=$(journal_dump "$JOURNAL" | sed -n 's/^S .* seq_last=\([0-9]*\) .*/\1/p')
  check "gains sequences continue above the experiments' (last excite seq ${SLAST:-?})" \
    '[ -n "$SLAST" ] && [ "$(journal_dump "$JOURNAL" | grep "^E " | sed "s/.* seq=\([0-9]*\) .*/\1/" | grep -v "^0$" | head -1)" -gt "$SLAST" ]'
  if [ "$MODE" = test ] && command -v lcm-logplayer > /dev/null && [ -x "$BIN/gaintune-linkcat" ]; then
    # the recorded log is an lcm-logger log: lcm-logplayer replays it, a monitor decodes it
    RURL=$(lcm_url $((PORT + 1)))
    "$BIN/gaintune-linkcat" --url "lcm://$RURL" --role monitor --recv --print > "$OUT/replay.out" 2>&1 &
    RMON=$!
    sleep 0.3
    timeout 30 lcm-logplayer -s 4 -l "$RURL" "$LOG"
    sleep 0.3
    kill -TERM "$RMON" 2>/dev/null; wait "$RMON" 2>/dev/null
    NREC=$(sed -n 's/^sysid: \([0-9]*\) rig_state_t of .*/\1/p' "$OUT/gaintuned.out")
    NPLAY=$(grep -c "^GT_RIG_STATE" "$OUT/replay.out")
    check "lcm-logplayer replays the recorded log: $NPLAY of $NREC rig_state_t decoded by a monitor" \
      '[ -n "$NREC" ] && [ "$NPLAY" -ge $((NREC * 95 / 100)) ] && grep -q "^GT_EXCITE" "$OUT/replay.out"'
  fi
fi
check "gaintune-rig stopped cleanly on SIGTERM (status $sim_rc)" '[ "$sim_rc" -eq 0 ]'
[ -n "$RELAY" ] && check "gaintune-relay stopped cleanly on SIGTERM (status $relay_rc)" '[ "$relay_rc" -eq 0 ]'
last=$(tail -n 1 "$OUT/gaintuned.out")
check "final line is best_cost=… best_episodes=3 … eta=… evaluations=$EVALS hard=… ($last)" \
  'grep -Eq "$(summary_re "$EVALS")" <<< "$last" && [[ "$last" == *" best_episodes=3 "* ]]'
check "one progress line per evaluation" \
  '[ "$(grep -c "^eval [0-9]*/$EVALS " "$OUT/gaintuned.out")" -eq "$EVALS" ]'
check "journal holds every evaluation exactly once" \
  '[ "$(journal_dump "$JOURNAL" | grep -c "^E ")" -eq "$EVALS" ] && [ "$(journal_dump "$JOURNAL" | grep "^E " | sed "s/.* eval=\([0-9]*\) .*/\1/" | sort -n | uniq | wc -l)" -eq "$EVALS" ]'
check "sent evaluations have strictly increasing sequence numbers" \
  'journal_dump "$JOURNAL" | grep "^E " | sed "s/.* seq=\([0-9]*\) .*/\1/" | grep -v "^0$" | awk "NR>1 && \$1<=p {exit 1} {p=\$1}"'
if [ -n "$MON" ]; then
  check "tuner status on LCM every iteration ($(grep -c '^GT_TUNER_STATUS' "$OUT/monitor.out") messages)" \
    '[ "$(grep -c "^GT_TUNER_STATUS" "$OUT/monitor.out")" -ge "$EVALS" ]'
fi
if [ "$MODE" = test ] && [ -z "$REC_FLAGS" ]; then
  # The README's inspection commands on the log gaintuned recorded identify the model gaintuned
  # identified: the same feeder and [sysid] options give the same transitions and the same MAP
  # (its LQR gain equals the one gaintuned printed), from the config or from the options.
  NX=$(sed -n 's/^nx = //p' "$CFG"); NU=$(sed -n 's/^nu = //p' "$CFG")
  "$BIN/gaintune" sysid --config "$CFG" --out "$OUT/model.txt" > "$OUT/map.csv" 2> "$OUT/sysid.err"
  src=$?
  dline=$(grep "^sysid: [0-9]* transitions in " "$OUT/gaintuned.out")
  dcount=$(sed -n 's/^sysid: \([0-9]* transitions in [0-9]* episodes\) from [^ ]* \((.*window)\); MAP .*/\1 \2/p' <<< "$dline")
  ccount=$(sed -n 's/^gaintune sysid: [^ ]*: \([0-9]* transitions in [0-9]* episodes\) \((.*window)\); .*/\1 \2/p' "$OUT/sysid.err")
  check "gaintune sysid --config reads the recorded log as gaintuned did (${ccount:-?})" \
    '[ "$src" -eq 0 ] && [ -n "$dcount" ] && [ "$ccount" = "$dcount" ]'
  cut -d, -f1-"$NX" "$OUT/map.csv" > "$OUT/A.csv"
  cut -d, -f$((NX + 1))- "$OUT/map.csv" > "$OUT/B.csv"
  dK=$(sed -n 's/.* MAP LQR rho=[^ ]* K=\[\(.*\)\]$/\1/p' <<< "$dline")
  cK=$("$BIN/gaintune" lqr --A "$OUT/A.csv" --B "$OUT/B.csv" --config "$CFG" | tr ',' '\n' | xargs printf '%.6g, ')
  check "its MAP's LQR gain is gaintuned's MAP LQR K=[${dK:-?}]" '[ -n "$dK" ] && [ "${cK%, }" = "$dK" ]'
  DT=$(sed -n 's/^dt = //p' "$CFG")
  WIN=$(sed -n 's/^state_window = \[\(.*\)\]$/\1/p' "$CFG" | tr -d ' ')
  RIG=$(sed -n 's/^rig_id = //p' "$CFG")
  "$BIN/gaintune" sysid --log "$LOG" --nx "$NX" --nu "$NU" --dt "$DT" --state-window "$WIN" --rig-id "$RIG" \
    --out "$OUT/model_opts.txt" > /dev/null 2>&1
  check "gaintune sysid --log with [sysid]'s dt, state_window and the rig id writes the same model file" \
    'cmp -s "$OUT/model.txt" "$OUT/model_opts.txt"'
  derr=$("$BIN/gaintune" sysid --log "$LOG" --nx "$NX" --nu "$NU" 2>&1 >/dev/null)
  check "without dt, the log's wall-clock stamps are refused, pointing at --dt" \
    '[[ "$derr" == *"uneven clock"*"--dt"* ]]'
  "$BIN/gaintune" domain --config "$CFG" --model "$OUT/model.txt" > "$OUT/domain.csv" 2> "$OUT/domain.err"
  drc=$?
  ddim=$(sed -n 's/^domain: .*, \([0-9]*\) search dimensions for .*/\1/p' "$OUT/gaintuned.out")
  check "gaintune domain --config: [sysid] model_samples, a PCA box of gaintuned's ${ddim:-?} dimensions" \
    '[ "$drc" -eq 0 ] && grep -qx "kind,pca" "$OUT/domain.csv" && grep -qx "samples,$(sed -n "s/^model_samples = //p" "$CFG")" "$OUT/domain.csv" && grep -qx "d,$ddim" "$OUT/domain.csv"'
fi
if [ "$MODE" = test ]; then
  # gaintune journal: a corrupted record is refused naming the file and its byte; a torn tail is
  # skipped with a note, the records before it printed
  cp "$JOURNAL" "$OUT/bad.journal"
  sline=$(grep -n "^GTJ1 S " "$OUT/bad.journal" | cut -d: -f1)
  soff=$(head -n $((sline - 1)) "$OUT/bad.journal" | wc -c)
  sed -i "${sline}s/recorded=1/recorded=0/" "$OUT/bad.journal"
  jerr=$("$BIN/gaintune" journal "$OUT/bad.journal" 2>&1 >/dev/null); jrc=$?
  check "gaintune journal refuses a corrupted record, naming the file and its byte ($jerr)" \
    '[ "$jrc" -eq 1 ] && [[ "$jerr" == *"$OUT/bad.journal: byte $soff: checksum mismatch"* ]]'
  cp "$JOURNAL" "$OUT/torn.journal"; printf 'GTJ1 E eval=99 se' >> "$OUT/torn.journal"
  jerr=$("$BIN/gaintune" journal "$OUT/torn.journal" 2>&1 >"$OUT/torn.dump"); jrc=$?
  check "gaintune journal skips a torn tail with a note, every record before it printed" \
    '[ "$jrc" -eq 0 ] && [[ "$jerr" == *"torn last record (17 bytes) skipped"* ]] && [ "$(wc -l < "$OUT/torn.dump")" -eq "$(wc -l < "$JOURNAL")" ]'
fi
check "best K written (1 row of 4)" '[ "$(awk -F, "{print NF}" "$BESTK")" = 4 ]'
check "PNG of the convergence" '[ -s "$PNG" ] && head -c 8 "$PNG" | od -An -tx1 | grep -q "89 50 4e 47"'

if [ "$MODE" = run ]; then
  t1=$(date +%s.%N)
  printf 'make run: %.1f s wall; outputs: %s %s %s\n' "$(awk -v a="$t0" -v b="$t1" 'BEGIN{print b-a}')" "$JOURNAL" "$BESTK" "$PNG"
  [ $failed -eq 0 ] || { echo "make run: checks failed (see above)"; exit 1; }
else
  [ $failed -eq 0 ] || { echo "# gaintuned stderr:"; sed 's/^/# /' "$OUT/gaintuned.err"; echo "# sim:"; tail -5 "$OUT/sim.out" | sed 's/^/# /'; }
fi
exit $failed
