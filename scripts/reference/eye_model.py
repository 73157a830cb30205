"""Extract the UPAT eye model (what study A needs) with OpenSim, and OpenSim's moment arms.

Writes
* assets/reference/eye/upat_v3_model.json  — the `apps::eye::EyeModel` of UPAT v3 (globe,
  eye joint, wrap spheres, six muscles with path points, Millard parameters *in use* after
  OpenSim finalised the model, passive tissue coefficients measured from the
  ExpressionBasedCoordinateForces);
* assets/reference/eye/upat_v3_moment_arms.json — OpenSim 4.6's musculotendon lengths and
  moment arms (computeMomentArm, i.e. −∂L/∂q) of the six muscles about the three eye
  coordinates on the horizontal, vertical and oblique gaze grids, and the r_eye rotation at
  each pose (to check the joint's kinematics).

OpenSim 4.6 loads v3 once the plugin-only FixationController element is removed (done here
on a temporary copy). v4 does not load as is (its joint sockets name `../r_eye`), and its
geometry and muscle parameters equal v3's; the script checks that claim on the text of the
path points, wrap dimensions, muscle parameters and tissue expressions of both files.

Usage: /work/venvs/eye/bin/python scripts/reference/eye_model.py
(environment: python3 -m venv /work/venvs/eye && /work/venvs/eye/bin/pip install opensim==4.6)
"""

import json
import math
import pathlib
import re
import tempfile

import opensim as osim

ROOT = pathlib.Path(__file__).resolve().parents[2]
UPAT = ROOT / "assets/eye/upat"
OUT = ROOT / "assets/reference/eye"
V3 = UPAT / "UPAT_Eye_Model_Passive_Pulleys_v3.osim"
V4 = UPAT / "UPAT_Eye_Model_Passive_Pulleys_v4.osim"

SHORT = {
    "r_Lateral_Rectus": "LR",
    "r_Medial_Rectus": "MR",
    "r_Superior_Rectus": "SR",
    "r_Inferior_Rectus": "IR",
    "r_Superior_Oblique": "SO",
    "r_Inferior_Oblique": "IO",
}


def load_without_controller(path):
    """The model with the plugin-only FixationController removed (temporary copy)."""
    text = path.read_text()
    text = re.sub(r"<FixationController.*?</FixationController>", "", text, flags=re.S)
    tmp = pathlib.Path(tempfile.mkdtemp()) / path.name
    tmp.write_text(text)
    return osim.Model(str(tmp))


def vec(v):
    return [v.get(i) for i in range(3)]


def rot_matrix(r):
    return [[r.get(i, j) for j in range(3)] for i in range(3)]


def fingerprint(text):
    """Numbers that define the geometry and muscles, for the v3 == v4 check."""
    keys = [
        "location",
        "dimensions",
        "max_isometric_force",
        "optimal_fiber_length",
        "tendon_slack_length",
        "pennation_angle_at_optimal",
        "max_contraction_velocity",
        "expression",
        "mass",
        "range",
        "axis",
    ]
    out = {}
    for k in keys:
        vals = re.findall(rf"<{k}>([^<]*)</{k}>", text)
        if k == "expression":
            out[k] = sorted(set(vals))
            continue
        # numbers, as a set of tuples (v3 writes 6 digits, v4 17; v3 also has zero joint
        # locations and a massless ground that v4 omits)
        tup = {tuple(float(x) for x in v.split()) for v in vals}
        out[k] = sorted(t for t in tup if any(x != 0.0 for x in t))
    return out


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    model = load_without_controller(V3)
    state = model.initSystem()

    body = model.getBodySet().get("r_eye")
    inertia = body.getInertia()
    mom, prod = vec(inertia.getMoments()), vec(inertia.getProducts())
    inertia_matrix = [
        [mom[0], prod[0], prod[1]],
        [prod[0], mom[1], prod[2]],
        [prod[1], prod[2], mom[2]],
    ]

    joint = osim.CustomJoint.safeDownCast(model.getJointSet().get("Right_Eye_Joint"))
    st = joint.getSpatialTransform()
    coords = []
    for i in range(3):
        ta = st.getTransformAxis(i)
        name = ta.getCoordinateNamesInArray().get(0)
        f = osim.LinearFunction.safeDownCast(ta.getFunction())
        assert f is not None and f.getSlope() == 1.0 and f.getIntercept() == 0.0, name
        c = model.getCoordinateSet().get(name)
        coords.append(
            {
                "name": name,
                "axis": vec(ta.getAxis()),
                "range": [c.getRangeMin(), c.getRangeMax()],
                "default_value": c.getDefaultValue(),
            }
        )
    for i in range(3, 6):
        assert st.getTransformAxis(i).getCoordinateNamesInArray().getSize() == 0
    # joint frames: parent and child offsets must be identity for the simple R = Π exp(q a)
    parent = joint.getParentFrame().findTransformInBaseFrame()
    child = joint.getChildFrame().findTransformInBaseFrame()
    for tr in (parent, child):
        assert max(abs(x) for x in vec(tr.p())) == 0.0
        assert max(abs(rot_matrix(tr.R())[i][j] - (i == j)) for i in range(3) for j in range(3)) == 0.0
    centre = vec(body.getPositionInGround(state))

    wraps = []
    for i in range(body.getWrapObjectSet().getSize()):
        w = osim.WrapEllipsoid.safeDownCast(body.getWrapObjectSet().get(i))
        dims = vec(w.get_dimensions())
        wraps.append(
            {
                "name": w.getName(),
                "frame": "r_eye",
                "centre": vec(w.get_translation()),
                "radii": dims,
                "xyz_body_rotation": vec(w.get_xyz_body_rotation()),
                "kind": "WrapEllipsoid",
                "quadrant": w.get_quadrant(),
            }
        )

    muscles = []
    for name, short in SHORT.items():
        m = osim.Millard2012EquilibriumMuscle.safeDownCast(model.getMuscles().get(name))
        gp = m.getGeometryPath()
        pts = []
        pps = gp.getPathPointSet()
        for k in range(pps.getSize()):
            pp = osim.PathPoint.safeDownCast(pps.get(k))
            pts.append(
                {
                    "name": pp.getName(),
                    "frame": pp.getParentFrame().getName(),
                    "location": vec(pp.get_location()),
                }
            )
        pws = gp.getWrapSet()
        assert pws.getSize() == 1
        pw = pws.get(0)
        assert pw.getStartPoint() == -1 and pw.getEndPoint() == -1
        fal = m.getActiveForceLengthCurve()
        fv = m.getForceVelocityCurve()
        fpe = m.getFiberForceLengthCurve()
        ft = m.getTendonForceLengthCurve()
        muscles.append(
            {
                "name": name,
                "short_name": short,
                "origin": pts[0],
                "pulley": pts[1],
                "insertion": pts[2],
                "wrap_surface": pw.getWrapObjectName(),
                "wrap_method": pw.getMethodName(),
                "max_isometric_force": m.getMaxIsometricForce(),
                "optimal_fiber_length": m.getOptimalFiberLength(),
                "tendon_slack_length": m.getTendonSlackLength(),
                "pennation_angle_at_optimal": m.getPennationAngleAtOptimalFiberLength(),
                "max_contraction_velocity": m.getMaxContractionVelocity(),
                "ignore_tendon_compliance": m.get_ignore_tendon_compliance(),
                "ignore_activation_dynamics": m.get_ignore_activation_dynamics(),
                "fiber_damping": m.getFiberDamping(),
                "activation_time_constant": m.getActivationTimeConstant(),
                "deactivation_time_constant": m.getDeactivationTimeConstant(),
                "minimum_activation": m.getMinimumActivation(),
                "min_control": m.getMinControl(),
                "max_control": m.getMaxControl(),
                "curves": {
                    "active_force_length": {
                        "min_norm_active_fiber_length": fal.getMinActiveFiberLength(),
                        "transition_norm_fiber_length": fal.getTransitionFiberLength(),
                        "max_norm_active_fiber_length": fal.getMaxActiveFiberLength(),
                        "shallow_ascending_slope": fal.getShallowAscendingSlope(),
                        "minimum_value": fal.getMinValue(),
                    },
                    "force_velocity": {
                        "concentric_slope_at_vmax": fv.getConcentricSlopeAtVmax(),
                        "concentric_slope_near_vmax": fv.getConcentricSlopeNearVmax(),
                        "isometric_slope": fv.getIsometricSlope(),
                        "eccentric_slope_at_vmax": fv.getEccentricSlopeAtVmax(),
                        "eccentric_slope_near_vmax": fv.getEccentricSlopeNearVmax(),
                        "max_eccentric_velocity_force_multiplier": fv.getMaxEccentricVelocityForceMultiplier(),
                        "concentric_curviness": fv.getConcentricCurviness(),
                        "eccentric_curviness": fv.getEccentricCurviness(),
                    },
                    "fiber_force_length": {
                        "strain_at_zero_force": fpe.getStrainAtZeroForce(),
                        "strain_at_one_norm_force": fpe.getStrainAtOneNormForce(),
                        "stiffness_at_low_force": fpe.getStiffnessAtLowForceInUse(),
                        "stiffness_at_one_norm_force": fpe.getStiffnessAtOneNormForceInUse(),
                        "curviness": fpe.getCurvinessInUse(),
                    },
                    "tendon_force_length": {
                        "strain_at_one_norm_force": ft.getStrainAtOneNormForce(),
                        "stiffness_at_one_norm_force": ft.getStiffnessAtOneNormForceInUse(),
                        "norm_force_at_toe_end": ft.getNormForceAtToeEndInUse(),
                        "curviness": ft.getCurvinessInUse(),
                    },
                },
            }
        )

    # passive tissue: evaluate OpenSim's expression force at a grid of (q, q̇) and fit
    # f = −k q − k3 q³ − c q̇ exactly (the fit residual proves the form)
    tissue = []
    fs = model.getForceSet()
    for i in range(fs.getSize()):
        f = osim.ExpressionBasedCoordinateForce.safeDownCast(fs.get(i))
        if f is None:
            continue
        cname = f.getCoordinateName()
        coord = model.getCoordinateSet().get(cname)
        rows, rhs = [], []
        for q in (-0.6, -0.3, 0.1, 0.45):
            for qd in (-2.0, 0.5, 3.0):
                coord.setValue(state, q)
                coord.setSpeedValue(state, qd)
                model.realizeVelocity(state)
                rows.append((q, q**3, qd))
                rhs.append(f.calcExpressionForce(state))
        # normal equations, 3×3
        import numpy as np

        a, b = np.array(rows), np.array(rhs)
        x, *_ = np.linalg.lstsq(a, b, rcond=None)
        resid = float(np.max(np.abs(a @ x - b)))
        assert resid < 1e-15, resid
        coord.setValue(state, 0.0)
        coord.setSpeedValue(state, 0.0)
        tissue.append(
            {
                "name": f.getName(),
                "coordinate": cname,
                "expression": f.get_expression(),
                "stiffness": -float(x[0]),
                "cubic_stiffness": -float(x[1]),
                "damping": -float(x[2]),
                "fit_max_residual": resid,
            }
        )

    t3, t4 = V3.read_text(), V4.read_text()
    f3, f4 = fingerprint(t3), fingerprint(t4)
    same = {k: f3[k] == f4[k] for k in f3}
    doc = {
        "name": model.getName(),
        "source": "UPAT eye model v3 (Filip, Stanev, Moustakas 2018; CC BY 4.0; github mitkof6/upat_eye_model), "
        "read by OpenSim " + osim.GetVersion() + " with the FixationController removed",
        "globe": {
            "body": "r_eye",
            "centre": centre,
            "radius": wraps[0]["radii"][0],
            "mass": body.getMass(),
            "mass_center": vec(body.getMassCenter()),
            "inertia": inertia_matrix,
        },
        "joint": {"name": joint.getName(), "parent": "ground", "child": "r_eye", "coordinates": coords},
        "wrap_surfaces": wraps,
        "muscles": muscles,
        "tissue": tissue,
        "v4_same_as_v3": same,
    }
    (OUT / "upat_v3_model.json").write_text(json.dumps(doc, indent=1))

    # ---- moment arms on the grids -------------------------------------------------
    cs = [model.getCoordinateSet().get(c["name"]) for c in coords]
    deg = math.pi / 180.0
    poses = []
    for a in range(-40, 41, 5):
        poses.append(("horizontal", (a * deg, 0.0, 0.0)))
    for a in range(-40, 41, 5):
        poses.append(("vertical", (0.0, a * deg, 0.0)))
    for h in (-30, -15, 15, 30):
        for v in (-30, -15, 15, 30):
            poses.append(("oblique", (h * deg, v * deg, 0.0)))
    for t in (-10, -5, 5, 10):
        poses.append(("torsion", (0.0, 0.0, t * deg)))
    rows = []
    for grid, q in poses:
        for c, v in zip(cs, q):
            c.setValue(state, v, False)
        model.assemble(state)
        model.realizePosition(state)
        rows_m = {}
        for name, short in SHORT.items():
            m = model.getMuscles().get(name)
            rows_m[short] = {
                "length": m.getLength(state),
                "moment_arms": [m.computeMomentArm(state, c) for c in cs],
                "path_points": m.getGeometryPath().getCurrentPath(state).getSize(),
            }
        rot = body.getTransformInGround(state).R()
        rows.append({"grid": grid, "q": list(q), "rotation": rot_matrix(rot), "muscles": rows_m})
    # OpenSim's force per unit activation F_act = F0 fL fV cos(alpha) (rigid tendon), the
    # quantity its StaticOptimization uses, at a few lengths and speeds
    probes = []
    for q, qd in [(0.0, 0.0), (0.2618, 0.0), (-0.4, 0.0), (0.2, 5.0), (-0.3, -8.0), (0.1, 2.0)]:
        for c, v in zip(cs, (q, 0.0, 0.0)):
            c.setValue(state, v, False)
        cs[0].setSpeedValue(state, qd)
        model.assemble(state)
        model.realizeVelocity(state)
        for name, short in SHORT.items():
            m = model.getMuscles().get(name)
            probes.append(
                {
                    "muscle": short,
                    "length": m.getLength(state),
                    "lengthening_speed": m.getLengtheningSpeed(state),
                    "active_force": m.calcInextensibleTendonActiveFiberForce(state, 1.0),
                    "min_control": m.getMinControl(),
                }
            )
    cs[0].setSpeedValue(state, 0.0)
    (OUT / "upat_v3_active_force.json").write_text(
        json.dumps(
            {
                "source": "OpenSim " + osim.GetVersion() + " Muscle.calcInextensibleTendonActiveFiberForce(state, 1) on UPAT v3",
                "probes": probes,
            },
            indent=1,
        )
    )
    (OUT / "upat_v3_moment_arms.json").write_text(
        json.dumps(
            {
                "source": "OpenSim " + osim.GetVersion() + " on UPAT v3 (FixationController removed): "
                "Muscle.getLength and computeMomentArm (−∂L/∂q) at the grid poses; rotation = r_eye in ground",
                "coordinates": [c["name"] for c in coords],
                "poses": rows,
            },
            indent=1,
        )
    )
    print("wrote", OUT / "upat_v3_model.json", "and moment arms for", len(rows), "poses; v4 == v3:", same)


if __name__ == "__main__":
    main()
