"""Reference wire lengths from OpenSim 4.6's Scholz2015GeometryPath (Simbody CableSpan).

Regenerates assets/reference/wrapping/scholz2015.json: one obstacle (ContactSphere,
ContactCylinder, ContactEllipsoid, ContactTorus) fixed to ground between two ground path
points, with a contact hint on the side the wire wraps. Also times one length evaluation
through the Python binding (path re-solved each call by moving the obstacle's body).

Usage: /work/venvs/wrapping/bin/python scripts/reference/wrapping_scholz2015.py
"""

import json
import math
import pathlib
import random
import time

import opensim as osim

OUT = pathlib.Path(__file__).resolve().parents[2] / "assets/reference/wrapping/scholz2015.json"


def rot(euler):
    r = osim.Rotation()
    r.setRotationToBodyFixedXYZ(osim.Vec3(*euler))
    return [[r.get(i, j) for j in range(3)] for i in range(3)]


def apply(m, v, t):
    return [t[i] + sum(m[i][j] * v[j] for j in range(3)) for i in range(3)]


def build(kind, dims, euler, loc, p, q, hint):
    model = osim.Model()
    g = model.getGround()
    spring = osim.PathSpring()
    spring.setName("spring")
    spring.setRestingLength(0.1)
    spring.setStiffness(1.0)
    spring.setDissipation(0.0)
    spring.set_path(osim.Scholz2015GeometryPath())
    model.addComponent(spring)
    path = osim.Scholz2015GeometryPath.safeDownCast(spring.updPath())
    path.appendPathPoint(g, osim.Vec3(*p))
    if kind == "sphere":
        obs = osim.ContactSphere(dims[0], osim.Vec3(*loc), g)
    elif kind == "cylinder":
        obs = osim.ContactCylinder(dims[0], osim.Vec3(*loc), osim.Vec3(*euler), g)
    elif kind == "ellipsoid":
        obs = osim.ContactEllipsoid(osim.Vec3(*dims), osim.Vec3(*loc), osim.Vec3(*euler), g)
    else:
        obs = osim.ContactTorus(dims[0], dims[1], osim.Vec3(*loc), osim.Vec3(*euler), g)
    model.addComponent(obs)
    path.appendObstacle(obs, osim.Vec3(*hint))
    path.appendPathPoint(g, osim.Vec3(*q))
    state = model.initSystem()
    model.realizePosition(state)
    return model, spring, state


def case(rng, kind):
    euler = [rng.uniform(-math.pi, math.pi) for _ in range(3)] if kind != "sphere" else [0, 0, 0]
    loc = [rng.uniform(-0.05, 0.05) for _ in range(3)]
    if kind == "sphere":
        dims = [rng.uniform(0.04, 0.1)]
    elif kind == "cylinder":
        dims = [rng.uniform(0.03, 0.08)]
    elif kind == "ellipsoid":
        dims = [rng.uniform(0.04, 0.1) for _ in range(3)]
    else:
        dims = [0.1, rng.uniform(0.02, 0.04)]
    if kind == "torus":
        # over the tube at azimuth phi: from above-outside to below-outside
        big, r = dims
        phi = rng.uniform(-math.pi, math.pi)
        er = [math.cos(phi), math.sin(phi), 0.0]
        ephi = [-math.sin(phi), math.cos(phi), 0.0]
        c = [big * er[i] for i in range(3)]
        off = rng.uniform(0.0, 0.5 * r)
        pl = [c[i] + 0.15 * (i == 2) + off * er[i] + rng.uniform(-0.03, 0.03) * ephi[i] for i in range(3)]
        ql = [c[i] - 0.15 * (i == 2) + off * er[i] + rng.uniform(-0.03, 0.03) * ephi[i] for i in range(3)]
        hint = [c[i] + r * er[i] for i in range(3)]
    else:
        s = max(dims)
        d = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(x * x for x in d))
        d = [x / n for x in d]
        pl = [3 * s * d[i] + rng.uniform(-0.5, 0.5) * s for i in range(3)]
        ql = [-3 * s * d[i] * rng.uniform(0.7, 1.4) + rng.uniform(-0.5, 0.5) * s for i in range(3)]
        mid = [0.5 * (pl[i] + ql[i]) for i in range(3)]
        if kind == "cylinder":
            mid[2] = 0.0
        m = math.sqrt(sum((mid[i] / (dims[i] if kind == "ellipsoid" else dims[0])) ** 2 for i in range(3)))
        if m < 0.05:
            return None
        hint = [mid[i] / m for i in range(3)]
        if kind == "cylinder":
            hint[2] = 0.5 * (pl[2] + ql[2])
        # both points must be outside
        def outside(v):
            if kind == "sphere":
                return math.sqrt(sum(x * x for x in v)) > 1.1 * dims[0]
            if kind == "cylinder":
                return math.hypot(v[0], v[1]) > 1.1 * dims[0]
            return sum((v[i] / dims[i]) ** 2 for i in range(3)) > 1.2
        if not (outside(pl) and outside(ql)):
            return None
    R = rot(euler)
    p, q = apply(R, pl, loc), apply(R, ql, loc)
    model, spring, state = build(kind, dims, euler, loc, p, q, hint)
    length = spring.getLength(state)
    return dict(kind=kind, dims=dims, euler_xyz_body=euler, rotation=R, translation=loc, p=p, q=q,
                contact_hint=hint, length=length)


def timing():
    # a sphere on a slider body: each evaluation moves the body so the path is re-solved
    model = osim.Model()
    body = osim.Body("b", 1.0, osim.Vec3(0), osim.Inertia(1e-3))
    model.addBody(body)
    joint = osim.SliderJoint("j", model.getGround(), body)
    model.addJoint(joint)
    spring = osim.PathSpring()
    spring.setName("spring")
    spring.setRestingLength(0.1)
    spring.setStiffness(1.0)
    spring.setDissipation(0.0)
    spring.set_path(osim.Scholz2015GeometryPath())
    model.addComponent(spring)
    path = osim.Scholz2015GeometryPath.safeDownCast(spring.updPath())
    path.appendPathPoint(model.getGround(), osim.Vec3(0.2, 0.01, 0.0))
    obs = osim.ContactSphere(0.05, osim.Vec3(0), body)
    model.addComponent(obs)
    path.appendObstacle(obs, osim.Vec3(0, 0.05, 0))
    path.appendPathPoint(model.getGround(), osim.Vec3(-0.2, 0.01, 0.0))
    state = model.initSystem()
    model.realizePosition(state)
    coord = joint.getCoordinate()
    n = 2000
    t0 = time.perf_counter()
    for i in range(n):
        coord.setValue(state, 1e-4 * (i % 50), False)
        model.realizePosition(state)
        spring.getLength(state)
    per_eval = (time.perf_counter() - t0) / n
    # Python-binding overhead alone: the same calls without re-solving (cached length)
    model.realizePosition(state)
    t0 = time.perf_counter()
    for i in range(n):
        spring.getLength(state)
    cached = (time.perf_counter() - t0) / n
    return dict(sphere_length_eval_s=per_eval, cached_getLength_call_s=cached)


def main():
    rng = random.Random(2016)
    cases = []
    for kind in ["sphere", "cylinder", "ellipsoid", "torus"]:
        n = 0
        while n < 8:
            c = case(rng, kind)
            if c is None:
                continue
            cases.append(c)
            n += 1
    tm = timing()
    # one case per line
    head = json.dumps(dict(opensim_version=osim.__version__, timing=tm))[:-1]
    body = ",\n".join(json.dumps(c) for c in cases)
    OUT.write_text(head + ', "cases": [\n' + body + '\n]}\n')
    print(f"wrote {len(cases)} cases to {OUT}; timing {tm}")


if __name__ == "__main__":
    main()
