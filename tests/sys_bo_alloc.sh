#!/usr/bin/env bash
# valgrind counts the heap allocations of `gaintune bench camel --runs 1` (four methods, one
# process) for 10 and for 40 iterations: equal totals mean the BO loop allocates nothing per
# iteration. About 8 s, so it is part of `make test`.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
# `make BUILD=... test` passes BUILD in the environment (command-line make variables are exported).
bin=${GAINTUNE:-${BUILD:-build}/bin/gaintune}
[ -x "$bin" ] || { bad "$bin not built"; finish; }
command -v valgrind >/dev/null || { bad "valgrind missing"; finish; }
if nm "$bin" 2>/dev/null | grep -q __asan_init || ldd "$bin" 2>/dev/null | grep -q libasan; then
  skip "$bin is built with AddressSanitizer, which valgrind cannot run"; finish
fi
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
clean=1
for T in 10 40; do
  valgrind --tool=memcheck --error-exitcode=99 "$bin" bench camel --runs 1 --iters "$T" --seed 3 -j 1 \
    >"$tmp/out$T" 2>"$tmp/vg$T"
  rc=$?
  if [ $rc -ne 0 ]; then echo "# iters $T: exit $rc"; tail -20 "$tmp/vg$T" | sed 's/^/# /'; clean=0; fi
done
a=$(sed -n 's/.*total heap usage: \([0-9,]*\) allocs.*/\1/p' "$tmp/vg10" | tr -d ,)
b=$(sed -n 's/.*total heap usage: \([0-9,]*\) allocs.*/\1/p' "$tmp/vg40" | tr -d ,)
echo "# heap allocations: iters 10 -> ${a:-?}, iters 40 -> ${b:-?}"
check "bench camel runs clean under memcheck" '[ "$clean" = 1 ]'
check "bench camel allocates the same for 10 and 40 iterations" '[ -n "$a" ] && [ "$a" = "$b" ]'
finish
