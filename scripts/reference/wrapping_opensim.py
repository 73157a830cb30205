"""Reference wire lengths from OpenSim's classic WrapSphere / WrapCylinder.

Regenerates assets/reference/wrapping/opensim_wrap.json. `planar` marks the sphere cases and
the cylinder cases with both end points at the same height along the axis (no helix pitch). Each case is a PathSpring with two
ground path points wrapping one ground-fixed wrap object (quadrant "all"). The cylinder is
given length 1000 (OpenSim cylinders are finite) so that it acts as an infinite one.

Usage: /work/venvs/wrapping/bin/python scripts/reference/wrapping_opensim.py
(environment: python -m venv /work/venvs/wrapping && pip install opensim==4.6)
"""

import json
import math
import pathlib
import random

import opensim as osim

OUT = pathlib.Path(__file__).resolve().parents[2] / "assets/reference/wrapping/opensim_wrap.json"


def rotation(euler):
    r = osim.Rotation()
    r.setRotationToBodyFixedXYZ(osim.Vec3(*euler))
    return [[r.get(i, j) for j in range(3)] for i in range(3)]


def solve(kind, radius, euler, translation, p, q):
    model = osim.Model()
    spring = osim.PathSpring("spring", 1.0, 1.0, 1.0)
    spring.updGeometryPath().appendNewPathPoint("p", model.getGround(), osim.Vec3(*p))
    spring.updGeometryPath().appendNewPathPoint("q", model.getGround(), osim.Vec3(*q))
    model.addComponent(spring)
    if kind == "sphere":
        w = osim.WrapSphere()
        w.set_radius(radius)
    else:
        w = osim.WrapCylinder()
        w.set_radius(radius)
        w.set_length(1000.0)
    w.setName("obstacle")
    w.set_quadrant("all")
    w.set_xyz_body_rotation(osim.Vec3(*euler))
    w.set_translation(osim.Vec3(*translation))
    w.setFrame(model.getGround())
    spring.updGeometryPath().addPathWrap(w)
    model.updGround().addWrapObject(w)
    model.finalizeConnections()
    state = model.initSystem()
    length = spring.getLength(state)
    # the wrap arc length sits on the path's second tangent point (a PathWrapPoint)
    arc = 0.0
    current = spring.getGeometryPath().getCurrentPath(state)
    for i in range(current.getSize()):
        wp = osim.PathWrapPoint.safeDownCast(current.get(i))
        if wp is not None:
            arc += wp.getWrapLength(state)
    wrapped = current.getSize() > 2
    return length, wrapped, arc


def main():
    rng = random.Random(2015)
    cases = []
    while len(cases) < 90:
        kind = "sphere" if len(cases) % 2 == 0 else "cylinder"
        radius = rng.uniform(0.02, 0.1)
        euler = [rng.uniform(-math.pi, math.pi) for _ in range(3)]
        translation = [rng.uniform(-0.1, 0.1) for _ in range(3)]
        rot = rotation(euler)
        # end points in the obstacle frame, pushed to the two sides so that most cases wrap
        def local_point(sign):
            while True:
                v = [rng.uniform(-0.3, 0.3) for _ in range(3)]
                v[0] = sign * rng.uniform(1.5 * radius, 0.3)
                d = math.hypot(v[0], v[1]) if kind == "cylinder" else math.sqrt(sum(c * c for c in v))
                if d > 1.05 * radius:
                    return v
        pl = local_point(1.0)
        # every third cylinder case has both points at the same axial height (a planar wrap)
        planar = kind == "cylinder" and len(cases) % 3 == 0
        if len(cases) % 6 < 4:
            # aim the second point through the obstacle: most of these wrap
            while True:
                f = rng.uniform(0.5, 2.0)
                ql = [-f * c + rng.uniform(-radius, radius) for c in pl]
                d = math.hypot(ql[0], ql[1]) if kind == "cylinder" else math.sqrt(sum(c * c for c in ql))
                if d > 1.05 * radius:
                    break
        else:
            ql = local_point(-1.0)
        if planar:
            ql[2] = pl[2]
        p = [translation[i] + sum(rot[i][j] * pl[j] for j in range(3)) for i in range(3)]
        q = [translation[i] + sum(rot[i][j] * ql[j] for j in range(3)) for i in range(3)]
        length, wrapped, arc = solve(kind, radius, euler, translation, p, q)
        cases.append(
            dict(kind=kind, radius=radius, euler_xyz_body=euler, rotation=rot,
                 translation=translation, p=p, q=q, length=length, wrapped=wrapped,
                 wrap_path_length=arc, planar=planar or kind == "sphere")
        )
    # OpenSim testWrapCylinder's two perpendicular cases, as a cross-check of the setup
    for p, q in [((2, 0.9, 0), (-2, 1.0, 0)), ((2, -2, 0), (-2, 2.1, 0))]:
        length, wrapped, arc = solve("cylinder", 1.0, [0, 0, 0], [0, 0, 0], p, q)
        cases.append(dict(kind="cylinder", radius=1.0, euler_xyz_body=[0, 0, 0],
                          rotation=rotation([0, 0, 0]), translation=[0, 0, 0], p=list(p),
                          q=list(q), length=length, wrapped=wrapped, wrap_path_length=arc,
                          planar=True))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    # one case per line
    head = json.dumps(dict(opensim_version=osim.__version__))[:-1]
    body = ",\n".join(json.dumps(c) for c in cases)
    OUT.write_text(head + ', "cases": [\n' + body + '\n]}\n')
    print(f"wrote {len(cases)} cases ({sum(c['wrapped'] for c in cases)} wrapped) to {OUT}")


if __name__ == "__main__":
    main()
