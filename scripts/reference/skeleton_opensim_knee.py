#!/usr/bin/env python3
"""gait2392 custom joints (knee_r: rotation + SimmSpline translations of the knee angle,
hip_r: three successive rotations, offset parent frame) from OpenSim (`pip install opensim`).

Reads gait2392 scaled to subject01 (`subject01_simbody.osim`, from opensim-org/opensim-models
`Pipelines/Gait2392_Simbody/`, CC BY 3.0), converts the two CustomJoints to the skeleton
crate's JSON description (each joint's child body attached to the world through the joint's
parent offset frame), and stores OpenSim's pose of the child body in the parent body at sampled
coordinate values and speeds (plus the child's spatial velocity relative to the parent), so the Rust test needs neither OpenSim nor the .osim file.

Usage: python scripts/reference/skeleton_opensim_knee.py [path/to/subject01_simbody.osim]
Writes assets/reference/skeleton/gait2392_knee_hip.json.
"""
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT = os.path.join(HERE, "..", "..", "..", "shared", "data", "opensim", "gait2392", "subject01_simbody.osim")
OUT = os.path.join(HERE, "..", "..", "assets", "reference", "skeleton", "gait2392_knee_hip.json")
JOINTS = {"knee_r": ("femur_r", "tibia_r"), "hip_r": ("pelvis", "femur_r")}


def floats(text):
    return [float(t) for t in text.split()]


def function(el):
    tag = el.tag
    if tag == "LinearFunction":
        s, i = floats(el.find("coefficients").text)
        return {"type": "linear", "slope": s, "intercept": i}
    if tag == "Constant":
        return {"type": "constant", "value": float(el.find("value").text)}
    if tag in ("SimmSpline", "NaturalCubicSpline"):
        kind = "simm_spline" if tag == "SimmSpline" else "natural_cubic_spline"
        return {"type": kind, "x": floats(el.find("x").text), "y": floats(el.find("y").text)}
    if tag == "PolynomialFunction":
        return {"type": "polynomial", "coefficients": floats(el.find("coefficients").text)[::-1]}
    if tag == "MultiplierFunction":
        inner = list(el.find("function"))[0]
        return {"type": "multiplier", "scale": float(el.find("scale").text), "function": function(inner)}
    raise ValueError(tag)


def xyz_body_fixed_quaternion(o):
    """OpenSim `orientation`: frame-fixed x-y-z rotation sequence -> quaternion (x, y, z, w)."""
    r = osim.Rotation(osim.BodyRotationSequence, o[0], osim.CoordinateAxis(0), o[1], osim.CoordinateAxis(1), o[2], osim.CoordinateAxis(2))
    q = r.convertRotationToQuaternion()
    return [q.get(1), q.get(2), q.get(3), q.get(0)]


def offset(joint_el, name):
    for f in joint_el.find("frames"):
        if f.get("name") == name:
            return {"translation": floats(f.find("translation").text), "rotation": xyz_body_fixed_quaternion(floats(f.find("orientation").text))}
    raise KeyError(name)


def body_desc(root, name):
    for b in root.iter("Body"):
        if b.get("name") == name:
            return float(b.find("mass").text), floats(b.find("mass_center").text), floats(b.find("inertia").text)
    raise KeyError(name)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else DEFAULT
    root = ET.parse(path).getroot()
    bodies = []
    for jname, (parent, child) in JOINTS.items():
        jel = next(j for j in root.iter("CustomJoint") if j.get("name") == jname)
        coords = [{"name": c.get("name"), "default": float(c.find("default_value").text),
                   "range": floats(c.find("range").text)} for c in jel.find("coordinates")]
        axes = []
        for ax in jel.find("SpatialTransform"):
            cs = (ax.find("coordinates").text or "").split()
            fn = [e for e in ax if e.tag not in ("coordinates", "axis")][0]
            a = {"axis": floats(ax.find("axis").text), "function": function(fn)}
            if cs:
                assert len(cs) == 1, "one coordinate per axis"
                a["coordinate"] = cs[0]
            axes.append(a)
        mass, com, inertia = body_desc(root, child)
        bodies.append({"name": child, "mass": mass, "com": com, "inertia": inertia, "joint": {
            "name": jname, "parent": "world", "type": "custom", "axes": axes, "coordinates": coords,
            "parent_offset": offset(jel, jel.find("socket_parent_frame").text),
            "child_offset": offset(jel, jel.find("socket_child_frame").text)}})
    desc = {"name": "gait2392_knee_hip", "gravity": [0.0, -9.80665, 0.0], "bodies": bodies}

    model = osim.Model(path)
    state = model.initSystem()
    cs = model.getCoordinateSet()
    rng = np.random.default_rng(2392)
    samples = []
    knee = list(np.linspace(-2.0943951, 0.17453293, 41)) + [-2.3, -1.74533, 0.197344, 0.6, 2.3]
    for k in knee:
        samples.append(("knee_r", {"knee_angle_r": float(k)}))
    for _ in range(20):
        samples.append(("hip_r", {"hip_flexion_r": float(rng.uniform(-0.5, 2.0)), "hip_adduction_r": float(rng.uniform(-0.8, 0.3)),
                                  "hip_rotation_r": float(rng.uniform(-0.7, 0.7))}))
    out = []
    for jname, values in samples:
        parent, child = JOINTS[jname]
        speeds = {n: float(rng.uniform(-2.0, 2.0)) for n in values}
        for n, v in values.items():
            cs.get(n).setValue(state, v, False)
            cs.get(n).setSpeedValue(state, speeds[n])
        model.realizeVelocity(state)
        pb, cb = model.getBodySet().get(parent), model.getBodySet().get(child)
        x = cb.findTransformBetween(state, pb)
        R = x.R()
        p = x.p()
        # all other speeds are zero, so the parent is at rest: the child's ground velocity,
        # re-expressed in the parent's axes, is its velocity relative to the parent
        rg = pb.getTransformInGround(state).R()
        vg = cb.getVelocityInGround(state)  # (angular, linear of the body origin)
        w = np.array([vg.get(0).get(i) for i in range(3)])
        v = np.array([vg.get(1).get(i) for i in range(3)])
        rgm = np.array([[rg.get(i, j) for j in range(3)] for i in range(3)])
        out.append({"joint": jname, "body": child, "coordinates": values, "speeds": speeds,
                    "rotation": [R.get(i, j) for i in range(3) for j in range(3)],
                    "translation": [p.get(i) for i in range(3)],
                    "velocity_in_parent": {"linear": (rgm.T @ v).tolist(), "angular": (rgm.T @ w).tolist()}})
        for n in values:
            cs.get(n).setValue(state, 0.0, False)
            cs.get(n).setSpeedValue(state, 0.0)
    ref = {"generator": "scripts/reference/skeleton_opensim_knee.py", "opensim_version": osim.__version__,
           "source": "gait2392 scaled to subject01 (subject01_simbody.osim), opensim-org/opensim-models Pipelines/Gait2392_Simbody, CC BY 3.0",
           "model": desc, "samples": out}
    with open(OUT, "w") as f:
        json.dump(ref, f, indent=0)
    print(f"{len(out)} samples -> {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
