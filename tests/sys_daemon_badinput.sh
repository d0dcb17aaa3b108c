#!/usr/bin/env bash
# Bad configs and logs reach gaintuned: each gets one error line naming the file and the line
# (configs) or the byte offset (logs), exit status 2 (config) or 1 (log), and no journal is
# created or changed. Bad excitation settings are refused before anything is sent, and a
# recording without a rig stops with no log written.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
OUT=$(mktemp -d /tmp/gt_sys_daemon_bad.XXXXXX)
trap 'rm -rf "$OUT"' EXIT

[ -x "$BIN/gaintuned" ] || { bad "$BIN/gaintuned not built"; finish; }

base() {  # a valid config using log $1
  sed -e "s#^log = .*#log = $1#" -e "s#^path = .*#path = $OUT/j.journal#" \
      -e "/^plot = /d" -e "/^best_k = /d" -e "/^status_url = /d" -e "s/^record = true/record = false/" \
      -e "s#^link = .*#link = lcm://$(lcm_url "$(private_port)")#" \
      configs/furuta_lcm.ini
}

expect() {  # name, config file, exit status, regex of the message
  local name=$1 cfg=$2 want_rc=$3 re=$4 out rc
  out=$(timeout 20 "$BIN/gaintuned" --config "$cfg" --quiet 2>&1 >/dev/null); rc=$?
  if [ "$rc" -eq "$want_rc" ] && [[ "$out" =~ $re ]] && [ ! -e "$OUT/j.journal" ]; then
    ok "$name: $out"
  else
    bad "$name: exit $rc (want $want_rc), message '$out' (want /$re/), journal $( [ -e "$OUT/j.journal" ] && echo created || echo absent)"
  fi
  rm -f "$OUT/j.journal"
}

LOG=$OUT/none.lcm
C=$OUT/c.ini
base "$LOG" | sed 's/^dda_gamma = /dda_gama = /' > "$C"
ln=$(grep -n '^dda_gama' "$C" | cut -d: -f1)
expect "unknown key" "$C" 2 "^gaintuned: $C:$ln: unknown key \[tuner\] dda_gama$"

base "$LOG" | sed 's/^nu = 1/nu =/' > "$C"
ln=$(grep -n '^nu =' "$C" | cut -d: -f1)
expect "missing value" "$C" 2 "^gaintuned: $C:$ln: missing value for \[rig\] nu$"

base "$LOG" | sed 's/^R = \[\[0.1\]\]/R = [0.1, 0] [0, 0.1]/' > "$C"
ln=$(grep -n '^R =' "$C" | cut -d: -f1)
expect "wrong dimensions" "$C" 2 "^gaintuned: $C:$ln: \[task\] R is 2 x 2, expected 1 x 1"

base "$LOG" | sed '/^x0 = /d' > "$C"
expect "missing key" "$C" 2 "^gaintuned: $C: missing key \[rig\] x0$"

# the excitation experiment's keys
base "$LOG" | sed 's/^signal = .*/signal = chirp/' > "$C"
ln=$(grep -n '^signal =' "$C" | cut -d: -f1)
expect "unknown excitation signal" "$C" 2 "^gaintuned: $C:$ln: \[sysid\] signal = 'chirp' is not white, prbs or multisine$"
base "$LOG" | sed 's/^amplitude = .*/amplitude = [2, 1]/' > "$C"
ln=$(grep -n '^amplitude =' "$C" | cut -d: -f1)
expect "amplitude per input" "$C" 2 "^gaintuned: $C:$ln: \[sysid\] amplitude is 1 x 2, expected 1 x 1"
base "$LOG" | sed 's/^ticks = .*/&\nx_limit = [3, 0, 100, 100]/' > "$C"
ln=$(grep -n '^x_limit = \[3, 0, 100, 100\]' "$C" | cut -d: -f1)
expect "experiment state limit" "$C" 2 "^gaintuned: $C:$ln: \[sysid\] x_limit entries must be > 0 \(state 2 is 0\)$"
# the experiments' start state ([sysid] x0: the configs' upright start, not the task's x0)
base "$LOG" | sed 's/^x0 = \[0, 0, 0, 0\]$/x0 = [0, 0, 0]/' > "$C"
ln=$(grep -n '^x0 = \[0, 0, 0\]' "$C" | cut -d: -f1)
expect "experiment start state of the wrong size" "$C" 2 "^gaintuned: $C:$ln: \[sysid\] x0 is 1 x 3, expected 1 x 4"
base "$LOG" | sed 's/^x0 = \[0, 0, 0, 0\]$/x0 = [0, 0.6, 0, 0]\nx_limit = [3, 0.5, 100, 100]/' > "$C"
expect "experiment start state outside its stop bounds" "$C" 2 "^gaintuned: $C(:[0-9]+)?: \[sysid\] x0 \(default: \[rig\] x0\): state 2 = 0.6 is outside x_limit 0.5$"
printf '1,2,3\n' > "$OUT/k3.csv"
base "$LOG" | sed -e 's/^record = false/record = true/' -e "s#^gain = .*#gain = $OUT/k3.csv#" > "$C"
ln=$(grep -n '^gain =' "$C" | cut -d: -f1)
expect "dither gain of the wrong shape (read before anything is sent)" "$C" 1 "^gaintuned: $C:$ln: \[sysid\] gain: $OUT/k3.csv is 1 x 3, expected nu x nx = 1 x 4"
base "$LOG" | sed -e 's/^record = false/record = true/' -e "s#^gain = .*#gain = $OUT/absent.csv#" > "$C"
expect "missing dither gain file" "$C" 1 "^gaintuned: $C:[0-9]+: \[sysid\] gain: $OUT/absent.csv: cannot open"
base "$OUT/rec.lcm" | sed -e 's/^record = false/record = true/' -e 's/^gain = .*/gain = none/' \
  -e 's/^report_timeout_ms = .*/report_timeout_ms = 800/' > "$C"
expect "recording with no rig on the link" "$C" 1 "gaintuned: rig 1 silent: no rig_status on lcm://[^ ]* within 800 ms$"
if [ -e "$OUT/rec.lcm" ] || [ -e "$OUT/rec.lcm.part" ]; then bad "no rig: a log was written"; else ok "no rig: no log or .part written"; fi

# logs: a truncated LCM log, a text file, a log of another message type
be32() { printf "$(printf '\\x%02x\\x%02x\\x%02x\\x%02x' $(( ($1 >> 24) & 255 )) $(( ($1 >> 16) & 255 )) $(( ($1 >> 8) & 255 )) $(( $1 & 255 )))"; }
event() {  # eventnum channel payload-bytes payload-char: one LCM log event (28-byte header)
  be32 $((0xEDA1DA01)); be32 0; be32 "$1"; be32 0; be32 $((1000 + $1)); be32 ${#2}; be32 "$3"
  printf '%s' "$2"; head -c "$3" /dev/zero | tr '\0' "$4"
}
{ for i in 0 1 2; do event $i GT_RIG_STATE 40 'x'; done; } > "$OUT/full.lcm"
head -c $(( $(stat -c %s "$OUT/full.lcm") - 7 )) "$OUT/full.lcm" > "$OUT/trunc.lcm"
{ for i in 0 1 2 3; do event $i GT_GAINS 32 'g'; done; } > "$OUT/other.lcm"
printf 'time,theta,alpha\n0,0.1,0\n' > "$OUT/text.lcm"
cut=$(( 2 * (28 + 12 + 40) ))
base "$OUT/trunc.lcm" > "$C"
expect "truncated log" "$C" 1 "^gaintuned: $OUT/trunc.lcm: truncated event at byte $cut"
base "$OUT/other.lcm" > "$C"
expect "log of another type" "$C" 1 "^gaintuned: $OUT/other.lcm: no gtmsg.rig_state_t events \(4 events: 4 on other channels"
base "$OUT/text.lcm" > "$C"
expect "not an LCM log" "$C" 1 "^gaintuned: $OUT/text.lcm: byte 0: not an LCM log"
base "$OUT/absent.lcm" > "$C"
expect "missing log" "$C" 1 "^gaintuned: $OUT/absent.lcm: no system-ID log"

out=$(timeout 20 "$BIN/gaintuned" --config /dev/null 2>&1); rc=$?
if [ "$rc" -eq 2 ] && [[ "$out" =~ "/dev/null: missing key [rig] nx" ]]; then ok "empty config: $out"; else bad "empty config: $rc '$out'"; fi
out=$(timeout 20 "$BIN/gaintuned" 2>&1); rc=$?
if [ "$rc" -eq 2 ] && [[ "$out" =~ usage ]]; then ok "no arguments: usage, exit 2"; else bad "no arguments: $rc '$out'"; fi
finish
