#!/usr/bin/env bash
# gaintune-rig's spidev: device against tests/standin/spidev_shim.so (LD_PRELOAD over open and
# ioctl on /dev/spidev9.*: SPI mode 2, 1 MHz, 17-byte frames answered by the ODE disk): a full
# session and every fault (tests/rig_standin.sh), plus a missing device and a wrong module id.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
for b in gaintune-rig gaintuned gaintune-sim tests/spidev_shim.so; do
  [ -e "$BIN/$b" ] || { bad "$BIN/$b not built"; finish; }
done
NAME=spidev
SHIM=$(cd "$BIN/tests" && pwd)/spidev_shim.so
DEV=spidev:/dev/spidev9.0
RUNENV="LD_PRELOAD=$SHIM"
NOGUARD_NOTE="whether the Qube's panel stops the motor when frames stop is not known"
device_faults() {
  local out rc
  out=$(LD_PRELOAD=$SHIM "$BIN/gaintune-rig" --device spidev:/dev/spidev7.7 --config configs/rig_disk.ini --link "pty://$OUT/x.pty" 2>&1); rc=$?
  check "spidev: no such device: exit $rc, the path and the cause named" \
    '[ "$rc" -eq 3 ] && [[ "$out" == *"/dev/spidev7.7: No such file"* ]]'
  rm -f "$STATE"
  out=$(GT_STANDIN_FAULT=module_id LD_PRELOAD=$SHIM "$BIN/gaintune-rig" --device "$DEV" --config configs/rig_disk.ini --link "pty://$OUT/x.pty" 2>&1); rc=$?
  check "spidev: wrong module id: exit $rc ($(echo "$out" | grep -o "module id.*" | cut -c1-60)...), left at the reset frame" \
    '[ "$rc" -eq 3 ] && [[ "$out" == *"module id 778, not 777"* ]] && left_safe'
}
. tests/rig_standin.sh
finish
