#!/usr/bin/env bash
# firmware-check: proves the linked Cortex-M4F image has no heap and no stdio, and prints its
# size. Usage: check.sh IMAGE.elf OBJDIR (OBJDIR holds the -fstack-usage .su files).
set -u
elf=$1; objdir=$2
nm=${ARM_NM:-arm-none-eabi-nm}; size=${ARM_SIZE:-arm-none-eabi-size}
forbidden='^(malloc|free|calloc|realloc|_malloc_r|_free_r|_calloc_r|_realloc_r|_sbrk|_sbrk_r|printf|fprintf|sprintf|snprintf|vprintf|vfprintf|vsnprintf|_printf_r|_vfprintf_r|puts|putchar|fwrite|fputs|_fwrite_r|exit|abort)$'
syms=$("$nm" "$elf") || { echo "FAIL: cannot read symbols of $elf"; exit 1; }
bad=$(echo "$syms" | awk '{print $NF}' | grep -E "$forbidden" | sort -u)
echo "firmware-check: $elf (Cortex-M4F, -mfpu=fpv4-sp-d16 -mfloat-abi=hard, newlib-nano, -Os)"
if [ -n "$bad" ]; then
  echo "FAIL: forbidden symbols in the image:"; echo "$bad" | sed 's/^/  /'
  exit 1
fi
echo "ok: no malloc/free/calloc/realloc/sbrk/printf family/exit/abort in the image (nm)"
for s in fwi_ctrl_step_raw fwi_ctrl_on_message fwi_home_step fwi_home_idle fwi_frame_decode fwi_isotp_rx_frame fwi_hmac_sha256 \
         fwi_qube_unpack fwi_qube_tach_counts_per_s fwi_est_update fwi_excite_gen_next \
         fwi_excite_check gtmsg_gains_t_decode gtmsg_excite_t_decode; do
  echo "$syms" | grep -q " $s\$" || { echo "FAIL: $s is not in the image"; exit 1; }
done
echo "ok: controller, homing, frame codec, ISO-TP, HMAC, Qube codec, estimator, excitation and LCM decode are linked in"
"$size" -A "$elf" | awk '$1 ~ /^\.(isr_vector|text|ARM.exidx|data|bss|stack)$/ {printf "  %-12s %7d bytes\n", $1, $2}'
sec() { "$size" -A "$elf" | awk -v n="$1" '$1 == n {print $2}'; }
vec=$(sec .isr_vector); txt=$(sec .text); exi=$(sec .ARM.exidx); data=$(sec .data)
bss=$(sec .bss); stack=$(sec .stack)
text=$((vec + txt + ${exi:-0}))
echo "text=$text data=${data:-0} bss=$bss (stack reserve $stack not counted)"
echo "flash = text + data = $((text + ${data:-0})) bytes; static RAM = data + bss = $((${data:-0} + bss)) bytes, plus the stack"
if compgen -G "$objdir/firmware_iface/src/*.su" >/dev/null; then
  echo "largest stack frames (-fstack-usage, bytes):"
  cat "$objdir"/firmware_iface/src/*.su "$objdir"/firmware_iface/fw/*.su "$objdir"/build/fw/gen/*.su 2>/dev/null \
    | sort -t$'\t' -k2 -n -r | head -6 | awk -F'\t' '{printf "  %6d  %s\n", $2, $1}'
fi
