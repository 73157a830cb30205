#!/usr/bin/env python3
"""Sophus (sophuspy) outputs for exp, log and composition on SO(3) and SE(3).

Writes assets/reference/liegroup/sophus.json, read by tests/liegroup_sophus.rs. Inputs are
random (seeded) and edge cases: tiny angles (1e-12 ... 1e-4), exactly pi about axes and
about (1, -1, 0)/sqrt2 (Pinocchio #1647), pi - 1e-9, and the rotation matrices of the
known log bugs (pytorch3d #413, diag(1, -1, -1)). Matrices are row-major. Composition cases
store Sophus's factor matrices, so they test composition and log independently of exp.
SE(3) exp cases also carry the exact value (mpmath, 50 digits): Sophus's own SE(3) exp
loses up to 2e-8 in the translation near theta = 1e-8 (its V matrix uses (1 - cos)/theta^2).

Usage: python scripts/reference/liegroup_sophus.py   (needs `pip install sophuspy "numpy<2"`;
sophuspy 1.2 crashes with numpy 2)
"""
import importlib.metadata
import json
import math
import os

import mpmath as mp
import numpy as np
import sophuspy as sp

mp.mp.dps = 50


def se3_exp_exact(xi):
    """SE(3) exp at 50 digits (Sophus loses up to 2e-8 in the translation at theta ~ 1e-8)."""
    x = [mp.mpf(float(v)) for v in xi]
    rho, phi = mp.matrix(x[:3]), mp.matrix(x[3:])
    th = mp.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    P = mp.matrix([[0, -phi[2], phi[1]], [phi[2], 0, -phi[0]], [-phi[1], phi[0], 0]])
    if th == 0:
        a, b = mp.mpf(1) / 2, mp.mpf(1) / 6
    else:
        a, b = (1 - mp.cos(th)) / th ** 2, (th - mp.sin(th)) / th ** 3
    R = mp.eye(3) + (mp.sin(th) / th if th != 0 else 1) * P + a * P * P
    t = rho + a * (P * rho) + b * (P * (P * rho))
    return [float(R[i, j]) for i in range(3) for j in range(3)], [float(t[i]) for i in range(3)]


def rand_axis(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def main():
    rng = np.random.default_rng(20261213)
    phis = []
    for theta in [0.0, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 0.1, 0.5, 1.0, 2.0, 3.0,
                  math.pi - 1e-6, math.pi - 1e-9, math.pi]:
        for _ in range(3):
            phis.append(rand_axis(rng) * theta)
    for axis in [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1 / math.sqrt(2), -1 / math.sqrt(2), 0)]:
        phis.append(np.array(axis, dtype=float) * math.pi)
    for _ in range(20):
        phis.append(rand_axis(rng) * rng.uniform(0, math.pi))

    so3_exp = [{"phi": list(p), "matrix": list(sp.SO3.exp(p).matrix().ravel())} for p in phis]

    mats = [sp.SO3.exp(p).matrix() for p in phis]
    mats += [np.diag([1.0, -1.0, -1.0]),
             np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
             np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])]
    so3_log = [{"matrix": list(m.ravel()), "phi": list(sp.SO3(m).log())} for m in mats]

    so3_compose = []
    for i in range(30):
        a, b = phis[rng.integers(len(phis))], phis[rng.integers(len(phis))]
        ab = sp.SO3.exp(a) * sp.SO3.exp(b)
        so3_compose.append({"ma": list(sp.SO3.exp(a).matrix().ravel()),
                            "mb": list(sp.SO3.exp(b).matrix().ravel()),
                            "matrix": list(ab.matrix().ravel()),
                            "log": list(ab.log())})

    xis = [np.concatenate([rng.normal(size=3) * 2.0, p]) for p in phis]
    se3_exp = []
    for x in xis:
        r, t = se3_exp_exact(x)
        se3_exp.append({"xi": list(x), "matrix": list(sp.SE3.exp(x).matrix().ravel()),
                        "exact_rotation": r, "exact_translation": t})
    se3_log = [{"matrix": list(sp.SE3.exp(x).matrix().ravel()), "xi": list(sp.SE3.exp(x).log())}
               for x in xis]
    se3_compose = []
    for i in range(30):
        a, b = xis[rng.integers(len(xis))], xis[rng.integers(len(xis))]
        ab = sp.SE3.exp(a) * sp.SE3.exp(b)
        se3_compose.append({"ma": list(sp.SE3.exp(a).matrix().ravel()),
                            "mb": list(sp.SE3.exp(b).matrix().ravel()),
                            "matrix": list(ab.matrix().ravel()),
                            "log": list(ab.log())})

    out = {"generator": "sophuspy " + importlib.metadata.version("sophuspy"),
           "so3_exp": so3_exp, "so3_log": so3_log, "so3_compose": so3_compose,
           "se3_exp": se3_exp, "se3_log": se3_log, "se3_compose": se3_compose}
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "..", "..", "assets", "reference", "liegroup", "sophus.json")
    with open(path + ".tmp", "w") as fh:
        json.dump(out, fh, indent=0)
    os.replace(path + ".tmp", path)
    print("wrote", path)


if __name__ == "__main__":
    main()
