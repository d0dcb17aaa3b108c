#!/usr/bin/env bash
# PROTOCOL.md §5's test vectors: (1) the block in the document is exactly what the C
# implementation computes (fwi-tool vectors), (2) Python's hmac/hashlib reproduce every tag and
# the rig nonce from the document's bytes alone, (3) for perturbed messages the C tag
# (fwi-tool tag) equals Python's. Fails when the document and the code disagree.
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
tool=${BUILD:-build}/bin/fwi-tool
doc=firmware_iface/PROTOCOL.md
[ -x "$tool" ] || { bad "$tool missing (run make)"; finish; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sed -n '/^<!-- vectors:begin/,/^<!-- vectors:end/p' "$doc" | sed '1d;$d' | sed '/^```/d' > "$tmp/doc.txt"
"$tool" vectors > "$tmp/c.txt" || { bad "fwi-tool vectors failed"; finish; }
if [ -s "$tmp/doc.txt" ] && diff <(sed '/^$/d' "$tmp/doc.txt") <(sed '/^$/d' "$tmp/c.txt") > "$tmp/diff"; then
  ok "PROTOCOL.md's vector block equals the C implementation's output"
else
  bad "PROTOCOL.md's vectors differ from fwi-tool vectors:"; head -20 "$tmp/diff" | sed 's/^/#   /'
fi
# the Python checks number their TAP lines on from the shell's
TOOL=$tool GT_TAP_N=$n python3 - "$tmp/doc.txt" <<'PY' || failed=1
import hashlib, hmac, os, subprocess, sys
# parse "name: hex" fields, continuation lines indented by two spaces, blank line between vectors
vecs, cur, last = [], None, None
for line in open(sys.argv[1]):
    line = line.rstrip("\n")
    if not line.strip():
        cur = None; continue
    if line.startswith("  ") and cur is not None:
        cur[last] += line.strip(); continue
    k, _, v = line.partition(":")
    if k == "vector":
        cur = {"vector": v.strip()}; vecs.append(cur)
    elif cur is not None:
        cur[k] = v.strip()
    last = k
n = int(os.environ["GT_TAP_N"])
def ok(cond, what):
    global n, bad
    n += 1
    print(("ok %d - " if cond else "not ok %d - ") % n + what)
    if not cond: bad = True
bad = False
ok(len(vecs) == 9, "9 vectors in the document (found %d)" % len(vecs))
H = lambda s: bytes.fromhex(s)
SIGNED_NONCES = {0x05, 0x06}   # rig_status_t, host_heartbeat_t carry host_nonce | rig_nonce
for v in vecs:
    key = H(v["key"])
    if "seed" in v:
        want = hmac.new(key, b"GTN1" + H(v["seed"]) + H(v["counter"]) + H(v["host_nonce"]),
                        hashlib.sha256).digest()[:16]
        ok(want == H(v["rig_nonce"]), "rig nonce derivation reproduces in Python")
        continue
    t, nh, nr, m, tag = int(v["type"], 16), H(v["host_nonce"]), H(v["rig_nonce"]), H(v["message"]), H(v["tag"])
    mac = hmac.new(key, b"GTA1" + bytes([t]) + nh + nr + m[:-32], hashlib.sha256).digest()
    good = mac == tag and m[-32:] == tag and m[-33] == 1
    if t in SIGNED_NONCES:
        good = good and m[-65:-49] == nh and m[-49:-33] == nr
    # rig id at bytes 8..11, the sequence at 12..19 of every signed type
    good = good and int.from_bytes(m[8:12], "big") == 7
    ok(good, "Python HMAC-SHA256 reproduces the tag of '%s'" % v["vector"])
    # perturbed copy: C and Python agree on bytes the document does not list
    p = bytearray(m); p[len(p) // 2] ^= 0x5A
    c = subprocess.run([os.environ["TOOL"], "tag", v["type"], v["key"], v["host_nonce"],
                        v["rig_nonce"], p.hex()], capture_output=True, text=True).stdout.strip()
    py = hmac.new(key, b"GTA1" + bytes([t]) + nh + nr + bytes(p[:-32]), hashlib.sha256).hexdigest()
    ok(c == py and c != tag.hex(), "C and Python agree on a perturbed '%s'" % v["vector"])
sys.exit(1 if bad else 0)
PY
exit $failed
