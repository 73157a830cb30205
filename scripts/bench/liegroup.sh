#!/usr/bin/env bash
# Runs the liegroup criterion benches (ours and nalgebra's equivalent primitive in the same
# run) ROUNDS times and prints, per primitive, the median over rounds of the per-call
# median, and the median over rounds of the ratio ours/nalgebra (a ratio taken within one
# round is robust to the load changing between rounds).
# Usage: ROUNDS=5 scripts/bench/liegroup.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
ROUNDS="${ROUNDS:-5}"
out="$(mktemp -d)"
cargo bench --bench liegroup --no-run
for r in $(seq 1 "$ROUNDS"); do
    cargo bench --bench liegroup -- --warm-up-time 0.5 --measurement-time 2 >/dev/null 2>&1
    mkdir -p "$out/$r"
    find target/criterion -path '*/new/estimates.json' | while read -r f; do
        d="$out/$r/$(dirname "$(dirname "$f")" | sed 's|target/criterion/||; s|/|_|g')"
        cp "$f" "$d.json"
    done
done
python3 - "$out" "$ROUNDS" <<'PY'
import json, pathlib, statistics, sys
out, rounds = pathlib.Path(sys.argv[1]), int(sys.argv[2])
BATCH = 256
def med(r, name):
    p = out / str(r) / f"{name}.json"
    return json.loads(p.read_text())["median"]["point_estimate"] if p.exists() else None
print(f"{'primitive':<16}{'sinew ns':>10}{'nalgebra ns':>13}{'ratio':>8}   (median of {rounds} rounds)")
for group in ["so3", "se3"]:
    for op in ["exp", "log", "compose", "act"]:
        n = BATCH - 1 if op == "compose" else BATCH
        ours = [med(r, f"{group}_{op}_sinew") for r in range(1, rounds + 1)]
        theirs = [med(r, f"{group}_{op}_nalgebra") for r in range(1, rounds + 1)]
        if None in ours or None in theirs:
            continue
        ratio = statistics.median(a / b for a, b in zip(ours, theirs))
        print(f"{group + ' ' + op:<16}{statistics.median(ours) / n:>10.2f}"
              f"{statistics.median(theirs) / n:>13.2f}{ratio:>8.2f}")
for name in ["so3", "se3"]:
    vals = [med(r, f"spline_evaluate_{name}") for r in range(1, rounds + 1)]
    if None not in vals:
        print(f"spline {name} evaluate with derivatives: {statistics.median(vals) / BATCH:.1f} ns per call")
PY
