#!/usr/bin/env bash
# `make bench-rig`: gaintune-rig's real-time loop on sim:furuta at 250 Hz and 1 kHz for
# SECONDS (default 60) each, with no host (the controller ticks, estimates and streams its
# rig_state on LCM, loopback, a private port: a send that never waits for a reader): wake-up latency p50 / p99 / max and overruns per rate, as
# measured on this machine (a figure, never a pass/fail). Usage: bench_loop.sh [SECONDS] [BIN]
set -u
SECS=${1:-60}
BIN=${2:-build/bin}
OUT=$(mktemp -d /tmp/gt_bench_rig.XXXXXX); trap 'rm -rf "$OUT"' EXIT
echo "rate_hz,seconds,ticks,overruns,latency_us_p50,latency_us_p99,latency_us_max,rt"
for rate in 250 1000; do
  port=$((20000 + ($$ + rate) % 20000))
  "$BIN/gaintune-rig" --device sim:furuta --link "lcm://udpm://239.255.76.67:$port?ttl=0" --realtime \
    --rate "$rate" --duration "$SECS" --heartbeat-timeout-ms 0 > "$OUT/rig$rate.out" 2>&1
  line=$(grep "^gaintune-rig: rig " "$OUT/rig$rate.out" | tail -1)
  get() { echo "$line" | sed -n "s/.* $1=\([^ ]*\).*/\1/p"; }
  rt=locked+fifo
  grep -q "warning: mlockall" "$OUT/rig$rate.out" && rt=${rt/locked/unlocked}
  grep -q "warning: SCHED_FIFO" "$OUT/rig$rate.out" && rt=${rt/fifo/normal}
  echo "$rate,$SECS,$(get timed),$(get overruns),$(get latency_us_p50),$(get latency_us_p99),$(get latency_us_max),$rt"
done
