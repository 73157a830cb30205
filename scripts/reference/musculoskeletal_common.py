#!/usr/bin/env python3
"""Shared helpers for the `musculoskeletal` OpenSim 4.6 reference generators.

Imported by scripts/reference/musculoskeletal_{counts,poses,id}.py and
scripts/bench/musculoskeletal_opensim.py. Run those from the repository root; they read the
models under assets/opensim/ (never modified: OpenSim's file log is switched off before any
model is loaded, and tools run in temporary copies) and write assets/reference/musculoskeletal/.

Peer: `pip install opensim==4.6 numpy` (PyPI wheel) in a venv, e.g.
    python3 -m venv /work/venvs/osimfix && /work/venvs/osimfix/bin/pip install opensim numpy
"""

import json
import os
import sys

import opensim as osim

# OpenSim writes opensim.log into the working directory on its first message unless the file
# sink is removed; the geometry (.vtp) warnings are irrelevant here.
osim.Logger.removeFileSink()
osim.Logger.setLevelString("error")

OUT_DIR = os.path.join("assets", "reference", "musculoskeletal")

# fixture stem -> model path relative to the repository root
MODELS = {
    "gait2392": "assets/opensim/gait2392/subject01_simbody.osim",
    "arm26": "assets/opensim/arm26/arm26.osim",
    "rajagopal2016": "assets/opensim/rajagopal2016/Rajagopal2016.osim",
    "walk3d": "assets/opensim/walk3d/subject_walk_scaled.osim",
    "fullbody": "assets/opensim/fullbody/cyclistFullBodyMuscle.osim",
}

GENERATOR_INFO = {"opensim_version": osim.__version__, "opensim_build": osim.GetVersionAndDate()}


def check_cwd():
    """Exit unless run from the repository root (all paths are relative to it)."""
    if not os.path.isfile(os.path.join("assets", "opensim", "gait2392", "subject01_simbody.osim")):
        sys.exit("run from the repository root (e.g. cd /work/main)")
    os.makedirs(OUT_DIR, exist_ok=True)


def write_json(name, obj):
    """Write compact JSON (floats as repr, i.e. round-trip precision) into OUT_DIR."""
    path = os.path.join(OUT_DIR, name)
    with open(path, "w") as f:
        json.dump(obj, f, separators=(",", ":"), allow_nan=False)
        f.write("\n")
    print(f"wrote {path} ({os.path.getsize(path)} bytes)")
    return path


def load(stem):
    """Load a model and build its system. Returns (model, default state)."""
    model = osim.Model(MODELS[stem])
    state = model.initSystem()
    return model, state


def items(set_):
    """The elements of an OpenSim Set / ArrayPtrs as a Python list."""
    return [set_.get(i) for i in range(set_.getSize())]


def str_array(arr):
    return [arr.get(i) for i in range(arr.getSize())]


MOTION_TYPES = {1: "rotational", 2: "translational", 3: "coupled"}


def motion_type(coord):
    return MOTION_TYPES.get(int(coord.getMotionType()), str(coord.getMotionType()))


def couplers(model):
    """CoordinateCouplerConstraints: list of (constraint, [independent names], dependent name)."""
    out = []
    for c in items(model.getConstraintSet()):
        cc = osim.CoordinateCouplerConstraint.safeDownCast(c)
        if cc is not None:
            out.append((cc, str_array(cc.getIndependentCoordinateNames()), cc.getDependentCoordinateName()))
    return out


def u_index_map(model, state):
    """For each coordinate (model order), its index in the state's generalized speed vector u."""
    coords = items(model.getCoordinateSet())
    idx = []
    work = osim.State(state)
    for c in coords:
        work.updU().setToZero()
        c.setSpeedValue(work, 1.0)
        u = work.getU()
        hits = [k for k in range(u.size()) if u.get(k) == 1.0]
        assert len(hits) == 1, c.getName()
        idx.append(hits[0])
    return idx


def set_pose(model, state, q_indep):
    """Set every coordinate named in q_indep (name -> value), then every coupler-dependent
    coordinate from its coupler function (value = scale_factor * f(independent values)),
    and realize Position. Returns the max |position constraint error| after realization."""
    cset = model.getCoordinateSet()
    for name, v in q_indep.items():
        cset.get(name).setValue(state, v, False)
    for cc, indep, dep in couplers(model):
        x = osim.Vector(len(indep), 0.0)
        for k, n in enumerate(indep):
            x.set(k, cset.get(n).getValue(state))
        scale = float(cc.getPropertyByName("scale_factor").toString())
        cset.get(dep).setValue(state, scale * cc.getFunction().calcValue(x), False)
    model.realizePosition(state)
    qerr = state.getQErr()
    return max((abs(qerr.get(k)) for k in range(qerr.size())), default=0.0)


def set_speeds(model, state, u_indep):
    """Set the speeds named in u_indep, the coupler-dependent speeds by the chain rule
    (u_dep = scale * sum_k df/dx_k * u_k), and realize Velocity. Returns max |velocity
    constraint error|."""
    cset = model.getCoordinateSet()
    for name, v in u_indep.items():
        cset.get(name).setSpeedValue(state, v)
    for cc, indep, dep in couplers(model):
        x = osim.Vector(len(indep), 0.0)
        for k, n in enumerate(indep):
            x.set(k, cset.get(n).getValue(state))
        scale = float(cc.getPropertyByName("scale_factor").toString())
        ud = 0.0
        for k, n in enumerate(indep):
            deriv = osim.StdVectorInt()
            deriv.push_back(k)
            ud += cc.getFunction().calcDerivative(deriv, x) * cset.get(n).getSpeedValue(state)
        cset.get(dep).setSpeedValue(state, scale * ud)
    model.realizeVelocity(state)
    uerr = state.getUErr()
    return max((abs(uerr.get(k)) for k in range(uerr.size())), default=0.0)


def coordinate_values(model, state):
    return [c.getValue(state) for c in items(model.getCoordinateSet())]


def coordinate_speeds(model, state):
    return [c.getSpeedValue(state) for c in items(model.getCoordinateSet())]


def dependent_names(model):
    return {dep for _, _, dep in couplers(model)}
