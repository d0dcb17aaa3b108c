#!/usr/bin/env bash
# gaintune-sim command line: --linearize format, --lqr → --episode round trip, unstable gains
# aborted, bad gain files and arguments rejected with one clear line, --record writes an LCM log,
# --excite runs excitation experiments through the firmware into an LCM log.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BUILD:-build}/bin/gaintune-sim
tmp=$(mktemp -d /tmp/sys_sim_cli.XXXXXX); trap 'rm -rf "$tmp"' EXIT

lin_shape() {  # system nx nu: A is nx rows of nx, blank line, B is nx rows of nu
  "$BIN" --system "$1" --linearize --dt 0.01 >"$tmp/lin" || return 1
  awk -v nx="$2" -v nu="$3" '
    /^$/ { blank++; next }
    { c = split($0, f, ","); for (i = 1; i <= c; i++) if (f[i] !~ /^-?[0-9.]+(e[-+]?[0-9]+)?$/) bad = 1
      if (blank == 0) { a++; if (c != nx) bad = 1 } else { b++; if (c != nu) bad = 1 } }
    END { exit !(blank == 1 && a == nx && b == nx && !bad) }' "$tmp/lin"
}
check_cmd "furuta --linearize prints 4x4 A, blank line, 4x1 B" lin_shape furuta 4 1
check_cmd "quadcopter --linearize prints 12x12 A, blank line, 12x4 B" lin_shape quadcopter 12 4

episode_roundtrip() {  # system horizon
  "$BIN" --system "$1" --lqr >"$tmp/K.csv" || return 1
  "$BIN" --system "$1" --episode --gains "$tmp/K.csv" --seed 4 >"$tmp/ep" || return 1
  grep -Eq "^cost=[0-9.e+-]+ steps=$2 abort=none$" "$tmp/ep" || { cat "$tmp/ep"; return 1; }
  # Same seed, same numbers; another seed, another cost.
  "$BIN" --system "$1" --episode --gains "$tmp/K.csv" --seed 4 | cmp -s - "$tmp/ep" || return 1
  ! "$BIN" --system "$1" --episode --gains "$tmp/K.csv" --seed 5 | cmp -s - "$tmp/ep"
}
check_cmd "cartpole nominal LQR episode completes 250 steps, repeats per seed" episode_roundtrip cartpole 250
check_cmd "furuta nominal LQR episode completes 1250 steps, repeats per seed" episode_roundtrip furuta 1250

unstable_aborts() {
  "$BIN" --system furuta --lqr | awk -F, '{ for (i = 1; i <= NF; i++) printf "%s%.17g", (i > 1 ? "," : ""), -$i; print "" }' >"$tmp/Kneg.csv"
  "$BIN" --system furuta --episode --gains "$tmp/Kneg.csv" | grep -Eq '^cost=.* steps=[0-9]+ abort=state_limit$'
}
check_cmd "positive-feedback gains abort on the state limit" unstable_aborts

rejects() {  # expected-stderr-regex, then args; must fail with exactly one stderr line matching
  local want=$1; shift
  if "$BIN" "$@" >/dev/null 2>"$tmp/e"; then return 1; fi
  [ "$(wc -l <"$tmp/e")" -eq 1 ] && grep -Eq -- "$want" "$tmp/e"
}
printf '1,2,3\n' >"$tmp/short.csv"
printf '1,2,x,4\n' >"$tmp/nan.csv"
printf '# K\n1,2,3,4\n5,6,7,8\n' >"$tmp/tall.csv"
check_cmd "a 1x3 K for furuta names the file and line" rejects "short.csv:1:6: 3 columns, expected 4" --system furuta --episode --gains "$tmp/short.csv"
check_cmd "a non-number names the entry" rejects "nan.csv:1:5: field 3 is not a number" --system furuta --episode --gains "$tmp/nan.csv"
check_cmd "too many rows is refused" rejects "tall.csv:3:1: more than 1 rows" --system furuta --episode --gains "$tmp/tall.csv"
check_cmd "a missing gains file names it" rejects "nope.csv: cannot open: No such file" --system furuta --episode --gains "$tmp/nope.csv"
check_cmd "an unknown system is refused" rejects "unknown system 'segway'" --system segway --lqr
check_cmd "two modes at once are refused" rejects "exactly one of" --system disk --lqr --linearize
check_cmd "a bad --dt is refused" rejects "--dt needs" --system disk --linearize --dt -1

record_log() {
  "$BIN" --system furuta --record "$tmp/f.lcm" --seed 2 | grep -Eq '^runs=5 events=[0-9]+ seconds=' || return 1
  # Every event starts with the LCM log sync word 0xEDA1DA01.
  [ "$(head -c 4 "$tmp/f.lcm" | od -An -tx1 | tr -d ' \n')" = "eda1da01" ]
}
check_cmd "--record writes an LCM event log of five runs" record_log
sysid_recovers_disk() {  # record → gaintune sysid --csv → [A B] within 1 % of --linearize
  "$BIN" --system disk --record "$tmp/d.lcm" --csv "$tmp/d.csv" --no-quantize --seed 3 >/dev/null || return 1
  "${BUILD:-build}/bin/gaintune" sysid --csv "$tmp/d.csv" --nx 2 --nu 1 >"$tmp/ab" || return 1
  "$BIN" --system disk --linearize >"$tmp/lin" || return 1
  # [A B] entries above 1e-3 within 1 %, the (zero) others within 2e-3 (noise leaks into them).
  awk -F, 'NR == FNR { if ($0 == "") { blank = 1; next } if (!blank) { a[++na] = $0 } else { b[++nb] = $0 } next }
    FNR <= 2 { split(a[FNR], ra, ","); for (j = 1; j <= 2; j++) ref[FNR, j] = ra[j]; ref[FNR, 3] = b[FNR]
      for (j = 1; j <= 3; j++) { d = $j - ref[FNR, j]; if (d < 0) d = -d; m = ref[FNR, j]; if (m < 0) m = -m
        if (m > 1e-3 && d > 0.01 * m) bad = 1; if (m <= 1e-3 && d > 2e-3) bad = 1 } }
    END { exit bad }' "$tmp/lin" "$tmp/ab"
}
check_cmd "the disk log through gaintune sysid recovers the FD model to 1 %" sysid_recovers_disk
check_cmd "--link points to gaintune-rig, the simulated rig on a link" rejects "gaintune-rig --device sim:" --system disk --link "bogus://x"
excite_log() {  # five firmware excitations until |alpha| > 30 deg → a log gaintune sysid reads
  "$BIN" --system furuta --excite white --amplitude 3 --ticks 2500 --limit 1=0.5236 --runs 5 \
    --log "$tmp/x.lcm" --seed 1 >"$tmp/xo" || return 1
  [ "$(grep -Ec '^run=[1-5] steps=[0-9]+ abort=state_limit$' "$tmp/xo")" = 5 ] || { cat "$tmp/xo"; return 1; }
  "${BUILD:-build}/bin/gaintune" sysid --log "$tmp/x.lcm" --nx 4 --nu 1 2>"$tmp/xs" >/dev/null || return 1
  grep -q "transitions in 5 episodes" "$tmp/xs"
}
check_cmd "--excite runs firmware experiments to their limit into a log gaintune sysid reads" excite_log
check_cmd "--excite with a bad signal is refused" rejects "white, prbs or multisine" --system disk --excite sine --log "$tmp/y.lcm"
check_cmd "--excite with a bad limit is refused" rejects "--limit needs I=V" --system disk --excite white --log "$tmp/y.lcm" --limit 5=1
finish
