#!/usr/bin/env bash
# Link faults: gaintuned ↔ gaintune-relay ↔ gaintune-rig (sim:furuta) over serial (pty pairs). The relay
# drops, duplicates, corrupts (one flipped bit) and delays serial frames in both directions.
# gaintuned first runs the closed-loop excitation through it and records the system-ID log
# (lost rig_state_t frames split the experiments into shorter episodes; the log still
# identifies), then tunes. Checks: the session completes; the rig ran every experiment and
# every sent evaluation exactly once (re-sent excite and gains messages are duplicates);
# every evaluation is journaled exactly once (duplicated and late reports are never counted
# twice); sent sequences increase; and no corrupted gain was applied: the simulator runs
# noise-free (encoders and estimator on, deterministic), so an episode's cost is a function of K
# alone, and every journaled cost equals an offline rerun of the journaled K through the same
# firmware controller (`gaintune-sim --episode`), to the last bit.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
OUT=$(mktemp -d /tmp/gt_sys_daemon_faults.XXXXXX)
SIM=""; RELAY=""
cleanup() {
  [ -n "$RELAY" ] && kill -TERM "$RELAY" 2>/dev/null
  [ -n "$SIM" ] && kill -TERM "$SIM" 2>/dev/null
  wait 2>/dev/null; [ -n "${GT_KEEP:-}" ] || rm -rf "$OUT"
}
trap cleanup EXIT
SIM_FLAGS="--noise 0"
EVALS=${GT_SYS_EVALS:-4}
for b in gaintune-sim gaintune-rig gaintuned gaintune-relay; do
  [ -x "$BIN/$b" ] || { bad "$BIN/$b not built"; finish; }
done

"$BIN/gaintune-sim" --system furuta --lqr > "$OUT/K_nominal.csv"
CFG=$OUT/faults.ini
# the task's own horizon (5 s), so the offline rerun below is the same episode. The system-ID log
# is recorded through the same faults (a sixth of its ticks lost), and now and then its MAP LQR
# aborts: a fixed penalty keeps the session going then, since what is under test is the link.
sed -e "s#^penalty = .*#penalty = 400#" -e "s#^link = .*#link = serial://$OUT/host.pty?baud=115200#" -e "s#^log = .*#log = $OUT/sysid.lcm#" \
    -e "s#^path = .*#path = $OUT/j.journal#" -e "/^plot = /d" -e "/^status_url = /d" \
    -e "s#^best_k = .*#best_k = $OUT/best.csv#" -e "s#^evaluations = .*#evaluations = $EVALS#" \
    -e "s#^gain = .*#gain = $OUT/K_nominal.csv#" \
    -e "s#^ack_timeout_ms = .*#ack_timeout_ms = 400#" -e "s#^report_timeout_ms = .*#report_timeout_ms = 8000#" \
    -e "s#^retries = .*#retries = 6#" configs/furuta_lcm.ini > "$CFG"

"$BIN/gaintune-rig" --device sim:furuta --homing teleport $SIM_FLAGS --link "pty://$OUT/rig.pty" --realtime > "$OUT/sim.out" 2>&1 &
SIM=$!
for _ in $(seq 50); do [ -e "$OUT/rig.pty" ] && break; sleep 0.1; done
"$BIN/gaintune-relay" --from "pty://$OUT/host.pty" --to "serial://$OUT/rig.pty?baud=115200" \
  --drop 0.03 --dup 0.05 --corrupt 0.15 --delay-ms 15 --seed "${GT_SYS_SEED:-7}" > "$OUT/relay.out" 2>&1 &
RELAY=$!
for _ in $(seq 50); do [ -e "$OUT/host.pty" ] && break; sleep 0.1; done

timeout 150 "$BIN/gaintuned" --config "$CFG" > "$OUT/d.out" 2> "$OUT/d.err"
rc=$?
kill -TERM "$RELAY"; wait "$RELAY"; RELAY=""
kill -TERM "$SIM"; wait "$SIM"; SIM=""
J=$OUT/j.journal
check "the session completes through the faults (exit $rc)" '[ "$rc" -eq 0 ]'
NEXP=$(sed -n 's/^experiments = //p' "$CFG")
check "gaintuned recorded the $NEXP experiments through the faults ($(sed -n 's/^sysid: \([0-9]*\) trans.*episodes.*/\1 transitions/p' "$OUT/d.out"))" \
  '[ "$(grep -c "^excite [0-9]*/$NEXP seq=" "$OUT/d.out")" -eq "$NEXP" ] && journal_dump "$OUT/j.journal" | grep -q "^S recorded=1 experiments=$NEXP "'
accepted=$(sed -n 's/.*stopped: \([0-9]*\) accepted.*/\1/p' "$OUT/sim.out")
check "the rig ran each experiment, each sent evaluation and each confirmation episode once ($accepted accepted)" \
  '[ "$accepted" = "$((NEXP + $(journal_dump "$OUT/j.journal" | grep -c "^[NV] ") + $(journal_dump "$OUT/j.journal" | grep "^E " | grep -vc " seq=0 ")))" ]'
for dir in to_rig to_host; do
  line=$(grep "^relay $dir " "$OUT/relay.out")
  check "relay $dir injected drops, duplicates and corruptions ($line)" \
    '[[ "$line" =~ dropped=[1-9] ]] && [[ "$line" =~ duplicated=[1-9] ]] && [[ "$line" =~ corrupted=[1-9] ]]'
done
check "every evaluation journaled exactly once, in order" \
  '[ -s "$J" ] && [ "$(journal_dump "$J" | grep "^E " | sed "s/.* eval=\([0-9]*\) .*/\1/" | tr "\n" " ")" = "$(seq -s " " 1 "$EVALS") " ]'
check "sent evaluations have strictly increasing sequences (no report counted twice)" \
  '[ -s "$J" ] && journal_dump "$J" | grep "^E " | sed "s/.* seq=\([0-9]*\) .*/\1/" | grep -v "^0$" | awk "NR>1 && \$1<=p {exit 1} {p=\$1}"'
# the applied gains are the journaled gains: rerun each K offline, same cost to the last bit
same=0; total=0
while read -r line; do
  case "$line" in *" status=ok "*) ;; *) continue ;; esac
  K=$(sed 's/.* K=\([^ ]*\).*/\1/' <<< "$line")
  Jj=$(sed 's/.* J=\([^ ]*\) .*/\1/' <<< "$line")
  echo "$K" > "$OUT/k.csv"
  Jr=$("$BIN/gaintune-sim" --system furuta $SIM_FLAGS --episode --gains "$OUT/k.csv" | sed -n 's/^cost=\([^ ]*\) .*/\1/p')
  total=$((total + 1))
  if awk -v a="$Jj" -v b="$Jr" 'BEGIN{exit !(a == b)}'; then same=$((same + 1)); else echo "# K=$K journal J=$Jj rerun J=$Jr"; fi
done < <(journal_dump "$J" 2>/dev/null | grep "^E ")
check "no corrupted gain applied: $same of $total journaled costs equal the offline rerun of their K" \
  '[ "$total" -gt 0 ] && [ "$same" -eq "$total" ]'
retries=$(grep -c "re-sending the same sequence" "$OUT/d.err")
echo "# daemon re-sent a sequence $retries times; $(grep -c "new sequence" "$OUT/d.err") new-sequence re-requests"
[ $failed -eq 0 ] || { echo "# gaintuned stderr:"; tail -20 "$OUT/d.err" | sed 's/^/# /'; sed 's/^/# /' "$OUT/relay.out"; tail -3 "$OUT/sim.out" | sed 's/^/# /'; }
exit $failed
