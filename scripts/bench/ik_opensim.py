#!/usr/bin/env python3
"""OpenSim 4.6 half of the `sinew ik` side-by-side benchmark.

Times, with the PyPI opensim 4.6 wheel, OpenSim's InverseKinematicsTool on exactly the files
`benches/ik.rs` and `sinew ik` use:

* gait2392: assets/opensim/gait2392/subject01_Setup_IK.xml as is (subject01_simbody.osim,
  subject01_walk1.trc, 0.5-2.5 s = 121 frames, accuracy 1e-5, 31 marker + 4 coordinate tasks);
* arm26: arm26.osim + arm26_elbow_flex.trc, every model marker at weight 1, whole trial
  (121 frames).

`*_tool_s` is the median wall time of InverseKinematicsTool.run() (it loads the model itself,
builds the system, solves every frame, writes the .mot and the marker errors) over ROUNDS runs;
`*_model_load_s` is the median of osim.Model(file) + initSystem() alone, so the solve-only
time is roughly the difference. Output: key=value lines (seconds).

Usage (from the repository root):
    /work/venvs/osimfix/bin/python scripts/bench/ik_opensim.py [ROUNDS]
"""
import os
import statistics
import sys
import tempfile
import time

import opensim as osim

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
G = os.path.join(ROOT, "assets", "opensim", "gait2392")
A = os.path.join(ROOT, "assets", "opensim", "arm26")


def gait_tool(tmp):
    tool = osim.InverseKinematicsTool(os.path.join(G, "subject01_Setup_IK.xml"))
    tool.set_model_file(os.path.join(G, "subject01_simbody.osim"))
    tool.setMarkerDataFileName(os.path.join(G, "subject01_walk1.trc"))
    tool.setResultsDir(tmp)
    tool.setOutputMotionFileName(os.path.join(tmp, "gait_ik.mot"))
    return tool


def arm_tool(tmp):
    model_file = os.path.join(A, "arm26.osim")
    model = osim.Model(model_file)
    tool = osim.InverseKinematicsTool()
    tool.setName("arm26")
    tool.set_model_file(model_file)
    tool.setMarkerDataFileName(os.path.join(A, "arm26_elbow_flex.trc"))
    markers = model.getMarkerSet()
    for i in range(markers.getSize()):
        t = osim.IKMarkerTask()
        t.setName(markers.get(i).getName())
        t.setWeight(1.0)
        tool.getIKTaskSet().cloneAndAppend(t)
    tool.setStartTime(0.0)
    tool.setEndTime(1.0)
    tool.setResultsDir(tmp)
    tool.setOutputMotionFileName(os.path.join(tmp, "arm_ik.mot"))
    return tool


def median_time(f, rounds):
    ts = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    osim.Logger.setLevelString("error")
    with tempfile.TemporaryDirectory() as tmp:
        for name, make, model_file in [
            ("gait2392", gait_tool, os.path.join(G, "subject01_simbody.osim")),
            ("arm26", arm_tool, os.path.join(A, "arm26.osim")),
        ]:
            tools = [make(tmp) for _ in range(rounds)]
            it = iter(tools)
            run = median_time(lambda: next(it).run(), rounds)

            def load():
                m = osim.Model(model_file)
                m.initSystem()

            print(f"{name}_tool_s={run:.6f}")
            print(f"{name}_model_load_s={median_time(load, rounds):.6f}")
    print(f"opensim_version={osim.__version__}")


if __name__ == "__main__":
    main()
