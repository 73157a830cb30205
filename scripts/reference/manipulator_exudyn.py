"""Study-C configuration SFLM rebuilt in Exudyn: fixture for crates/apps/tests/manipulator_exudyn.rs.

Same model as apps::manipulator::model::build for assets/manipulator/sflm.toml (every number is
read from that file): a 20 kg platform driven at x = v t, two 1 kg wheels on prismatic struts
(along the platform's y axis, no relative rotation) with linear spring-dampers (free length
L0) and a vertical, one-sided tyre contact F = max(0, K_t p + C_t dp/dt), p = r - (y - h(x))
over the same cosine bump; a serial arm of two flexible links (geometrically exact 2-D
Simo-Reissner beams, ObjectBeamGeometricallyExact2D, with EI, EA, kappa G A, rho A and rho I of
the solid 14 mm circle, kappa = 6(1 + nu)/(7 + 6 nu), stiffness-proportional damping
beta EI, beta EA, beta kappa G A), revolute joints at the platform mount and at the elbow,
both joint angles prescribed by the closed-form inverse kinematics of the minimum-jerk task
(node rotation = cross-section rotation, as flexbody's clamped floating frame), a 3 kg payload
rigid body sharing the end node. Start: static equilibrium at t = 0, then every node given
v_x = v (as flexbody's consistent start). Implicit generalized-alpha (index 3), rho_inf = 0.8,
h = 1e-5 s, fixed step, full Newton, relative tolerance 1e-8 (static solve 1e-10). Measured
sensitivities: tolerance 1e-9 instead of 1e-8 changes the outputs by < 1e-9 m (at 4 elements,
h = 1e-4); h = 1e-4 instead of 1e-5 by < 1e-7 m (32 elements); 16 instead of 32 elements per
link by 1.4e-5 m at the end effector (exudyn_sflm_16el_h1e-05.csv; the O(h^2) mesh error of
the 32-element fixture is about a third of that).

What differs from flexbody (cannot be made identical in Exudyn): the beam element (Exudyn:
two-node linear interpolation, one-point integration, geometrically exact; flexbody:
floating-frame linear Timoshenko element with interdependent interpolation, exact for
nodal loads) -- so the fixture uses a mesh fine enough to be converged (32 elements per
link; run with other counts for the convergence study) -- and the beam theory's geometric
non-linearity (axial-force / bending coupling, included here, absent in flexbody's linear
FFRF without geometric stiffening).

Writes assets/reference/manipulator/exudyn_sflm.csv (solve about 150 s) every 0.5 ms: t,
end-effector x and y (world), platform x, y and angle, tip deflection of each link (transverse displacement of
the link's end node in the frame of its start node's cross section), and the two driving
torques (on the driven link, N m).

Run: /work/venvs/flexbody/bin/python scripts/reference/manipulator_exudyn.py [elements step]
(with arguments the output is exudyn_sflm_<elements>el_h<step>.csv, for the convergence study).
"""
import math
import os
import sys
import time
import tomllib

import numpy as np
import exudyn as exu
from exudyn.itemInterface import (
    LoadMassProportional, MarkerBodyMass, MarkerBodyPosition, MarkerBodyRigid,
    MarkerNodeCoordinate, MarkerNodePosition, NodePointGround, NodeRigidBody2D,
    ObjectBeamGeometricallyExact2D, ObjectConnectorCoordinate,
    ObjectConnectorCoordinateSpringDamper, ObjectConnectorSpringDamper, ObjectJointPrismatic2D,
    ObjectJointRevolute2D, ObjectRigidBody2D)

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CONFIG = os.path.join(ROOT, "assets", "manipulator", "sflm.toml")
NE = int(sys.argv[1]) if len(sys.argv) > 1 else 32
H = float(sys.argv[2]) if len(sys.argv) > 2 else 1e-5
RHO_INF = 0.8
OUTPUT = 5e-4

with open(CONFIG, "rb") as f:
    CFG = tomllib.load(f)
SIM, ROAD, PLAT, LINKS, TASK = (CFG["simulation"], CFG["road"], CFG["platform"], CFG["links"],
                                CFG["task"])
T_END = SIM["duration"]
G = SIM["gravity"]
assert CFG["arm"] == "serial" and CFG["flexible_links"] and not CFG["flexible_joints"]


# ---- task and inverse kinematics (apps::manipulator::model::{task_point, leg}) ----
def task_point(t):
    big_t = T_END
    tau = min(max(t / big_t, 0.0), 1.0)
    if t <= 0.0 or t >= big_t:
        s, ds, dds = tau, 0.0, 0.0
    else:
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / big_t
        dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / big_t**2
    a = np.array(TASK["start"], float)
    d = np.array(TASK["end"], float) - a
    return a + d * s, d * ds, d * dds


def leg(l1, l2, t, sign):
    """Absolute angles (theta, phi) of the two links and their rates."""
    p, v, _ = task_point(t)
    r = np.linalg.norm(p)
    c = (r * r + l1 * l1 - l2 * l2) / (2 * l1 * r)
    th = math.atan2(p[1], p[0]) + sign * math.acos(c)
    e = p - l1 * np.array([math.cos(th), math.sin(th)])
    ph = math.atan2(e[1], e[0])
    jac = np.column_stack([l1 * np.array([-math.sin(th), math.cos(th)]),
                           l2 * np.array([-math.sin(ph), math.cos(ph)])])
    rates = np.linalg.solve(jac, v)
    return th, ph, rates[0], rates[1]


L1, L2 = LINKS["link"][0]["length"], LINKS["link"][1]["length"]
TH0, PH0, _, _ = leg(L1, L2, 0.0, TASK["branch"])


def joint_angles(t):
    """(theta1, theta2 relative), rates."""
    th, ph, dth, dph = leg(L1, L2, t, TASK["branch"])
    rel = ph - th
    rel0 = PH0 - TH0
    rel -= 2 * math.pi * round((rel - rel0) / (2 * math.pi))
    return th, rel, dth, dph - dth


STATIC = [True]  # drivers frozen at t = 0 during the static solve


def t_eff(t):
    return 0.0 if STATIC[0] else t


# ---- model ----
def build():
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddNode(NodePointGround())
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    gvec = [0.0, -G, 0.0]

    # platform initial guess (model.rs): springs and tyres compressed by half the weight each
    masses = [k["mass"] for k in LINKS["link"]]
    sprung = PLAT["mass"] + sum(masses) + SIM["payload"]
    wheel_y = PLAT["wheel_radius"] - (sprung + 2 * PLAT["wheel_mass"]) * G / 2 / PLAT["tyre_stiffness"]
    plat_y = wheel_y + PLAT["suspension_free_length"] - sprung * G / 2 / PLAT["suspension_stiffness"]

    n_plat = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, plat_y, 0.0]))
    b_plat = mbs.AddObject(ObjectRigidBody2D(nodeNumber=n_plat, mass=PLAT["mass"],
                                             inertia=PLAT["inertia"]))
    mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=b_plat)),
                                     loadVector=gvec))
    # platform drive x = v t
    speed = SIM["speed"]
    mbs.AddObject(ObjectConnectorCoordinate(
        markerNumbers=[m_ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_plat, coordinate=0))],
        offsetUserFunction=lambda mbs, t, i, off: speed * t_eff(t),
        offsetUserFunction_t=lambda mbs, t, i, off: 0.0 if STATIC[0] else speed))

    bump_start = PLAT["front_wheel_offset"] + ROAD["bump_start"]
    bump_len, bump_h = ROAD["bump_length"], ROAD["bump_height"]

    def road(x):
        if bump_start <= x <= bump_start + bump_len:
            w = 2 * math.pi / bump_len
            return 0.5 * bump_h * (1 - math.cos(w * (x - bump_start))), 0.5 * bump_h * w * math.sin(w * (x - bump_start))
        return 0.0, 0.0

    wheels = []
    for dx in (-PLAT["rear_wheel_offset"], PLAT["front_wheel_offset"]):
        n_w = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[dx, wheel_y, 0.0]))
        b_w = mbs.AddObject(ObjectRigidBody2D(nodeNumber=n_w, mass=PLAT["wheel_mass"],
                                              inertia=PLAT["wheel_inertia"]))
        wheels.append(n_w)
        mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=b_w)),
                                         loadVector=gvec))
        station = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_plat, localPosition=[dx, 0.0, 0.0]))
        centre = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_w, localPosition=[0.0, 0.0, 0.0]))
        # strut: wheel centre on the platform's local y axis through the station, no rotation
        mbs.AddObject(ObjectJointPrismatic2D(markerNumbers=[station, centre], axisMarker0=[0, 1, 0],
                                             normalMarker1=[1, 0, 0], constrainRotation=True))
        mbs.AddObject(ObjectConnectorSpringDamper(
            markerNumbers=[mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_plat, localPosition=[dx, 0, 0])),
                           mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_w, localPosition=[0, 0, 0]))],
            referenceLength=PLAT["suspension_free_length"], stiffness=PLAT["suspension_stiffness"],
            damping=PLAT["suspension_damping"]))

        # tyre: vertical one-sided contact; the connector force f acts as -f on the wheel's y
        def tyre(mbs, t, item, disp, vel, k, d, off, n_w=n_w, y_ref=wheel_y):
            x = mbs.GetNodeOutput(n_w, exu.OutputVariableType.Position)[0]
            vx = mbs.GetNodeOutput(n_w, exu.OutputVariableType.Velocity)[0]
            h, dh = road(x)
            pen = PLAT["wheel_radius"] - (y_ref + disp - h)
            if pen <= 0.0:
                return 0.0
            return -max(PLAT["tyre_stiffness"] * pen + PLAT["tyre_damping"] * (-vel + dh * vx), 0.0)

        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[m_ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_w, coordinate=1))],
            springForceUserFunction=tyre))

    # links: geometrically exact beams, NE elements each
    E, nu, dia, beta = LINKS["youngs_modulus"], LINKS["poisson"], LINKS["diameter"], LINKS["structural_damping"]
    area = math.pi * dia**2 / 4
    inertia = math.pi * dia**4 / 64
    kappa = 6 * (1 + nu) / (7 + 6 * nu)
    shear = kappa * E / (2 * (1 + nu)) * area
    base = np.array([0.0, plat_y + PLAT["mount_height"]])
    link_nodes = []
    start = base
    for spec, ang in zip(LINKS["link"], (TH0, PH0)):
        length, mass = spec["length"], spec["mass"]
        rho = mass / (area * length)
        u = np.array([math.cos(ang), math.sin(ang)])
        nodes = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[*(start + u * length * i / NE), ang]))
                 for i in range(NE + 1)]
        for i in range(NE):
            e = mbs.AddObject(ObjectBeamGeometricallyExact2D(
                nodeNumbers=[nodes[i], nodes[i + 1]], length=length / NE, massPerLength=rho * area,
                crossSectionInertia=rho * inertia, bendingStiffness=E * inertia,
                axialStiffness=E * area, shearStiffness=shear, bendingDamping=beta * E * inertia,
                axialDamping=beta * E * area, shearDamping=beta * shear))
            mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=e)),
                                             loadVector=gvec))
        link_nodes.append(nodes)
        start = start + u * length

    # joint 1: revolute at the mount, relative angle prescribed (coordinates exclude references)
    mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[
        mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_plat, localPosition=[0, PLAT["mount_height"], 0])),
        mbs.AddMarker(MarkerNodePosition(nodeNumber=link_nodes[0][0]))]))
    th1_0, rel_0, _, _ = joint_angles(0.0)
    drive1 = mbs.AddObject(ObjectConnectorCoordinate(
        markerNumbers=[mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_plat, coordinate=2)),
                       mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=link_nodes[0][0], coordinate=2))],
        offsetUserFunction=lambda mbs, t, i, off: joint_angles(t_eff(t))[0] - th1_0,
        offsetUserFunction_t=lambda mbs, t, i, off: 0.0 if STATIC[0] else joint_angles(t)[2]))
    # joint 2: elbow revolute between link 1's end node and link 2's start node
    mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[
        mbs.AddMarker(MarkerNodePosition(nodeNumber=link_nodes[0][-1])),
        mbs.AddMarker(MarkerNodePosition(nodeNumber=link_nodes[1][0]))]))
    drive2 = mbs.AddObject(ObjectConnectorCoordinate(
        markerNumbers=[mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=link_nodes[0][-1], coordinate=2)),
                       mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=link_nodes[1][0], coordinate=2))],
        offsetUserFunction=lambda mbs, t, i, off: joint_angles(t_eff(t))[1] - rel_0,
        offsetUserFunction_t=lambda mbs, t, i, off: 0.0 if STATIC[0] else joint_angles(t)[3]))
    # payload: rigid body on the end node (its centre at the node, rotating with the section)
    b_pay = mbs.AddObject(ObjectRigidBody2D(nodeNumber=link_nodes[1][-1], mass=SIM["payload"],
                                            inertia=SIM["payload_inertia"]))
    mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=b_pay)),
                                     loadVector=gvec))
    mbs.Assemble()
    return sc, mbs, dict(platform=n_plat, wheels=wheels, links=link_nodes, drivers=[drive1, drive2])


def record(mbs, idx, t, rows):
    def pos(n):
        return mbs.GetNodeOutput(n, exu.OutputVariableType.Position)[:2]

    def rot(n):
        return mbs.GetNodeOutput(n, exu.OutputVariableType.Rotation)[2]

    ee = pos(idx["links"][1][-1])
    pp = pos(idx["platform"])
    row = [t, ee[0], ee[1], pp[0], pp[1], rot(idx["platform"])]
    for nodes in idx["links"]:
        a = rot(nodes[0])
        n = np.array([-math.sin(a), math.cos(a)])
        row.append(float(n @ (pos(nodes[-1]) - pos(nodes[0]))))
    # driving torque on the driven link: the coordinate constraint q1 - q0 - f(t) = 0 acts
    # with -lambda on q1 (the link side)
    for d in idx["drivers"]:
        row.append(-float(mbs.GetObjectOutput(d, exu.OutputVariableType.Force)))
    rows.append(row)


def main():
    sc, mbs, idx = build()
    st = exu.SimulationSettings()
    st.staticSolver.newton.relativeTolerance = 1e-10
    st.staticSolver.newton.absoluteTolerance = 1e-12
    st.staticSolver.verboseMode = 0
    st.solution.file.write = False
    STATIC[0] = True
    mbs.SolveStatic(st)
    q_static = mbs.systemData.GetODE2Coordinates()
    mbs.systemData.SetODE2Coordinates(q_static, configuration=exu.ConfigurationType.Initial)
    v0 = np.zeros(len(q_static))
    for n in range(mbs.systemData.NumberOfNodes()):
        node = mbs.GetNode(n)
        if node["nodeType"] == "RigidBody2D":
            v0[mbs.GetNodeODE2Index(n)] = SIM["speed"]
    mbs.systemData.SetODE2Coordinates_t(v0, configuration=exu.ConfigurationType.Initial)
    STATIC[0] = False

    rows = []
    step_out = int(round(OUTPUT / H))
    counter = [0]

    def pre_step(mbs, t_new):
        # called before each step with the converged state of the previous step; the
        # argument is the end time of the step about to be computed
        t = H * round(t_new / H - 1.0)
        k = t / OUTPUT
        if abs(k - round(k)) < 1e-6 * step_out and (not rows or t > rows[-1][0] + 0.5 * OUTPUT):
            record(mbs, idx, t, rows)
        counter[0] += 1
        return True

    mbs.SetPreStepUserFunction(pre_step)
    ti = st.timeIntegration
    ti.numberOfSteps = int(round(T_END / H))
    ti.endTime = T_END
    ti.generalizedAlpha.spectralRadius = RHO_INF
    ti.newton.relativeTolerance = 1e-8
    ti.newton.absoluteTolerance = 1e-12
    ti.newton.useModifiedNewton = False
    ti.adaptiveStep = False
    ti.verboseMode = 0
    t0 = time.perf_counter()
    mbs.SolveDynamic(st)
    wall = time.perf_counter() - t0
    record(mbs, idx, T_END, rows)
    out = os.path.join(ROOT, "assets", "reference", "manipulator",
                       "exudyn_sflm.csv" if len(sys.argv) == 1 else f"exudyn_sflm_{NE}el_h{H:g}.csv")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as f:
        f.write(f"# exudyn {exu.config.Version()}; study C SFLM (assets/manipulator/sflm.toml); "
                f"{NE} ObjectBeamGeometricallyExact2D elements per link; generalized-alpha "
                f"rho_inf = {RHO_INF}, h = {H:g} s; scripts/reference/manipulator_exudyn.py\n")
        f.write("t,ee_x,ee_y,platform_x,platform_y,platform_angle,link1_tip_deflection,"
                "link2_tip_deflection,torque1,torque2\n")
        for r in rows:
            f.write(f"{r[0]:.6f}," + ",".join(f"{x:.12e}" for x in r[1:]) + "\n")
    print(f"wrote {len(rows)} rows to {out}; {counter[0]} steps, solve wall time {wall:.1f} s",
          file=sys.stderr)


if __name__ == "__main__":
    main()
