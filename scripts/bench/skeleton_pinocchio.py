#!/usr/bin/env python3
"""Times Pinocchio's Python bindings (`pip install pin`) on the skeleton fixture models.

Builds the models from assets/reference/skeleton/<name>.model.json exactly as
scripts/reference/skeleton_pinocchio.py does, and prints one JSON object
{"<model>_<algo>": median seconds per call, ..., "call_overhead": s, "pinocchio": version}.
The call overhead is the per-call time of `pin.rnea` on a one-revolute-joint model, i.e.
the Python -> C++ binding cost plus a trivial kernel.

Usage: python scripts/bench/skeleton_pinocchio.py [ROUNDS]
"""
import json
import os
import statistics
import sys
import timeit

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "reference"))
from skeleton_pinocchio import Rng, build_pin, normalized, random_configuration  # noqa: E402

ASSETS = os.path.join(HERE, "..", "..", "assets", "reference", "skeleton")


def per_call(fn, number, rounds):
    return statistics.median(t / number for t in timeit.repeat(fn, number=number, repeat=rounds))


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    out = {"pinocchio": pin.__version__}
    for name in ("skeleton155", "humanoid32"):
        with open(os.path.join(ASSETS, f"{name}.model.json")) as f:
            desc = json.load(f)
        model, _ = build_pin(desc)
        data = model.createData()
        rng = Rng(1155)  # the same stream and state as benches/skeleton.rs
        q = normalized(model, desc, random_configuration(model, desc, rng))
        v = rng.vector(model.nv, -1.0, 1.0)
        a = rng.vector(model.nv, -1.0, 1.0)
        tau = rng.vector(model.nv, -10.0, 10.0)
        n = 2000
        out[f"{name}_rnea"] = per_call(lambda: pin.rnea(model, data, q, v, a), n, rounds)
        out[f"{name}_crba"] = per_call(lambda: pin.crba(model, data, q), n, rounds)
        out[f"{name}_aba"] = per_call(lambda: pin.aba(model, data, q, v, tau), n, rounds)
        out[f"{name}_crba_ldlt"] = per_call(lambda: (pin.crba(model, data, q), pin.cholesky.decompose(model, data)), n, rounds)
        out[f"{name}_joint_jacobians"] = per_call(lambda: pin.computeJointJacobians(model, data, q), n, rounds)
    # binding overhead: one revolute joint
    m1 = pin.Model()
    j = m1.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    m1.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    d1 = m1.createData()
    z = np.zeros(1)
    out["call_overhead"] = per_call(lambda: pin.rnea(m1, d1, z, z, z), 20000, rounds)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
