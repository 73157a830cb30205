#!/usr/bin/env python3
"""Model inventories as OpenSim 4.6 loads them: assets/reference/musculoskeletal/<model>_counts.json.

For each model in musculoskeletal_common.MODELS: bodies (ground excluded), joints with their
types, coordinates (motion type, range, default, locked, clamped, coupler-dependent), muscles
with their classes, constraints (CoordinateCouplerConstraint: independent/dependent
coordinates and function class), wrap objects per body (type, quadrant, active), path-point
classes over all muscles, markers, non-muscle forces per class, muscle groups (ObjectGroups of
the ForceSet) and the total mass. Schema: assets/reference/musculoskeletal/README.md.

Usage (from the repository root):
    /work/venvs/osimfix/bin/python scripts/reference/musculoskeletal_counts.py
"""

import os
import sys
from collections import Counter

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import musculoskeletal_common as mc  # noqa: E402
import opensim as osim  # noqa: E402


def inventory(stem):
    model, state = mc.load(stem)
    bodies = mc.items(model.getBodySet())
    joints = mc.items(model.getJointSet())
    coords = mc.items(model.getCoordinateSet())
    muscles = mc.items(model.getMuscles())
    dependents = mc.dependent_names(model)
    muscle_names = {m.getName() for m in muscles}

    coord_joint = {}
    for j in joints:
        for k in range(j.numCoordinates()):
            coord_joint[j.get_coordinates(k).getName()] = j.getName()

    constraints = []
    for c in mc.items(model.getConstraintSet()):
        entry = {"name": c.getName(), "type": c.getConcreteClassName(), "enforced": bool(c.isEnforced(state))}
        cc = osim.CoordinateCouplerConstraint.safeDownCast(c)
        if cc is not None:
            entry["independent"] = mc.str_array(cc.getIndependentCoordinateNames())
            entry["dependent"] = cc.getDependentCoordinateName()
            entry["function"] = cc.getFunction().getConcreteClassName()
            entry["scale_factor"] = float(cc.getPropertyByName("scale_factor").toString())
        constraints.append(entry)

    wraps_per_body = {}
    wrap_classes = Counter()
    for b in bodies:
        ws = mc.items(b.getWrapObjectSet())
        if ws:
            wraps_per_body[b.getName()] = [
                {"name": w.getName(), "type": w.getConcreteClassName(), "quadrant": w.get_quadrant(), "active": bool(w.get_active())}
                for w in ws
            ]
            wrap_classes.update(w.getConcreteClassName() for w in ws)
    ground_wraps = mc.items(model.getGround().getWrapObjectSet())
    if ground_wraps:
        wraps_per_body["ground"] = [
            {"name": w.getName(), "type": w.getConcreteClassName(), "quadrant": w.get_quadrant(), "active": bool(w.get_active())}
            for w in ground_wraps
        ]
        wrap_classes.update(w.getConcreteClassName() for w in ground_wraps)

    path_points = Counter()
    path_wraps = Counter()
    for m in muscles:
        gp = m.getGeometryPath()
        path_points.update(p.getConcreteClassName() for p in mc.items(gp.getPathPointSet()))
        path_wraps.update(pw.getWrapObject().getConcreteClassName() for pw in mc.items(gp.getWrapSet()))

    other_forces = Counter(
        f.getConcreteClassName() for f in mc.items(model.getForceSet()) if f.getName() not in muscle_names
    )

    fs = model.getForceSet()
    groups = {}
    for g in range(fs.getNumGroups()):
        grp = fs.getGroup(g)
        groups[grp.getName()] = [grp.getMembers().get(k).getName() for k in range(grp.getMembers().getSize())]

    return {
        "model": stem,
        "file": mc.MODELS[stem],
        "generator": "scripts/reference/musculoskeletal_counts.py",
        **mc.GENERATOR_INFO,
        "total_mass_kg": model.getTotalMass(state),
        "gravity": [model.getGravity().get(k) for k in range(3)],
        "nq": state.getNQ(),
        "nu": state.getNU(),
        "bodies": {"count": len(bodies), "names": [b.getName() for b in bodies]},
        "joints": {
            "count": len(joints),
            "by_type": dict(Counter(j.getConcreteClassName() for j in joints)),
            "items": [
                {
                    "name": j.getName(),
                    "type": j.getConcreteClassName(),
                    "parent": j.getParentFrame().findBaseFrame().getName(),
                    "child": j.getChildFrame().findBaseFrame().getName(),
                    "coordinates": [j.get_coordinates(k).getName() for k in range(j.numCoordinates())],
                }
                for j in joints
            ],
        },
        "coordinates": {
            "count": len(coords),
            "locked": sum(bool(c.getDefaultLocked()) for c in coords),
            "items": [
                {
                    "name": c.getName(),
                    "joint": coord_joint.get(c.getName()),
                    "motion_type": mc.motion_type(c),
                    "range": [c.getRangeMin(), c.getRangeMax()],
                    "default": c.getDefaultValue(),
                    "locked": bool(c.getDefaultLocked()),
                    "clamped": bool(c.getDefaultClamped()),
                    "dependent": c.getName() in dependents,
                }
                for c in coords
            ],
        },
        "muscles": {
            "count": len(muscles),
            "by_class": dict(Counter(m.getConcreteClassName() for m in muscles)),
            "items": [{"name": m.getName(), "class": m.getConcreteClassName()} for m in muscles],
        },
        "constraints": {
            "count": len(constraints),
            "by_type": dict(Counter(c["type"] for c in constraints)),
            "items": constraints,
        },
        "wrap_objects": {"count": sum(wrap_classes.values()), "by_type": dict(wrap_classes), "per_body": wraps_per_body},
        "path_wraps_by_type": dict(path_wraps),
        "path_points_by_class": dict(path_points),
        "markers": model.getMarkerSet().getSize(),
        "forces_not_muscles": dict(other_forces),
        "muscle_groups": groups,
    }


def main():
    mc.check_cwd()
    stems = sys.argv[1:] or list(mc.MODELS)
    for stem in stems:
        inv = inventory(stem)
        mc.write_json(f"{stem}_counts.json", inv)
        print(
            f"  {stem}: {inv['bodies']['count']} bodies, {inv['joints']['count']} joints, "
            f"{inv['coordinates']['count']} coords ({inv['coordinates']['locked']} locked), "
            f"{inv['muscles']['count']} muscles {inv['muscles']['by_class']}, constraints {inv['constraints']['by_type']}, "
            f"wraps {inv['wrap_objects']['by_type']}, points {inv['path_points_by_class']}, "
            f"markers {inv['markers']}, other forces {inv['forces_not_muscles']}"
        )


if __name__ == "__main__":
    main()
