#!/usr/bin/env bash
# A whole tuning session over serial on a real pseudo-terminal pair, the excitation recorded
# through it first (tests/daemon_session.sh): gaintune-sim owns the pty
# (link pty://PATH: posix_openpt, raw mode, slave exposed at PATH) and gaintuned opens the slave
# as serial://PATH?baud=115200 (termios raw). Frames are COBS + CRC-32 (firmware_iface).
set -u
BIN=${BIN:-build/bin}
# The first session records the system-ID log through its link (tests/daemon_session.sh);
# GT_REC_FLAGS=--no-quantize (a diagnostic) records true states beforehand instead.
REC_FLAGS=${GT_REC_FLAGS:-}
SIM_FLAGS=${GT_SIM_FLAGS:-}
OUT=$(mktemp -d /tmp/gt_sys_daemon_serial.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
n=0; failed=0
ok()  { n=$((n + 1)); echo "ok $n - $1"; }
bad() { n=$((n + 1)); failed=1; echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }
. tests/daemon_session.sh
session serial "pty://$OUT/rig.pty" "serial://$OUT/rig.pty?baud=115200" "${GT_SYS_EVALS:-5}"
exit $failed
