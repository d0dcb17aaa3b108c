#!/usr/bin/env bash
# Reports are never lost: gaintuned against gaintune-rig --device sim:furuta at full speed (episodes as fast as
# they run, rig_state every tick) over LCM, with the host's retry path off ([safety] retries =
# 0: a lost ack or report stops the session) and the pre-check off (every evaluation is an
# episode on the rig; the rig's watchdog is 5 s so that the daemon's optimiser pauses, during
# which it sends no heartbeats, do not turn gains into NO_HEARTBEAT refusals). The rig repeats each report until a heartbeat
# acknowledges it; the daemon's closing line counts reports that arrived on their first
# transmission and those recovered by a repeat. Runs in a private network namespace (the
# project's LCM URL is then ours alone); skipped where unshare -n is not allowed.
#   GT_LOSS_EVALS (default 30; the acceptance figure uses 200), GT_LOSS_REPEAT_MS (default
#   100; 0 shows the loss without the repeat: the session then stops at the first lost report),
#   GT_LOSS_KEY (default 1: a signed session; 0: without keys), GT_LOSS_HORIZON (default 1250
#   ticks, the configs/furuta_lcm.ini episode: 1250 rig_state messages per burst).
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-${BUILD:-build}/bin}
EVALS=${GT_LOSS_EVALS:-30}
REPEAT=${GT_LOSS_REPEAT_MS:-100}
KEYED=${GT_LOSS_KEY:-1}
if ! unshare -n true 2>/dev/null; then
  echo "# unshare -n not permitted here: report-loss session not run (skipped)"; exit 0
fi
OUT=$(mktemp -d /tmp/gt_sys_report_loss.XXXXXX); trap 'rm -rf "$OUT"' EXIT
URL='udpm://239.255.76.67:7667?ttl=0'
"$BIN/gaintune-sim" --system furuta --no-quantize --record "$OUT/sysid.lcm" > /dev/null 2>&1
KEYCFG=(); KEYARG=""
if [ "$KEYED" = 1 ]; then
  (umask 077; head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$OUT/rig.key")
  KEYCFG=(-e "s#^rig_id = 1#rig_id = 1\nkey_file = $OUT/rig.key#"); KEYARG="--key-file $OUT/rig.key"
fi
sed -e "s#^link = .*#link = lcm://$URL#" -e "s#^log = .*#log = $OUT/sysid.lcm#" \
    -e "s#^path = .*#path = $OUT/j.journal#" -e "/^plot = /d" -e "/^best_k = /d" \
    -e "/^status_url = /d" -e "s#^evaluations = .*#evaluations = $EVALS#" \
    -e "s#^horizon = .*#horizon = ${GT_LOSS_HORIZON:-1250}#" -e "s#^retries = .*#retries = 0#" "${KEYCFG[@]}" \
    -e "s#^precheck = true#precheck = false#" configs/furuta_lcm.ini > "$OUT/cfg.ini"
unshare -n sh -c "ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 3
  '$BIN/gaintune-rig' --device sim:furuta --homing teleport --link 'lcm://$URL' --report-repeat-ms $REPEAT --heartbeat-timeout-ms 5000 $KEYARG > '$OUT/sim.out' 2>&1 &
  sim=\$!; sleep 0.3
  timeout 900 '$BIN/gaintuned' --config '$OUT/cfg.ini' > '$OUT/d.out' 2> '$OUT/d.err'; echo \$? > '$OUT/rc'
  kill -TERM \$sim; wait \$sim"
rc=$(cat "$OUT/rc")
line=$(grep "reports .* first transmission" "$OUT/d.err")
first=$(echo "$line" | sed -n 's/.*reports \([0-9]*\) first transmission.*/\1/p')
rep=$(echo "$line" | sed -n 's/.*first transmission, \([0-9]*\) recovered.*/\1/p')
echo "# $EVALS episodes ($([ "$KEYED" = 1 ] && echo signed || echo unsigned)), rig report repeat ${REPEAT} ms, host retries 0: ${first:-?} reports on their first transmission, ${rep:-?} recovered by the rig's repeat"
echo "# sim: $(tail -1 "$OUT/sim.out")"
grep -m3 "no report\|no ack\|did not\|silent" "$OUT/d.err" | sed 's/^/# /'
echo "# journal: $(journal_dump "$OUT/j.journal" 2>/dev/null | grep '^E ' | sed 's/.* status=\([a-z-]*\) .*/\1/' | sort | uniq -c | tr '\n' ' ')"
acc=$(sed -n 's/.*stopped: \([0-9]*\) accepted.*/\1/p' "$OUT/sim.out")
EPIS=$((EVALS + $(grep -c "^GTJ1 [NV] " "$OUT/j.journal" 2>/dev/null)))  # and the nominal gain's, when measured, and the confirmation's
check "gaintuned ran all $EVALS episodes without the host's retry path (exit $rc)" '[ "$rc" -eq 0 ]'
check "$EPIS episodes ran on the rig (accepted: ${acc:-?})" '[ "${acc:-0}" -eq "$EPIS" ]'
check "every report arrived: first ${first:-?} + repeated ${rep:-?} = $EPIS" '[ "$((${first:-0} + ${rep:-0}))" -eq "$EPIS" ]'
[ $failed -ne 0 ] && { echo "# gaintuned stderr (last lines):"; tail -8 "$OUT/d.err" | sed 's/^/#   /'; tail -3 "$OUT/d.out" | sed 's/^/#   /'; }
finish
