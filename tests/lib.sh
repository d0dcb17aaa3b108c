# What every tests/*.sh shares: TAP checks and private ports. Source it first:
#   . "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
# Checks print `ok N - NAME` or `not ok N - NAME` (tools/run_tests.sh counts them), then any
# detail lines as `# ...`; a failed check sets failed=1, so a script ends with `finish` (or
# `exit $failed` after its own diagnostics).
#   ok NAME                 a check that passed
#   bad NAME [DETAIL...]    a check that failed, each DETAIL printed as a `# ` line
#   skip WHY                a check that cannot run on this machine (counted apart, never passed)
#   check NAME CONDITION    CONDITION is shell code (a string, eval'ed): ok when it succeeds
#   check_cmd NAME CMD...   CMD run as given: ok when it exits 0; else bad with the command and
#                           the first 20 lines of what it printed
#   finish                  prints the plan `1..N` and exits 0, or 1 after a failed check
# Ports: LCM only on the project's group udpm://239.255.76.67 with ttl=0, on a port of this
# script's own so that tests running at once never hear each other:
#   private_port [OFFSET]   20000 + (PID + OFFSET) mod 20000; a script needing two independent
#                           ranges passes an OFFSET (PORT + 1 ... stay its own)
#   lcm_url PORT            udpm://239.255.76.67:PORT?ttl=0
n=0
failed=0

ok() { n=$((n + 1)); echo "ok $n - $1"; }

bad() {
  n=$((n + 1)); failed=1; echo "not ok $n - $1"; shift
  local l
  for l in "$@"; do echo "# $l"; done
}

skip() { n=$((n + 1)); echo "ok $n - # SKIP $1"; }

check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

check_cmd() {
  local name=$1 out rc
  shift
  out=$(mktemp "${TMPDIR:-/tmp}/gt_check.XXXXXX")
  "$@" > "$out" 2>&1
  rc=$?
  if [ $rc -eq 0 ]; then ok "$name"
  else
    bad "$name" "command (exit $rc): $*"
    head -20 "$out" | sed 's/^/#   /'
  fi
  rm -f "$out"
  return $rc
}

finish() { echo "1..$n"; exit $failed; }

private_port() { echo $((20000 + ($$ + ${1:-0}) % 20000)); }

lcm_url() { echo "udpm://239.255.76.67:$1?ttl=0"; }

# Journals: the records of a gaintuned journal as `gaintune journal` prints them (checked; one
# line each, its kind letter then key=value fields), never the raw file.
#   journal_dump FILE       every record
#   records FILE KIND       the records of one kind (H S C I E D Q R X), kind letter first
# ERE of the summary line gaintuned ends with after N evaluations (its confirmation of the best
# on, the default): best_cost=... best_episodes=... best_sd=... nominal_cost=... noise=... eta=...
# evaluations=N hard=H.
summary_re() { echo "^best_cost=[-0-9.e+a-z]+ best_episodes=[0-9]+ best_sd=[-0-9.e+a-z]+ nominal_cost=[-0-9.e+a-z]+ noise=[-0-9.e+a-z]+ eta=[-0-9.e+a-z]+ evaluations=$1 hard=[0-9]+\$"; }
journal_dump() { "${BIN:-${BUILD:-build}/bin}/gaintune" journal "$1"; }
records() { journal_dump "$1" | grep "^$2 "; }
