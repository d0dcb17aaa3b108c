#!/usr/bin/env bash
# Links between real processes (gaintune-linkcat on both ends): every protocol type in its own
# direction over serial (pty:// <-> serial://), CAN frames (can+unix:// listen <-> connect) and
# LCM udpm on loopback; a pty:// device outliving a host restart; a serial <-> LCM bridge
# (gaintune-relay at message level). Receivers rebuild every message's exact bytes from its
# number. TAP output; every process under `timeout`.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
B=${BIN:-${BUILD:-build}/bin}
T=$(mktemp -d /tmp/gt-cross.XXXXXX)
U=$(lcm_url "$(private_port)")   # the project group, a port of our own
cleanup() { jobs -p | xargs -r kill 2>/dev/null; wait 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
cat_() { timeout -k 5 30 "$B/gaintune-linkcat" "$@"; }
wait_path() { for _ in $(seq 200); do [ -e "$1" ] && return 0; sleep 0.02; done; return 1; }

# one KIND TYPE SENDER_ROLE RECV_URL SEND_URL WAITFOR
one() {
  local kind=$1 type=$2 srole=$3 rurl=$4 surl=$5 waitfor=$6 rrole=host
  [ "$srole" = host ] && rrole=rig
  rm -f "$T/rx"
  rm -f "$T/ready"
  cat_ --url "$rurl" --role "$rrole" --recv --count 5 --idle-ms 4000 --ready "$T/ready" >"$T/rx" 2>&1 &
  local rp=$!
  wait_path "$T/ready"; [ -n "$waitfor" ] && wait_path "$waitfor"
  cat_ --url "$surl" --role "$srole" --send "$type" --count 5 --interval-ms 2 >"$T/tx" 2>&1
  wait "$rp"
  if grep -q 'received=5 valid=5 corrupt=0 duplicates=0 unique=5 first=1 last=5' "$T/rx"; then
    ok "$kind: 5 $type ($srole -> $rrole) across processes, byte-exact"
  else bad "$kind: $type $srole -> $rrole" "$(cat "$T/rx")" "$(cat "$T/tx")"; fi
}

for spec in gains:host host_heartbeat:host ack:rig report:rig rig_state:rig rig_status:rig; do
  type=${spec%%:*}; srole=${spec##*:}
  one serial "$type" "$srole" "pty://$T/s.tty" "serial://$T/s.tty?baud=115200" "$T/s.tty"
  rm -f "$T/c.sock"
  one can "$type" "$srole" "can+unix://$T/c.sock?listen&rig=4" "can+unix://$T/c.sock?rig=4&wait_ms=3000" "$T/c.sock"
  one lcm "$type" "$srole" "lcm://$U" "lcm://$U" ""
done

# A pty:// device (the rig) keeps working across two host processes.
cat_ --url "pty://$T/d.tty" --role rig --recv --count 10 --idle-ms 4000 >"$T/dev" 2>&1 &
dp=$!
wait_path "$T/d.tty"
cat_ --url "serial://$T/d.tty" --role host --send gains --count 5 --interval-ms 2 >/dev/null 2>&1
cat_ --url "serial://$T/d.tty" --role host --send gains --count 5 --interval-ms 2 >/dev/null 2>&1
wait "$dp"
if grep -q 'received=10 valid=10 corrupt=0 duplicates=5 unique=5' "$T/dev"; then
  ok "pty device outlives its host: 10 gains from two host processes in turn"
else bad "pty device outlives its host" "$(cat "$T/dev")"; fi

# A serial host bridged onto LCM (relay at message level): gains one way, reports the other.
timeout -k 5 60 "$B/gaintune-relay" --from "pty://$T/b.tty" --to "lcm://$U" >"$T/bridge" 2>&1 &
bp=$!
wait_path "$T/b.tty"
cat_ --url "lcm://$U" --role rig --recv --count 5 --idle-ms 4000 >"$T/brx" 2>&1 &
rp=$!
sleep 0.3
cat_ --url "serial://$T/b.tty" --role host --send gains --count 5 --interval-ms 2 >/dev/null 2>&1
wait "$rp"
cat_ --url "serial://$T/b.tty" --role host --recv --count 5 --idle-ms 4000 >"$T/bhx" 2>&1 &
hp=$!
sleep 0.3
cat_ --url "lcm://$U" --role rig --send report --count 5 --interval-ms 2 >/dev/null 2>&1
wait "$hp"
kill "$bp"; wait "$bp" 2>/dev/null
if grep -q 'received=5 valid=5' "$T/brx" && grep -q 'received=5 valid=5' "$T/bhx" && grep -q 'level=messages' "$T/bridge"; then
  ok "serial <-> LCM bridge: 5 gains to an LCM rig, 5 reports back to the serial host"
else bad "serial <-> LCM bridge" "$(cat "$T/brx")" "$(cat "$T/bhx")" "$(cat "$T/bridge")"; fi

finish
