#!/usr/bin/env bash
# Side-by-side timing of the skeleton crate (criterion, benches/skeleton.rs) and Pinocchio's
# Python bindings (scripts/bench/skeleton_pinocchio.py) on the same models and state, in one
# run. Prints per-call medians and the ratio skeleton / Pinocchio, with Pinocchio's time both
# as measured through Python and minus the measured binding call overhead.
# Usage: PYTHON=/path/to/venv/bin/python ROUNDS=3 scripts/bench/skeleton_pinocchio.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
PYTHON="${PYTHON:-python3}"
ROUNDS="${ROUNDS:-3}"
out="$(mktemp -d)"
target="${CARGO_TARGET_DIR:-target}"
cargo bench --bench skeleton --no-run
for r in $(seq 1 "$ROUNDS"); do
    cargo bench --bench skeleton -- --warm-up-time 1 --measurement-time 3 >/dev/null 2>&1
    mkdir -p "$out/$r"
    for d in "$target"/criterion/*_*/new; do
        n="$(basename "$(dirname "$d")")"
        cp "$d/estimates.json" "$out/$r/$n.json"
    done
    "$PYTHON" scripts/bench/skeleton_pinocchio.py 5 > "$out/$r/pinocchio.json"
done
"$PYTHON" - "$out" "$ROUNDS" <<'PY'
import json, pathlib, statistics, sys
out, rounds = pathlib.Path(sys.argv[1]), int(sys.argv[2])
pins = [json.loads((out / str(r) / "pinocchio.json").read_text()) for r in range(1, rounds + 1)]
oh = statistics.median(p["call_overhead"] for p in pins) * 1e6
print(f"Pinocchio {pins[0]['pinocchio']} via Python; binding call overhead {oh:.2f} us (median of {rounds} rounds)")
print(f"{'benchmark':<30}{'skeleton us':>12}{'pin(py) us':>12}{'pin-oh us':>11}{'ratio':>8}{'ratio(-oh)':>12}")
for model in ("skeleton155", "humanoid32"):
    for algo in ("rnea", "crba", "aba", "crba_ldlt", "joint_jacobians"):
        name = f"{model}_{algo}"
        ours, theirs, ratios, ratios_oh = [], [], [], []
        for r in range(1, rounds + 1):
            p = out / str(r) / f"{name}.json"
            if not p.exists():
                continue
            o = json.loads(p.read_text())["median"]["point_estimate"] / 1e3
            t = pins[r - 1][name] * 1e6
            t_oh = t - pins[r - 1]["call_overhead"] * 1e6
            ours.append(o); theirs.append(t); ratios.append(o / t); ratios_oh.append(o / t_oh)
        if ours:
            print(f"{name:<30}{statistics.median(ours):>12.2f}{statistics.median(theirs):>12.2f}"
                  f"{statistics.median(theirs) - oh:>11.2f}{statistics.median(ratios):>8.2f}{statistics.median(ratios_oh):>12.2f}")
PY
