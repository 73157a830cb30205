#!/usr/bin/env bash
# Runs the liegroup criterion benches (ours and nalgebra in the same run) and prints the
# per-call medians and the ratio ours/nalgebra for each primitive.
# Usage: scripts/bench/liegroup.sh [extra criterion args]
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo bench --bench liegroup -- "$@"
python3 - <<'PY'
import json, pathlib
root = pathlib.Path("target/criterion")
BATCH = 256
def median_ns(group, op, who):
    p = root / group / op / who / "new" / "estimates.json"
    return json.loads(p.read_text())["median"]["point_estimate"] if p.exists() else None
print(f"{'primitive':<16}{'sinew ns':>10}{'nalgebra ns':>13}{'ratio':>8}")
for group in ["so3", "se3"]:
    for op in ["exp", "log", "compose", "act"]:
        ours, theirs = median_ns(group, op, "sinew"), median_ns(group, op, "nalgebra")
        if ours is None or theirs is None:
            continue
        n = BATCH - 1 if op == "compose" else BATCH
        print(f"{group + ' ' + op:<16}{ours / n:>10.2f}{theirs / n:>13.2f}{ours / theirs:>8.2f}")
for name in ["so3", "se3"]:
    p = root / "spline" / "evaluate" / name / "new" / "estimates.json"
    if p.exists():
        ns = json.loads(p.read_text())["median"]["point_estimate"] / BATCH
        print(f"spline {name} evaluate with derivatives: {ns:.1f} ns per call")
PY
