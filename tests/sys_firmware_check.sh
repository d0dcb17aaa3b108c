#!/usr/bin/env bash
# The embedded claims, checked on every `make test`: the Cortex-M4F image of firmware_iface
# (`make firmware-check`'s, built by `make test` beforehand) has no heap and no stdio and links
# every hot path in (firmware_iface/fw/check.sh), and its size is printed into the log.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
FW=${BUILD:-build}/fw
ELF=$FW/fwi_m4.elf
[ -s "$ELF" ] || { bad "$ELF not built (make test builds it; make firmware-check alone does too)"; finish; }
out=$(firmware_iface/fw/check.sh "$ELF" "$FW/obj" 2>&1)
rc=$?
echo "$out" | sed 's/^/# /'
check "firmware-check: no malloc/printf family in the image, hot paths linked in (exit $rc)" \
  '[ "$rc" -eq 0 ] && [ "$(echo "$out" | grep -c "^ok: ")" -eq 2 ]'
flash=$(echo "$out" | sed -n 's/^flash = text + data = \([0-9]*\) bytes.*/\1/p')
check "firmware-check printed the image's size (flash ${flash:-?} bytes)" '[ -n "$flash" ] && [ "$flash" -gt 0 ]'
finish
