#!/usr/bin/env python3
"""Muscle lengths, moment arms and lengthening speeds at random poses, from OpenSim 4.6.

Writes, for every model in musculoskeletal_common.MODELS,
assets/reference/musculoskeletal/<model>_poses.json, and for gait2392, arm26 and
rajagopal2016 also <model>_velocity.json. Schemas: assets/reference/musculoskeletal/README.md.

Poses. Pose 0 is the model's default pose; poses 1..N draw every unlocked, non-dependent
coordinate uniformly in its [range_min, range_max] (numpy default_rng(SEED) created afresh per
model, one draw per such coordinate in the model's coordinate order, pose by pose). Locked
coordinates stay at their default values. Each CoordinateCouplerConstraint's dependent
coordinate is then set to scale_factor * f(independent values), evaluated with the
constraint's own function, and the pose is realized to Position; the position-constraint
error of every pose is recorded (it is 0 to round-off). `q` lists ALL coordinates actually in
the state (model coordinate order; rad or m), so the Rust side reproduces the pose exactly by
setting them.

Quantities (OpenSim API):
* lengths: Muscle.getLength(state) (= GeometryPath length, m);
* moment arms: Muscle.computeMomentArm(state, coordinate) (m or dimensionless for
  translational coordinates), for the (muscle, coordinate) pairs in `spanned`. A coordinate
  is spanned when its joint lies in the minimal subtree joining the bodies of the muscle's
  path points and wrap objects, or a MovingPathPoint / ConditionalPathPoint of the muscle
  depends on it; couplers are closed over (if any coordinate of a coupler is spanned, all of
  the coupler's coordinates are). The filter is checked: at pose 1 all NON-spanned pairs are
  evaluated too and their largest |moment arm| is recorded (`unspanned_max_abs_moment_arm`).
  OpenSim's moment arm is the coupled one: MomentArmSolver sets the coordinate's speed to 1,
  projects u onto the constraint manifold, and returns -dL/dt, so for an independent
  coordinate of a coupler it is -(dL/dq_i + dL/dq_dep * scale * df/dq_i), and for the
  dependent coordinate it returns the same value as for its (single) independent coordinate.
  Locked coordinates are NOT frozen by computeMomentArm: it returns the plain -dL/dq_i.
* lengthening speeds: Muscle.getLengtheningSpeed(state) at random speeds (rotational
  uniform in [-3, 3] rad/s, translational in [-1, 1] m/s, locked 0, coupler-dependent by the
  chain rule), checked against -sum_i ma_i * u_i over the independent spanned coordinates.

The 520-muscle fullbody model stores lengths at every pose but moment arms only at poses 0-4
(keeps the file under 3 MB).

Usage (from the repository root):
    /work/venvs/osimfix/bin/python scripts/reference/musculoskeletal_poses.py [model ...]
"""

import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import musculoskeletal_common as mc  # noqa: E402
import opensim as osim  # noqa: E402

SEED = 20261213
N_RANDOM = 20
MOMENT_ARM_POSES = {"fullbody": 5}  # others: all poses
VELOCITY_MODELS = ["gait2392", "arm26", "rajagopal2016"]
N_VELOCITY = 5
VELOCITY_SEED = 20261214
FD_STEP = 1e-4  # rad or m; Richardson extrapolation of h and h/2 central differences
FD_RELIABLE = 1e-6  # |D(h) - D(h/2)| above this flags a discontinuity within +-h
WRAP_CLASS = {"WrapCylinder": "sphere_cylinder", "WrapSphere": "sphere_cylinder",
              "WrapEllipsoid": "ellipsoid_torus", "WrapTorus": "ellipsoid_torus"}


def base_body(frame):
    return frame.findBaseFrame().getName()


def joint_chains(model):
    """body name -> list of joint names from that body up to ground."""
    parent_joint = {}
    for j in mc.items(model.getJointSet()):
        parent_joint[base_body(j.getChildFrame())] = j
    chains = {}
    for b in ["ground"] + [b.getName() for b in mc.items(model.getBodySet())]:
        chain, cur = [], b
        while cur in parent_joint:
            j = parent_joint[cur]
            chain.append(j.getName())
            cur = base_body(j.getParentFrame())
        chains[b] = chain
    return chains


def muscle_path_info(model):
    """Per muscle: spanned coordinate names (model order), wraps, conditional points."""
    chains = joint_chains(model)
    joint_coords = {j.getName(): [j.get_coordinates(k).getName() for k in range(j.numCoordinates())]
                    for j in mc.items(model.getJointSet())}
    coord_order = [c.getName() for c in mc.items(model.getCoordinateSet())]
    coupler_groups = [set(indep) | {dep} for _, indep, dep in mc.couplers(model)]
    info = {}
    for mu in mc.items(model.getMuscles()):
        gp = mu.getGeometryPath()
        bodies, extra = set(), set()
        conditional = []
        for pp in mc.items(gp.getPathPointSet()):
            bodies.add(base_body(pp.getParentFrame()))
            mpp = osim.MovingPathPoint.safeDownCast(pp)
            if mpp is not None:
                for has, get in [(mpp.hasXCoordinate, mpp.getXCoordinate), (mpp.hasYCoordinate, mpp.getYCoordinate),
                                 (mpp.hasZCoordinate, mpp.getZCoordinate)]:
                    if has():
                        extra.add(get().getName())
            cpp = osim.ConditionalPathPoint.safeDownCast(pp)
            if cpp is not None:
                extra.add(cpp.getCoordinate().getName())
                conditional.append(pp.getName())
        wraps = []
        for pw in mc.items(gp.getWrapSet()):
            wo = pw.getWrapObject()
            bodies.add(base_body(wo.getFrame()))
            wraps.append({"path_wrap": pw.getName(), "wrap_object": wo.getName(), "type": wo.getConcreteClassName(),
                          "body": base_body(wo.getFrame()), "quadrant": wo.get_quadrant(),
                          "range": [pw.get_range(0), pw.get_range(1)], "method": pw.getMethodName()})
        sets = [set(chains[b]) for b in bodies]
        joints = set.union(*sets) - set.intersection(*sets)
        spanned = {c for j in joints for c in joint_coords[j]} | extra
        for g in coupler_groups:
            if spanned & g:
                spanned |= g
        classes = {WRAP_CLASS.get(w["type"], "other") for w in wraps}
        wrap_class = ("ellipsoid_torus" if "ellipsoid_torus" in classes or "other" in classes
                      else "sphere_cylinder" if classes else "none")
        info[mu.getName()] = {"spanned": [c for c in coord_order if c in spanned], "wraps": wraps,
                              "wrap_class": wrap_class, "conditional_points": conditional}
    return info


def random_pose(model, rng, free_coords):
    q = {}
    for c in free_coords:
        q[c.getName()] = float(rng.uniform(c.getRangeMin(), c.getRangeMax()))
    return q


def free_coordinates(model):
    dep = mc.dependent_names(model)
    return [c for c in mc.items(model.getCoordinateSet()) if not c.getDefaultLocked() and c.getName() not in dep]


def engaged(model, state, mu, info):
    """(names of wraps whose points are in the current path, active conditional points)."""
    cp = mu.getGeometryPath().getCurrentPath(state)
    names = [cp.get(k).getAbsolutePathString().split("/") for k in range(cp.getSize())]
    wrap_names = {w["path_wrap"] for w in info["wraps"]}
    wraps = sorted({p[-2] for p in names if len(p) >= 2 and p[-2] in wrap_names})
    point_names = {p[-1] for p in names}
    cond = [int(n in point_names) for n in info["conditional_points"]]
    return wraps, cond


def fd_moment_arms(model, pose_state, q_all, info, muscles):
    """Richardson-extrapolated central differences of OpenSim's own lengths:
    ma_fd = -dL/dq (coupled: perturbing an independent coordinate moves its coupler-dependent
    one), for every muscle and spanned coordinate. Locks are released in the working state so
    locked coordinates can be perturbed. Returns ({muscle: [ma_fd]}, {muscle: [err_est]}),
    aligned with info[muscle]["spanned"]; dependent coordinates copy their (single)
    independent's value, as OpenSim's computeMomentArm does."""
    cset = model.getCoordinateSet()
    coords = mc.items(cset)
    dep_of = {dep: indep for _, indep, dep in mc.couplers(model)}
    base = {c.getName(): v for c, v in zip(coords, q_all) if c.getName() not in dep_of}
    # a copy: Model.initializeState() hands out the model's one working state, so calling it
    # here would overwrite the caller's pose
    state = osim.State(pose_state)
    for c in coords:
        if c.getDefaultLocked():
            c.setLocked(state, False)
    by_coord = {}
    for mu in muscles:
        for c in info[mu.getName()]["spanned"]:
            by_coord.setdefault(c, []).append(mu)
    h = FD_STEP
    deriv, err = {}, {}
    for c, mus in by_coord.items():
        if c in dep_of:
            continue
        ls = []
        for d in (h, -h, h / 2, -h / 2):
            q = dict(base)
            q[c] += d
            mc.set_pose(model, state, q)
            ls.append([mu.getLength(state) for mu in mus])
        for k, mu in enumerate(mus):
            d1 = (ls[0][k] - ls[1][k]) / (2 * h)
            d2 = (ls[2][k] - ls[3][k]) / h
            deriv[(mu.getName(), c)] = -(4 * d2 - d1) / 3
            err[(mu.getName(), c)] = abs(d2 - d1)
    for dep, indep in dep_of.items():
        if len(indep) == 1:
            for mu in by_coord.get(dep, []):
                deriv[(mu.getName(), dep)] = deriv[(mu.getName(), indep[0])]
                err[(mu.getName(), dep)] = err[(mu.getName(), indep[0])]
    out_d, out_e = {}, {}
    for mu in muscles:
        n = mu.getName()
        out_d[n] = [deriv.get((n, c)) for c in info[n]["spanned"]]
        out_e[n] = [float(f"{err[(n, c)]:.2g}") if (n, c) in err else None for c in info[n]["spanned"]]
    return out_d, out_e


def poses_fixture(stem):
    model, state = mc.load(stem)
    muscles = mc.items(model.getMuscles())
    cset = model.getCoordinateSet()
    coords = mc.items(cset)
    info = muscle_path_info(model)
    rng = np.random.default_rng(SEED)
    free = free_coordinates(model)
    n_ma = MOMENT_ARM_POSES.get(stem, N_RANDOM + 1)
    poses = []
    unspanned_max = None
    t_len = t_ma = 0.0
    n_ma_calls = 0
    api_vs_fd = {}
    for p in range(N_RANDOM + 1):
        state = model.initializeState()
        q = {} if p == 0 else random_pose(model, rng, free)
        qerr = mc.set_pose(model, state, q)
        t0 = time.perf_counter()
        lengths = [mu.getLength(state) for mu in muscles]
        t_len += time.perf_counter() - t0
        entry = {"q": mc.coordinate_values(model, state), "max_position_constraint_error": qerr, "lengths": lengths}
        if p < n_ma:
            t0 = time.perf_counter()
            entry["moment_arms"] = {mu.getName(): [mu.computeMomentArm(state, cset.get(c)) for c in info[mu.getName()]["spanned"]]
                                    for mu in muscles}
            t_ma += time.perf_counter() - t0
            n_ma_calls += sum(len(i["spanned"]) for i in info.values())
            fd, fd_err = fd_moment_arms(model, state, entry["q"], info, muscles)
            entry["moment_arms_fd"] = {n: v for n, v in fd.items() if info[n]["wrap_class"] != "none"}
            entry["moment_arms_fd_error_estimate"] = {n: v for n, v in fd_err.items() if info[n]["wrap_class"] != "none"}
            for n, vals in entry["moment_arms"].items():
                wc = info[n]["wrap_class"]
                for c, a, b, e in zip(info[n]["spanned"], vals, fd[n], fd_err[n]):
                    if b is None:
                        continue
                    cur = api_vs_fd.setdefault(wc, {"max_abs_diff": 0.0, "pairs": 0, "fd_unreliable_pairs": 0})
                    cur["pairs"] += 1
                    if e > FD_RELIABLE:
                        # a path discontinuity (ConditionalPathPoint switch, wrap on/off) within +-h
                        cur["fd_unreliable_pairs"] += 1
                        continue
                    if abs(a - b) > cur["max_abs_diff"]:
                        cur.update({"max_abs_diff": abs(a - b), "muscle": n, "coordinate": c, "pose": p,
                                    "computeMomentArm": a, "fd": b, "fd_error_estimate": e})
        wraps_on, cond_on = {}, {}
        for mu in muscles:
            i = info[mu.getName()]
            if i["wraps"] or i["conditional_points"]:
                w, c = engaged(model, state, mu, i)
                if i["wraps"]:
                    wraps_on[mu.getName()] = w
                if i["conditional_points"]:
                    cond_on[mu.getName()] = c
        if wraps_on:
            entry["wraps_engaged"] = wraps_on
        if cond_on:
            entry["conditional_active"] = cond_on
        if p == 1:
            unspanned_max = {"value": 0.0, "muscle": None, "coordinate": None}
            for mu in muscles:
                sp = set(info[mu.getName()]["spanned"])
                for c in coords:
                    if c.getName() not in sp:
                        v = abs(mu.computeMomentArm(state, c))
                        if v > unspanned_max["value"]:
                            unspanned_max = {"value": v, "muscle": mu.getName(), "coordinate": c.getName()}
        poses.append(entry)
    print(f"  {stem}: lengths {1e6 * t_len / (len(poses) * len(muscles)):.1f} us/muscle, "
          f"moment arms {1e6 * t_ma / max(n_ma_calls, 1):.1f} us/call, unspanned max {unspanned_max}")
    for wc, v in api_vs_fd.items():
        print(f"    computeMomentArm vs -dL/dq (fd), {wc}: {v}")
    out = {
        "model": stem,
        "file": mc.MODELS[stem],
        "generator": "scripts/reference/musculoskeletal_poses.py",
        **mc.GENERATOR_INFO,
        "seed": SEED,
        "units": {"q": "rad (rotational) or m (translational)", "lengths": "m",
                  "moment_arms": "m (rotational coordinate) or dimensionless (translational)"},
        "coordinate_names": [c.getName() for c in coords],
        "coordinate_motion_types": [mc.motion_type(c) for c in coords],
        "locked": [c.getName() for c in coords if c.getDefaultLocked()],
        "couplers": [{"independent": indep, "dependent": dep, "function": cc.getFunction().getConcreteClassName()}
                     for cc, indep, dep in mc.couplers(model)],
        "sampled": [c.getName() for c in free],
        "muscle_names": [mu.getName() for mu in muscles],
        "muscle_classes": [mu.getConcreteClassName() for mu in muscles],
        "wrap_class": [info[mu.getName()]["wrap_class"] for mu in muscles],
        "wraps": {m: i["wraps"] for m, i in info.items() if i["wraps"]},
        "conditional_points": {m: i["conditional_points"] for m, i in info.items() if i["conditional_points"]},
        "spanned": {m: i["spanned"] for m, i in info.items()},
        "moment_arm_poses": n_ma,
        "unspanned_max_abs_moment_arm": unspanned_max,
        "fd_step": FD_STEP,
        "computeMomentArm_vs_fd_by_wrap_class": api_vs_fd,
        "poses": poses,
    }
    mc.write_json(f"{stem}_poses.json", out)
    return model, info


def velocity_fixture(stem):
    model, state = mc.load(stem)
    muscles = mc.items(model.getMuscles())
    cset = model.getCoordinateSet()
    info = muscle_path_info(model)
    dep = mc.dependent_names(model)
    rng = np.random.default_rng(VELOCITY_SEED)
    free = free_coordinates(model)
    samples = []
    worst = 0.0
    for _ in range(N_VELOCITY):
        state = model.initializeState()
        q = random_pose(model, rng, free)
        qerr = mc.set_pose(model, state, q)
        u = {}
        for c in free:
            lim = 3.0 if mc.motion_type(c) == "rotational" else 1.0
            u[c.getName()] = float(rng.uniform(-lim, lim))
        uerr = mc.set_speeds(model, state, u)
        speeds = [mu.getLengtheningSpeed(state) for mu in muscles]
        # independent check: dL/dt = -sum_i ma_i u_i over independent spanned coordinates
        for mu, v in zip(muscles, speeds):
            chk = -sum(mu.computeMomentArm(state, cset.get(c)) * cset.get(c).getSpeedValue(state)
                       for c in info[mu.getName()]["spanned"] if c not in dep)
            worst = max(worst, abs(chk - v))
        samples.append({"q": mc.coordinate_values(model, state), "u": mc.coordinate_speeds(model, state),
                        "max_position_constraint_error": qerr, "max_velocity_constraint_error": uerr,
                        "lengthening_speeds": speeds})
    print(f"  {stem} velocity: max |getLengtheningSpeed + sum ma*u| = {worst:.3e} m/s")
    out = {
        "model": stem,
        "file": mc.MODELS[stem],
        "generator": "scripts/reference/musculoskeletal_poses.py",
        **mc.GENERATOR_INFO,
        "seed": VELOCITY_SEED,
        "units": {"q": "rad or m", "u": "rad/s or m/s", "lengthening_speeds": "m/s"},
        "coordinate_names": [c.getName() for c in mc.items(cset)],
        "muscle_names": [mu.getName() for mu in muscles],
        "check_max_abs_speed_minus_moment_arm_sum": worst,
        "samples": samples,
    }
    mc.write_json(f"{stem}_velocity.json", out)


def main():
    mc.check_cwd()
    stems = sys.argv[1:] or list(mc.MODELS)
    for stem in stems:
        poses_fixture(stem)
        if stem in VELOCITY_MODELS:
            velocity_fixture(stem)


if __name__ == "__main__":
    main()
