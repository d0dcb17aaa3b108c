#!/usr/bin/env bash
# CAN on real SocketCAN where the kernel has it: a vcan interface, a rig and a host process
# (gaintune-linkcat) exchanging gains (80-frame ISO-TP) and reports over can://IFACE, with the
# kernel's CAN_RAW filters selecting each side's identifier. Where AF_CAN is missing (this
# kernel) or vcan cannot be created, it says so and is skipped (exit 77: the test runner counts a skip, not a pass).
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
B=${BIN:-${BUILD:-build}/bin}
IF=gtvcan$(( $$ % 1000 ))
probe=$(timeout -k 5 10 "$B/gaintune-linkcat" --url "can://$IF" --role host --recv --count 1 --idle-ms 10 2>&1)
if echo "$probe" | grep -q "socket(AF_CAN)"; then
  echo "# AF_CAN is not available on this kernel: SocketCAN/vcan not exercised (skipped): $probe"
  exit 77
fi
if ! { ip link add dev "$IF" type vcan 2>/dev/null || { modprobe vcan 2>/dev/null && ip link add dev "$IF" type vcan; }; }; then
  echo "# AF_CAN exists but vcan interface $IF cannot be created (no vcan module or no permission): skipped"
  exit 77
fi
ip link set up "$IF"
T=$(mktemp -d /tmp/gt-vcan.XXXXXX)
cleanup() { jobs -p | xargs -r kill 2>/dev/null; wait 2>/dev/null; ip link del "$IF" 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
cat_() { timeout -k 5 30 "$B/gaintune-linkcat" "$@"; }

cat_ --url "can://$IF?rig=3" --role rig --recv --count 10 --idle-ms 4000 >"$T/rx" 2>&1 &
rp=$!; sleep 0.3
cat_ --url "can://$IF?rig=3" --role host --send gains --count 10 --interval-ms 2 >/dev/null 2>&1
wait "$rp"
if grep -q 'received=10 valid=10 corrupt=0 duplicates=0 unique=10' "$T/rx"; then ok "vcan: 10 gains host -> rig (ISO-TP, 81 frames each)"
else bad "vcan gains" "$(cat "$T/rx")"; fi

cat_ --url "can://$IF?rig=3" --role host --recv --count 10 --idle-ms 4000 >"$T/rx2" 2>&1 &
rp=$!; sleep 0.3
cat_ --url "can://$IF?rig=3" --role rig --send report --count 10 --interval-ms 2 >/dev/null 2>&1
wait "$rp"
if grep -q 'received=10 valid=10 corrupt=0' "$T/rx2"; then ok "vcan: 10 reports rig -> host"
else bad "vcan reports" "$(cat "$T/rx2")"; fi

# another rig's traffic on the same bus is filtered out by the kernel
cat_ --url "can://$IF?rig=4" --role rig --recv --idle-ms 1500 >"$T/rx3" 2>&1 &
rp=$!; sleep 0.3
cat_ --url "can://$IF?rig=3" --role host --send host_heartbeat --count 5 --interval-ms 2 >/dev/null 2>&1
wait "$rp"
if grep -q 'received=0 ' "$T/rx3"; then ok "vcan: rig 4 sees none of rig 3's traffic"
else bad "vcan filters" "$(cat "$T/rx3")"; fi

finish
