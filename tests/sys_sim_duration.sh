#!/usr/bin/env bash
# PROTOCOL.md §6.7: `gaintune-rig --device sim:… --link … --duration S` is S seconds of wall-clock
# time even when episodes run faster than real time, and never ends an episode: the rig stops
# at the first moment after S with nothing homing, running or exciting. A daemon keeps it busy with full-speed
# episodes (horizon 1250) during the whole time. Private network namespace; skipped without it.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-${BUILD:-build}/bin}
if ! unshare -n true 2>/dev/null; then
  echo "# unshare -n not permitted here: --duration not exercised (skipped)"; exit 0
fi
OUT=$(mktemp -d /tmp/gt_sys_duration.XXXXXX); trap 'rm -rf "$OUT"' EXIT
URL='udpm://239.255.76.67:7667?ttl=0'
"$BIN/gaintune-sim" --system furuta --no-quantize --record "$OUT/sysid.lcm" > /dev/null 2>&1
sed -e "s#^link = .*#link = lcm://$URL#" -e "s#^log = .*#log = $OUT/sysid.lcm#" \
    -e "s#^path = .*#path = $OUT/j.journal#" -e "/^plot = /d" -e "/^best_k = /d" \
    -e "/^status_url = /d" -e "s#^evaluations = .*#evaluations = 200#" \
    -e "s#^retries = .*#retries = 0#" \
    -e "s#^precheck = true#precheck = false#" configs/furuta_lcm.ini > "$OUT/cfg.ini"
unshare -n sh -c "ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 3
  t0=\$(date +%s.%N)
  '$BIN/gaintune-rig' --device sim:furuta --homing teleport --link 'lcm://$URL' --duration 3 > '$OUT/sim.out' 2>&1 &
  s=\$!
  timeout 60 '$BIN/gaintuned' --config '$OUT/cfg.ini' > /dev/null 2>&1 & d=\$!
  wait \$s; echo \$? > '$OUT/rc'
  t1=\$(date +%s.%N)
  awk -v a=\$t0 -v b=\$t1 'BEGIN{printf \"%.2f\", b-a}' > '$OUT/wall'
  kill -TERM \$d 2>/dev/null; wait \$d"
wall=$(cat "$OUT/wall"); rc=$(cat "$OUT/rc")
line=$(tail -1 "$OUT/sim.out")
acc=$(echo "$line" | sed -n 's/.*stopped: \([0-9]*\) accepted.*/\1/p')
comp=$(echo "$line" | sed -n 's/.* \([0-9]*\) completed.*/\1/p')
abo=$(echo "$line" | sed -n 's/.* \([0-9]*\) aborted.*/\1/p')
echo "# --duration 3: ran ${wall} s wall; ${acc:-?} accepted, ${comp:-?} completed, ${abo:-?} aborted"
check "gaintune-rig exits 0 (got $rc)" '[ "$rc" = 0 ]'
check "--duration 3 is wall-clock time: ran ${wall} s (≥ 3, < 6)" \
  'awk -v w="$wall" "BEGIN{exit !(w >= 3 && w < 6)}"'
check "episodes ran at full speed meanwhile (${acc:-0} accepted) and none was cut: completed + aborted = accepted" \
  '[ "${acc:-0}" -ge 2 ] && [ "$((${comp:-0} + ${abo:-0}))" = "${acc:-x}" ]'
finish
