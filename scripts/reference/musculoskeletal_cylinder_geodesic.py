#!/usr/bin/env python3
"""OpenSim's WrapCylinder path length vs the exact shortest (geodesic) path, closed form.

Reads <model>_poses.json (run musculoskeletal_poses.py first) for arm26, rajagopal2016, walk3d
and fullbody, and for every pose and muscle whose current OpenSim path has exactly one wrap
engaged and that wrap is a WrapCylinder, computes the exact shortest path around the
(infinite) cylinder between the path points just before and after the wrap:
unrolling the cylinder and its two tangent planes, L_wrap = sqrt(S^2 + dz^2), with
S = sqrt(|p|^2 - r^2) + r*dphi + sqrt(|q|^2 - r^2) in the cross-section and dz the axial offset
of the two points (cylinder frame: translation + body-fixed XYZ rotation of the WrapCylinder).
Of the two wrap directions the one closest to OpenSim's length is taken (same side as OpenSim).
The rest of the path (straight segments between OpenSim's path points) is added unchanged.

Writes assets/reference/musculoskeletal/cylinder_geodesic_check.json:
  {"cases": [{"model", "pose", "muscle", "path_wrap", "opensim_length", "geodesic_length",
  "dphi", "regular"}...], "summary": {model: {n, n_regular, max_excess, min_excess,
  median_excess, n_excess_gt_1e-6, n_excess_gt_1e-3}}}
(m, rad). "regular" = the wrap arc dphi <= pi; the others (fullbody only: abdominal TR*/SUP
muscles on quadrant-restricted cylinders at extreme random lumbar poses) wrap the long way
round, where OpenSim's path is not a shortest path at all; the summary covers regular cases.
In the regular cases OpenSim's length is never below the geodesic and exceeds it by up to
~0.4 mm, so an exact geodesic implementation cannot meet 1e-6 m against OpenSim there; it
should reproduce geodesic_length to round-off instead.

Usage (from the repository root):
    /work/venvs/osimfix/bin/python scripts/reference/musculoskeletal_cylinder_geodesic.py
"""

import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import musculoskeletal_common as mc  # noqa: E402
import opensim as osim  # noqa: E402

STEMS = ["arm26", "rajagopal2016", "walk3d", "fullbody"]


def v3(v):
    return np.array([v.get(0), v.get(1), v.get(2)])


def rot_xyz(a, b, c):
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rx @ ry @ rz


def in_cylinder_frame(model, state, wrap, point_ground):
    pb = v3(model.getGround().findStationLocationInAnotherFrame(state, osim.Vec3(*point_ground), wrap.getFrame()))
    t = v3(wrap.get_translation())
    return rot_xyz(*v3(wrap.get_xyz_body_rotation())).T @ (pb - t)


def geodesics(p, q, r):
    """Shortest-path lengths around an infinite cylinder (axis z, radius r) for both wrap
    directions: [(length, dphi)]."""
    dp, dq = math.hypot(p[0], p[1]), math.hypot(q[0], q[1])
    if dp <= r or dq <= r:
        return []
    ap, aq = math.atan2(p[1], p[0]), math.atan2(q[1], q[0])
    bp, bq = math.acos(r / dp), math.acos(r / dq)
    out = []
    for sgn in (1.0, -1.0):
        dphi = ((aq - sgn * bq) - (ap + sgn * bp)) * sgn % (2 * math.pi)
        s = math.sqrt(dp * dp - r * r) + r * dphi + math.sqrt(dq * dq - r * r)
        out.append((math.hypot(s, q[2] - p[2]), dphi))
    return out


def check(stem):
    model, _ = mc.load(stem)
    cset = model.getCoordinateSet()
    with open(os.path.join(mc.OUT_DIR, f"{stem}_poses.json")) as f:
        fixture = json.load(f)
    names = fixture["coordinate_names"]
    cases = []
    for pi, pose in enumerate(fixture["poses"]):
        state = model.initializeState()
        for c in mc.items(cset):
            if c.getDefaultLocked():
                c.setLocked(state, False)
        for n, v in zip(names, pose["q"]):
            cset.get(n).setValue(state, v, False)
        model.realizePosition(state)
        for mu in mc.items(model.getMuscles()):
            gp = mu.getGeometryPath()
            if gp.getWrapSet().getSize() == 0:
                continue
            length = mu.getLength(state)
            cp = gp.getCurrentPath(state)
            pts = [cp.get(k) for k in range(cp.getSize())]
            paths = [p.getAbsolutePathString().split("/") for p in pts]
            wrap_idx = [k for k, p in enumerate(paths) if p[-1].startswith("pwpt")]
            if len(wrap_idx) != 2:
                continue
            pw = [x for x in mc.items(gp.getWrapSet()) if x.getName() == paths[wrap_idx[0]][-2]][0]
            wo = pw.getWrapObject()
            if wo.getConcreteClassName() != "WrapCylinder":
                continue
            r = osim.WrapCylinder.safeDownCast(wo).get_radius()
            loc = [v3(p.getLocationInGround(state)) for p in pts]
            i0, i1 = wrap_idx[0] - 1, wrap_idx[1] + 1
            straight = sum(np.linalg.norm(loc[k + 1] - loc[k]) for k in range(len(pts) - 1) if k + 1 <= i0 or k >= i1)
            g = geodesics(in_cylinder_frame(model, state, wo, loc[i0]), in_cylinder_frame(model, state, wo, loc[i1]), r)
            if not g:
                continue
            best = min(g, key=lambda x: abs(x[0] - (length - straight)))
            cases.append({"model": stem, "pose": pi, "muscle": mu.getName(), "path_wrap": pw.getName(),
                          "opensim_length": length, "geodesic_length": float(straight + best[0]), "dphi": best[1]})
    for c in cases:
        c["regular"] = c["dphi"] <= math.pi
    ex = [c["opensim_length"] - c["geodesic_length"] for c in cases if c["regular"]]
    summary = {"n": len(cases), "n_regular": len(ex), "max_excess": max(ex), "min_excess": min(ex),
               "median_excess": float(np.median(ex)), "n_excess_gt_1e-6": sum(e > 1e-6 for e in ex),
               "n_excess_gt_1e-3": sum(e > 1e-3 for e in ex)} if ex else {"n": len(cases), "n_regular": 0}
    print(f"  {stem}: {summary}")
    return cases, summary


def main():
    mc.check_cwd()
    out = {"generator": "scripts/reference/musculoskeletal_cylinder_geodesic.py", **mc.GENERATOR_INFO,
           "units": {"lengths": "m", "dphi": "rad"}, "cases": [], "summary": {}}
    for stem in STEMS:
        cases, summary = check(stem)
        out["cases"] += cases
        out["summary"][stem] = summary
    mc.write_json("cylinder_geodesic_check.json", out)


if __name__ == "__main__":
    main()
