#!/usr/bin/env python3
"""Reference fixtures for `musculoskeletal::ik` from OpenSim 4.6's InverseKinematicsTool.

Writes, under assets/reference/ik/:

* gait2392_ik_opensim46.mot -- subject01_walk1.trc solved with subject01_Setup_IK.xml as is
  (time range 0.5 .. 2.5 s, accuracy 1e-5, its marker and coordinate tasks), OpenSim's own
  output file;
* gait2392_ik_marker_errors_opensim46.sto -- the tool's `_ik_marker_errors.sto` (total squared
  error, RMS, max per frame, over the markers in use);
* gait2392_ik_model_marker_locations_opensim46.sto -- the tool's
  `_ik_model_marker_locations.sto`: the model markers in ground at the solution (m);
* arm26_ik_opensim46.mot, arm26_ik_marker_errors_opensim46.sto,
  arm26_ik_model_marker_locations_opensim46.sto -- arm26_elbow_flex.trc with every model marker
  at weight 1 (the GUI default when there is no setup), the whole trial, accuracy 1e-5;
* arm26_clamped_ik_opensim46.mot, arm26_clamped_ik_marker_errors_opensim46.sto (and marker
  locations) -- the same with r_shoulder_elev locked (at its default 0) and r_elbow_flex
  clamped to [0.3, 2.26892803] rad (default value 0.3), so that the early frames (elbow below 0.3 rad) sit on the
  bound.

Run:
    /work/venvs/osimfix/bin/python scripts/reference/ik_opensim.py
"""
import os
import shutil
import tempfile
import time

import opensim as osim

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT = os.path.join(ROOT, "assets", "reference", "ik")
G = os.path.join(ROOT, "assets", "opensim", "gait2392")
A = os.path.join(ROOT, "assets", "opensim", "arm26")


def run_tool(tool, name, tmp):
    tool.setName(name)
    tool.setResultsDir(tmp)
    tool.setOutputMotionFileName(os.path.join(tmp, name + "_ik.mot"))
    tool.set_report_errors(True)
    tool.set_report_marker_locations(True)
    t0 = time.perf_counter()
    tool.run()
    return time.perf_counter() - t0


def copy_outputs(tmp, name, prefix):
    shutil.copy(os.path.join(tmp, name + "_ik.mot"), os.path.join(OUT, prefix + "_ik_opensim46.mot"))
    shutil.copy(
        os.path.join(tmp, name + "_ik_marker_errors.sto"),
        os.path.join(OUT, prefix + "_ik_marker_errors_opensim46.sto"),
    )
    shutil.copy(
        os.path.join(tmp, name + "_ik_model_marker_locations.sto"),
        os.path.join(OUT, prefix + "_ik_model_marker_locations_opensim46.sto"),
    )


def gait2392(tmp):
    tool = osim.InverseKinematicsTool(os.path.join(G, "subject01_Setup_IK.xml"))
    tool.set_model_file(os.path.join(G, "subject01_simbody.osim"))
    tool.setMarkerDataFileName(os.path.join(G, "subject01_walk1.trc"))
    return run_tool(tool, "gait2392", tmp)


def arm26(tmp, name="arm26", model_file=os.path.join(A, "arm26.osim")):
    model = osim.Model(model_file)
    tool = osim.InverseKinematicsTool()
    tool.set_model_file(model_file)
    tool.setMarkerDataFileName(os.path.join(A, "arm26_elbow_flex.trc"))
    tasks = tool.getIKTaskSet()
    markers = model.getMarkerSet()
    for i in range(markers.getSize()):
        t = osim.IKMarkerTask()
        t.setName(markers.get(i).getName())
        t.setApply(True)
        t.setWeight(1.0)
        tasks.cloneAndAppend(t)
    trc = osim.TimeSeriesTableVec3(os.path.join(A, "arm26_elbow_flex.trc"))
    times = trc.getIndependentColumn()
    tool.setStartTime(times[0])
    tool.setEndTime(times[-1])
    tool.set_accuracy(1e-5)
    return run_tool(tool, name, tmp)


def arm26_clamped(tmp):
    model = osim.Model(os.path.join(A, "arm26.osim"))
    coords = model.getCoordinateSet()
    shoulder = coords.get("r_shoulder_elev")
    shoulder.set_locked(True)
    elbow = coords.get("r_elbow_flex")
    elbow.set_clamped(True)
    elbow.setRangeMin(0.3)
    elbow.setDefaultValue(0.3)  # OpenSim requires the default within the range
    path = os.path.join(tmp, "arm26_clamped.osim")
    model.printToXML(path)
    return arm26(tmp, "arm26_clamped", path)


def main():
    os.makedirs(OUT, exist_ok=True)
    osim.Logger.setLevelString("warn")
    with tempfile.TemporaryDirectory() as tmp:
        tg = gait2392(tmp)
        copy_outputs(tmp, "gait2392", "gait2392")
        ta = arm26(tmp)
        copy_outputs(tmp, "arm26", "arm26")
        arm26_clamped(tmp)
        copy_outputs(tmp, "arm26_clamped", "arm26_clamped")
    print(f"opensim {osim.__version__}: gait2392 {tg:.2f} s, arm26 {ta:.2f} s")


if __name__ == "__main__":
    main()
