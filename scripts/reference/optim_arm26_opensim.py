#!/usr/bin/env python3
"""OpenSim static optimisation on arm26, and the per-frame matrices of the same problem.

Writes assets/reference/optim/arm26_so.json: for every frame of OpenSim's StaticOptimization
on arm26 (OpenSim 4.6 from PyPI, the model's arm26_Setup_StaticOptimization.xml: p = 2,
use_muscle_physiology = true, IK coordinates low-pass filtered at 6 Hz, 0-1 s; the setup lists
no reserve actuators) the time, OpenSim's activations, and the torque-level data of the same
problem for the `optim` crate, and an independent solution of that QP by scipy's SLSQP
(ftol 1e-15; scipy_activations):

* moment_arms[j][m]: Muscle.computeMomentArm(state, coordinate j) (m);
* active_force[m]: Muscle.calcInextensibleTendonActiveFiberForce(state, 1.0) (N), the force per
  unit activation that OpenSim's SO uses (StaticOptimization::record, use_muscle_physiology);
* tau[j]: the generalized forces the muscles must supply, InverseDynamicsSolver.solve at the
  SO target accelerations with all muscles disabled (gravity, inertia; N m).

OpenSim's SO overrides each muscle's tendon force with a * active_force, so no passive force
enters (passive_force = 0). States: q, qdot, qddot from the GCV splines (degree 5) of the
padded, 6-Hz low-pass-filtered IK coordinates, as AnalyzeTool/StaticOptimization do.

Model and motion: /work/shared/data/opensim/arm26 (opensim-org/opensim-models, CC BY 3.0),
read here only; the Rust test reads only the JSON written here.

Usage (from the repository root):
    /work/venvs/optim/bin/pip install opensim==4.6
    /work/venvs/optim/bin/python scripts/reference/optim_arm26_opensim.py [arm26_dir]
"""

import json
import os
import shutil
import sys
import tempfile

import numpy as np
import opensim as osim
from scipy.optimize import minimize


def read_sto(path):
    with open(path) as f:
        lines = f.read().splitlines()
    i = next(k for k, line in enumerate(lines) if line.strip() == "endheader")
    cols = lines[i + 1].split()
    rows = [[float(v) for v in line.split()] for line in lines[i + 2:] if line.strip()]
    return cols, rows


def main():
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(root), "shared", "data", "opensim", "arm26")
    work = tempfile.mkdtemp(prefix="arm26_so_")
    for name in ["arm26.osim", "arm26_Setup_StaticOptimization.xml"]:
        shutil.copy(os.path.join(src, name), work)
    shutil.copy(os.path.join(src, "reference", "arm26_InverseKinematics.mot"), work)
    os.chdir(work)

    # 1. OpenSim's own static optimisation
    tool = osim.AnalyzeTool("arm26_Setup_StaticOptimization.xml")
    tool.setResultsDir(work)
    tool.setName("arm26")
    tool.setCoordinatesFileName("arm26_InverseKinematics.mot")
    tool.run()
    act_file = [f for f in os.listdir(work) if f.endswith("StaticOptimization_activation.sto")][0]
    cols, act_rows = read_sto(os.path.join(work, act_file))

    # 2. the same states, rebuilt as StaticOptimization does
    model = osim.Model("arm26.osim")
    state = model.initSystem()
    coords = model.getCoordinateSet()
    ncoord = coords.getSize()
    muscles = model.getMuscles()
    nm = muscles.getSize()
    names = [muscles.get(i).getName() for i in range(nm)]
    assert cols[1:1 + nm] == names, (cols, names)
    lo = [muscles.get(i).getMinControl() for i in range(nm)]
    hi = [muscles.get(i).getMaxControl() for i in range(nm)]
    store = osim.Storage("arm26_InverseKinematics.mot")
    if store.isInDegrees():
        model.getSimbodyEngine().convertDegreesToRadians(store)
    store.pad(store.getSize() // 2)
    store.lowpassIIR(6.0)
    splines = osim.GCVSplineSet(5, store)
    coord_names = [coords.get(j).getName() for j in range(ncoord)]
    spline_idx = []
    for cn in coord_names:
        for k in range(splines.getSize()):
            if splines.get(k).getName() == cn:
                spline_idx.append(k)
                break
    assert len(spline_idx) == ncoord, coord_names

    frames = []
    for row in act_rows:
        t = row[0]
        for j in range(ncoord):
            sp = splines.get(spline_idx[j])
            coords.get(j).setValue(state, sp.calcValue(osim.Vector(1, t)), False)
            coords.get(j).setSpeedValue(state, sp.calcDerivative(osim.StdVectorInt([0]), osim.Vector(1, t)))
        model.assemble(state)
        model.realizeVelocity(state)
        qdd = osim.Vector(ncoord, 0.0)
        for j in range(ncoord):
            sp = splines.get(spline_idx[j])
            qdd.set(j, sp.calcDerivative(osim.StdVectorInt([0, 0]), osim.Vector(1, t)))
        arms = [[muscles.get(m).computeMomentArm(state, coords.get(j)) for m in range(nm)] for j in range(ncoord)]
        fact = [muscles.get(m).calcInextensibleTendonActiveFiberForce(state, 1.0) for m in range(nm)]
        # required generalized forces with the muscles switched off
        for m in range(nm):
            muscles.get(m).setAppliesForce(state, False)
        model.realizeVelocity(state)
        tau = osim.InverseDynamicsSolver(model).solve(state, qdd)
        for m in range(nm):
            muscles.get(m).setAppliesForce(state, True)
        # independent QP reference: SLSQP on min Σa² s.t. B a = τ, min_control ≤ a ≤ max_control
        B = np.array(arms) * np.array(fact)
        tv = np.array([tau.get(j) for j in range(ncoord)])
        sol = minimize(lambda a: a @ a, np.full(nm, 0.1), jac=lambda a: 2 * a, method="SLSQP",
                       constraints=[dict(type="eq", fun=lambda a: B @ a - tv, jac=lambda a: B)],
                       bounds=list(zip(lo, hi)), options=dict(ftol=1e-15, maxiter=1000))
        assert sol.success, sol.message
        frames.append(dict(
            time=t,
            activations=row[1:1 + nm],
            scipy_activations=list(sol.x),
            moment_arms=arms,
            active_force=fact,
            tau=[tau.get(j) for j in range(ncoord)],
        ))

    doc = dict(
        generator="scripts/reference/optim_arm26_opensim.py",
        opensim=osim.GetVersion() if hasattr(osim, "GetVersion") else "4.6",
        model="arm26 (opensim-org/opensim-models, CC BY 3.0)",
        muscles=names,
        min_control=lo,
        max_control=hi,
        coordinates=coord_names,
        settings="activation_exponent 2, use_muscle_physiology true, lowpass 6 Hz, no reserves",
        frames=frames,
    )
    out = os.path.join(root, "assets", "reference", "optim", "arm26_so.json")
    with open(out, "w") as f:
        json.dump(doc, f, indent=0)
        f.write("\n")
    print(f"{len(frames)} frames -> {out}")


if __name__ == "__main__":
    main()
