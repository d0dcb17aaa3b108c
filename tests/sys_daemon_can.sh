#!/usr/bin/env bash
# A whole tuning session over CAN. This kernel may have no AF_CAN, so the session runs over an
# AF_UNIX SOCK_SEQPACKET socket carrying 16-byte struct can_frame records (can+unix://: the
# same ISO-TP transport and frame codec, no kernel filters or error frames). Where AF_CAN and a
# vcan interface exist (GT_VCAN, default vcan0), the session also runs on can://vcan0;
# otherwise that case is reported as skipped.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
# The first session records the system-ID log through its link (tests/daemon_session.sh);
# GT_REC_FLAGS=--no-quantize (a diagnostic) records true states beforehand instead.
REC_FLAGS=${GT_REC_FLAGS:-}
SIM_FLAGS=${GT_SIM_FLAGS:-}
OUT=$(mktemp -d /tmp/gt_sys_daemon_can.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
. tests/daemon_session.sh
session can-socketpair "can+unix://$OUT/can.sock?listen&wait_ms=20000" "can+unix://$OUT/can.sock?wait_ms=5000" "${GT_SYS_EVALS:-5}"
VCAN=${GT_VCAN:-vcan0}
if [ -d /proc/net/can ] && [ -e "/sys/class/net/$VCAN" ]; then
  session can-vcan "can://$VCAN" "can://$VCAN" "${GT_SYS_EVALS:-5}"
else
  skip "can://$VCAN: no AF_CAN or no $VCAN interface on this kernel"
fi
finish
