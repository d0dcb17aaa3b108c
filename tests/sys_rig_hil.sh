#!/usr/bin/env bash
# gaintune-rig's hil: device against tests/standin/libhil_standin.so (Quanser's HIL C API
# signatures, the ODE disk behind them), loaded by path: a full session and every fault
# (tests/rig_standin.sh), plus the library missing, the board not found and a card without the
# HIL watchdog.
set -u
n=0; failed=0
ok()   { n=$((n + 1)); echo "ok $n - $1"; }
bad()  { n=$((n + 1)); failed=1; echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }
BIN=${BIN:-build/bin}
for b in gaintune-rig gaintuned gaintune-sim tests/libhil_standin.so; do
  [ -e "$BIN/$b" ] || { echo "not ok 1 - $BIN/$b not built"; exit 1; }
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
exit $failed
