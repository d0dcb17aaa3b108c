#!/usr/bin/env bash
# A whole tuning session over serial on a real pseudo-terminal pair, the excitation recorded
# through it first (tests/daemon_session.sh): gaintune-rig --device sim:furuta owns the pty
# (link pty://PATH: posix_openpt, raw mode, slave exposed at PATH) and gaintuned opens the slave
# as serial://PATH?baud=115200 (termios raw). Frames are COBS + CRC-32 (firmware_iface).
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
# The first session records the system-ID log through its link (tests/daemon_session.sh);
# GT_REC_FLAGS=--no-quantize (a diagnostic) records true states beforehand instead.
REC_FLAGS=${GT_REC_FLAGS:-}
SIM_FLAGS=${GT_SIM_FLAGS:-}
OUT=$(mktemp -d /tmp/gt_sys_daemon_serial.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
. tests/daemon_session.sh
session serial "pty://$OUT/rig.pty" "serial://$OUT/rig.pty?baud=115200" "${GT_SYS_EVALS:-5}"
# a signed session (both sides hold the key): the excitation's excite_t are signed like gains
if command -v xxd > /dev/null; then
  (umask 077; head -c 32 /dev/urandom | xxd -p -c 64 > "$OUT/rig.key")
  SESSION_LOG=$OUT/signed.lcm SIM_FLAGS="${SIM_FLAGS:-} --key-file $OUT/rig.key" \
    session serial-signed "pty://$OUT/rig2.pty" "serial://$OUT/rig2.pty?baud=115200" 3 \
    -e "s#^rig_id = 1#rig_id = 1\nkey_file = $OUT/rig.key#"
  check "serial-signed: the rig refused nothing ($(sed -n 's/.*refused: //p' "$OUT/serial-signed.sim.out"))" \
    'grep -q "refused: 0 crc, 0 framing, 0 oversize, 0 fingerprint, 0 foreign, 0 auth, 0 stale" "$OUT/serial-signed.sim.out"'
else
  skip "signed session: no xxd to make a key"
fi
finish
