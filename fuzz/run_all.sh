#!/usr/bin/env bash
# Runs every fuzz target in turn (one at a time: the machine's cores are shared) for up to
# 1e6 executions, with libFuzzer's >1 s hang and 2 GB memory criteria. New corpus entries go
# to $WORK/<target> (outside git); the seeds in fuzz/corpus/<target> are read only.
# Usage: fuzz/run_all.sh [seconds-per-target] [targets…]
set -u
cd "$(dirname "$0")"
secs=${1:-600}
shift || true
targets=${*:-expression storage trc setup_xml osim4 osim3 manipulator_toml eye_json innervation_csv skeleton_json contact_toml groups_toml}
WORK=${WORK:-/tmp/sinew-fuzz}
bin=${CARGO_TARGET_DIR:-target}/x86_64-unknown-linux-gnu/release
for t in $targets; do
  case $t in
    osim4|osim3|setup_xml) len=16384 ;;
    eye_json|skeleton_json) len=16384 ;;
    *) len=8192 ;;
  esac
  mkdir -p "$WORK/$t" "$WORK/artifacts/$t"
  "$bin/$t" "$WORK/$t" "corpus/$t" -runs=1000000 -max_total_time="$secs" -timeout=1 \
    -rss_limit_mb=2048 -max_len=$len -print_final_stats=1 \
    -artifact_prefix="$WORK/artifacts/$t/" > "$WORK/$t.log" 2>&1
  echo "$t exit $? $(grep -E 'stat::number_of_executed_units|stat::average_exec_per_sec' "$WORK/$t.log" | tr '\n' ' ')"
done
