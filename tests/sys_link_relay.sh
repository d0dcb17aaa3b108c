#!/usr/bin/env bash
# The fault relay (build/bin/gaintune-relay) between real processes: serial over pseudo-terminals
# (byte level), CAN frames over AF_UNIX seqpacket sockets (frame level), LCM udpm on loopback
# (message level). gaintune-linkcat sends numbered messages and the receiver rebuilds every
# message's exact bytes from its number, so a corrupted message that got through is counted.
# TAP output; bounded: every process runs under `timeout`.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
B=${BIN:-${BUILD:-build}/bin}
T=$(mktemp -d /tmp/gt-relay.XXXXXX)
# The project's group on ports of this run's own, so other tests on 7667 are not disturbed.
P1=$(private_port); P2=$((P1 + 1))
U1="udpm://239.255.76.67:$P1?ttl=0"; U2="udpm://239.255.76.67:$P2?ttl=0"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
field() { sed -n "s/.*[ ]$2=\([-0-9]*\).*/\1/p" "$1" | head -1; }   # file key [line filter]
dirfield() { grep "relay $2 " "$1" | sed -n "s/.* $3=\([0-9]*\).*/\1/p"; }

wait_ready() {  # file: wait for the relay's ready line
  for _ in $(seq 100); do grep -q '^relay ready' "$1" 2>/dev/null && return 0; sleep 0.05; done; return 1
}

# run_case NAME FROM TO HOST_URL RIG_URL TYPE COUNT INTERVAL_MS IDLE_MS RELAY_ARGS...
# Sends TYPE from the host side through the relay to a receiving rig; leaves $T/NAME.{relay,rx}.
run_case() {
  local name=$1 from=$2 to=$3 hurl=$4 rurl=$5 type=$6 count=$7 iv=$8 idle=$9; shift 9
  timeout -k 5 60 "$B/gaintune-relay" --from "$from" --to "$to" "$@" >"$T/$name.relay" 2>"$T/$name.relay.err" &
  local rp=$!; pids+=("$rp")
  wait_ready "$T/$name.relay" || { echo "# relay did not start: $(cat "$T/$name.relay.err")"; return 1; }
  timeout -k 5 60 "$B/gaintune-linkcat" --url "$rurl" --role rig --recv --idle-ms "$idle" --print >"$T/$name.rx" 2>&1 &
  local xp=$!
  sleep 0.2
  timeout -k 5 60 "$B/gaintune-linkcat" --url "$hurl" --role host --send "$type" --count "$count" \
    --interval-ms "$iv" >"$T/$name.tx" 2>&1
  wait "$xp"
  kill -TERM "$rp"; wait "$rp"
  return 0
}

# 1. serial, no faults: everything arrives once, in order, byte-exact.
run_case clean "pty://$T/h1.tty" "pty://$T/r1.tty" "serial://$T/h1.tty" "serial://$T/r1.tty" gains 100 1 1000
r=$T/clean.rx
if [ "$(field "$r" received)" = 100 ] && [ "$(field "$r" unique)" = 100 ] && [ "$(field "$r" corrupt)" = 0 ] \
   && [ "$(grep -c ' ok$' "$r")" = 100 ] && grep ' seq=' "$r" | sed 's/.*seq=\([0-9]*\).*/\1/' | sort -nc; then
  ok "serial through a fault-free relay: 100 of 100 gains, in order, byte-exact"
else bad "serial through a fault-free relay" "$(tail -1 "$r")" "$(cat "$T/clean.relay")"; fi

# 2. serial, byte level: corrupted frames never reach the rig; drops and dups are what the relay did.
run_case ser "pty://$T/h2.tty" "pty://$T/r2.tty" "serial://$T/h2.tty" "serial://$T/r2.tty" gains 300 1 1500 \
  --corrupt 0.15 --drop 0.05 --dup 0.1 --delay-ms 3 --seed 11
r=$T/ser.rx; rl=$T/ser.relay
cor=$(dirfield "$rl" to_rig corrupted); dup=$(dirfield "$rl" to_rig duplicated)
if [ "$(field "$r" corrupt)" = 0 ] && [ "${cor:-0}" -gt 10 ] && [ "$(field "$r" unique)" -gt 150 ] \
   && [ "$(field "$r" unique)" -lt 300 ] && [ "$(field "$r" duplicates)" -le "${dup:-0}" ]; then
  ok "serial bytes level: $cor frames corrupted by the relay, none delivered ($(field "$r" unique) unique of 300, $(field "$r" duplicates) duplicates of $dup)"
else bad "serial bytes level: no corrupted gains delivered" "$(tail -1 "$r")" "$(cat "$rl")"; fi

# 3. CAN frame level (ISO-TP, 81 frames per gains): corrupted frames never make a message.
run_case can "can+unix://$T/h.sock?listen" "can+unix://$T/r.sock?listen" "can+unix://$T/h.sock" \
  "can+unix://$T/r.sock" gains 60 2 2500 --corrupt 0.005 --drop 0.001 --dup 0.002 --delay-ms 1 --seed 5
r=$T/can.rx; rl=$T/can.relay
cor=$(dirfield "$rl" to_rig corrupted); units=$(dirfield "$rl" to_rig units)
if [ "$(field "$r" corrupt)" = 0 ] && [ "${cor:-0}" -gt 5 ] && [ "$(field "$r" unique)" -gt 10 ] \
   && [ "${units:-0}" -ge 4000 ]; then
  ok "CAN frame level: $cor of $units frames corrupted, no corrupted gains assembled ($(field "$r" unique) of 60 whole)"
else bad "CAN frame level: no corrupted gains assembled" "$(tail -1 "$r")" "$(cat "$rl")" "$(cat "$T/can.tx")"; fi

# 4. LCM message level: drops and duplicates are exact; corruption gets through (LCM has no
#    checksum): the relay's corrupted count equals what the receiver finds. This is why gains
#    over LCM need the HMAC tag when the medium can corrupt.
run_case lcm "lcm://$U1" "lcm://$U2" "lcm://$U1" "lcm://$U2" report 200 1 1500 --corrupt 0.05 --drop 0.1 --dup 0.1 --seed 9
r=$T/lcm.rx; rl=$T/lcm.relay
fw=$(dirfield "$rl" to_rig forwarded); cor=$(dirfield "$rl" to_rig corrupted); dup=$(dirfield "$rl" to_rig duplicated)
# a report is not rig-bound: the relay only forwards what its rig-facing role receives
r2=$T/lcm.rx
if [ "$(field "$r2" received)" = 0 ]; then
  ok "LCM: a report sent by the host is not forwarded toward the rig (roles filter direction)"
else bad "LCM role filter" "$(tail -1 "$r2")" "$(cat "$rl")"; fi
run_case lcm2 "lcm://$U1" "lcm://$U2" "lcm://$U1" "lcm://$U2" gains 200 1 1500 --corrupt 0.05 --drop 0.1 --dup 0.1 --seed 9
r=$T/lcm2.rx; rl=$T/lcm2.relay
fw=$(dirfield "$rl" to_rig forwarded); cor=$(dirfield "$rl" to_rig corrupted); dup=$(dirfield "$rl" to_rig duplicated)
if [ "$(field "$r" received)" = "$fw" ] && [ "$(field "$r" corrupt)" = "$cor" ] && [ "${cor:-0}" -gt 0 ]; then
  ok "LCM message level: received = forwarded = $fw, corrupted $cor = undetected $cor (no checksum on LCM)"
else bad "LCM message level accounting" "$(tail -1 "$r")" "$(cat "$rl")"; fi

# 5. delay keeps order: 40 messages each held 0..40 ms arrive complete and in order.
run_case delay "pty://$T/h5.tty" "pty://$T/r5.tty" "serial://$T/h5.tty" "serial://$T/r5.tty" gains 40 1 1500 \
  --delay-ms 40 --seed 2
r=$T/delay.rx
if [ "$(field "$r" unique)" = 40 ] && grep ' seq=' "$r" | sed 's/.*seq=\([0-9]*\).*/\1/' | sort -nc; then
  ok "delay 0..40 ms per frame: 40 of 40, in order"
else bad "delay keeps order" "$(tail -1 "$r")"; fi

# 6. the same seed and traffic give the same faults.
run_case seedA "pty://$T/h6.tty" "pty://$T/r6.tty" "serial://$T/h6.tty" "serial://$T/r6.tty" gains 100 1 1000 \
  --corrupt 0.1 --drop 0.1 --dup 0.1 --seed 42
run_case seedB "pty://$T/h7.tty" "pty://$T/r7.tty" "serial://$T/h7.tty" "serial://$T/r7.tty" gains 100 1 1000 \
  --corrupt 0.1 --drop 0.1 --dup 0.1 --seed 42
a=$(grep 'relay to_rig' "$T/seedA.relay"); b=$(grep 'relay to_rig' "$T/seedB.relay")
ra=$(grep -v '^linkcat' "$T/seedA.rx" | md5sum); rb=$(grep -v '^linkcat' "$T/seedB.rx" | md5sum)
if [ -n "$a" ] && [ "$a" = "$b" ] && [ "$ra" = "$rb" ]; then ok "seed 42 twice: identical faults and deliveries ($a)"
else bad "same seed, same faults" "$a" "$b" "$(tail -1 "$T/seedA.rx")" "$(tail -1 "$T/seedB.rx")"; fi

# 7. a serial peer hanging up stops the relay with the URL and the cause.
timeout -k 5 30 "$B/gaintune-linkcat" --url "pty://$T/dev.tty" --role rig --recv --idle-ms 20000 >/dev/null 2>&1 &
dp=$!; pids+=("$dp")
for _ in $(seq 100); do [ -L "$T/dev.tty" ] && break; sleep 0.05; done
timeout -k 5 30 "$B/gaintune-relay" --from "pty://$T/h8.tty" --to "serial://$T/dev.tty" >"$T/gone.out" 2>"$T/gone.err" &
rp=$!
wait_ready "$T/gone.out"
kill "$dp"; wait "$dp" 2>/dev/null
wait "$rp"; rc=$?
if [ "$rc" = 1 ] && grep -q "serial://$T/dev.tty: read: " "$T/gone.err"; then
  ok "peer gone: relay exits 1 with '$(cat "$T/gone.err")'"
else bad "peer gone stops the relay" "rc=$rc" "$(cat "$T/gone.err")"; fi

# 8. bad usage is refused with the reason.
"$B/gaintune-relay" --from loop://a --to loop://b --drop 1.5 2>"$T/usage.err"; rc=$?
if [ "$rc" = 2 ] && grep -q "drop '1.5' is not a probability" "$T/usage.err"; then ok "bad --drop refused (exit 2)"
else bad "bad --drop refused" "rc=$rc $(cat "$T/usage.err")"; fi

finish
