#!/usr/bin/env bash
# Side by side: `sinew so` and OpenSim 4.6's AnalyzeTool (StaticOptimization) on the same
# gait2392 subject01_walk1 files (setup_static_optimization.xml: 151 frames, 92 muscles +
# 6 residuals, measured ground forces). Whole-tool wall time, each including its model
# loading, spline fitting and file output; runs interleaved so both see the same load.
# Prints medians and the ratio.
#
# Usage (from the repository root): scripts/bench/so_opensim.sh [runs] [python]
#   python: an interpreter with opensim 4.6 (default /work/venvs/so/bin/python)
set -euo pipefail
runs=${1:-5}
py=${2:-/work/venvs/so/bin/python}
root=$(cd "$(dirname "$0")/../.." && pwd)
cargo build --release --quiet -p sinew --manifest-path "$root/Cargo.toml"
bin="${CARGO_TARGET_DIR:-$root/target}/release/sinew"
work=$(mktemp -d)
cp "$root"/assets/opensim/gait2392/so/*.{osim,xml,sto,mot} "$work"/
cat > "$work/run.py" <<'PY'
import opensim as osim, sys, time
osim.Logger.setLevelString("error")
t = time.perf_counter()
tool = osim.AnalyzeTool(sys.argv[1] + "/setup_static_optimization.xml")
tool.setResultsDir(sys.argv[1] + "/osim_out")
tool.run()
print(time.perf_counter() - t)
PY
ours=(); theirs=()
for i in $(seq "$runs"); do
  t0=$(date +%s.%N)
  "$bin" --quiet so --setup "$work/setup_static_optimization.xml" --out "$work/sinew_out" > /dev/null
  t1=$(date +%s.%N)
  ours+=("$(echo "$t1 - $t0" | bc -l)")
  if [ "$i" -le 3 ]; then
    theirs+=("$("$py" "$work/run.py" "$work" 2>/dev/null | tail -1)")
  fi
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
mo=$(median "${ours[@]}"); mt=$(median "${theirs[@]}")
echo "load: $(cat /proc/loadavg)"
echo "sinew so      median of ${#ours[@]}: ${mo} s  (${ours[*]})"
echo "OpenSim 4.6   median of ${#theirs[@]}: ${mt} s  (${theirs[*]})"
echo "ratio OpenSim / sinew: $(echo "$mt / $mo" | bc -l | cut -c1-6)"
echo "per frame: sinew $(echo "$mo / 151 * 1000" | bc -l | cut -c1-6) ms, OpenSim $(echo "$mt / 151 * 1000" | bc -l | cut -c1-6) ms"
rm -rf "$work"
