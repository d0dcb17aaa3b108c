#!/usr/bin/env bash
# gaintune-rig's hil: device against tests/standin/libhil_standin.so (Quanser's HIL C API
# signatures, the ODE disk behind them), loaded by path: a full session and every fault
# (tests/rig_standin.sh), plus the library missing, the board not found and a card without the
# HIL watchdog.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
for b in gaintune-rig gaintuned gaintune-sim tests/libhil_standin.so; do
  [ -e "$BIN/$b" ] || { bad "$BIN/$b not built"; finish; }
done
NAME=hil
LIB=$(cd "$BIN/tests" && pwd)/libhil_standin.so
DEV="hil:qube_servo2_usb:0?lib=$LIB"
RUNENV=""
NOGUARD_NOTE="the stand-in does not model the HIL watchdog's expiry; a card that honours it zeroes the motor"
device_faults() {
  local out rc
  out=$("$BIN/gaintune-rig" --device "hil:qube_servo2_usb:0?lib=$OUT/no_such_libhil.so" --config configs/rig_disk.ini --link "pty://$OUT/x.pty" 2>&1); rc=$?
  check "hil: library missing: exit $rc, the library and what to install named ($(echo "$out" | tail -1 | cut -c1-120)...)" \
    '[ "$rc" -eq 3 ] && [[ "$out" == *"no_such_libhil.so"* ]] && [[ "$out" == *"install the Quanser SDK"* ]]'
  out=$(env -u GT_HIL_LIBRARY LD_LIBRARY_PATH=/nonexistent "$BIN/gaintune-rig" --device hil:qube_servo3_usb:0 --config configs/rig_disk.ini --link "pty://$OUT/x.pty" 2>&1); rc=$?
  check "hil: no library given and none installed: exit $rc, libhil.so.1 named" \
    '[ "$rc" -eq 3 ] && [[ "$out" == *"libhil.so"* ]] && [[ "$out" == *"quanser-sdk"* ]]'
  out=$(GT_STANDIN_FAULT=board_not_found "$BIN/gaintune-rig" --device "$DEV" --config configs/rig_disk.ini --link "pty://$OUT/x.pty" 2>&1); rc=$?
  check "hil: board not found: exit $rc ($(echo "$out" | grep -o "board not found.*" | head -1 | cut -c1-90)...)" \
    '[ "$rc" -eq 3 ] && [[ "$out" == *"board not found"* ]] && [[ "$out" == *"plugged in"* ]]'
  out=$("$BIN/gaintune-rig" --device "hil:qube_servo2_usb:1?lib=$LIB" --config configs/rig_disk.ini --link "pty://$OUT/x.pty" 2>&1); rc=$?
  check "hil: another identifier (no such board): exit $rc" '[ "$rc" -eq 3 ] && [[ "$out" == *"board not found"* ]]'
  rm -f "$STATE"
  out=$(GT_STANDIN_FAULT=no_watchdog timeout 10 "$BIN/gaintune-rig" --device "$DEV" --config configs/rig_disk.ini --link "pty://$OUT/x.pty" --duration 0.5 2>&1); rc=$?
  check "hil: a card without the watchdog is said so, and the rig runs (exit $rc)" \
    '[ "$rc" -eq 0 ] && [[ "$out" == *"does not support the HIL watchdog"* ]] && left_safe'
  out=$(timeout 10 "$BIN/gaintune-rig" --device "$DEV" --config configs/rig_disk.ini --link "pty://$OUT/x.pty" --duration 0.5 2>&1)
  check "hil: the watchdog armed where the card supports it" '[[ "$out" == *"watchdog armed"* ]]'
  out=$("$BIN/gaintune-rig" --device "$DEV" --config configs/rig_disk.ini --link "pty://$OUT/x.pty" --homing teleport 2>&1); rc=$?
  check "hil: teleport refused on a real device (exit $rc)" '[ "$rc" -eq 2 ] && [[ "$out" == *"only sim: devices can teleport"* ]]'
}
. tests/rig_standin.sh

# A Furuta session on the stand-in (GT_RIG_FURUTA=1): the pendulum starts hanging; the
# excitation and a few evaluations, every one homed by the swing-up (no teleport). Not run by
# default: on this stand-in the swing-up sometimes lets the arm run past its limit and homes
# again, and a loaded machine then stretches the session past its timeout (docs/RIG.md).
if [ "${GT_RIG_FURUTA:-0}" != 1 ]; then
  skip "hil furuta: the Furuta session on the stand-in runs with GT_RIG_FURUTA=1 (its swing-up is not reliable enough there for make test)"
  finish
fi
FOUT=$OUT/furuta
mkdir -p "$FOUT"
sed -e "s|^link = .*|link = serial://$FOUT/rig.pty?baud=115200|" -e "s|^log = .*|log = $FOUT/sysid.lcm|" \
    -e "s|^path = .*|path = $FOUT/furuta.journal|" -e "s|^best_k = .*|best_k = $FOUT/best_K.csv|" \
    -e "s|^experiments = .*|experiments = 2|" -e "s|^evaluations = .*|evaluations = 4|" -e "s|^retries = .*|retries = 10|" \
    -e '/^plot = /d' -e '/^status_url = /d' -e '/^status_channel = /d' \
    configs/rig_furuta_host.ini > "$FOUT/host.ini"
# the rig's watchdog at 3 s and no rig_state outside the experiments (--state-decimation 0):
# gaintuned neither heartbeats nor reads the link while its tuner computes the next gain, which
# takes longer than the config's 500 ms on a loaded machine (the rig then refuses with
# NO_HEARTBEAT, its pendulum falls in SAFE, and the 250 Hz state stream backs up in the pty)
sed -e 's/^heartbeat_timeout_ms = .*/heartbeat_timeout_ms = 3000/' configs/rig_furuta.ini > "$FOUT/rig.ini"
rm -f "$STATE"
GT_STANDIN_PLANT=furuta GT_STANDIN_START=hanging GT_STANDIN_SEED=${GT_STANDIN_SEED:-7} \
  "$BIN/gaintune-rig" --device "$DEV" --config "$FOUT/rig.ini" --link "pty://$FOUT/rig.pty" --state-decimation 0 \
  > "$FOUT/rig.out" 2>&1 &
RIG=$!
for _ in $(seq 50); do [ -e "$FOUT/rig.pty" ] && break; sleep 0.1; done
timeout 240 "$BIN/gaintuned" --config "$FOUT/host.ini" > "$FOUT/session.out" 2> "$FOUT/session.err"
rc=$?
kill -TERM "$RIG"; wait "$RIG"; rig_rc=$?
check "hil furuta: gaintuned ran the session from hanging (exit $rc): $(tail -1 "$FOUT/session.out")" \
  '[ "$rc" -eq 0 ] && grep -Eq "$(summary_re 4)" "$FOUT/session.out"'
ran=$(grep -cE "^eval [0-9]+/4 seq=[0-9]+ (ok|aborted) " "$FOUT/session.out")
nom=$(grep -c "^nominal: the \[sysid\] gain ran on the rig" "$FOUT/session.out")
rehome=$(grep -c "^rig 1: homing failed for .* run again" "$FOUT/session.out")  # each run again
check "hil furuta: both experiments completed, $ran of 4 evaluations ran on the rig ($rehome homing failures run again: $(grep -o "homing failed for seq [0-9]* ([^)]*)" "$FOUT/session.out" | head -1))" \
  '[ "$(grep -c "^excite [0-9]*/2 .* end=completed" "$FOUT/session.out")" -eq 2 ] && [ "$ran" -ge 1 ]'
check "hil furuta: every experiment and episode homed physically with a swing-up, no teleport (exit $rig_rc): $(grep -o "reset=.*homing_s_max=[^ ]*" "$FOUT/rig.out")" \
  '[ "$rig_rc" -eq 0 ] && grep -q "reset=physical homings=$((2 + nom + ran + rehome)) swingups=[1-9][0-9]* teleports=0" "$FOUT/rig.out" && left_safe'
# the rig's counters as gaintuned read them from its last rig_status on the link
st_line=$(grep -o "rig 1 status: .*" "$FOUT/session.err" | tail -1)
rig_sw=$(sed -n 's/.* swingups=\([0-9]*\) .*/\1/p' "$FOUT/rig.out" | tail -1)
rig_ov=$(sed -n 's/.* overruns=\([0-9]*\) .*/\1/p' "$FOUT/rig.out" | tail -1)
st_sw=$(echo "$st_line" | sed -n 's/.* swingups=\([0-9]*\) .*/\1/p')
st_ov=$(echo "$st_line" | sed -n 's/.* loop_overruns=\([0-9]*\) .*/\1/p')
check "hil furuta: rig_status carries the loop and homing counters ($st_line; the rig's line: swingups=$rig_sw overruns=$rig_ov)" \
  '[ -n "$st_sw" ] && [ "$st_sw" = "$rig_sw" ] && [ "$st_ov" -le "$rig_ov" ] && [[ "$st_line" == *"homing_last_s="* ]] && [[ "$st_line" != *"homing_last_s=0.000"* ]]'
finish
