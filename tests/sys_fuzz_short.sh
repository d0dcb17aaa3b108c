#!/usr/bin/env bash
# A short, deterministic libFuzzer pass over every firmware_iface harness (frame, ISO-TP,
# controller) on each `make test`: fixed seeds and a fixed number of inputs, a fresh corpus
# (the committed protocol example for the frame decoder), so a run is repeatable and bounded.
# `make fuzz` is the long, time-bounded campaign with a corpus kept between runs.
# Inputs per harness and seed: 200000 for the decoders, 20000 for the controller (each input a
# script of messages and steps); GT_FUZZ_RUNS overrides all three, GT_FUZZ_SEEDS the seeds ("1 2").
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
DIR=${FUZZ_DIR:-build-fuzz}
SEEDS=${GT_FUZZ_SEEDS:-1 2}
# The same inputs every run also need the same addresses (the harnesses' coverage depends on
# them): address-space randomisation off for the fuzzer where the kernel lets us.
NORAND=(setarch "$(uname -m)" -R)
"${NORAND[@]}" true 2>/dev/null || { NORAND=(); echo "# setarch -R refused: addresses (and coverage) vary between runs"; }
T=$(mktemp -d /tmp/gt_fuzz_short.XXXXXX)
trap 'rm -rf "$T"' EXIT
for name in frame isotp ctrl; do
  case $name in ctrl) RUNS=${GT_FUZZ_RUNS:-20000} ;; *) RUNS=${GT_FUZZ_RUNS:-200000} ;; esac
  bin=$DIR/fuzz_$name
  if [ ! -x "$bin" ]; then bad "$bin not built (make test builds it)"; continue; fi
  for seed in $SEEDS; do
    corpus=$T/$name.$seed; mkdir -p "$corpus" "$T/art"
    [ "$name" = frame ] && printf '\x05\x02\x06\x05\x17\x83\xb5\x79\x00' > "$corpus/seed-protocol-example"
    log=$T/$name.$seed.log
    t0=$(date +%s.%N)
    # -max_total_time bounds a pathological slowdown; the pass itself ends at -runs
    timeout 300 "${NORAND[@]}" "$bin" -seed="$seed" -runs="$RUNS" -max_total_time=240 -reload=0 -print_final_stats=1 \
      -artifact_prefix="$T/art/" "$corpus" > "$log" 2>&1
    rc=$?
    t1=$(date +%s.%N)
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$')
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 | grep -oE '[0-9]+')
    secs=$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b - a}')
    if [ $rc -eq 0 ] && [ "${execs:-0}" -ge "$RUNS" ]; then
      ok "fuzz_$name seed $seed: $execs inputs in $secs s, coverage ${cov:-?} edges, no findings"
    else
      bad "fuzz_$name seed $seed: exit $rc after ${execs:-?} of $RUNS inputs ($secs s)" \
        "$(grep -E 'ERROR|SUMMARY|==[0-9]+==|Test unit written' "$log" | head -5)"
    fi
  done
done
finish
