#!/usr/bin/env bash
# Signed sessions end to end (PROTOCOL.md §5): gaintune-rig --key-file and gaintuned with
# [rig] key_file run whole tuning sessions over LCM and over serial; then the probe:
#  - an lcm-logplayer replay of the recorded LCM session's host messages onto a freshly started
#    rig: nothing taken (no gains accepted, the rig stays SAFE), every recorded gains message
#    counted as an auth failure by the rig;
#  - the same replay during a second live session, plus forged unsigned gains, heartbeats, acks,
#    reports and statuses (gaintune-linkcat): the live session completes with exactly its own
#    episodes accepted; the daemon refuses the replayed and forged rig messages (counted by
#    cause) and the rig counts the replayed and forged host messages;
#  - serial with a relay flipping bits in frames: the rig counts CRC errors and the daemon logs
#    the rising counter.
# LCM parts run in a private network namespace (the project URL is ours alone there); they are
# skipped where unshare -n is not allowed.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-${BUILD:-build}/bin}
EVALS=${GT_SYS_EVALS:-4}
OUT=$(mktemp -d /tmp/gt_sys_auth.XXXXXX); [ -n "${GT_KEEP:-}" ] || trap 'rm -rf "$OUT"' EXIT
URL='udpm://239.255.76.67:7667?ttl=0'
field() { sed -n "s/.* \([0-9][0-9]*\) $2.*/\1/p" "$1" | tail -1; }  # "N word" in a stop line
(umask 077; head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$OUT/rig.key")
"$BIN/gaintune-sim" --system furuta --no-quantize --record "$OUT/sysid.lcm" > /dev/null 2>&1
mkcfg() { # NAME LINK [extra sed]
  local name=$1 link=$2; shift 2
  sed -e "s#^link = .*#link = $link#" -e "s#^log = .*#log = $OUT/sysid.lcm#" \
      -e "s#^path = .*#path = $OUT/$name.journal#" -e "/^plot = /d" \
      -e "/^best_k = /d" -e "/^status_url = /d" \
      -e "s#^evaluations = .*#evaluations = $EVALS#" -e "s#^horizon = .*#horizon = 250#" \
      -e "s#^rig_id = 1#rig_id = 1\nkey_file = $OUT/rig.key#" "$@" configs/furuta_lcm.ini > "$OUT/$name.ini"
}
final_ok() { tail -n 1 "$1" | grep -Eq "$(summary_re "$EVALS")"; }
# Events on channel $2 in the LCM log $1 (each: sync word, event number, time, channel and data
# lengths, channel, data).
lcm_count() {
  python3 - "$1" "$2" <<'PY'
import struct, sys
b, n, i = open(sys.argv[1], 'rb').read(), 0, 0
while i + 28 <= len(b):
    sync, _, _, cl, dl = struct.unpack('>IqqII', b[i:i + 28])
    if sync != 0xEDA1DA01: sys.exit('bad sync at byte %d' % i)
    n += b[i + 28:i + 28 + cl].decode() == sys.argv[2]
    i += 28 + cl + dl
print(n)
PY
}
sent() { echo $(( $(journal_dump "$1" | grep "^E " | grep -vc " seq=0 ") + $(journal_dump "$1" | grep -c "^[NV] ") )); }  # gains sent: evaluations (pre-check rejections are not), the nominal gain and the confirmation episodes

# --- the key file is refused when others can read it ---
mkcfg perms "lcm://$URL"
chmod 644 "$OUT/rig.key"
msg=$("$BIN/gaintuned" --config "$OUT/perms.ini" 2>&1 >/dev/null); rc=$?
check "gaintuned refuses a world-readable key file, naming it (exit $rc)" \
  '[ "$rc" -ne 0 ] && [[ "$msg" == *"key_file $OUT/rig.key is readable or writable by group or others (mode 0644)"* ]]'
msg=$("$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "lcm://$URL" --key-file "$OUT/rig.key" 2>&1); rc=$?
check "gaintune-rig refuses it too (exit $rc)" '[ "$rc" -ne 0 ] && [[ "$msg" == *"--key-file $OUT/rig.key"*"0644"* ]]'
chmod 600 "$OUT/rig.key"

if unshare -n true 2>/dev/null; then
  mkcfg lcm "lcm://$URL"
  mkcfg live "lcm://$URL"
  cat > "$OUT/ns.sh" <<NS
set -u
ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 3
# 1. a signed session, recorded
lcm-logger --lcm-url='$URL' -q -f '$OUT/session.lcm' > /dev/null 2>&1 & lg=\$!
'$BIN/gaintune-rig' --device sim:furuta --homing teleport --link 'lcm://$URL' --key-file '$OUT/rig.key' > '$OUT/lcm.sim' 2>&1 & sim=\$!
sleep 0.3
timeout 120 '$BIN/gaintuned' --config '$OUT/lcm.ini' > '$OUT/lcm.out' 2> '$OUT/lcm.err'; echo \$? > '$OUT/lcm.rc'
kill -TERM \$sim; wait \$sim; sleep 0.2; kill -INT \$lg; wait \$lg
# 2. the recording's host messages (gains, heartbeats) replayed onto a freshly started rig (no
#    host), once the rig has its link open (its banner); without the rig's own stream of states
#    the replay is no burst a loopback socket could drop from
'$BIN/gaintune-rig' --device sim:furuta --homing teleport --link 'lcm://$URL' --key-file '$OUT/rig.key' > '$OUT/replay.sim' 2>&1 & sim=\$!
for i in \$(seq 100); do grep -q '^gaintune-rig: furuta rig' '$OUT/replay.sim' && break; sleep 0.1; done
lcm-logplayer -s 4 -e '^(GT_GAINS|GT_HOST_HEARTBEAT)\$' --lcm-url='$URL' '$OUT/session.lcm' > /dev/null 2>&1
sleep 0.3; kill -TERM \$sim; wait \$sim
# 3. a live session (real time: ~1 s per episode) while the recording is replayed and
#    forgeries are sent, both once the daemon has its link open (1 s after its start; its set-up
#    takes ~0.3 s, the session ~5 s)
'$BIN/gaintune-rig' --device sim:furuta --homing teleport --link 'lcm://$URL' --key-file '$OUT/rig.key' --realtime > '$OUT/live.sim' 2>&1 & sim=\$!
sleep 0.3
timeout 120 '$BIN/gaintuned' --config '$OUT/live.ini' > '$OUT/live.out' 2> '$OUT/live.err' & dm=\$!
sleep 1
lcm-logplayer --lcm-url='$URL' '$OUT/session.lcm' > /dev/null 2>&1 & pl=\$!
for t in gains host_heartbeat; do
  '$BIN/gaintune-linkcat' --url 'lcm://$URL' --role host --send \$t --count 5 --interval-ms 50 > /dev/null 2>&1
done
for t in ack report rig_status; do
  '$BIN/gaintune-linkcat' --url 'lcm://$URL' --role rig --send \$t --count 5 --interval-ms 50 > /dev/null 2>&1
done
wait \$pl
wait \$dm; echo \$? > '$OUT/live.rc'
kill -TERM \$sim; wait \$sim
NS
  unshare -n bash "$OUT/ns.sh"
  rc=$(cat "$OUT/lcm.rc" 2>/dev/null || echo x)
  check "LCM: a signed session completes $EVALS evaluations (exit $rc)" '[ "$rc" = 0 ] && final_ok "$OUT/lcm.out"'
  nsent=$(sent "$OUT/lcm.journal")
  check "LCM: the rig ran signed sessions, accepted the $nsent sent and refused nothing ($(tail -1 "$OUT/lcm.sim" | sed 's/.*refused: //'))" \
    'grep -q "signed sessions" "$OUT/lcm.sim" && tail -1 "$OUT/lcm.sim" | grep -q "0 auth, 0 stale" && [ "$nsent" -ge 1 ] && [ "$(field "$OUT/lcm.sim" accepted)" = "$nsent" ]'
  check "LCM: the daemon refused nothing and did not restart ($(grep 'signed session' "$OUT/lcm.err"))" \
    'grep -q "signed session: 0 restarts, refused 0 unsigned, 0 bad tag, 0 other session, 0 stale" "$OUT/lcm.err"'
  check "LCM: the session was recorded ($(stat -c %s "$OUT/session.lcm" 2>/dev/null) bytes)" '[ -s "$OUT/session.lcm" ]'
  # every replayed gains message is refused on its tag (replayed heartbeats add to the count when
  # the player gets to them before the rig is stopped); the gains played are those recorded
  acc=$(field "$OUT/replay.sim" accepted); auth=$(field "$OUT/replay.sim" auth)
  played=$(lcm_count "$OUT/session.lcm" GT_GAINS)
  check "replay onto a fresh rig: 0 gains accepted ($acc), the $played recorded gains counted as auth failures ($auth)" \
    '[ "$acc" = 0 ] && [ "${played:-0}" -ge 1 ] && [ "${auth:-0}" -ge "$played" ]'
  rc=$(cat "$OUT/live.rc" 2>/dev/null || echo x)
  check "replay + forgeries during a live session: it completes $EVALS evaluations (exit $rc)" \
    '[ "$rc" = 0 ] && final_ok "$OUT/live.out"'
  acc=$(field "$OUT/live.sim" accepted); auth=$(field "$OUT/live.sim" auth); lsent=$(sent "$OUT/live.journal")
  check "live rig: exactly the live session's $lsent sent gains accepted ($acc), replayed and forged host messages counted ($auth auth failures)" \
    '[ "$lsent" -ge 1 ] && [ "$acc" = "$lsent" ] && [ "${auth:-0}" -ge 10 ]'
  line=$(grep "signed session" "$OUT/live.err")
  check "live daemon: replayed and forged rig messages refused and counted ($line)" \
    '[[ "$line" =~ refused\ [1-9][0-9]*\ unsigned ]] && [[ "$line" =~ ,\ [1-9][0-9]*\ other\ session ]]'
  check "live daemon: the rising counters were logged" 'grep -q "rejected input rising:.*auth +" "$OUT/live.err" && grep -q "rejected input rising:.*refused here" "$OUT/live.err"'
  check "live journal: every evaluation once (the replayed reports counted nothing)" \
    '[ "$(journal_dump "$OUT/live.journal" | grep -c "^E ")" -eq "$EVALS" ]'
else
  echo "# unshare -n not permitted here: the LCM sessions and the replay probe were not run (skipped)"
fi

# --- serial: a signed session, then one through a bit-flipping relay ---
mkcfg serial "serial://$OUT/rig.pty?baud=115200"
"$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "pty://$OUT/rig.pty" --realtime --state-decimation 10 \
  --key-file "$OUT/rig.key" > "$OUT/serial.sim" 2>&1 & sim=$!
sleep 0.3
timeout 150 "$BIN/gaintuned" --config "$OUT/serial.ini" > "$OUT/serial.out" 2> "$OUT/serial.err"; rc=$?
kill -TERM $sim; wait $sim
check "serial: a signed session completes $EVALS evaluations (exit $rc)" '[ "$rc" = 0 ] && final_ok "$OUT/serial.out"'
check "serial: nothing refused on either side" \
  'tail -1 "$OUT/serial.sim" | grep -q "0 crc, 0 framing, 0 oversize, 0 fingerprint, 0 foreign, 0 auth, 0 stale" && grep -q "refused 0 unsigned, 0 bad tag, 0 other session, 0 stale" "$OUT/serial.err"'
mkcfg flaky "serial://$OUT/host.pty?baud=115200" -e "s#^retries = .*#retries = 10#" -e "s#^ack_timeout_ms = .*#ack_timeout_ms = 400#"
"$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "pty://$OUT/rig2.pty" --realtime --state-decimation 10 \
  --key-file "$OUT/rig.key" > "$OUT/flaky.sim" 2>&1 & sim=$!
sleep 0.3
"$BIN/gaintune-relay" --from "pty://$OUT/host.pty" --to "serial://$OUT/rig2.pty?baud=115200" \
  --corrupt 0.1 --only to-rig --seed 5 > "$OUT/relay.out" 2>&1 & relay=$!
sleep 0.3
timeout 200 "$BIN/gaintuned" --config "$OUT/flaky.ini" > "$OUT/flaky.out" 2> "$OUT/flaky.err"; rc=$?
kill -TERM $relay $sim; wait $relay; wait $sim
crc=$(field "$OUT/flaky.sim" crc)
check "serial with corrupted frames to the rig: the session completes (exit $rc)" '[ "$rc" = 0 ] && final_ok "$OUT/flaky.out"'
check "the rig counted the corrupted frames as CRC errors ($crc) and the daemon logged them rising" \
  '[ "${crc:-0}" -gt 0 ] && grep -q "rejected input rising:.*crc +" "$OUT/flaky.err"'
if [ $failed -ne 0 ]; then
  for f in lcm.err live.err serial.err flaky.err lcm.sim replay.sim live.sim serial.sim flaky.sim relay.out; do
    [ -f "$OUT/$f" ] && { echo "# --- $f"; tail -6 "$OUT/$f" | sed 's/^/# /'; }
  done
fi
finish
