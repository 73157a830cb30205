#!/usr/bin/env bash
# Study A side by side with OpenSim 4.6: static optimisation of the same planned motion on
# the same model (UPAT v3, tissue damping 0).
#  * Sinew: criterion `eye_so_frame` (one frame of inverse dynamics + paths + Millard force
#    maps + QP) and `eye_study_total` (the whole study, both SO conventions and the forward
#    check included), from crates/apps/benches/eye.rs;
#  * OpenSim: AnalyzeTool + StaticOptimization over the same frames
#    (scripts/reference/eye_static_optimization.py, wall time of tool.run()).
# Prints medians over ROUNDS rounds, the per-frame ratio and the load.
# Usage: ROUNDS=3 scripts/bench/eye_opensim.sh  (needs /work/venvs/eye with opensim 4.6)
set -euo pipefail
cd "$(dirname "$0")/../.."
ROUNDS="${ROUNDS:-3}"
PY="${PY:-/work/venvs/eye/bin/python}"
# absolute: criterion writes under $CARGO_TARGET_DIR from the package directory
export CARGO_TARGET_DIR="$(realpath -m "${CARGO_TARGET_DIR:-target}")"
out="$(mktemp -d)"
cargo bench -p apps --bench eye --no-run
for r in $(seq 1 "$ROUNDS"); do
    cargo bench -p apps --bench eye -- --warm-up-time 1 --measurement-time 3 >/dev/null 2>&1
    for n in eye_so_frame eye_study/eye_study_total; do
        f="$CARGO_TARGET_DIR/criterion/$n/new/estimates.json"
        python3 -c "import json,sys; print(json.load(open('$f'))['median']['point_estimate'])" >>"$out/$(basename $n).$r"
    done
    tmp="$(mktemp -d)"
    cp assets/reference/eye/upat_v3_static_optimization.json "$tmp/keep.json"
    "$PY" scripts/reference/eye_static_optimization.py >"$tmp/log" 2>&1
    python3 -c "import json; d=json.load(open('assets/reference/eye/upat_v3_static_optimization.json')); print(d['analyze_tool_seconds'], d['frames'])" >>"$out/opensim.$r"
    cp "$tmp/keep.json" assets/reference/eye/upat_v3_static_optimization.json
done
python3 - "$out" "$ROUNDS" <<'PY'
import pathlib, statistics, sys
out, rounds = pathlib.Path(sys.argv[1]), int(sys.argv[2])
so = [float((out / f"eye_so_frame.{r}").read_text().split()[0]) * 1e-3 for r in range(1, rounds + 1)]
tot = [float((out / f"eye_study_total.{r}").read_text().split()[0]) * 1e-9 for r in range(1, rounds + 1)]
os_ = [(out / f"opensim.{r}").read_text().split() for r in range(1, rounds + 1)]
os_frame = [float(s) / float(n) * 1e6 for s, n in os_]
ratio = statistics.median(o / s for o, s in zip(os_frame, so))
print(f"Sinew ID + SO per frame     {statistics.median(so):10.2f} µs   (target < 20 µs)")
print(f"Sinew whole study           {statistics.median(tot):10.3f} s    (target < 2 s)")
print(f"OpenSim SO per frame        {statistics.median(os_frame):10.2f} µs   (AnalyzeTool.run / frames)")
print(f"ratio OpenSim / Sinew       {ratio:10.1f}×   (target ≥ 100×)")
print("load:", open('/proc/loadavg').read().strip())
PY
