#!/usr/bin/env python3
"""OpenSim 4.6 half of the `sinew analyze` side-by-side benchmark.

Times, with the PyPI opensim 4.6 wheel:
1. AnalyzeTool + MuscleAnalysis (compute_moments on, all muscles, all coordinates) on
   gait2392 (assets/opensim/gait2392/subject01_simbody.osim, subject01_walk1_ik.mot,
   0.4-1.6 s; the file starts at 0.5 s, so 0.5-1.6 s is analysed), no filtering;
2. the same on the 520-muscle fullbody model (assets/opensim/fullbody/cyclistFullBodyMuscle.osim)
   over a short synthetic motion, assets/reference/musculoskeletal/fullbody_bench_motion.mot
   (written here, deterministic: every unlocked, non-dependent coordinate moves as
   default + 0.15 * (max - min) * sin(2 pi t / T), clipped to its range; locked at default;
   FULLBODY_FRAMES frames at 100 Hz, of which the frames in [0, FULLBODY_ANALYSED_END] are
   analysed: MuscleAnalysis calls computeMomentArm for all 520 x 171 pairs per frame), so
   `sinew analyze` can run on the very same file;
3. the Python-API cost at one fullbody pose (pose 1 of fullbody_poses.json): all 520
   Muscle.getLength and Muscle.computeMomentArm over the spanned (muscle, coordinate) pairs
   listed in fullbody_poses.json (the other entries of the moment-arm matrix are zero).

Each figure is the median over repeats; MuscleAnalysis is timed around AnalyzeTool.run()
(`*_run_s`, model already loaded) and including the model load (`*_total_s`). Output is
`key=value` lines (seconds) that a shell script can ratio against `sinew analyze`.
MuscleAnalysis also computes fibre lengths, forces, etc. (muscle equilibrium each frame);
that work is part of the figure, as it is part of what a user waits for.

Usage (from the repository root; ~5-15 min on a loaded 2-core machine):
    /work/venvs/osimfix/bin/python scripts/bench/musculoskeletal_opensim.py [--quick] [--parts gait2392,pose,fullbody]
"""

import json
import math
import os
import shutil
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "reference"))
import musculoskeletal_common as mc  # noqa: E402
import opensim as osim  # noqa: E402

FULLBODY_FRAMES = 6  # GCV splining of the coordinates needs >= 6 rows
FULLBODY_ANALYSED_END = 0.01  # analyse the first two frames only: ~6 min/frame on a loaded machine
FULLBODY_MOTION = os.path.join(mc.OUT_DIR, "fullbody_bench_motion.mot")


def write_fullbody_motion(path, frames):
    model = osim.Model(mc.MODELS["fullbody"])
    model.initSystem()
    dep = mc.dependent_names(model)
    coords = [c for c in mc.items(model.getCoordinateSet()) if c.getName() not in dep]
    period = 0.1
    rows = []
    for k in range(frames):
        t = 0.01 * k
        row = [t]
        for c in coords:
            v = c.getDefaultValue()
            if not c.getDefaultLocked():
                lo, hi = c.getRangeMin(), c.getRangeMax()
                v = min(max(v + 0.15 * (hi - lo) * math.sin(2 * math.pi * t / period), lo), hi)
            row.append(v)
        rows.append(row)
    with open(path, "w") as f:
        f.write(f"fullbody_bench_motion\nversion=1\nnRows={frames}\nnColumns={len(coords) + 1}\ninDegrees=no\nendheader\n")
        f.write("\t".join(["time"] + [c.getName() for c in coords]) + "\n")
        for row in rows:
            f.write("\t".join(repr(v) for v in row) + "\n")


SETUP = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <AnalyzeTool name="{name}">
    <model_file>{model}</model_file>
    <replace_force_set>false</replace_force_set>
    <results_directory>results</results_directory>
    <output_precision>8</output_precision>
    <initial_time>{t0}</initial_time>
    <final_time>{t1}</final_time>
    <solve_for_equilibrium_for_auxiliary_states>false</solve_for_equilibrium_for_auxiliary_states>
    <AnalysisSet name="Analyses">
      <objects>
        <MuscleAnalysis name="MuscleAnalysis">
          <on>true</on>
          <start_time>{t0}</start_time>
          <end_time>{t1}</end_time>
          <step_interval>1</step_interval>
          <in_degrees>true</in_degrees>
          <muscle_list>all</muscle_list>
          <moment_arm_coordinate_list>all</moment_arm_coordinate_list>
          <compute_moments>true</compute_moments>
        </MuscleAnalysis>
      </objects>
      <groups />
    </AnalysisSet>
    <coordinates_file>{coords}</coordinates_file>
    <lowpass_cutoff_frequency_for_coordinates>-1</lowpass_cutoff_frequency_for_coordinates>
  </AnalyzeTool>
</OpenSimDocument>
"""


def muscle_analysis(name, model_path, coords_path, t0, t1, repeats):
    """Median (run, total) seconds and the number of frames MuscleAnalysis wrote."""
    runs, totals, frames = [], [], None
    for _ in range(repeats):
        work = tempfile.mkdtemp(prefix=f"osimfix_bench_{name}_")
        try:
            shutil.copy(model_path, work)
            shutil.copy(coords_path, work)
            setup = os.path.join(work, "setup.xml")
            with open(setup, "w") as f:
                f.write(SETUP.format(name=name, model=os.path.basename(model_path), t0=t0, t1=t1,
                                     coords=os.path.basename(coords_path)))
            cwd = os.getcwd()
            os.chdir(work)
            try:
                ta = time.perf_counter()
                tool = osim.AnalyzeTool(setup)
                tb = time.perf_counter()
                ok = tool.run()
                tc = time.perf_counter()
            finally:
                os.chdir(cwd)
            if not ok:
                raise RuntimeError(f"AnalyzeTool failed for {name}")
            runs.append(tc - tb)
            totals.append(tc - ta)
            length_file = [f for f in os.listdir(os.path.join(work, "results")) if f.endswith("_Length.sto")][0]
            with open(os.path.join(work, "results", length_file)) as f:
                lines = f.read().splitlines()
            frames = len(lines) - lines.index("endheader") - 2
        finally:
            shutil.rmtree(work, ignore_errors=True)
    return statistics.median(runs), statistics.median(totals), frames


def one_pose(repeats_len, repeats_ma):
    with open(os.path.join(mc.OUT_DIR, "fullbody_poses.json")) as f:
        fixture = json.load(f)
    model, state = mc.load("fullbody")
    cset = model.getCoordinateSet()
    names = fixture["coordinate_names"]
    q = fixture["poses"][1]["q"]
    muscles = mc.items(model.getMuscles())
    pairs = [(mu, cset.get(c)) for mu in muscles for c in fixture["spanned"][mu.getName()]]

    def set_q():
        for n, v in zip(names, q):
            c = cset.get(n)
            if not c.getDefaultLocked():
                c.setValue(state, v, False)
        model.realizePosition(state)

    t_len = []
    for _ in range(repeats_len):
        t0 = time.perf_counter()
        set_q()  # invalidates the cached path lengths
        for mu in muscles:
            mu.getLength(state)
        t_len.append(time.perf_counter() - t0)
    t_ma = []
    for _ in range(repeats_ma):
        set_q()
        t0 = time.perf_counter()
        for mu, c in pairs:
            mu.computeMomentArm(state, c)
        t_ma.append(time.perf_counter() - t0)
    return statistics.median(t_len), statistics.median(t_ma), len(pairs)


def main():
    mc.check_cwd()
    quick = "--quick" in sys.argv
    print(f"opensim_version={osim.__version__}")
    with open("/proc/loadavg") as f:
        print(f"loadavg_start={f.read().split()[0]}")
    parts = sys.argv[sys.argv.index("--parts") + 1].split(",") if "--parts" in sys.argv else ["gait2392", "pose", "fullbody"]
    reps = 1 if quick else 3
    if "gait2392" in parts:
        gait2392(reps)
    if "pose" in parts:
        pose(quick)
    if "fullbody" in parts:
        fullbody()
    with open("/proc/loadavg") as f:
        print(f"loadavg_end={f.read().split()[0]}")


def gait2392(reps):
    run, total, frames = muscle_analysis("gait2392", mc.MODELS["gait2392"], "assets/opensim/gait2392/subject01_walk1_ik.mot",
                                         0.4, 1.6, reps)
    print(f"gait2392_muscleanalysis_frames={frames}")
    print(f"gait2392_muscleanalysis_run_s={run:.4f}")
    print(f"gait2392_muscleanalysis_total_s={total:.4f}")
    print(f"gait2392_muscleanalysis_per_frame_s={run / frames:.5f}")


def pose(quick):
    tl, tm, npairs = one_pose(3 if quick else 11, 1 if quick else 3)
    print(f"fullbody_pose_lengths_s={tl:.6f}")
    print(f"fullbody_pose_moment_arm_pairs={npairs}")
    print(f"fullbody_pose_moment_arms_s={tm:.4f}")
    print(f"fullbody_pose_lengths_and_moment_arms_s={tl + tm:.4f}")


def fullbody():
    write_fullbody_motion(FULLBODY_MOTION, FULLBODY_FRAMES)
    run, total, frames = muscle_analysis("fullbody", mc.MODELS["fullbody"], FULLBODY_MOTION,
                                         0.0, FULLBODY_ANALYSED_END, 1)
    print(f"fullbody_muscleanalysis_motion={FULLBODY_MOTION}")
    print(f"fullbody_muscleanalysis_frames={frames}")
    print(f"fullbody_muscleanalysis_run_s={run:.4f}")
    print(f"fullbody_muscleanalysis_total_s={total:.4f}")
    print(f"fullbody_muscleanalysis_per_frame_s={run / frames:.4f}")


if __name__ == "__main__":
    main()
