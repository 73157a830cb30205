#!/usr/bin/env bash
# `sinew analyze` against OpenSim 4.6's MuscleAnalysis on the same files, in one go.
# Usage: scripts/bench/musculoskeletal.sh [python-with-opensim] [parts]
#   parts: comma list for the OpenSim script (default gait2392; fullbody takes ~10 min/frame).
# Prints the median wall time of ROUNDS runs of ours (whole command: import, all frames,
# writing every table) and OpenSim's, per frame, and their ratio.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${1:-python3}
PARTS=${2:-gait2392}
ROUNDS=${ROUNDS:-5}
cargo build --release --quiet --bin sinew
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
ours() { # model motion frames
    for _ in $(seq "$ROUNDS"); do
        s=$(date +%s.%N)
        ./target/release/sinew --quiet analyze --model "$1" --coordinates "$2" --out "$(mktemp -d)" >/dev/null
        e=$(date +%s.%N)
        echo "($e - $s) / $3" | bc -l
    done | median
}
echo "loadavg $(cut -d' ' -f1-3 /proc/loadavg)"
g=$(ours assets/opensim/gait2392/subject01_simbody.osim assets/opensim/gait2392/subject01_walk1_ik.mot 211)
echo "sinew gait2392 analyze per frame (211 frames, median of $ROUNDS): $g s"
f=$(ours assets/opensim/fullbody/cyclistFullBodyMuscle.osim assets/reference/musculoskeletal/fullbody_bench_motion.mot 6)
echo "sinew fullbody analyze per frame (6 frames, median of $ROUNDS): $f s"
out=$("$PY" scripts/bench/musculoskeletal_opensim.py --parts "$PARTS")
echo "$out"
og=$(echo "$out" | sed -n 's/^gait2392_muscleanalysis_per_frame_s=//p')
[ -n "$og" ] && echo "ratio OpenSim/sinew, gait2392 per frame: $(echo "$og / $g" | bc -l | cut -c1-7)"
of=$(echo "$out" | sed -n 's/^fullbody_muscleanalysis_per_frame_s=//p')
[ -n "$of" ] && echo "ratio OpenSim/sinew, fullbody per frame: $(echo "$of / $f" | bc -l | cut -c1-7)"
echo "loadavg $(cut -d' ' -f1-3 /proc/loadavg)"
