#!/usr/bin/env bash
# Sim-in-the-loop with several rigs: gaintune-rig --device sim:furuta instances with distinct rig ids and gaintuned
# ([rig] rig_ids) in separate processes on one LCM URL. Also `make run RIGS=N` (with --run N):
# the 20-evaluation Furuta session of configs/furuta_lcm.ini on N simulated rigs in real time,
# outputs in build/run-rigs/, and the line `rigs=N wall_s=… best_cost=… eta=… evaluations=…`
# (wall_s: gaintuned's start to its exit; eta against the nominal LQR's cost on the simulated
# plant, as `make run`). `--run N --compare` (make run RIGS=N COMPARE=1) first runs the same
# session on one rig and prints both lines and wall_ratio=.
#
# Test mode (private port, 3 rigs, 1 s episodes, temp dir):
#   1. a session completes: every evaluation journaled exactly once, run on more than one rig;
#   2. gaintuned killed -9 at 10 random points (seed printed) while evaluations are in flight,
#      restarted each time:
#      the session completes, every evaluation exactly once in the final journal;
#   3. one rig killed -9 mid-episode: its evaluation is re-run on another rig, the session
#      goes on on the others; the rig started again rejoins and runs later evaluations; the
#      journal has R state=out, Q (before the evaluation's next I) and R state=in, and a resume
#      of that journal shows them;
#   4. two processes claiming one rig id: the session stops with a clear message;
#   5. signed sessions with a key per rig ([rig] key_dir, gaintune-rig --key-file each): the
#      session completes on all three; a rig holding another rig's key runs nothing; a group-
#      writable key directory, a readable key and one key_file for several rigs are refused;
#   6. rigs on two links ([rig] rig_links): rig 1 on LCM, rig 2 on a pty serial link; the
#      serial rig killed -9 and started again: the session goes on on LCM, the serial link is
#      re-opened and rig 2 rejoins;
#   7. check 1 again inside a private network namespace (unshare -n, lo + a multicast route) on
#      the project's default URL (skipped where unshare -n is not permitted).
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BIN=${BIN:-build/bin}
MODE=test
N=3
COMPARE=0
if [ "${1:-}" = "--run" ]; then MODE=run; N=${2:-4}; [ "${3:-}" = "--compare" ] && COMPARE=1; fi
for b in gaintune-sim gaintune-rig gaintuned; do
  [ -x "$BIN/$b" ] || { bad "$BIN/$b not built"; finish; }
done
if [ "$MODE" = run ]; then
  OUT=build/run-rigs
  mkdir -p "$OUT"
  URL="udpm://239.255.76.67:7667?ttl=0"
  EVALS=20
  HORIZON=1250
else
  OUT=$(mktemp -d /tmp/gt_sys_daemon_rigs.XXXXXX)
  PORT=$(private_port)
  URL=$(lcm_url "$PORT")
  [ -n "${GT_RIGS_INNER:-}" ] && URL="udpm://239.255.76.67:7667?ttl=0" # a private namespace
  EVALS=12
  HORIZON=250
fi
CFG=$OUT/furuta_rigs.ini
JOURNAL=$OUT/furuta_rigs.journal
LOG=$OUT/furuta_sysid.lcm
ids=$(seq -s, 1 "$N")
write_cfg() { # $1 = rig ids
  sed -e "s#^link = .*#link = lcm://$URL#" -e "s#^rig_id = .*#rig_ids = $1#" \
      -e "s#^log = .*#log = $LOG#" -e "s#^path = .*#path = $JOURNAL#" \
      -e "s#^plot = .*#plot = $OUT/furuta_rigs_convergence.png#" \
      -e "s#^best_k = .*#best_k = $OUT/furuta_rigs_best_K.csv#" \
      -e "s#^status_url = .*#status_url = $URL#" -e "s#^evaluations = .*#evaluations = $EVALS#" \
      -e "s#^gain = .*#gain = $OUT/K_nominal.csv#" \
      -e "s#^horizon = .*#horizon = $HORIZON#" configs/furuta_lcm.ini > "$CFG"
}
write_cfg "$ids"
# Test mode pins the search box the kill and rejoin timings below were set on (0.75 posterior std,
# c fixed at 1): a wider box makes many evaluations pre-check rejections, which take no rig time,
# and the sessions end before a restarted rig is heard again.
[ "$MODE" = test ] && sed -i "s#^method = k-pca-dda#method = k-pca-dda\nbeta = 0.75\nposterior_scale = 1#" "$CFG"
"$BIN/gaintune-sim" --system furuta --lqr > "$OUT/K_nominal.csv"
# The system-ID log from the rig's sensors: in run mode gaintuned records the closed-loop
# excitation on rig 1 through the link ([sysid] record = true); the test's kills would land in
# that recording, so test mode records the same excitation (the config's, the studies' rig
# experiment: from upright, as gaintune-sim --excite starts at x0 = 0, 3 V held 5 ticks, the
# rig's own limits) beforehand in process.
if [ "$MODE" = test ] && [ ! -s "$LOG" ]; then
  "$BIN/gaintune-sim" --system furuta --excite white --amplitude 3 --hold 5 --ticks 285 --runs 5 \
    --closed-loop --log "$LOG" > "$OUT/record.out" 2>&1
fi

SIMS=()
start_rig() { # $1 = rig id; the pid goes to SIM_PID (a rig still running as SIMS[$1] is stopped first)
  [ -n "${SIMS[$1]:-}" ] && { kill -TERM "${SIMS[$1]}" 2>/dev/null; wait "${SIMS[$1]}" 2>/dev/null; }
  "$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "lcm://$URL" --realtime --rig-id "$1" >> "$OUT/sim$1.out" 2>&1 &
  SIM_PID=$!
  SIMS[$1]=$SIM_PID
}
stop_rigs() {
  for p in "${SIMS[@]}"; do kill -TERM "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  SIMS=()
}
cleanup() { stop_rigs; [ "$MODE" = test ] && [ -z "${GT_KEEP:-}" ] && rm -rf "$OUT"; }
trap cleanup EXIT
evals_once() { # every evaluation 1..EVALS has exactly one E record
  [ "$(journal_dump "$JOURNAL" | grep -c '^E ')" -eq "$EVALS" ] &&
  [ "$(journal_dump "$JOURNAL" | grep '^E ' | sed 's/.* eval=\([0-9]*\) .*/\1/' | sort -n | uniq | wc -l)" -eq "$EVALS" ]
}
open_intents() { # evaluations with an I record and no E record
  comm -23 <(journal_dump "$JOURNAL" | grep '^I ' | sed 's/.* eval=\([0-9]*\) .*/\1/' | sort -u) \
           <(journal_dump "$JOURNAL" | grep '^E ' | sed 's/.* eval=\([0-9]*\) .*/\1/' | sort -u) | wc -l
}

if [ "$MODE" = run ]; then
  # J_LQR for eta: the nominal LQR on the simulated plant through the firmware controller
  "$BIN/gaintune-sim" --system furuta --lqr > "$OUT/K_lqr.csv" &&
    JLQR=$("$BIN/gaintune-sim" --system furuta --episode --gains "$OUT/K_lqr.csv" | sed -n 's/^cost=\([^ ]*\) .*/\1/p')
  session() { # $1 = rigs; prints the rigs= line, sets WALL
    write_cfg "$(seq -s, 1 "$1")"
    [ -n "${JLQR:-}" ] && sed -i "s/^R = \(.*\)$/R = \1\nlqr_cost = $JLQR/" "$CFG"
    rm -f "$JOURNAL"
    for r in $(seq 1 "$1"); do start_rig "$r"; done
    local t0 t1 rc last
    t0=$(date +%s.%N)
    timeout 400 "$BIN/gaintuned" --config "$CFG" | tee "$OUT/gaintuned-$1.out"
    rc=${PIPESTATUS[0]}
    t1=$(date +%s.%N)
    stop_rigs
    last=$(tail -n 1 "$OUT/gaintuned-$1.out")
    [ "$rc" -eq 0 ] && [[ "$last" =~ ^best_cost= ]] || { echo "make run RIGS=$1: gaintuned exit $rc"; exit 1; }
    WALL=$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}')
    LINE="rigs=$1 wall_s=$WALL $last"
  }
  if [ "$COMPARE" = 1 ]; then session 1; W1=$WALL; L1=$LINE; fi
  session "$N"
  [ "$COMPARE" = 1 ] && echo "$L1"
  echo "$LINE"
  [ "$COMPARE" = 1 ] && awk -v a="$WALL" -v b="$W1" -v n="$N" 'BEGIN{printf "wall_ratio=%.3f (rigs=%d over rigs=1)\n", a/b, n}'
  exit 0
fi


# 1. a whole session on three rigs
rm -f "$JOURNAL"
for r in 1 2 3; do start_rig "$r"; done
timeout 120 "$BIN/gaintuned" --config "$CFG" > "$OUT/d1.out" 2> "$OUT/d1.err"; rc=$?
check "3 rigs: gaintuned exit 0 (got $rc)" '[ "$rc" -eq 0 ]'
check "3 rigs: final line ($(tail -n 1 "$OUT/d1.out"))" 'tail -n 1 "$OUT/d1.out" | grep -Eq "$(summary_re "$EVALS")"'
check "3 rigs: every evaluation journaled exactly once" evals_once
check "3 rigs: evaluations ran on all three rigs" \
  '[ "$(journal_dump "$JOURNAL" | grep "^E " | sed -n "s/.* rig=\([0-9]*\).*/\1/p" | sort -u | wc -l)" -eq 3 ]'
[ -n "${GT_RIGS_INNER:-}" ] && exit $failed

# 2. gaintuned killed -9 at 10 points with evaluations in flight, restarted after each (a session
# long enough that the tenth kill still finds it running)
rm -f "$JOURNAL"
EVALS=$((2 * EVALS))
sed -i "s#^evaluations = .*#evaluations = $EVALS#" "$CFG"
kills=0; inflight=0; opens=""; resumes=0
# A start resumes (and says "replayed in completion order") when the journal already holds a
# completed evaluation; a kill during the first episode (the MAP LQR) leaves none.
journaled() { [ -f "$JOURNAL" ] && journal_dump "$JOURNAL" | grep -q "^E "; }
SEED=${GT_SEED:-$$}
RANDOM=$SEED
echo "# kill points: seed $SEED (GT_SEED=$SEED repeats them)"
for k in $(seq 10); do
  delay=$(awk -v r=$RANDOM 'BEGIN{printf "%.2f", 0.6 + 1.2 * r / 32767}')  # 0.6-1.8 s into each run
  journaled && resumes=$((resumes + 1))
  "$BIN/gaintuned" --config "$CFG" >> "$OUT/d2.out" 2>> "$OUT/d2.err" &
  dp=$!
  sleep "$delay"
  if kill -9 "$dp" 2>/dev/null; then kills=$((kills + 1)); fi
  wait "$dp" 2>/dev/null
  o=$(open_intents); opens="$opens $o"
  [ "$o" -ge 3 ] && inflight=$((inflight + 1))
done
journaled && resumes=$((resumes + 1))
timeout 120 "$BIN/gaintuned" --config "$CFG" > "$OUT/d2f.out" 2>> "$OUT/d2.err"; rc=$?
check "kill -9 x10: $kills kills, $inflight of them with evaluations in flight on all 3 rigs (in flight at each kill:$opens)" \
  '[ "$kills" -eq 10 ] && [ "$inflight" -ge 5 ]'
check "kill -9 x10: the resumed session completes (exit $rc)" '[ "$rc" -eq 0 ] && [[ "$(tail -n 1 "$OUT/d2f.out")" =~ evaluations=$EVALS\ hard=[0-9]+$ ]]'
check "kill -9 x10: every evaluation exactly once in the final journal" evals_once
replayed=$(cat "$OUT/d2.out" "$OUT/d2f.out" | grep -c "replayed in completion order")
check "kill -9 x10: every resume replayed in completion order ($replayed of $resumes starts on a journal with evaluations)" \
  '[ "$resumes" -ge 5 ] && [ "$replayed" -eq "$resumes" ]'

# 3. one rig killed -9 mid-episode, started again 3 s later (a 24-evaluation session)
rm -f "$JOURNAL"
EVALS=24
sed -i "s#^evaluations = .*#evaluations = $EVALS#" "$CFG"
timeout 120 "$BIN/gaintuned" --config "$CFG" > "$OUT/d3.out" 2> "$OUT/d3.err" &
dp=$!
sleep 2.5
kill -9 "${SIMS[2]}"; wait "${SIMS[2]}" 2>/dev/null; unset 'SIMS[2]'
sleep 3
start_rig 2
wait "$dp"; rc=$?
check "rig 2 killed -9: the session completes on the others (exit $rc)" '[ "$rc" -eq 0 ]'
check "rig 2 killed -9: its evaluation re-queued ($(grep -o "rig 2 out: evaluation [0-9]* re-queued" "$OUT/d3.out"))" \
  'grep -q "rig 2 out: evaluation [0-9]* re-queued" "$OUT/d3.out"'
ev=$(sed -n 's/^rig 2 out: evaluation \([0-9]*\) re-queued.*/\1/p' "$OUT/d3.out" | head -1)
check "rig 2 killed -9: evaluation ${ev:-?} sent to rig 2, then run on another rig" \
  '[ -n "$ev" ] && journal_dump "$JOURNAL" | grep -q "^I eval=$ev .* rig=2 " && journal_dump "$JOURNAL" | grep "^E eval=$ev " | grep -qvE " rig=2( |$)"'
check "rig 2 killed -9: every evaluation exactly once" evals_once
qline=$(journal_dump "$JOURNAL" | grep -nE "^Q eval=${ev:-x} .* from_rig=2 reason=silent( |$)" | head -1 | cut -d: -f1)
ioth=$(journal_dump "$JOURNAL" | grep -n "^I eval=${ev:-x} " | grep -v " rig=2 " | head -1 | cut -d: -f1)
check "rig 2 killed -9: journal R state=out, then Q eval=${ev:-?} from_rig=2 (line ${qline:-?}) before its I on another rig (line ${ioth:-?})" \
  'journal_dump "$JOURNAL" | grep -qE "^R rig=2 state=out reason=silent( |$)" && [ -n "$qline" ] && [ -n "$ioth" ] && [ "$qline" -lt "$ioth" ]'
check "rig 2 started again: journal R rig=2 state=in" 'journal_dump "$JOURNAL" | grep -qE "^R rig=2 state=in reason=heard( |$)"'
last2=$(journal_dump "$JOURNAL" | grep "^E " | grep -E " rig=2( |$)" | tail -1 | sed 's/.* eval=\([0-9]*\) .*/\1/')
check "rig 2 started again: it rejoins and runs evaluation ${last2:-?} (> ${ev:-?})" \
  'grep -q "^rig 2 answers again" "$OUT/d3.out" && [ -n "$last2" ] && [ -n "$ev" ] && [ "$last2" -gt "$ev" ]'
# the session's journal resumed with 4 more evaluations: its Q and R records are replayed
sed -i "s#^evaluations = .*#evaluations = 28#" "$CFG"
timeout 60 "$BIN/gaintuned" --config "$CFG" > "$OUT/d3r.out" 2> "$OUT/d3r.err"; rc=$?
check "resume after a take-out: completes (exit $rc), shows the re-queue of evaluation ${ev:-?} from the journal" \
  '[ "$rc" -eq 0 ] && grep -q "^journal: evaluation ${ev:-x} was re-queued off rig 2 (silent)" "$OUT/d3r.out" && grep -q "^journal: rig 2 back (heard)" "$OUT/d3r.out"'
EVALS=12
sed -i "s#^evaluations = .*#evaluations = $EVALS#" "$CFG"

# 4. two processes claiming rig 2 (the second one started later, with its own noise seed)
start_rig 2
sleep 1.5
"$BIN/gaintune-rig" --device sim:furuta --homing teleport --seed 9 --link "lcm://$URL" --realtime --rig-id 2 >> "$OUT/sim2b.out" 2>&1 &
SIMS[9]=$!
rm -f "$JOURNAL"
timeout 60 "$BIN/gaintuned" --config "$CFG" > "$OUT/d4.out" 2> "$OUT/d4.err"; rc=$?
check "two processes as rig 2: exit 1 with a clear message" \
  '[ "$rc" -eq 1 ] && grep -q "two rigs answer as rig 2 .*rig ids must be unique" "$OUT/d4.err"'

# 5. signed sessions, one key per rig ([rig] key_dir holding rig<ID>.key)
stop_rigs
KEYS=$OUT/keys
mkdir -p "$KEYS"; chmod 700 "$KEYS"
for r in 1 2 3; do (umask 077; head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$KEYS/rig$r.key"); done
sed -i "s#^rig_ids = .*#rig_ids = 1,2,3\nkey_dir = $KEYS#" "$CFG"
start_keyed_rig() { # $1 = rig id, $2 = its key file
  [ -n "${SIMS[$1]:-}" ] && { kill -TERM "${SIMS[$1]}" 2>/dev/null; wait "${SIMS[$1]}" 2>/dev/null; }
  "$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "lcm://$URL" --realtime --rig-id "$1" --key-file "$2" >> "$OUT/sim$1.out" 2>&1 &
  SIMS[$1]=$!
}
for r in 1 2 3; do start_keyed_rig "$r" "$KEYS/rig$r.key"; done
rm -f "$JOURNAL"
timeout 120 "$BIN/gaintuned" --config "$CFG" > "$OUT/d5.out" 2> "$OUT/d5.err"; rc=$?
check "signed, a key per rig: the 3-rig session completes (exit $rc)" \
  '[ "$rc" -eq 0 ] && [[ "$(tail -n 1 "$OUT/d5.out")" =~ evaluations=$EVALS\ hard=[0-9]+$ ]] && evals_once'
check "signed, a key per rig: evaluations ran on all three rigs, each in a signed session with no refusals" \
  '[ "$(journal_dump "$JOURNAL" | grep "^E " | sed -n "s/.* rig=\([0-9]*\).*/\1/p" | sort -u | wc -l)" -eq 3 ] &&
   [ "$(grep -c "signed session: [0-9]* restarts, refused 0 unsigned, 0 bad tag" "$OUT/d5.err")" -eq 3 ]'
stop_rigs
# rig 3 holds rig 1's key: it is never taken, the session completes on rigs 1 and 2
start_keyed_rig 1 "$KEYS/rig1.key"; start_keyed_rig 2 "$KEYS/rig2.key"; start_keyed_rig 3 "$KEYS/rig1.key"
rm -f "$JOURNAL"
timeout 120 "$BIN/gaintuned" --config "$CFG" > "$OUT/d5b.out" 2> "$OUT/d5b.err"; rc=$?
check "signed: a rig with another rig's key runs nothing, its refused tags are counted; the others finish (exit $rc)" \
  '[ "$rc" -eq 0 ] && evals_once && ! journal_dump "$JOURNAL" | grep "^E " | grep -qE " rig=3( |$)" &&
   grep -Eq "^rig 3: .*signed session: .*refused ([1-9][0-9]* unsigned|[0-9]+ unsigned, [1-9][0-9]* bad tag)" "$OUT/d5b.err"'
stop_rigs
chmod 770 "$KEYS"
msg=$("$BIN/gaintuned" --config "$CFG" 2>&1 >/dev/null); rc=$?
check "signed: a key directory writable by the group is refused, naming it (exit $rc)" \
  '[ "$rc" -ne 0 ] && [[ "$msg" == *"key_dir $KEYS is writable by group or others (mode 0770)"* ]]'
chmod 700 "$KEYS"; chmod 644 "$KEYS/rig2.key"
msg=$("$BIN/gaintuned" --config "$CFG" 2>&1 >/dev/null); rc=$?
check "signed: a readable rig key is refused, naming the file and the rig (exit $rc)" \
  '[ "$rc" -ne 0 ] && [[ "$msg" == *"$KEYS/rig2.key is readable or writable by group or others (mode 0644)"*"(the key of rig 2)"* ]]'
sed -i "s#^key_dir = .*#key_file = $KEYS/rig1.key#" "$CFG"; chmod 600 "$KEYS/rig2.key"
msg=$("$BIN/gaintuned" --config "$CFG" 2>&1 >/dev/null); rc=$?
check "signed: one key_file for several rig_ids is refused, pointing at key_dir (exit $rc)" \
  '[ "$rc" -ne 0 ] && [[ "$msg" == *"key_file with several rig_ids"*"key_dir"* ]]'
sed -i "/^key_file = /d" "$CFG"

# 6. rigs on different links: rig 1 on LCM, rig 2 on a pty serial link ([rig] rig_links)
"$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "lcm://$URL" --realtime --rig-id 1 >> "$OUT/sim1.out" 2>&1 &
SIMS[1]=$!
"$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "pty://$OUT/rig2.pty" --realtime --rig-id 2 >> "$OUT/sim2.out" 2>&1 &
SIMS[2]=$!
sleep 0.3 # the rig creates the pty first
sed -i -e "s#^rig_ids = .*#rig_ids = 1,2\nrig_links = lcm://$URL serial://$OUT/rig2.pty?baud=115200#" "$CFG"
rm -f "$JOURNAL"
timeout 120 "$BIN/gaintuned" --config "$CFG" > "$OUT/d6.out" 2> "$OUT/d6.err"; rc=$?
check "two links (LCM + pty serial): the session completes (exit $rc), every evaluation once" \
  '[ "$rc" -eq 0 ] && [[ "$(tail -n 1 "$OUT/d6.out")" =~ evaluations=$EVALS\ hard=[0-9]+$ ]] && evals_once'
check "two links: evaluations ran on both rigs" \
  '[ "$(journal_dump "$JOURNAL" | grep "^E " | sed -n "s/.* rig=\([0-9]*\).*/\1/p" | sort -u | tr "\n" " ")" = "1 2 " ]'
# the serial rig killed -9 mid-episode and started again (a new pty at the same path)
rm -f "$JOURNAL"
sed -i "s#^evaluations = .*#evaluations = 24#" "$CFG"
timeout 120 "$BIN/gaintuned" --config "$CFG" > "$OUT/d6b.out" 2> "$OUT/d6b.err" &
dp=$!
sleep 2.5
kill -9 "${SIMS[2]}"; wait "${SIMS[2]}" 2>/dev/null
sleep 2
"$BIN/gaintune-rig" --device sim:furuta --homing teleport --link "pty://$OUT/rig2.pty" --realtime --rig-id 2 >> "$OUT/sim2.out" 2>&1 &
SIMS[2]=$!
wait "$dp"; rc=$?
check "two links, the serial rig killed -9: the session completes on LCM (exit $rc), every evaluation once" \
  '[ "$rc" -eq 0 ] && [ "$(journal_dump "$JOURNAL" | grep -c "^E ")" -eq 24 ] && journal_dump "$JOURNAL" | grep -q "^R rig=2 state=out"'
check "two links: the serial link re-opened, rig 2 rejoins and runs later evaluations" \
  'journal_dump "$JOURNAL" | grep -q "^R rig=2 state=in" && journal_dump "$JOURNAL" | grep "^E " | tail -8 | grep -qE " rig=2( |$)"'
sed -i "s#^evaluations = .*#evaluations = $EVALS#" "$CFG"
stop_rigs
sed -i -e "/^rig_links = /d" -e "s#^rig_ids = .*#rig_ids = $ids#" "$CFG"

# 7. the 3-rig session in a private network namespace, rigs and daemon as separate processes
if unshare -n true 2>/dev/null; then
  ns=$(unshare -n bash -c "ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 3
    GT_RIGS_INNER=1 BIN='$BIN' bash '$0'" 2>&1); rc=$?
  check "private network namespace: 3 rigs + gaintuned on udpm://239.255.76.67:7667 ($(echo "$ns" | grep -c '^ok') checks ok)" \
    '[ "$rc" -eq 0 ] && [ "$(echo "$ns" | grep -c "^ok")" -eq 4 ]'
else
  echo "# unshare -n not permitted here: the namespace run is skipped"
fi

[ $failed -eq 0 ] || { echo "# gaintuned stderr:"; for f in "$OUT"/d*.err; do tail -n 3 "$f" | sed "s|^|# $(basename "$f"): |"; done; }
exit $failed
