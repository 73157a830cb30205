#!/usr/bin/env bash
# `sinew ik` against OpenSim 4.6's InverseKinematicsTool on the same files, in one go.
# Usage: scripts/bench/ik_opensim.sh [python-with-opensim]
# Ours: the criterion bench `benches/ik.rs` (median of its samples): `ik/gait2392/tool` (import
# the model, .trc and setup, solve the 121 frames, write the .mot and marker errors — what
# InverseKinematicsTool.run() does), `ik/gait2392/solve` (the frames only) and
# `ik/arm26/solve`; plus, when the `sinew` binary has the `ik` command, the median wall time of
# ROUNDS whole `sinew ik --setup` processes (WITH_CLI=0 skips that release build). OpenSim: scripts/bench/ik_opensim.py (median of
# ROUNDS tool runs). Prints medians, ratios and the load before and after.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${1:-/work/venvs/osimfix/bin/python}
ROUNDS=${ROUNDS:-5}
TARGET=${CARGO_TARGET_DIR:-target}
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
crit() { # criterion id directory → median seconds
    "$PY" -c "import json,sys; print(json.load(open(sys.argv[1]))['median']['point_estimate']*1e-9)" \
        "$TARGET/criterion/ik/$1/new/estimates.json"
}
echo "loadavg before: $(cut -d' ' -f1-3 /proc/loadavg)"
cargo bench --quiet --bench ik -- --noplot >/dev/null 2>&1
tool=$(crit gait2392_tool)
solve=$(crit gait2392_solve)
arm=$(crit arm26_solve)
echo "sinew gait2392 tool (import + 121 frames + write), criterion median: $tool s"
echo "sinew gait2392 solve (121 frames), criterion median: $solve s ($(echo "$solve / 121 * 1000" | bc -l | cut -c1-6) ms/frame)"
echo "sinew arm26 solve (121 frames), criterion median: $arm s"
cli=""
if [ "${WITH_CLI:-1}" = 1 ] && cargo build --release --quiet --bin sinew \
    && "$TARGET/release/sinew" ik --help >/dev/null 2>&1; then
    tmp=$(mktemp -d)
    cp assets/opensim/gait2392/subject01_Setup_IK.xml "$tmp/"
    sed -i "s#<model_file>.*</model_file>#<model_file>$PWD/assets/opensim/gait2392/subject01_simbody.osim</model_file>#; s#<marker_file>.*</marker_file>#<marker_file>$PWD/assets/opensim/gait2392/subject01_walk1.trc</marker_file>#" "$tmp/subject01_Setup_IK.xml"
    cli=$(for _ in $(seq "$ROUNDS"); do
        s=$(date +%s.%N)
        "$TARGET/release/sinew" --quiet ik --setup "$tmp/subject01_Setup_IK.xml" >/dev/null
        e=$(date +%s.%N)
        echo "$e - $s" | bc -l
    done | median)
    rm -rf "$tmp"
    echo "sinew ik --setup gait2392 (whole process), median of $ROUNDS: $cli s"
fi
out=$("$PY" scripts/bench/ik_opensim.py "$ROUNDS" 2>/dev/null | grep '=')
echo "$out"
og=$(echo "$out" | sed -n 's/^gait2392_tool_s=//p')
ol=$(echo "$out" | sed -n 's/^gait2392_model_load_s=//p')
oa=$(echo "$out" | sed -n 's/^arm26_tool_s=//p')
oal=$(echo "$out" | sed -n 's/^arm26_model_load_s=//p')
echo "ratio OpenSim tool / sinew tool, gait2392: $(echo "$og / $tool" | bc -l | cut -c1-7)"
echo "ratio OpenSim (tool − model load) / sinew solve, gait2392: $(echo "($og - $ol) / $solve" | bc -l | cut -c1-7)"
echo "ratio OpenSim (tool − model load) / sinew solve, arm26: $(echo "($oa - $oal) / $arm" | bc -l | cut -c1-7)"
[ -n "$cli" ] && echo "ratio OpenSim tool / sinew ik process, gait2392: $(echo "$og / $cli" | bc -l | cut -c1-7)"
echo "loadavg after: $(cut -d' ' -f1-3 /proc/loadavg)"
