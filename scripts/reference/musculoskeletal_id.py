#!/usr/bin/env python3
"""Inverse dynamics references from OpenSim 4.6.

1. OpenSim's InverseDynamicsTool, run in a temporary copy of the inputs (nothing is written
   next to assets/), on
   * gait2392: assets/opensim/gait2392/subject01_Setup_InverseDynamics.xml as is (0.4-1.6 s,
     external loads subject01_walk1_grf.xml, 6 Hz low-pass on the coordinates, muscles
     excluded) -> gait2392_id_opensim46.sto;
   * arm26: arm26.osim with reference/arm26_InverseKinematics.mot, no external loads, muscles
     excluded, 0-1 s, both unfiltered and 6 Hz -> arm26_id_opensim46{,_6hz}.sto;
   * walk3d: subject_walk_scaled.osim with coordinates.sto (its /jointset/.../value column
     labels renamed to plain coordinate names in the temporary copy: OpenSim 4.6's ID tool
     silently reads path labels as missing coordinates) and grf_walk.xml (grf_walk.mot),
     0.45-1.8 s, muscles excluded, unfiltered -> walk3d_id_opensim46.sto and 6 Hz ->
     walk3d_id_opensim46_6hz.sto (the shipped id_walk.sto matches the 6 Hz run in the
     lumbar and arm columns exactly).
   Each output is compared column by column with the shipped reference
   (assets/opensim/*/reference/...; the reference is linearly interpolated onto our times where
   they differ) and the RMS / max |difference| per column go to id_comparison.json.
2. gait2392_id_gravity.json (and arm26_id_gravity.json): InverseDynamicsSolver.solve at 10
   random (q, qdot, qddot) with every muscle disabled, so only gravity and inertia act (no
   external loads, no filtering): generalized forces in the model's coordinate order.
   Seed 20261215; q uniform in each coordinate's range, qdot in [-3, 3] rad/s or [-1, 1] m/s,
   qddot in [-20, 20] rad/s^2 or [-5, 5] m/s^2. Sample 0 is the default pose at rest, whose
   pelvis_ty force must equal total mass * |g| (checked here and recorded).

Usage (from the repository root):
    /work/venvs/osimfix/bin/python scripts/reference/musculoskeletal_id.py
"""

import json
import math
import os
import shutil
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import musculoskeletal_common as mc  # noqa: E402
import opensim as osim  # noqa: E402

GRAVITY_SEED = 20261215
N_GRAVITY = 10


def read_sto(path):
    with open(path) as f:
        lines = f.read().splitlines()
    i = next(k for k, line in enumerate(lines) if line.strip() == "endheader")
    cols = lines[i + 1].split("\t") if "\t" in lines[i + 1] else lines[i + 1].split()
    cols = [c.strip() for c in cols]
    rows = np.array([[float(v) for v in line.split()] for line in lines[i + 2:] if line.strip()])
    return cols, rows


def compare(ours_path, ref_path):
    """RMS and max |diff| per column of ours vs the reference (interpolated onto our times)."""
    oc, orows = read_sto(ours_path)
    rc, rrows = read_sto(ref_path)
    t = orows[:, 0]
    rt = rrows[:, 0]
    keep = (t >= rt[0] - 1e-9) & (t <= rt[-1] + 1e-9)
    t = t[keep]
    out = {"rows_compared": int(keep.sum()), "time_range": [float(t[0]), float(t[-1])],
           "reference_rows": len(rt), "our_rows": len(orows), "columns": {}}
    exact_times = len(rt) == len(t) and np.allclose(rt, t, atol=1e-6)
    out["times_match_reference"] = bool(exact_times)
    for k, name in enumerate(oc[1:], start=1):
        if name not in rc:
            out["columns"][name] = None
            continue
        ref = rrows[:, rc.index(name)]
        r = ref if exact_times else np.interp(t, rt, ref)
        d = orows[keep, k] - r
        out["columns"][name] = {"rms": float(np.sqrt(np.mean(d * d))), "max_abs": float(np.max(np.abs(d)))}
    out["missing_in_ours"] = [c for c in rc[1:] if c not in oc]
    vals = [v["rms"] for v in out["columns"].values() if v]
    out["max_rms"] = max(vals)
    out["median_rms"] = float(np.median(vals))
    return out


def run_tool(tool, work, out_name):
    tool.setResultsDir(work)
    tool.setOutputGenForceFileName(out_name)
    if not tool.run():
        raise RuntimeError(f"InverseDynamicsTool failed for {out_name}")
    return os.path.join(work, out_name)


def excluded(names):
    a = osim.ArrayStr()
    for n in names:
        a.append(n)
    return a


def id_gait2392(work):
    src = "assets/opensim/gait2392"
    for f in ["subject01_Setup_InverseDynamics.xml", "subject01_simbody.osim", "subject01_walk1_grf.xml",
              "subject01_walk1_grf.mot", "subject01_walk1_ik.mot"]:
        shutil.copy(os.path.join(src, f), work)
    cwd = os.getcwd()
    os.chdir(work)
    try:
        tool = osim.InverseDynamicsTool("subject01_Setup_InverseDynamics.xml")
        path = run_tool(tool, work, "gait2392_id_opensim46.sto")
    finally:
        os.chdir(cwd)
    return path, os.path.join(src, "reference", "InverseDynamicsOutput.sto"), {
        "setup": "assets/opensim/gait2392/subject01_Setup_InverseDynamics.xml (as is)",
        "time_range": [0.4, 1.6], "lowpass_hz": 6.0, "external_loads": "subject01_walk1_grf.xml",
        "forces_to_exclude": ["muscles"]}


def id_generic(work, model_file, coords_file, loads_file, t0, t1, lowpass, out_name, exclude):
    tool = osim.InverseDynamicsTool()
    tool.setName(out_name)
    tool.setModelFileName(model_file)
    tool.setCoordinatesFileName(coords_file)
    if loads_file:
        tool.setExternalLoadsFileName(loads_file)
    tool.setStartTime(t0)
    tool.setEndTime(t1)
    tool.setLowpassCutoffFrequency(lowpass)
    tool.setExcludedForces(excluded(exclude))
    return run_tool(tool, work, out_name)


def id_arm26(work, lowpass, out_name):
    src = "assets/opensim/arm26"
    shutil.copy(os.path.join(src, "arm26.osim"), work)
    shutil.copy(os.path.join(src, "reference", "arm26_InverseKinematics.mot"), work)
    cwd = os.getcwd()
    os.chdir(work)
    try:
        path = id_generic(work, "arm26.osim", "arm26_InverseKinematics.mot", None, 0.0, 1.0, lowpass, out_name,
                          ["Muscles"])
    finally:
        os.chdir(cwd)
    return path, os.path.join(src, "reference", "arm26_InverseDynamics.sto"), {
        "model": "arm26.osim", "coordinates": "reference/arm26_InverseKinematics.mot", "time_range": [0.0, 1.0],
        "lowpass_hz": lowpass, "external_loads": None, "forces_to_exclude": ["Muscles"]}


def plain_coordinate_labels(src, dest):
    """Copy a states-style .sto whose columns are /jointset/<joint>/<coordinate>/value paths,
    renaming them to plain coordinate names. OpenSim 4.6's InverseDynamicsTool does not map
    such path labels: it silently treats every coordinate as missing (all zero)."""
    with open(src) as f:
        lines = f.read().splitlines()
    i = lines.index("endheader")
    cols = [c.split("/")[-2] if c.startswith("/") and c.endswith("/value") else c for c in lines[i + 1].split("\t")]
    with open(dest, "w") as f:
        f.write("\n".join(lines[: i + 1] + ["\t".join(cols)] + lines[i + 2:]) + "\n")


def id_walk3d(work, lowpass, out_name):
    src = "assets/opensim/walk3d"
    for f in ["subject_walk_scaled.osim", "grf_walk.xml", "grf_walk.mot"]:
        shutil.copy(os.path.join(src, f), work)
    plain_coordinate_labels(os.path.join(src, "coordinates.sto"), os.path.join(work, "coordinates_plain.sto"))
    cwd = os.getcwd()
    os.chdir(work)
    try:
        path = id_generic(work, "subject_walk_scaled.osim", "coordinates_plain.sto", "grf_walk.xml", 0.45, 1.8,
                          lowpass, out_name, ["Muscles"])
    finally:
        os.chdir(cwd)
    return path, os.path.join(src, "reference", "id_walk.sto"), {
        "model": "subject_walk_scaled.osim",
        "coordinates": "coordinates.sto with /jointset/<joint>/<coord>/value labels renamed to <coord>",
        "time_range": [0.45, 1.8], "lowpass_hz": None if lowpass < 0 else lowpass,
        "external_loads": "grf_walk.xml (datafile grf_walk.mot)", "forces_to_exclude": ["Muscles"]}


def gravity_fixture(stem):
    model = osim.Model(mc.MODELS[stem])
    for mu in mc.items(model.getMuscles()):
        mu.set_appliesForce(False)
    state = model.initSystem()
    coords = mc.items(model.getCoordinateSet())
    uidx = mc.u_index_map(model, state)
    solver = osim.InverseDynamicsSolver(model)
    rng = np.random.default_rng(GRAVITY_SEED)
    samples = []
    for k in range(N_GRAVITY + 1):
        state = model.initializeState()
        if k == 0:
            q = {}
            u = {c.getName(): 0.0 for c in coords}
            a = {c.getName(): 0.0 for c in coords}
        else:
            q = {c.getName(): float(rng.uniform(c.getRangeMin(), c.getRangeMax())) for c in coords}
            u, a = {}, {}
            for c in coords:
                rot = mc.motion_type(c) == "rotational"
                u[c.getName()] = float(rng.uniform(-3, 3) if rot else rng.uniform(-1, 1))
                a[c.getName()] = float(rng.uniform(-20, 20) if rot else rng.uniform(-5, 5))
        mc.set_pose(model, state, q)
        mc.set_speeds(model, state, u)
        udot = osim.Vector(state.getNU(), 0.0)
        for c, i in zip(coords, uidx):
            udot.set(i, a[c.getName()])
        tau = solver.solve(state, udot)
        samples.append({"q": mc.coordinate_values(model, state), "qdot": mc.coordinate_speeds(model, state),
                        "qddot": [a[c.getName()] for c in coords],
                        "generalized_forces": [tau.get(i) for i in uidx]})
    names = [c.getName() for c in coords]
    g = model.getGravity()
    gnorm = math.sqrt(sum(g.get(i) ** 2 for i in range(3)))
    mass = model.getTotalMass(state)
    static = None
    if "pelvis_ty" in names:
        f = samples[0]["generalized_forces"][names.index("pelvis_ty")]
        static = {"pelvis_ty_force": f, "total_mass_times_g": mass * gnorm, "difference": f - mass * gnorm}
        print(f"  {stem} gravity static check: pelvis_ty {f!r} vs m*g {mass * gnorm!r}")
    out = {
        "model": stem, "file": mc.MODELS[stem], "generator": "scripts/reference/musculoskeletal_id.py",
        **mc.GENERATOR_INFO, "seed": GRAVITY_SEED,
        "method": "InverseDynamicsSolver.solve(state, udot), all muscles appliesForce=false, no external loads",
        "units": {"q": "rad or m", "qdot": "rad/s or m/s", "qddot": "rad/s^2 or m/s^2",
                  "generalized_forces": "N m (rotational) or N (translational)"},
        "gravity": [g.get(i) for i in range(3)], "total_mass_kg": mass,
        "coordinate_names": names, "sample0_static_check": static, "samples": samples,
    }
    mc.write_json(f"{stem}_id_gravity.json", out)


def main():
    mc.check_cwd()
    results = {"generator": "scripts/reference/musculoskeletal_id.py", **mc.GENERATOR_INFO, "cases": {}}
    jobs = [
        ("gait2392", lambda w: id_gait2392(w)),
        ("arm26", lambda w: id_arm26(w, -1.0, "arm26_id_opensim46.sto")),
        ("arm26_6hz", lambda w: id_arm26(w, 6.0, "arm26_id_opensim46_6hz.sto")),
        ("walk3d_6hz", lambda w: id_walk3d(w, 6.0, "walk3d_id_opensim46_6hz.sto")),
        ("walk3d", lambda w: id_walk3d(w, -1.0, "walk3d_id_opensim46.sto")),
    ]
    for name, job in jobs:
        work = tempfile.mkdtemp(prefix=f"osimfix_id_{name}_")
        try:
            path, ref, setup = job(work)
            dest = os.path.join(mc.OUT_DIR, os.path.basename(path))
            shutil.copy(path, dest)
            cmp = compare(dest, ref)
            cmp["reference"] = ref
            cmp["output"] = dest
            cmp["setup"] = setup
            results["cases"][name] = cmp
            worst = max((v["rms"], k) for k, v in cmp["columns"].items() if v)
            print(f"  {name}: wrote {dest}; rows {cmp['rows_compared']}, max RMS {worst[1]} {worst[0]:.4g}, "
                  f"median RMS {cmp['median_rms']:.3g}, times match: {cmp['times_match_reference']}")
        finally:
            shutil.rmtree(work, ignore_errors=True)
    mc.write_json("id_comparison.json", results)
    for stem in ["gait2392", "arm26"]:
        gravity_fixture(stem)


if __name__ == "__main__":
    main()
