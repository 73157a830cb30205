#!/usr/bin/env python3
"""Held-pose forward dynamics references from OpenSim 4.6 (gait2392).

Every coordinate of assets/opensim/gait2392/subject01_simbody.osim is locked at a seated pose
(hip_flexion_r 90 deg, everything else at its default value) except the free ones; every
muscle is disabled (appliesForce false) and no coordinate is clamped, so only gravity acts.
The model is released from rest and integrated with OpenSim's Manager (RungeKuttaMerson,
accuracy 1e-12, max step 1e-3 s); the free coordinates are sampled every 10 ms for 1 s.

Cases (-> assets/reference/musculoskeletal/gait2392_forward_dynamics.json):
* knee_between_knots: knee_angle_r free from -72.5 deg with hip_flexion_r 74 deg (the swing
  stays between the knee splines' knots at -80 and -70 deg, where the dynamics are smooth);
* knee_ankle_large_swing: knee_angle_r and ankle_angle_r free, knee from -50 deg, ankle 10 deg
  (the swing crosses many knots of the C1 SimmSplines).

Usage (from the repository root):
    /work/venvs/reflex/bin/python scripts/reference/musculoskeletal_forward_dynamics.py
"""

import json
import math
import os

import opensim as osim

osim.Logger.removeFileSink()  # no opensim.log next to the assets
osim.Logger.setLevelString("warn")

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
MODEL = os.path.join(ROOT, "assets/opensim/gait2392/subject01_simbody.osim")
OUT = os.path.join(ROOT, "assets/reference/musculoskeletal/gait2392_forward_dynamics.json")


def run(pose_deg, free, duration=1.0, sample=0.01):
    model = osim.Model(MODEL)
    for i in range(model.getMuscles().getSize()):
        model.getMuscles().get(i).set_appliesForce(False)
    state = model.initSystem()
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        c.setClamped(state, False)
    for name, v in pose_deg.items():
        c = cs.get(name)
        c.setValue(state, math.radians(v) if c.getMotionType() == 1 else v, False)
    for i in range(cs.getSize()):
        c = cs.get(i)
        c.setSpeedValue(state, 0.0)
        c.setLocked(state, c.getName() not in free)
    model.assemble(state)
    model.realizeAcceleration(state)
    times, values = [], []
    manager = osim.Manager(model)
    manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
    manager.setIntegratorAccuracy(1e-12)
    manager.setIntegratorMaximumStepSize(1e-3)
    state.setTime(0.0)
    manager.initialize(state)
    n = int(round(duration / sample))
    for k in range(n + 1):
        t = k * sample
        s = manager.integrate(t) if k > 0 else state
        times.append(t)
        values.append([cs.get(f).getValue(s) for f in free])
    start = {cs.get(i).getName(): cs.get(i).getValue(state) for i in range(cs.getSize())}
    return {"free": free, "start": start, "time": times, "values": values}


def main():
    cases = {
        "knee_between_knots": run(
            {"hip_flexion_r": 74.0, "knee_angle_r": -72.5}, ["knee_angle_r"]
        ),
        "knee_ankle_large_swing": run(
            {"hip_flexion_r": 90.0, "knee_angle_r": -50.0, "ankle_angle_r": 10.0},
            ["knee_angle_r", "ankle_angle_r"],
        ),
    }
    out = {
        "source": "OpenSim " + osim.GetVersion() + ", scripts/reference/musculoskeletal_forward_dynamics.py",
        "model": "assets/opensim/gait2392/subject01_simbody.osim",
        "cases": cases,
    }
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
    for name, c in cases.items():
        print(name, "final", [math.degrees(v) for v in c["values"][-1]])


if __name__ == "__main__":
    main()
