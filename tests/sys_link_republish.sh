#!/usr/bin/env bash
# Serial and CAN traffic republished on LCM reaches lcm-logger: a host link with
# republish_url (gaintune-linkcat --republish) exchanges gains and reports with a rig over a
# pseudo-terminal and over CAN frames (can+unix); a real lcm-logger records the republished
# channels; playing the log back (lcm://file://LOG?mode=r) yields every message byte-exact.
# TAP output; every process under `timeout`.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
B=${BIN:-${BUILD:-build}/bin}
T=$(mktemp -d /tmp/gt-repub.XXXXXX)
U=$(lcm_url "$(private_port)")   # the project group, a port of our own
cleanup() { jobs -p | xargs -r kill 2>/dev/null; wait 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
cat_() { timeout -k 5 30 "$B/gaintune-linkcat" "$@"; }
wait_path() { for _ in $(seq 200); do [ -e "$1" ] && return 0; sleep 0.02; done; return 1; }

if ! command -v lcm-logger >/dev/null; then echo "# lcm-logger not installed: skipped"; exit 0; fi

# kind RIG_URL HOST_URL
session() {
  local kind=$1 rurl=$2 hurl=$3 log=$T/$1.lcm
  timeout -k 5 60 lcm-logger --lcm-url="$U" "$log" >"$T/$kind.logger" 2>&1 &
  local lp=$!
  sleep 0.5
  # gains host -> rig
  cat_ --url "$rurl" --role rig --recv --count 10 --idle-ms 4000 >"$T/$kind.rx1" 2>&1 &
  local rp=$!
  wait_path "${4:-/dev/null}"
  cat_ --url "$hurl" --role host --send gains --count 10 --interval-ms 2 --republish "lcm://$U" >/dev/null 2>&1
  wait "$rp"
  # reports rig -> host
  cat_ --url "$rurl" --role rig --send report --count 10 --interval-ms 2 --start-ms 500 >/dev/null 2>&1 &
  rp=$!
  wait_path "${4:-/dev/null}"
  cat_ --url "$hurl" --role host --recv --count 10 --idle-ms 4000 --republish "lcm://$U" >"$T/$kind.rx2" 2>&1
  wait "$rp"
  sleep 0.3
  kill -INT "$lp"; wait "$lp"
  cat_ --url "lcm://file://$log?mode=r" --role monitor --recv --idle-ms 2000 --print >"$T/$kind.play" 2>"$T/$kind.play.err"
  local g r
  g=$(grep -c '^GT_GAINS seq=.* ok$' "$T/$kind.play"); r=$(grep -c '^GT_REPORT seq=.* ok$' "$T/$kind.play")
  if grep -q 'received=10 valid=10' "$T/$kind.rx1" && grep -q 'received=10 valid=10' "$T/$kind.rx2" \
     && [ "$g" = 10 ] && [ "$r" = 10 ] && grep -q 'received=20 valid=20 corrupt=0' "$T/$kind.play"; then
    ok "$kind: lcm-logger recorded the republished traffic: $g gains, $r reports, byte-exact on playback"
  else bad "$kind: republished traffic in lcm-logger's log" "$(tail -1 "$T/$kind.rx1")" "$(tail -1 "$T/$kind.rx2")" \
      "$(tail -1 "$T/$kind.play")" "$(cat "$T/$kind.play.err")" "$(cat "$T/$kind.logger")"; fi
}

session serial "pty://$T/r.tty" "serial://$T/r.tty" "$T/r.tty"
session can "can+unix://$T/c.sock?listen" "can+unix://$T/c.sock?wait_ms=3000" "$T/c.sock"

finish
