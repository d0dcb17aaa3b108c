# Sourced by tests/sys_daemon_{serial,can}.sh: one tuning session of gaintuned against
# gaintune-rig --device sim:furuta (encoders, teleport homing) over the given links, with TAP
# checks. Not a test by itself.
# The first session of a script has no system-ID log yet: gaintuned runs the closed-loop
# excitation on the rig through that session's link and records it ([sysid] record = true);
# later sessions identify from that log. GT_REC_FLAGS (a diagnostic, e.g. --no-quantize)
# records it beforehand with gaintune-sim --record instead.
#   session NAME RIG_URL DAEMON_URL EVALS [extra sed expressions for the config]
# Needs: BIN, OUT (a scratch dir), tests/lib.sh sourced by the caller. SESSION_LOG: the log
# (default $OUT/sysid.lcm); SIM_FLAGS: extra gaintune-rig flags for the rig.
session() {
  local name=$1 rig_url=$2 daemon_url=$3 evals=$4; shift 4
  local cfg=$OUT/$name.ini j=$OUT/$name.journal log=${SESSION_LOG:-$OUT/sysid.lcm}
  sed -e "s#^link = .*#link = $daemon_url#" -e "s#^log = .*#log = $log#" \
      -e "s#^path = .*#path = $j#" -e "s#^plot = .*#plot = $OUT/$name.png#" \
      -e "s#^best_k = .*#best_k = $OUT/$name.csv#" -e "s#^gain = .*#gain = $OUT/K_nominal.csv#" -e "s#^status_url = .*#status_url = ${STATUS_URL:-$(lcm_url "$(private_port 313)")}#" \
      -e "s#^evaluations = .*#evaluations = $evals#" -e "s#^horizon = .*#horizon = ${GT_SYS_HORIZON:-250}#" \
      "$@" configs/furuta_lcm.ini > "$cfg"
  [ -s "$OUT/K_nominal.csv" ] || "$BIN/gaintune-sim" --system furuta --lqr > "$OUT/K_nominal.csv"
  if [ -n "${REC_FLAGS:-}" ] && [ ! -s "$log" ]; then
    "$BIN/gaintune-sim" --system furuta $REC_FLAGS --record "$log" > "$OUT/record.out" 2>&1
  fi
  local records=0
  [ -s "$log" ] || records=1
  "$BIN/gaintune-rig" --device sim:furuta --homing teleport $SIM_FLAGS --link "$rig_url" --realtime > "$OUT/$name.sim.out" 2>&1 &
  local sim=$!
  sleep 0.3  # the rig creates the pty / listening socket first
  timeout 150 "$BIN/gaintuned" --config "$cfg" > "$OUT/$name.out" 2> "$OUT/$name.err"
  local rc=$?
  kill -TERM "$sim" 2>/dev/null
  wait "$sim"; local sim_rc=$?
  check "$name: gaintuned completes (exit $rc)" '[ "$rc" -eq 0 ]'
  check "$name: gaintune-rig stops cleanly on SIGTERM (exit $sim_rc)" '[ "$sim_rc" -eq 0 ]'
  if [ "$records" = 1 ]; then
    local nexp accepted
    nexp=$(sed -n 's/^experiments = //p' "$cfg")
    accepted=$(sed -n 's/.*stopped: \([0-9]*\) accepted.*/\1/p' "$OUT/$name.sim.out")
    check "$name: gaintuned ran the $nexp experiments on the rig through $daemon_url and recorded them" \
      '[ "$(grep -c "^excite [0-9]*/$nexp seq=" "$OUT/$name.out")" -eq "$nexp" ] && [ -s "$log" ] && journal_dump "$j" | grep -q "^S recorded=1 experiments=$nexp "'
    check "$name: the rig accepted each experiment, each sent evaluation and each confirmation episode once ($accepted accepted)" \
      '[ "$accepted" = "$((nexp + $(journal_dump "$j" | grep -c "^[NV] ") + $(journal_dump "$j" | grep "^E " | grep -vc " seq=0 ")))" ]'
  fi
  check "$name: final line best_cost=… eta=… evaluations=$evals hard=…" \
    'tail -n 1 "$OUT/$name.out" | grep -Eq "$(summary_re "$evals")"'
  check "$name: every evaluation journaled exactly once, in order" \
    '[ "$(journal_dump "$j" | grep "^E " | sed "s/.* eval=\([0-9]*\) .*/\1/" | tr "\n" " ")" = "$(seq -s " " 1 "$evals") " ]'
  check "$name: sent evaluations have strictly increasing sequences" \
    '[ -s "$j" ] && journal_dump "$j" | grep "^E " | sed "s/.* seq=\([0-9]*\) .*/\1/" | grep -v "^0$" | awk "NR>1 && \$1<=p {exit 1} {p=\$1}"'
  if [ "$failed" -ne 0 ]; then
    echo "# $name gaintuned stderr:"; tail -20 "$OUT/$name.err" | sed 's/^/# /'
    echo "# $name sim:"; tail -10 "$OUT/$name.sim.out" | sed 's/^/# /'
  fi
}
