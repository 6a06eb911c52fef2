#!/usr/bin/env bash
# Compares two basplan binaries on the same request, alternating plans so that both see
# the same machine load: the median of each one's own `solve_ms` (or of the summary's
# FIELD, such as `motion_ms`) and their ratio; then whether the two plan the same
# trajectory (every sample's joints, to the bit) and the same plan (every sample and
# every figure of the summary but the two times).
# Usage: benches/ab-binaries.sh OLD_BINARY NEW_BINARY [REQUEST] [ROUNDS] [FIELD]
# (e.g. OLD built from an earlier commit in a second clone, NEW = target/release/basplan).
set -euo pipefail
old=$1 new=$2
req=${3:-$(dirname "$0")/../examples/paper-case2-iiwa7.json}
rounds=${4:-40}
field=${5:-solve_ms}
for _ in $(seq "$rounds"); do
  for side in old new; do
    echo "$side $("${!side}" plan "$req" --summary | python3 -c "import json,sys; print(json.load(sys.stdin)['$field'])")"
  done
done | FIELD=$field python3 -c '
import os, statistics, sys
ms = {"old": [], "new": []}
for line in sys.stdin:
    side, v = line.split()
    ms[side].append(float(v))
o, n = statistics.median(ms["old"]), statistics.median(ms["new"])
k, name = len(ms["old"]), os.environ["FIELD"]
print(f"{name}: old {o:.3f} ms  new {n:.3f} ms  new/old {n / o:.3f}  ({k} plans each)")'
same=$(python3 - "$old" "$new" "$req" <<'PY'
import json, subprocess, sys
old, new, req = sys.argv[1:]
def plan(binary):
    plan = json.loads(subprocess.run([binary, "plan", req], check=True, capture_output=True).stdout)
    for key in ("solve_ms", "motion_ms"):
        del plan["summary"][key]
    return plan
a, b = plan(old), plan(new)
joints = [s["joints"] for s in a["samples"]] == [s["joints"] for s in b["samples"]]
print(("identical" if joints else "different") + "; whole plans " + ("identical" if a == b else "different"))
PY
)
echo "trajectories (every sample's joints): $same"
