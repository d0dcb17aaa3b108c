#!/usr/bin/env bash
# Crash safety: kill -9 gaintuned at ten random points of a session against gaintune-rig
# --device sim:furuta, restarting it each time. Transport: serial over ptys through
# gaintune-relay with no faults — the relay's pty endpoint survives its peer (the daemon) being
# killed and reopening it, while the rig keeps its own link. The final journal must hold every
# evaluation exactly once, with strictly increasing sequence numbers, and the session completes.
# A kill while a record is half-written leaves a torn last line: the next start drops it.
# First the recording: gaintuned runs the closed-loop excitation through the link; a kill -9
# and a SIGTERM in the middle of it leave no log (only LOG.part), the rig goes SAFE, and the
# next start records again with new sequences; the kills then land in the tuning session.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
# Diagnostic only: GT_REC_FLAGS=--no-quantize records true states beforehand (gaintune-sim
# --record) and skips the recording phase.
REC_FLAGS=${GT_REC_FLAGS:-}
SIM_FLAGS=${GT_SIM_FLAGS:-}
OUT=$(mktemp -d /tmp/gt_sys_daemon_crash.XXXXXX)
SIM=""; RELAY=""
cleanup() { [ -n "$RELAY" ] && kill -TERM "$RELAY" 2>/dev/null; [ -n "$SIM" ] && kill -TERM "$SIM" 2>/dev/null; wait 2>/dev/null; [ -n "${GT_KEEP:-}" ] || rm -rf "$OUT"; }
trap cleanup EXIT
PORT=$(private_port 7919)
URL=$(lcm_url "$PORT")
EVALS=${GT_SYS_EVALS:-24}
SEED=${GT_SYS_SEED:-$$}
RANDOM=$SEED
echo "# seed $SEED (GT_SYS_SEED=$SEED reproduces the kill times)"
CFG=$OUT/furuta.ini
sed -e "s#^link = .*#link = serial://$OUT/host.pty?baud=115200#" -e "s#^log = .*#log = $OUT/sysid.lcm#" \
    -e "s#^path = .*#path = $OUT/j.journal#" -e "/^plot = /d" \
    -e "s#^best_k = .*#best_k = $OUT/best.csv#" -e "s#^status_url = .*#status_url = $URL#" \
    -e "s#^gain = .*#gain = $OUT/K_nominal.csv#" \
    -e "s#^evaluations = .*#evaluations = $EVALS#" -e "s#^horizon = .*#horizon = ${GT_SYS_HORIZON:-250}#" \
    configs/furuta_lcm.ini > "$CFG"


"$BIN/gaintune-sim" --system furuta --lqr > "$OUT/K_nominal.csv"
if [ -n "$REC_FLAGS" ]; then
  "$BIN/gaintune-sim" --system furuta $REC_FLAGS --record "$OUT/sysid.lcm" > "$OUT/record.out" 2>&1
  check "diagnostic: system-ID log recorded beforehand ($REC_FLAGS)" '[ -s "$OUT/sysid.lcm" ]'
fi
"$BIN/gaintune-rig" --device sim:furuta --homing teleport $SIM_FLAGS --link "pty://$OUT/rig.pty" --realtime > "$OUT/sim.out" 2>&1 &
SIM=$!
for _ in $(seq 50); do [ -e "$OUT/rig.pty" ] && break; sleep 0.1; done
"$BIN/gaintune-relay" --from "pty://$OUT/host.pty" --to "serial://$OUT/rig.pty?baud=115200" > "$OUT/relay.out" 2>&1 &
RELAY=$!
for _ in $(seq 50); do [ -e "$OUT/host.pty" ] && break; sleep 0.1; done

LOG=$OUT/sysid.lcm
if [ -z "$REC_FLAGS" ]; then
  # kill -9 mid-recording (5 experiments of 1.14 s at real time take > 5.7 s)
  "$BIN/gaintuned" --config "$CFG" > "$OUT/rk.out" 2> "$OUT/rk.err" &
  D=$!
  sleep 2.5
  kill -9 "$D"; wait "$D" 2>/dev/null
  check "kill -9 mid-recording leaves no log, only the partial $LOG.part ($(grep -c "^excite " "$OUT/rk.out") experiments done)" \
    '[ ! -e "$LOG" ] && [ -s "$LOG.part" ] && [ ! -e "$OUT/j.journal" ]'
  # SIGTERM mid-recording: heartbeats stop (the rig's watchdog ends the experiment), SAFE, exit 0
  "$BIN/gaintuned" --config "$CFG" > "$OUT/rt.out" 2> "$OUT/rt.err" &
  D=$!
  sleep 2.5
  kill -TERM "$D"; wait "$D"; trc=$?
  check "SIGTERM mid-recording: exit 0, rig SAFE confirmed, no log (exit $trc: $(tail -n 1 "$OUT/rt.err"))" \
    '[ "$trc" -eq 0 ] && grep -q "stopped by SIGTERM" "$OUT/rt.err" && grep -q "SAFE mode confirmed" "$OUT/rt.err" && [ ! -e "$LOG" ]'
  # the next start records all of it; stop it once the journal names the log
  "$BIN/gaintuned" --config "$CFG" > "$OUT/rec.out" 2> "$OUT/rec.err" &
  D=$!
  for _ in $(seq 200); do journal_dump "$OUT/j.journal" 2>/dev/null | grep -q "^S " && break; sleep 0.1; done
  kill -TERM "$D"; wait "$D"
  check "a restart records the whole experiment again ($(grep -c "^excite " "$OUT/rec.out") experiments; seqs $(sed -n 's/^excite [0-9]*\/[0-9]* seq=\([0-9]*\) .*/\1/p' "$OUT/rec.out" | tr "\n" " "))" \
    '[ -s "$LOG" ] && [ "$(grep -c "^excite " "$OUT/rec.out")" -eq "$(sed -n "s/^experiments = //p" "$CFG")" ]'
  first_rec_seq=$(sed -n 's/^excite 1\/[0-9]* seq=\([0-9]*\) .*/\1/p' "$OUT/rec.out")
  last_killed_seq=$(cat "$OUT/rk.out" "$OUT/rt.out" | sed -n 's/^excite [0-9]*\/[0-9]* seq=\([0-9]*\) .*/\1/p' | sort -n | tail -1)
  check "its sequences are above the interrupted recordings' (first $first_rec_seq > ${last_killed_seq:-none})" \
    '[ -n "$first_rec_seq" ] && [ "$first_rec_seq" -gt "${last_killed_seq:-0}" ]'
fi

# SIGTERM mid-session: the current write finishes, heartbeats stop, the rig enters SAFE, exit 0
"$BIN/gaintuned" --config "$CFG" --quiet > "$OUT/term.out" 2> "$OUT/term.err" &
D=$!
sleep 1.6
kill -TERM "$D"
wait "$D"; trc=$?
check "SIGTERM: exit 0 with the reason, rig in SAFE confirmed (exit $trc: $(tail -n 1 "$OUT/term.err"))" \
  '[ "$trc" -eq 0 ] && grep -q "stopped by SIGTERM" "$OUT/term.err" && grep -q "SAFE mode confirmed" "$OUT/term.err"'

kills=0
for i in $(seq 1 10); do
  "$BIN/gaintuned" --config "$CFG" --quiet > "$OUT/d$i.out" 2> "$OUT/d$i.err" &
  D=$!
  # a random point 0.2 .. 3.7 s into this run: start-up, waiting for the rig, intent written,
  # gains in flight, episode running, report received, record being written
  ms=$((200 + RANDOM % 3500))
  sleep "$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))"
  if kill -9 "$D" 2>/dev/null; then kills=$((kills + 1)); fi
  wait "$D" 2>/dev/null
  evals=$(journal_dump "$OUT/j.journal" 2>/dev/null | grep -c "^E ")
  echo "# kill $i after ${ms} ms: $evals evaluations journaled"
done
check "ten kill -9 at random points ($kills landed while running)" '[ "$kills" -eq 10 ]'

timeout 150 "$BIN/gaintuned" --config "$CFG" > "$OUT/final.out" 2> "$OUT/final.err"
rc=$?
check "the resumed session completes (exit $rc)" '[ "$rc" -eq 0 ]'
check "final line reports $EVALS evaluations" 'tail -n 1 "$OUT/final.out" | grep -Eq "$(summary_re "$EVALS")"'
J=$OUT/j.journal
check "every evaluation exactly once, in order" \
  '[ "$(journal_dump "$J" | grep "^E " | sed "s/.* eval=\([0-9]*\) .*/\1/" | tr "\n" " ")" = "$(seq -s " " 1 "$EVALS") " ]'
check "sent evaluations have distinct, increasing sequences (no report counted twice)" \
  'journal_dump "$J" | grep "^E " | sed "s/.* seq=\([0-9]*\) .*/\1/" | grep -v "^0$" | awk "NR>1 && \$1<=p {exit 1} {p=\$1}"'
check "intents without an evaluation were re-requested with new sequences" \
  '[ "$(journal_dump "$J" | grep -c "^I ")" -ge "$(journal_dump "$J" | grep "^E " | grep -vc " seq=0 ")" ]'
check "the journal ends with the session's end record" 'journal_dump "$J" | tail -n 1 | grep -q "^X "'
check "one S record names the log, kept through every restart" \
  '[ "$(journal_dump "$J" | grep -c "^S ")" -eq 1 ] && { [ -n "$REC_FLAGS" ] || journal_dump "$J" | grep -q "^S recorded=1 "; }'
check "every line of the journal carries a valid record (no torn line left)" \
  'journal_dump "$J" > /dev/null 2> "$OUT/dump.err" && [ ! -s "$OUT/dump.err" ]'
[ $failed -eq 0 ] || { echo "# final stderr:"; sed 's/^/# /' "$OUT/final.err"; }
exit $failed
