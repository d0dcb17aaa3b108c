#!/usr/bin/env bash
# lcm-spy sees every gaintune type. Headless part: lcm's own ClassDiscoverer (what spy runs at
# start) finds a class for every firmware_iface/msg/*.lcm in the types jar. Display part (when
# Xvfb is installed): the real lcm.spy.Spy starts on an Xvfb display and decodes gains_t
# published by a C process (tests/spy/SpyProbe.java reads spy's own channel table), and
# `make spy` itself starts spy (no -Xincgc failure, jchart2d found). TAP output; bounded.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
B=${BUILD:-build}
JAR=$B/share/gaintune_types.jar
LCM_JAR=${LCM_JAR:-/usr/share/java/lcm.jar}
JCHART=${JCHART_JAR:-/usr/share/java/jchart2d.jar}
# The project's group on a port of this run's own: other tests on 7667 never see our gains.
URL=$(lcm_url "$(private_port)")
T=$(mktemp -d /tmp/gt-spy.XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT

types=$(sed -n 's/^ *struct *\([A-Za-z0-9_]*\).*/\1/p' firmware_iface/msg/*.lcm | sort)
ntypes=$(echo "$types" | wc -l)

# 1. class discovery finds every type
if [ -f "$JAR" ]; then
  CLASSPATH=$JAR timeout -k 5 60 java -cp "$LCM_JAR" lcm.util.ClassDiscoverer >"$T/disc" 2>&1
  missing=""
  for t in $types; do grep -q "class gtmsg\.$t\$" "$T/disc" || missing="$missing $t"; done
  if [ -z "$missing" ] && [ "$ntypes" -ge 7 ]; then
    ok "ClassDiscoverer finds all $ntypes gtmsg types in $JAR"
  else bad "ClassDiscoverer finds every gtmsg type" "missing:$missing" "$(head -20 "$T/disc")"; fi
else
  bad "types jar $JAR exists (make builds it)"
fi

# 2. spy's own type database (LCMTypeDatabase) and the probe need a display: Xvfb.
if ! command -v Xvfb >/dev/null; then
  echo "# Xvfb not installed: lcm-spy under a display not exercised (skipped)"
  finish
fi
Xvfb -displayfd 3 -nolisten tcp -screen 0 1280x800x24 3>"$T/dpy" >"$T/xvfb.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -s "$T/dpy" ] && break; sleep 0.05; done
if [ ! -s "$T/dpy" ]; then
  echo "# Xvfb did not start ($(head -3 "$T/xvfb.log")): display part skipped"
  finish
fi
export DISPLAY=:$(head -1 "$T/dpy")
echo "# Xvfb on $DISPLAY"

# 3. the real Spy decodes gains published by a C process (gaintune-linkcat).
timeout -k 5 60 java -cp "$LCM_JAR:$JCHART:$JAR:$B/spyprobe" lcm.spy.SpyProbe "$URL" GT_GAINS gtmsg.gains_t 20 45 \
  >"$T/probe" 2>&1 &
pp=$!; pids+=($pp)
timeout -k 5 60 "$B/bin/gaintune-linkcat" --url "lcm://$URL" --role host --send gains --count 2000 --interval-ms 20 \
  >/dev/null 2>&1 &
lp=$!; pids+=($lp)
wait "$pp"; rc=$?
kill "$lp" 2>/dev/null
if [ "$rc" = 0 ] && grep -q "Found $ntypes LCM types" "$T/probe" && grep -q '^spy decoded channel=GT_GAINS class=gtmsg.gains_t' "$T/probe"; then
  ok "lcm-spy under Xvfb: $(grep '^spy decoded' "$T/probe")"
else bad "lcm-spy under Xvfb decodes GT_GAINS" "rc=$rc" "$(head -20 "$T/probe")"; fi

# 4. `make spy` starts spy (runs until timeout stops it: exit 124) and finds the types.
timeout -k 5 12 make -s --no-print-directory spy SPY_URL="$URL" >"$T/make" 2>&1; rc=$?
if [ "$rc" = 124 ] && grep -q "Found $ntypes LCM types" "$T/make" && ! grep -qiE "exception|unrecognized|could not" "$T/make"; then
  ok "make spy starts lcm-spy on $DISPLAY with all $ntypes types"
else bad "make spy starts lcm-spy" "rc=$rc" "$(head -20 "$T/make")"; fi

# 5. without a display `make spy` says what is missing.
env -u DISPLAY timeout -k 5 30 make -s --no-print-directory spy >"$T/nod" 2>&1; rc=$?
if [ "$rc" != 0 ] && grep -q "no X display" "$T/nod"; then ok "make spy without DISPLAY: '$(grep -m1 'no X display' "$T/nod")'"
else bad "make spy without DISPLAY fails clearly" "rc=$rc" "$(cat "$T/nod")"; fi

finish
