"""Reference lengths, tangent points and moment arms from OpenSim's classic wrap objects.

Regenerates assets/reference/wrapping/classic_*.json for crates/wrapping/tests/classic.rs
(`wrapping::classic`, OpenSim's `GeometryPath::applyWrapObjects` with WrapSphere, WrapCylinder,
WrapEllipsoid and WrapTorus).

Every case is a small model: ground, a body `b` on a PinJoint about the ground z axis through
the origin (coordinate `q`), one PathSpring whose path points sit on ground or on `b`, and one
or two wrap objects (on ground or on `b`) in its PathWrapSet, with a quadrant, an ellipsoid
method and optionally a range. Each case is evaluated at several values of q in the order
listed; per pose the fixture holds the path length, the moment arm about q
(`GeometryPath::computeMomentArm`) and, per PathWrap, whether it wrapped and its two tangent
points in ground. The Rust test rebuilds the world geometry from the local data and q
(rotation about z by q for everything on `b`).

Files:
  classic_sphere.json, classic_cylinder.json, classic_ellipsoid.json, classic_torus.json
      one wrap object per path, random geometry, all quadrants (and methods)
  classic_multi.json   two wrap objects on one path (the up-to-8-iteration loop), ranges,
                       points inside objects
  classic_testwrapcylinder.json   OpenSim testWrapCylinder's geometry (r = 1, length 10)

  classic_models.json   every muscle with a PathWrapSet in arm26 and Rajagopal2016 at the
                        21 poses of assets/reference/musculoskeletal/*_poses.json: OpenSim's
                        inputs to applyWrapObjects (active points and wrap object poses in
                        ground, ranges as active-point indices) and the path length

Usage: /work/venvs/wrapcompat/bin/python scripts/reference/wrapping_classic.py [models]
(environment: python3 -m venv /work/venvs/wrapcompat && pip install opensim==4.6)
"""

import json
import math
import pathlib
import random

import opensim as osim

OUT = pathlib.Path(__file__).resolve().parents[2] / "assets/reference/wrapping"
UNIQUE_NAMES = True
QUADRANTS = ["all", "+x", "-x", "+y", "-y", "+z", "-z"]
METHODS = ["hybrid", "midpoint", "axial"]


def rotation(euler):
    r = osim.Rotation()
    r.setRotationToBodyFixedXYZ(osim.Vec3(*euler))
    return [[r.get(i, j) for j in range(3)] for i in range(3)]


def build(case):
    """OpenSim model for a case description; returns (model, spring, coordinate)."""
    model = osim.Model()
    body = osim.Body("b", 1.0, osim.Vec3(0), osim.Inertia(0.1, 0.1, 0.1))
    model.addBody(body)
    joint = osim.PinJoint("pin", model.getGround(), osim.Vec3(0), osim.Vec3(0),
                          body, osim.Vec3(0), osim.Vec3(0))
    joint.updCoordinate().setName("q")
    joint.updCoordinate().setRangeMin(-10.0)
    joint.updCoordinate().setRangeMax(10.0)
    model.addJoint(joint)
    frames = {"ground": model.getGround(), "body": body}
    spring = osim.PathSpring("spring", 1.0, 1.0, 1.0)
    path = spring.updGeometryPath()
    for k, (frame, loc) in enumerate(case["points"]):
        path.appendNewPathPoint(f"p{k}", frames[frame], osim.Vec3(*loc))
    model.addComponent(spring)
    objects = []
    for k, ob in enumerate(case["obstacles"]):
        kind = ob["kind"]
        if kind == "sphere":
            w = osim.WrapSphere()
            w.set_radius(ob["radius"])
        elif kind == "cylinder":
            w = osim.WrapCylinder()
            w.set_radius(ob["radius"])
            w.set_length(ob["length"])
        elif kind == "ellipsoid":
            w = osim.WrapEllipsoid()
            w.set_dimensions(osim.Vec3(*ob["semi_axes"]))
        else:
            w = osim.WrapTorus()
            w.set_inner_radius(ob["inner_radius"])
            w.set_outer_radius(ob["outer_radius"])
        w.setName(f"w{k}")
        w.set_quadrant(ob["quadrant"])
        w.set_active(ob.get("active", True))
        w.set_xyz_body_rotation(osim.Vec3(*ob["euler_xyz_body"]))
        w.set_translation(osim.Vec3(*ob["translation"]))
        w.setFrame(frames[ob["frame"]])
        frames[ob["frame"]].addWrapObject(w)
        objects.append(w)
    for wrap in case["wraps"]:
        path.addPathWrap(objects[wrap["obstacle"]])
        if UNIQUE_NAMES:
            path.updWrapSet().get(path.getWrapSet().getSize() - 1).setName(f"pathwrap{path.getWrapSet().getSize()}")
    model.finalizeConnections()
    for k, wrap in enumerate(case["wraps"]):
        pw = path.updWrapSet().get(k)
        pw.set_method(wrap["method"])
        pw.set_range(0, wrap["range"][0])
        pw.set_range(1, wrap["range"][1])
    model.finalizeFromProperties()
    return model, spring


def evaluate(case):
    model, spring = build(case)
    state = model.initSystem()
    coord = model.getCoordinateSet().get("q")
    path = spring.getGeometryPath()
    poses = []
    for q in case["q"]:
        coord.setValue(state, q, False)
        model.realizePosition(state)
        length = path.getLength(state)
        wraps = []
        current = path.getCurrentPath(state)
        names = [current.get(i).getName() for i in range(current.getSize())]
        found = {}
        i = 0
        while i < current.getSize():
            wp = osim.PathWrapPoint.safeDownCast(current.get(i))
            if wp is not None:
                wq = osim.PathWrapPoint.safeDownCast(current.get(i + 1))
                r1 = wp.getLocationInGround(state)
                r2 = wq.getLocationInGround(state)
                found[wp.getWrapObject().getName()] = dict(
                    wrapped=True, r1=[r1[j] for j in range(3)], r2=[r2[j] for j in range(3)],
                    wrap_length=wq.getWrapLength(state), index=i)
                i += 2
            else:
                i += 1
        for k in range(path.getWrapSet().getSize()):
            name = path.getWrapSet().get(k).getWrapObjectName()
            wraps.append(found.get(name, dict(wrapped=False)))
        moment_arm = path.computeMomentArm(state, coord)
        poses.append(dict(q=q, length=length, moment_arm=moment_arm, wraps=wraps,
                          path_size=len(names)))
    out = dict(case)
    for ob in out["obstacles"]:
        ob["rotation"] = rotation(ob["euler_xyz_body"])
    out["poses"] = poses
    return out


def random_obstacle(rng, kind, frame, quadrant=None):
    ob = dict(kind=kind, frame=frame,
              quadrant=quadrant if quadrant is not None else rng.choice(QUADRANTS),
              euler_xyz_body=[rng.uniform(-math.pi, math.pi) for _ in range(3)],
              translation=[rng.uniform(0.1, 0.2), rng.uniform(-0.05, 0.05),
                           rng.uniform(-0.05, 0.05)])
    if kind == "sphere":
        ob["radius"] = rng.uniform(0.02, 0.06)
        size = ob["radius"]
    elif kind == "cylinder":
        ob["radius"] = rng.uniform(0.02, 0.06)
        ob["length"] = rng.choice([rng.uniform(0.05, 0.2), 1.0])
        size = ob["radius"]
    elif kind == "ellipsoid":
        ob["semi_axes"] = [rng.uniform(0.02, 0.07) for _ in range(3)]
        size = max(ob["semi_axes"])
    else:
        ob["inner_radius"] = rng.uniform(0.01, 0.025)
        ob["outer_radius"] = rng.uniform(0.05, 0.09)
        size = ob["outer_radius"]
    return ob, size


def around(rng, centre, size, sign):
    """A point 1.3–4 sizes from `centre`, on the `sign` side in y (ground frame)."""
    while True:
        d = [rng.uniform(-1, 1) for _ in range(3)]
        d[1] = sign * abs(d[1]) - 0.6 * sign
        n = math.sqrt(sum(c * c for c in d))
        if n > 1e-3:
            f = rng.uniform(1.5, 4.0) * size / n
            return [centre[i] + f * d[i] for i in range(3)]


def single_cases(rng, kind, n):
    cases = []
    for k in range(n):
        frame = rng.choice(["ground", "body"])
        quadrant = QUADRANTS[k % len(QUADRANTS)]
        ob, size = random_obstacle(rng, kind, frame, quadrant)
        c = ob["translation"]
        if kind == "torus":
            # through the hole, near the rim: points on both sides of the torus plane
            rot = rotation(ob["euler_xyz_body"])
            def local(sign):
                phi = rng.uniform(-0.4, 0.4)
                rho = rng.uniform(0.0, 0.7) * ob["outer_radius"]
                h = sign * rng.uniform(1.0, 3.0) * ob["outer_radius"]
                v = [rho * math.cos(phi), rho * math.sin(phi), h]
                return [c[i] + sum(rot[i][j] * v[j] for j in range(3)) for i in range(3)]
            pa, pb = local(1.0), local(-1.0)
        else:
            pa = around(rng, c, size, 1.0)
            if rng.random() < 0.3:
                pb = around(rng, c, size, -1.0)
            else:
                # aim through the obstacle (most of these wrap)
                f = rng.uniform(0.5, 2.0)
                pb = [c[i] - f * (pa[i] - c[i]) + rng.uniform(-0.7, 0.7) * size for i in range(3)]
        points = [["ground", pa], [rng.choice(["ground", "body"]), pb]]
        if frame == "ground" and points[1][0] == "ground":
            points[1][0] = "body"
        if k % 4 == 3:
            # a via point: the wrap object picks the segment with the least length change
            mid = [0.5 * (pa[i] + pb[i]) + rng.uniform(-2, 2) * size for i in range(3)]
            points.insert(1, [rng.choice(["ground", "body"]), mid])
        method = METHODS[(k // len(QUADRANTS)) % 3] if kind == "ellipsoid" else "hybrid"
        qs = [0.0] + [rng.uniform(-0.2, 0.2) for _ in range(7)]
        cases.append(dict(name=f"{kind}_{k}", points=points, obstacles=[ob],
                          wraps=[dict(obstacle=0, method=method, range=[-1, -1])], q=qs))
    return cases


def refined_cases(rng, n):
    """One cylinder plus an inactive second wrap object: with two PathWraps OpenSim refines
    the cylinder's tangent points (singleWrap is false)."""
    cases = single_cases(rng, "cylinder", n)
    for c in cases:
        c["name"] = "refined_" + c["name"]
        dummy, _ = random_obstacle(rng, "sphere", "ground", "all")
        dummy["active"] = False
        c["obstacles"].append(dummy)
        c["wraps"].append(dict(obstacle=1, method="hybrid", range=[-1, -1]))
    return cases


def multi_cases(rng, n):
    cases = []
    combos = [("cylinder", "cylinder"), ("sphere", "cylinder"), ("ellipsoid", "cylinder"),
              ("cylinder", "sphere"), ("ellipsoid", "sphere"), ("torus", "cylinder")]
    for k in range(n):
        ka, kb = combos[k % len(combos)]
        oa, sa = random_obstacle(rng, ka, "ground", rng.choice(["all", "+x", "-y", "all"]))
        ob, sb = random_obstacle(rng, kb, "body", rng.choice(["all", "+y", "-x", "all"]))
        # gastrocnemius-like: the two obstacles apart along x, the path runs past both
        oa["translation"] = [0.05, rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02)]
        ob["translation"] = [0.18, rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02)]
        p0 = [-0.05, rng.uniform(-0.1, 0.1), rng.uniform(-0.05, 0.05)]
        p1 = [0.3, rng.uniform(-0.1, 0.1), rng.uniform(-0.05, 0.05)]
        points = [["ground", p0]]
        if k % 3 == 2:
            points.append([rng.choice(["ground", "body"]),
                           [0.12, rng.uniform(-0.12, 0.12), rng.uniform(-0.05, 0.05)]])
        points.append(["body", p1])
        wraps = [dict(obstacle=0, method=rng.choice(METHODS), range=[-1, -1]),
                 dict(obstacle=1, method=rng.choice(METHODS), range=[-1, -1])]
        if len(points) == 3 and k % 2 == 0:
            wraps[0]["range"] = [1, 2]
            wraps[1]["range"] = [2, 3]
        if k % 5 == 4:
            wraps.reverse()
        qs = [0.0] + [rng.uniform(-0.6, 0.6) for _ in range(7)]
        cases.append(dict(name=f"multi_{ka}_{kb}_{k}", points=points, obstacles=[oa, ob],
                          wraps=wraps, q=qs))
    # points inside an object: no wrap over it (and the order swap of the first two objects)
    for k in range(6):
        kind = ["sphere", "cylinder", "ellipsoid"][k % 3]
        oa, sa = random_obstacle(rng, kind, "ground", "all")
        oa["translation"] = [0.0, 0.0, 0.0]
        ob, sb = random_obstacle(rng, "cylinder", "body", "all")
        ob["translation"] = [0.15, 0.0, 0.0]
        points = [["ground", [0.0, 0.2 * sa, 0.1 * sa]], ["body", [0.3, rng.uniform(-0.05, 0.05), 0.0]]]
        wraps = [dict(obstacle=0, method="hybrid", range=[-1, -1]),
                 dict(obstacle=1, method="hybrid", range=[-1, -1])]
        if k >= 3:
            wraps.reverse()
        qs = [rng.uniform(-0.5, 0.5) for _ in range(6)]
        cases.append(dict(name=f"inside_{kind}_{k}", points=points, obstacles=[oa, ob],
                          wraps=wraps, q=qs))
    return cases


def testwrapcylinder_cases():
    cases = []
    for name, p, q in [("perpendicular_1", (2, 0.9, 0), (-2, 1.0, 0)),
                       ("perpendicular_2", (2, -2, 0), (-2, 2.1, 0)),
                       ("perpendicular_1_reversed", (-2, 1.0, 0), (2, 0.9, 0)),
                       ("perpendicular_2_reversed", (-2, 2.1, 0), (2, -2, 0)),
                       ("both_inside", (0.5, 0.1, 0), (-0.5, 0.2, 0))]:
        ob = dict(kind="cylinder", frame="ground", quadrant="all", radius=1.0, length=10.0,
                  euler_xyz_body=[0.0, 0.0, 0.0], translation=[0.0, 0.0, 0.0])
        cases.append(dict(name=name, points=[["ground", list(p)], ["ground", list(q)]],
                          obstacles=[ob], wraps=[dict(obstacle=0, method="hybrid", range=[-1, -1])],
                          q=[0.0]))
    return cases


def finite_or_none(v):
    """JSON has no NaN: OpenSim's NaN results (a few ellipsoid wraps) are written as null."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: finite_or_none(x) for k, x in v.items()}
    if isinstance(v, list):
        return [finite_or_none(x) for x in v]
    return v


def write(name, cases):
    out = OUT / f"classic_{name}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    head = json.dumps(dict(opensim_version=osim.__version__,
                           generator="scripts/reference/wrapping_classic.py"))[:-1]
    body = ",\n".join(json.dumps(finite_or_none(evaluate(c)), allow_nan=False) for c in cases)
    out.write_text(head + ', "cases": [\n' + body + '\n]}\n')
    data = json.loads(out.read_text())
    n = sum(len(c["poses"]) for c in data["cases"])
    w = sum(any(x["wrapped"] for x in p["wraps"]) for c in data["cases"] for p in c["poses"])
    print(f"{out.name}: {len(cases)} cases, {n} poses, {w} wrapped")


def main():
    rng = random.Random(46)
    write("testwrapcylinder", testwrapcylinder_cases())
    write("sphere", single_cases(rng, "sphere", 42))
    write("cylinder", single_cases(rng, "cylinder", 42))
    write("ellipsoid", single_cases(rng, "ellipsoid", 126))
    write("torus", single_cases(rng, "torus", 56))
    write("multi", multi_cases(rng, 36))
    write("refined", refined_cases(rng, 42))


if __name__ == "__main__" and len(__import__("sys").argv) == 1:
    main()


# --------------------------------------------------------------------------------------------
# Real models: the wrapping inputs of every muscle with a PathWrapSet, exactly as OpenSim's
# applyWrapObjects sees them (active points in ground, wrap object poses in ground, ranges
# mapped to active-point indices), at the poses of the musculoskeletal fixtures.
MODELS = [("arm26", "assets/opensim/arm26/arm26.osim", "assets/reference/musculoskeletal/arm26_poses.json"),
          ("rajagopal2016", "assets/opensim/rajagopal2016/Rajagopal2016.osim",
           "assets/reference/musculoskeletal/rajagopal2016_poses.json")]


def transform_rows(x):
    r, p = x.R(), x.p()
    return [[r.get(i, j) for j in range(3)] for i in range(3)], [p[i] for i in range(3)]


def wrap_object_spec(wo):
    for cls, kind in [(osim.WrapCylinder, "cylinder"), (osim.WrapSphere, "sphere"),
                      (osim.WrapEllipsoid, "ellipsoid"), (osim.WrapTorus, "torus")]:
        w = cls.safeDownCast(wo)
        if w is None:
            continue
        spec = dict(kind=kind, name=wo.getName(), quadrant=wo.get_quadrant(), active=wo.get_active())
        if kind == "cylinder":
            spec.update(radius=w.get_radius(), length=w.get_length())
        elif kind == "sphere":
            spec.update(radius=w.get_radius())
        elif kind == "ellipsoid":
            d = w.get_dimensions()
            spec.update(semi_axes=[d[0], d[1], d[2]])
        else:
            spec.update(inner_radius=w.get_inner_radius(), outer_radius=w.get_outer_radius())
        return spec
    raise ValueError(wo.getConcreteClassName())


def model_cases(root):
    out = []
    for name, osim_file, poses_file in MODELS:
        model = osim.Model(str(root / osim_file))
        state = model.initSystem()
        poses = json.loads((root / poses_file).read_text())["poses"]
        coords = model.getCoordinateSet()
        muscles = model.getMuscles()
        for m in range(muscles.getSize()):
            muscle = muscles.get(m)
            gp = osim.GeometryPath.safeDownCast(muscle.getPath())
            if gp is None or gp.getWrapSet().getSize() == 0:
                continue
            evaluations = []
            for pose in poses:
                for i in range(coords.getSize()):
                    coords.get(i).setValue(state, pose["q"][i], False)
                model.realizePosition(state)
                pps = gp.getPathPointSet()
                active = [i for i in range(pps.getSize()) if pps.get(i).isActive(state)]
                points = []
                for i in active:
                    p = pps.get(i).getLocationInGround(state)
                    points.append([p[0], p[1], p[2]])
                obstacles, wraps = [], []
                for k in range(gp.getWrapSet().getSize()):
                    pw = gp.getWrapSet().get(k)
                    wo = pw.getWrapObject()
                    spec = wrap_object_spec(wo)
                    x_gf = wo.getFrame().getTransformInGround(state)
                    x_gp = x_gf.compose(wo.getTransform())
                    spec["rotation"], spec["translation"] = transform_rows(x_gp)
                    obstacles.append(spec)
                    # OpenSim's range scan: first/last active point within [start, end]
                    n = pps.getSize()
                    start = 0 if pw.get_range(0) < 1 else pw.get_range(0) - 1
                    end = n - 1 if pw.get_range(1) < 1 else pw.get_range(1) - 1
                    inside = [j for j, i in enumerate(active) if start <= i <= end]
                    first, last = (inside[0], inside[-1]) if inside else (1, 0)
                    wraps.append(dict(obstacle=k, method=pw.get_method(), first=first, last=last))
                evaluations.append(dict(points=points, obstacles=obstacles, wraps=wraps,
                                        length=gp.getLength(state)))
            out.append(dict(model=name, muscle=muscle.getName(), evaluations=evaluations))
    return out


def write_models():
    root = pathlib.Path(__file__).resolve().parents[2]
    cases = model_cases(root)
    out = OUT / "classic_models.json"
    head = json.dumps(dict(opensim_version=osim.__version__,
                           generator="scripts/reference/wrapping_classic.py models"))[:-1]
    body = ",\n".join(json.dumps(finite_or_none(c), allow_nan=False) for c in cases)
    out.write_text(head + ', "muscles": [\n' + body + '\n]}\n')
    print(f"{out.name}: {len(cases)} muscles")


if __name__ == "__main__" and len(__import__("sys").argv) > 1 and __import__("sys").argv[1] == "models":
    write_models()
