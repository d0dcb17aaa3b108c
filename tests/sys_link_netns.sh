#!/usr/bin/env bash
# LCM needs a multicast route. In a private network namespace (unshare -n: only lo, no routes)
# a link on the project group fails with a message saying so; after `ip route add 224.0.0.0/4
# dev lo` two processes talk over it. Skipped (with a message) where unshare -n is not allowed.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
B=${BIN:-${BUILD:-build}/bin}
if ! unshare -n true 2>/dev/null; then
  echo "# unshare -n not permitted here: namespace fallback not exercised (skipped)"
  exit 0
fi
U='udpm://239.255.76.67:7667?ttl=0'   # the namespace is private: the default port is ours

out=$(unshare -n sh -c "ip link set lo up; timeout -k 5 20 $B/gaintune-linkcat --url 'lcm://$U' --role host --send gains --count 1" 2>&1); rc=$?
if [ "$rc" = 1 ] && echo "$out" | grep -q "lcm://$U: lcm_create($U) failed (is there a multicast route?"; then
  ok "no multicast route: link_open fails naming the URL and the missing route"
else bad "no multicast route: clear failure" "rc=$rc" "$(echo "$out" | tail -3)"; fi

out=$(unshare -n sh -c "
  ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 3
  timeout -k 5 20 $B/gaintune-linkcat --url 'lcm://$U' --role rig --recv --count 5 --idle-ms 4000 &
  rp=\$!; sleep 0.3
  timeout -k 5 20 $B/gaintune-linkcat --url 'lcm://' --role host --send gains --count 5 --interval-ms 2 >/dev/null
  wait \$rp" 2>&1); rc=$?
if [ "$rc" = 0 ] && echo "$out" | grep -q 'received=5 valid=5 corrupt=0 duplicates=0 unique=5'; then
  ok "private namespace + route on lo: 5 gains between two processes on lcm:// ($U)"
else bad "namespace fallback carries LCM" "rc=$rc" "$out"; fi

finish
