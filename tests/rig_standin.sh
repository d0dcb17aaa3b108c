#!/usr/bin/env bash
# gaintune-rig against a stand-in Qube (tests/standin/): a full tuning session (excitation and
# evaluations, physical homing) and every fault, with TAP checks. Not a test by itself:
# tests/sys_rig_hil.sh and tests/sys_rig_spidev.sh source it after setting
#   NAME    hil | spidev
#   DEV     the --device URL
#   RUNENV  the environment the rig needs (e.g. LD_PRELOAD=... for spidev)
# and the functions device_faults (their own open-time faults). The link is a pty pair:
# gaintune-rig serves pty://, gaintuned opens serial:// (no network).
BIN=${BIN:-build/bin}
OUT=${BUILD:-build}/test-rig-$NAME
rm -rf "$OUT"; mkdir -p "$OUT"
STATE=$OUT/device.state
export GT_STANDIN_STATE=$STATE
K=$OUT/K_nominal.csv
"$BIN/gaintune-sim" --system disk --lqr > "$K"

host_cfg() {  # the host config for a rig on $OUT/$1.pty, journal $OUT/$1.journal
  sed -e "s|^link = .*|link = serial://$OUT/$1.pty?baud=115200|" \
      -e "s|^log = .*|log = $OUT/$1_sysid.lcm|" -e "s|^gain = .*|gain = $K|" \
      -e "s|^path = .*|path = $OUT/$1.journal|" -e "s|^best_k = .*|best_k = $OUT/$1_K.csv|" \
      configs/rig_disk_host.ini > "$OUT/$1.ini"
}
start_rig() {  # name, extra args: the rig on $OUT/name.pty in the background (RIG = its pid)
  local name=$1; shift
  env $RUNENV "$BIN/gaintune-rig" --device "$DEV" --config configs/rig_disk.ini \
    --link "pty://$OUT/$name.pty" "$@" > "$OUT/$name.rig" 2>&1 &
  RIG=$!
  for _ in $(seq 50); do [ -e "$OUT/$name.pty" ] && break; sleep 0.1; done
}
field() { sed -n "s/.*$1=\([^ ]*\).*/\1/p" "$STATE"; }
wait_amp() {  # until the amplifier is $1 in an episode (LEDs: homing yellow, running blue,
              # exciting magenta), at most $2 tenths of a second
  for _ in $(seq "$2"); do
    case "$(field leds)" in 1.00,1.00,0.00|0.00,0.00,1.00|1.00,0.00,1.00) [ "$(field amp)" = "$1" ] && return 0;; esac
    sleep 0.1
  done; return 1
}
control_pid() { sed -n 's/.*control pid \([0-9]*\).*/\1/p' "$OUT/$1.rig"; }
left_safe() { [ "$(field amp)" = 0 ] && [ "$(field volts)" = 0.0000 ]; }

# 1. a whole session: excitation, system ID, evaluations, every episode homed physically
host_cfg session
rm -f "$STATE"
start_rig session
timeout 240 "$BIN/gaintuned" --config "$OUT/session.ini" > "$OUT/session.out" 2> "$OUT/session.err"
rc=$?
kill -TERM "$RIG"; wait "$RIG"; rig_rc=$?
NEXP=$(sed -n 's/^experiments = //p' "$OUT/session.ini")
NEV=$(sed -n 's/^evaluations = //p' "$OUT/session.ini")
NNOM=$(grep -c "^nominal: the \[sysid\] gain ran on the rig" "$OUT/session.out")  # the balance gain's episode
NCONF=$(grep -c "^confirm [0-9]*/[0-9]* " "$OUT/session.out")  # the confirmation of the best
check "$NAME: gaintuned ran the session (exit $rc): $(tail -1 "$OUT/session.out")" \
  '[ "$rc" -eq 0 ] && grep -Eq "$(summary_re "$NEV")" "$OUT/session.out"'
check "$NAME: all $NEXP excitation experiments completed on the stand-in" \
  '[ "$(grep -c "^excite [0-9]*/$NEXP .* end=completed" "$OUT/session.out")" -eq "$NEXP" ]'
check "$NAME: every evaluation ran (ok) with physical homing: $(grep -o "reset=.*homing_s_max=[^ ]*" "$OUT/session.rig")" \
  '[ "$(grep -c "^eval [0-9]*/$NEV .* ok " "$OUT/session.out")" -eq "$NEV" ] && [ "$NCONF" -ge 3 ] && grep -q "reset=physical homings=$((NEXP + NNOM + NEV + NCONF)) swingups=0 teleports=0" "$OUT/session.rig"'
# the loop and homing counters as gaintuned read them from the rig's last rig_status on the link
st_line=$(grep -o "rig 1 status: .*" "$OUT/session.err" | tail -1)
st_ov=$(echo "$st_line" | sed -n 's/.* loop_overruns=\([0-9]*\) .*/\1/p')
st_lat=$(echo "$st_line" | sed -n 's/.* loop_latency_max_us=\([0-9]*\) .*/\1/p')
rig_ov=$(sed -n 's/.* overruns=\([0-9]*\) .*/\1/p' "$OUT/session.rig" | tail -1)
rig_lat=$(sed -n 's/.* latency_us_max=\([0-9]*\).*/\1/p' "$OUT/session.rig" | tail -1)
check "$NAME: rig_status carries the loop and homing counters ($st_line; the rig's line: overruns=$rig_ov latency_us_max=$rig_lat)" \
  '[ -n "$st_ov" ] && [ -n "$rig_ov" ] && [ "$st_ov" -le "$rig_ov" ] && [ "$st_lat" -le "$rig_lat" ] && [[ "$st_line" == *" swingups=0 falls=0 homing_last_s="* ]] && [[ "$st_line" != *"homing_last_s=0.000"* ]]'
check "$NAME: SIGTERM stops the rig cleanly (exit $rig_rc) and leaves 0 V, amplifier off ($(cat "$STATE"))" \
  '[ "$rig_rc" -eq 0 ] && left_safe && grep -q "guard: .* reset: 0 V, amplifier off" "$OUT/session.rig"'

# 2. faults during an episode: the status bit aborts with its own reason, 0 V, amplifier off
for f in amp_fault stall_error stall_detected; do
  host_cfg "$f"
  rm -f "$STATE"
  GT_STANDIN_FAULT="$f@350" start_rig "$f"
  timeout 30 "$BIN/gaintuned" --config "$OUT/$f.ini" > "$OUT/$f.out" 2> "$OUT/$f.err" &
  D=$!
  wait "$RIG"; rig_rc=$?
  for _ in $(seq 50); do kill -0 "$D" 2>/dev/null || break; sleep 0.1; done
  kill -TERM "$D" 2>/dev/null; wait "$D"; d_rc=$?
  want=$f; [ "$f" = amp_fault ] && want=amplifier_fault
  check "$NAME: $f at sample 350 stops the rig (exit $rig_rc): $(grep -o "device fault.*" "$OUT/$f.rig" | head -1)" \
    '[ "$rig_rc" -eq 4 ] && grep -q "device fault: $want" "$OUT/$f.rig" && left_safe'
  check "$NAME: $f: the episode in progress was aborted with a report, not left running" \
    'grep -q " 1 aborted" "$OUT/$f.rig"'
  check "$NAME: $f: gaintuned stopped the session on the report's own reason (exit $d_rc): $(grep -o "device fault: [a-z ]*" "$OUT/$f.err" | head -1)" \
    '[ "$d_rc" -ne 0 ] && grep -q "device fault: ${want/_/ }" "$OUT/$f.err" && ! grep -q "non-finite" "$OUT/$f.err"'
done

# 3. the link goes silent mid-episode: the controller's watchdog aborts it and falls back to
# its safe controller (SAFE: the LEDs red; the disk's position gain towards 0)
host_cfg silent
rm -f "$STATE"
start_rig silent
"$BIN/gaintuned" --config "$OUT/silent.ini" > "$OUT/silent.out" 2> "$OUT/silent.err" &
D=$!  # gaintuned itself (not under timeout): SIGSTOP must reach it
wait_amp 1 100; leds_before=$(field leds)
kill -STOP "$D"
sleep 1.5
leds_silent=$(field leds)
kill -CONT "$D"; kill -TERM "$D"; wait "$D" 2>/dev/null
kill -TERM "$RIG"; wait "$RIG"; rig_rc=$?
check "$NAME: link silent mid-episode: the watchdog aborted it and the rig is in SAFE (LEDs $leds_before -> $leds_silent), then stopped cleanly" \
  '[ "$leds_before" != 1.00,0.00,0.00 ] && [ "$leds_silent" = 1.00,0.00,0.00 ] && grep -q " 1 aborted" "$OUT/silent.rig" && [ "$rig_rc" -eq 0 ] && left_safe'

# 4. kill -9 of the control process mid-episode: the guard resets the device
host_cfg kill9
rm -f "$STATE"
start_rig kill9
timeout 60 "$BIN/gaintuned" --config "$OUT/kill9.ini" > "$OUT/kill9.out" 2> "$OUT/kill9.err" &
D=$!
wait_amp 1 100; amp_before=$(field amp)
CP=$(control_pid kill9)
kill -9 "$CP"
wait "$RIG"; rig_rc=$?
kill -TERM "$D" 2>/dev/null; wait "$D" 2>/dev/null
check "$NAME: kill -9 of the control process (pid $CP) mid-episode: the guard left 0 V, amplifier off (amp $amp_before, then: $(cat "$STATE"); exit $rig_rc)" \
  '[ "$amp_before" = 1 ] && left_safe && [ "$rig_rc" -eq 137 ] && grep -q "killed by signal 9" "$OUT/kill9.rig"'

# 5. kill -9 of the guard: the control process gets SIGTERM and stops safely itself
host_cfg kguard
rm -f "$STATE"
start_rig kguard
timeout 60 "$BIN/gaintuned" --config "$OUT/kguard.ini" > "$OUT/kguard.out" 2> "$OUT/kguard.err" &
D=$!
wait_amp 1 100; amp_before=$(field amp)
CP=$(control_pid kguard)
kill -9 "$RIG"; wait "$RIG" 2>/dev/null
for _ in $(seq 50); do kill -0 "$CP" 2>/dev/null || break; sleep 0.1; done
kill -TERM "$D" 2>/dev/null; wait "$D" 2>/dev/null
check "$NAME: kill -9 of the guard: the control process stopped safely by itself (amp $amp_before, then: $(cat "$STATE"))" \
  '[ "$amp_before" = 1 ] && ! kill -0 "$CP" 2>/dev/null && left_safe'

# 6. kill -9 without the guard (--no-guard): what the device is left with
host_cfg noguard
rm -f "$STATE"
start_rig noguard --no-guard
timeout 60 "$BIN/gaintuned" --config "$OUT/noguard.ini" > "$OUT/noguard.out" 2> "$OUT/noguard.err" &
D=$!
wait_amp 1 100
kill -9 "$RIG"; wait "$RIG" 2>/dev/null
sleep 0.3
kill -TERM "$D" 2>/dev/null; wait "$D" 2>/dev/null
echo "# $NAME: kill -9 with --no-guard leaves: $(cat "$STATE") ($NOGUARD_NOTE)"
check "$NAME: kill -9 with --no-guard leaves the last command applied (amplifier on): the guard is what resets it" \
  '[ "$(field amp)" = 1 ]'

device_faults
