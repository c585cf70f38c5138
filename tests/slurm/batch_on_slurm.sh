#!/usr/bin/env bash
# `coverpath batch --slurm` for real: starts a one-node Slurm on this machine
# (scripts/slurm-local: munge, slurmctld and slurmd on localhost), plans a
# small plate through it, checks that its batch.json equals that of the same
# batch planned here (timings aside), that a second submission plans only
# what is not done, and that a part that crashes in its task is recorded;
# then shuts Slurm down.
#
#   tests/slurm/batch_on_slurm.sh BUILD/apps/cli/coverpath
# Exit 0: passed; 1: failed; 77: skipped (not root, or no Slurm installed,
# outside CI; in CI, where scripts/install-deps installs Slurm, it fails).
set -euo pipefail

cli="$(realpath "${1:?usage: batch_on_slurm.sh COVERPATH}")"
root="$(cd "$(dirname "$0")/../.." && pwd)"
work="$(mktemp -d /tmp/coverpath-slurm.XXXXXX)"
state="$work/slurm"

skip_or_fail() {
  if [ -n "${CI:-}" ]; then echo "batch_on_slurm: $1 (CI must have it)" >&2; exit 1; fi
  echo "batch_on_slurm: skipped: $1"
  exit 77
}
[ "$(id -u)" -eq 0 ] || skip_or_fail "not root: slurmd needs root to start jobs"
command -v slurmctld >/dev/null && command -v sbatch >/dev/null || skip_or_fail "no Slurm (scripts/install-deps)"

cleanup() {
  "$root/scripts/slurm-local" stop "$state" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT

failures=0
check() {  # check CONDITION-STATUS WHAT
  if [ "$1" -eq 0 ]; then echo "ok   $2"; else echo "FAIL $2"; failures=$((failures + 1)); fi
}

# The plate: three small spheres (metres) and a file that is not a mesh.
mkdir -p "$work/plate"
python3 - "$work/plate" <<'EOF'
import math, sys
t = (1 + 5 ** 0.5) / 2
def sphere(r, path):
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
         [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
         [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
         [8, 6, 7], [9, 8, 1]]
    unit = lambda p: [x / math.sqrt(sum(y * y for y in p)) for x in p]
    v = [unit(p) for p in v]
    for _ in range(3):
        mids, out = {}, []
        def mid(a, b):
            k = (min(a, b), max(a, b))
            if k not in mids:
                v.append(unit([(v[a][i] + v[b][i]) / 2 for i in range(3)]))
                mids[k] = len(v) - 1
            return mids[k]
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        f = out
    with open(path, "w") as o:
        o.writelines("v %.7f %.7f %.7f\n" % tuple(r * x for x in p) for p in v)
        o.writelines("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in f)
for i, r in enumerate([0.024, 0.028, 0.032]):
    sphere(r, "%s/ball_%d.obj" % (sys.argv[1], i))
open(sys.argv[1] + "/broken.stl", "w").write("solid broken\n")
EOF

start=$(date +%s)
eval "$("$root/scripts/slurm-local" start "$state")"
set +e  # from here on, every check counts and the script goes on

# The same batch here and through Slurm. Both exit 26: one part is refused.
"$cli" -q batch "$work/plate" -o "$work/local" -j 2 --part-memory-gb 2 --no-thumbnails
check $(( $? == 26 ? 0 : 1 )) "the local batch exits 26 (a part refused)"
"$cli" -q batch "$work/plate" -o "$work/cluster" --slurm --slurm-wait --slurm-max-parallel 2 --part-memory-gb 2 \
  --no-thumbnails
check $(( $? == 26 ? 0 : 1 )) "the Slurm batch exits 26 (a part refused)"

compare() {  # compare A B: batch.json files equal but for their timings
  python3 - "$1" "$2" <<'EOF'
import json, sys
def strip(path):
    s = json.load(open(path))
    s.pop("run", None)
    for p in s["parts"]:
        p.pop("planning_s", None)
        p.pop("peak_memory_mb", None)
    return s
a, b = strip(sys.argv[1]), strip(sys.argv[2])
if a != b:
    for pa, pb in zip(a["parts"], b["parts"]):
        if pa != pb:
            print("differs:", pa["name"], {k: (pa.get(k), pb.get(k)) for k in set(pa) | set(pb) if pa.get(k) != pb.get(k)})
    sys.exit(1)
EOF
}
compare "$work/local/batch.json" "$work/cluster/batch.json"
check $? "Slurm's batch.json equals the local one, timings aside"
grep -q '"planned": 3' "$work/cluster/batch.json"
check $? "three parts planned on Slurm"
test -s "$work/cluster/index.html" && test -s "$work/cluster/batch.csv"
check $? "index.html and batch.csv written by the collect job"
ls "$work"/cluster/slurm/part-*.out >/dev/null 2>&1
check $? "each task's output is in OUT/slurm"

# Resume across submissions: one part's folder gone, one part that crashes.
rm -rf "$work/cluster/ball_1"
out="$(COVERPATH_TEST_HOOK=crash=ball_1.obj "$cli" batch "$work/plate" -o "$work/cluster" --slurm --slurm-wait \
  --part-memory-gb 2 --no-thumbnails 2>&1)"
echo "$out" | grep -q "1 of 4 parts submitted"
check $? "a second submission plans only the part not done ($(echo "$out" | head -1))"
python3 - "$work/cluster/batch.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
p = {q["name"]: q for q in s["parts"]}
ok = p["ball_1"]["status"] == "failed" and p["ball_1"]["signal"] == "SIGSEGV" and p["ball_0"]["status"] == "planned"
sys.exit(0 if ok else 1)
EOF
check $? "the part that crashed in its Slurm task is recorded as failed (SIGSEGV), the others stay planned"

"$root/scripts/slurm-local" stop "$state" >/dev/null 2>&1
echo "batch_on_slurm: $( [ $failures -eq 0 ] && echo "all checks passed" || echo "$failures check(s) failed") in $(( $(date +%s) - start )) s"
[ $failures -eq 0 ]
