"""OpenSim 4.6 static optimisation of study A's planned eye motion on UPAT v3.

Input: assets/reference/eye/eye_motion.sto — the planned scan path (Listing's law, main
sequence, SO(3) spline) written by `apps::eye::run` (`eye_motion.sto` in its output
directory; copy it here when the plan changes). Output:
assets/reference/eye/upat_v3_static_optimization.json with OpenSim's activations per frame
(StaticOptimization: p = 2, use_muscle_physiology = true, no reserves, coordinates not
filtered) and the wall time of AnalyzeTool.run (for scripts/bench/eye_opensim.sh).

The model is UPAT v3 with the plugin-only FixationController removed and, as in UPAT's own
saccade runs ("kv0") and in the Rust study's default, the tissue damping term of the three
ExpressionBasedCoordinateForces set to zero.

Usage (repository root): /work/venvs/eye/bin/python scripts/reference/eye_static_optimization.py [motion.sto] [--every N]
"""

import json
import os
import pathlib
import re
import sys
import tempfile
import time

import opensim as osim

ROOT = pathlib.Path(__file__).resolve().parents[2]
V3 = ROOT / "assets/eye/upat/UPAT_Eye_Model_Passive_Pulleys_v3.osim"
OUT = ROOT / "assets/reference/eye"


def read_sto(path):
    lines = pathlib.Path(path).read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if line.strip() == "endheader")
    cols = lines[i + 1].split()
    rows = [[float(v) for v in line.split()] for line in lines[i + 2:] if line.strip()]
    return cols, rows


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    motion = pathlib.Path(args[0]) if args else OUT / "eye_motion.sto"
    work = pathlib.Path(tempfile.mkdtemp(prefix="eye_so_"))
    text = V3.read_text()
    text = re.sub(r"<FixationController.*?</FixationController>", "", text, flags=re.S)
    n_sub = text.count("-1*0.002*qdot")
    assert n_sub == 3, n_sub
    text = text.replace("-1*0.002*qdot", "-0*qdot")
    (work / "eye.osim").write_text(text)
    cols, rows = read_sto(motion)
    t0, t1 = rows[0][0], rows[-1][0]
    (work / "motion.sto").write_text(pathlib.Path(motion).read_text())
    os.chdir(work)

    tool = osim.AnalyzeTool()
    tool.setName("eye")
    tool.setModelFilename("eye.osim")
    tool.setCoordinatesFileName("motion.sto")
    tool.setLowpassCutoffFrequency(-1.0)
    tool.setInitialTime(t0)
    tool.setFinalTime(t1)
    tool.setResultsDir(str(work))
    so = osim.StaticOptimization()
    so.setStartTime(t0)
    so.setEndTime(t1)
    so.setUseModelForceSet(True)
    so.setActivationExponent(2.0)
    so.setUseMusclePhysiology(True)
    so.setConvergenceCriterion(1e-10)
    so.setMaxIterations(1000)
    tool.getAnalysisSet().cloneAndAppend(so)
    # a setup file loaded by the constructor makes run() read the model and the motion
    tool.printToXML("setup.xml")
    tool = osim.AnalyzeTool("setup.xml")
    start = time.perf_counter()
    tool.run()
    wall = time.perf_counter() - start
    act_file = [f for f in os.listdir(work) if f.endswith("StaticOptimization_activation.sto")][0]
    acols, arows = read_sto(work / act_file)
    names = ["r_Lateral_Rectus", "r_Medial_Rectus", "r_Superior_Rectus", "r_Inferior_Rectus", "r_Superior_Oblique", "r_Inferior_Oblique"]
    idx = [acols.index(n) for n in names]
    doc = {
        "source": "OpenSim " + osim.GetVersion() + " AnalyzeTool + StaticOptimization (p = 2, use_muscle_physiology, no reserves, "
        "no filtering) on UPAT v3 (FixationController removed, tissue damping 0) and the planned motion " + motion.name,
        "muscles": ["LR", "MR", "SR", "IR", "SO", "IO"],
        "frames": len(arows),
        "analyze_tool_seconds": wall,
        "time": [r[0] for r in arows],
        "activations": [[r[i] for i in idx] for r in arows],
    }
    (OUT / "upat_v3_static_optimization.json").write_text(json.dumps(doc))
    print(f"{len(arows)} frames, AnalyzeTool.run {wall:.3f} s -> {OUT / 'upat_v3_static_optimization.json'}")


if __name__ == "__main__":
    main()
