#!/usr/bin/env python3
"""Reference fixtures for the `skeleton` crate from Pinocchio (`pip install pin`).

Builds two random models -- a humanoid-like tree (free-flyer + 2x6 legs + 2 torso + 2x6 arms,
nv 32, like Pinocchio's humanoidRandom) and a 155-DOF tree (free-flyer + 21 spherical + 86
revolute, the "skeleton155" of docs/reference/liegroup.md) -- writes each model's description in
the skeleton crate's serde JSON format, builds the *same* model in Pinocchio from that JSON, and
stores Pinocchio's outputs at 20 random states.

The states are not stored: both sides draw them from the same SplitMix64 stream
(`skeleton::sample::Rng`, mirrored below bit for bit), in this order per state:
  q   = random_configuration (nq uniforms in [-1, 1), then a unit quaternion per
        spherical/free joint in joint order, overwriting its 4 entries)
  v   = nv uniforms in [-1, 1)
  a   = nv uniforms in [-1, 1)
  tau = nv uniforms in [-10, 10)   (ABA input)
  w   = nv uniforms in [-1, 1)     (probe for M w)
  y   = 6 uniforms in [-1, 1)      (probe for J^T y)
The first state's q is stored as a check that both generators agree.

Spatial vectors are linear first (v, w) in both Pinocchio and skeleton.

Usage: python scripts/reference/skeleton_pinocchio.py   (writes assets/reference/skeleton/)
"""
import json
import math
import os
import sys

import numpy as np
import pinocchio as pin

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "reference", "skeleton")
M64 = (1 << 64) - 1
NSTATES = 20


class Rng:
    """SplitMix64, identical to skeleton::sample::Rng."""

    def __init__(self, seed):
        self.s = (seed ^ 0x9E3779B97F4A7C15) & M64

    def next_u64(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & M64
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
        return z ^ (z >> 31)

    def uniform(self, lo, hi):
        return lo + (hi - lo) * (float(self.next_u64() >> 11) / float(1 << 53))

    def vector(self, n, lo, hi):
        return np.array([self.uniform(lo, hi) for _ in range(n)])

    def quaternion(self):
        while True:
            v = [self.uniform(-1.0, 1.0) for _ in range(4)]
            n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3])
            if 0.1 < n <= 1.0:
                return [x / n for x in v]


# ---------------------------------------------------------------- model descriptions
def unit(v):
    v = np.asarray(v, dtype=float)
    return (v / np.linalg.norm(v)).tolist()


class Builder:
    def __init__(self, name, seed):
        self.rs = np.random.default_rng(seed)
        self.desc = {"name": name, "gravity": [0.0, 0.0, -9.81], "bodies": [], "frames": []}

    def quat(self):
        q = self.rs.normal(size=4)
        return unit(q)

    def body(self, name, parent, kind):
        rs = self.rs
        a, b, c = rs.uniform(0.02, 0.1), rs.uniform(0.02, 0.1), rs.uniform(0.005, 0.02)
        j = {"name": name + "_joint", "parent": parent, **kind,
             "parent_offset": {"translation": rs.uniform(-0.3, 0.3, 3).tolist(), "rotation": self.quat()}}
        self.desc["bodies"].append({
            "name": name, "mass": float(rs.uniform(0.5, 5.0)), "com": rs.uniform(-0.1, 0.1, 3).tolist(),
            "inertia": [a + c, b + c, a + b] + rs.uniform(-0.004, 0.004, 3).tolist(), "joint": j})
        return name

    def rev(self, name, parent):
        return self.body(name, parent, {"type": "revolute", "axis": unit(self.rs.normal(size=3))})

    def sph(self, name, parent):
        return self.body(name, parent, {"type": "spherical"})

    def chain(self, prefix, parent, n, kind="rev"):
        p = parent
        for k in range(n):
            p = (self.rev if kind == "rev" else self.sph)(f"{prefix}{k}", p)
        return p

    def frame(self, name, body):
        self.desc["frames"].append({"name": name, "body": body, "placement": {
            "translation": self.rs.uniform(-0.2, 0.2, 3).tolist(), "rotation": self.quat()}})


def humanoid32():
    b = Builder("humanoid32", 32)
    b.body("pelvis", "world", {"type": "free"})
    lfoot = b.chain("lleg", "pelvis", 6)
    rfoot = b.chain("rleg", "pelvis", 6)
    chest = b.chain("torso", "pelvis", 2)
    lhand = b.chain("larm", chest, 6)
    b.chain("rarm", chest, 6)
    b.frame("lhand_tool", lhand)
    b.frame("rfoot_sole", rfoot)
    return b.desc


def skeleton155():
    """Free-flyer + 21 spherical + 86 revolute, emitted in depth-first pre-order."""
    b = Builder("skeleton155", 155)
    b.body("pelvis", "world", {"type": "free"})
    thorax = b.chain("spine", "pelvis", 5, "sph")
    head = b.chain("neck", thorax, 3, "sph")
    b.sph("eye_l", head)
    b.sph("eye_r", head)
    b.rev("jaw", head)
    tip = None
    for side in ("l", "r"):
        sh = b.chain(f"girdle_{side}", thorax, 3, "sph")
        wrist = b.chain(f"arm_{side}", sh, 4)
        for f in range(5):
            tip = b.chain(f"finger_{side}{f}_", wrist, 4 if f == 0 else 3)
    for side in ("l", "r"):
        hip = b.sph(f"hip_{side}", "pelvis")
        b.rev(f"patella_{side}", hip)
        mtp = b.chain(f"leg_{side}", hip, 4)
        for t in range(5):
            b.chain(f"toe_{side}{t}_", mtp, 2)
    tail = b.chain("tail_s", "pelvis", 3, "sph")
    tail_tip = b.chain("tail_r", tail, 15)
    b.frame("finger_tip", tip)
    b.frame("tail_tip", tail_tip)
    return b.desc


# ---------------------------------------------------------------- the same model in Pinocchio
def se3(p):
    x, y, z, w = p.get("rotation", [0, 0, 0, 1])
    return pin.SE3(pin.Quaternion(w, x, y, z).normalized().toRotationMatrix(), np.array(p.get("translation", [0, 0, 0])))


def build_pin(desc):
    model = pin.Model()
    model.gravity = pin.Motion(np.array(desc["gravity"]), np.zeros(3))
    jid = {"world": 0}
    for b in desc["bodies"]:  # already depth-first
        j = b["joint"]
        t = j["type"]
        if t == "free":
            jm = pin.JointModelFreeFlyer()
        elif t == "spherical":
            jm = pin.JointModelSpherical()
        elif t == "revolute":
            jm = pin.JointModelRevoluteUnaligned(*j["axis"])
        else:
            raise ValueError(t)
        i = model.addJoint(jid[j["parent"]], jm, se3(j.get("parent_offset", {})), j["name"])
        ixx, iyy, izz, ixy, ixz, iyz = b["inertia"]
        I3 = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        model.appendBodyToJoint(i, pin.Inertia(b["mass"], np.array(b["com"]), I3), pin.SE3.Identity())
        model.addBodyFrame(b["name"], i, pin.SE3.Identity(), 0)
        jid[b["name"]] = i
    fids = []
    for f in desc["frames"]:
        parent = jid[f["body"]]
        fr = pin.Frame(f["name"], parent, model.getFrameId(f["body"]), se3(f["placement"]), pin.FrameType.OP_FRAME)
        fids.append(model.addFrame(fr))
    return model, fids


def random_configuration(model, desc, rng):
    q = rng.vector(model.nq, -1.0, 1.0)
    for i, b in enumerate(desc["bodies"]):
        t = b["joint"]["type"]
        jm = model.joints[i + 1]
        if t == "spherical":
            q[jm.idx_q:jm.idx_q + 4] = rng.quaternion()
        elif t == "free":
            q[jm.idx_q + 3:jm.idx_q + 7] = rng.quaternion()
    return q


def normalized(model, desc, q):
    q = q.copy()
    for i, b in enumerate(desc["bodies"]):
        t = b["joint"]["type"]
        s = model.joints[i + 1].idx_q + (3 if t == "free" else 0)
        if t in ("spherical", "free"):
            q[s:s + 4] /= np.linalg.norm(q[s:s + 4])
    return q


def fmt(x):
    return [float("%.15g" % v) for v in np.ravel(x)]


def reference(desc, seed, full):
    model, fids = build_pin(desc)
    data = model.createData()
    rng = Rng(seed)
    states = []
    first_q = None
    for k in range(NSTATES):
        q = random_configuration(model, desc, rng)
        v = rng.vector(model.nv, -1.0, 1.0)
        a = rng.vector(model.nv, -1.0, 1.0)
        tau_in = rng.vector(model.nv, -10.0, 10.0)
        w = rng.vector(model.nv, -1.0, 1.0)
        y = rng.vector(6, -1.0, 1.0)
        if first_q is None:
            first_q = q.tolist()
        qn = normalized(model, desc, q)
        s = {}
        s["rnea"] = fmt(pin.rnea(model, data, qn, v, a))
        s["nle"] = fmt(pin.nonLinearEffects(model, data, qn, v))
        s["aba"] = fmt(pin.aba(model, data, qn, v, tau_in))
        M = pin.crba(model, data, qn)
        M = np.triu(M) + np.triu(M, 1).T
        J = pin.computeJointJacobians(model, data, qn).copy()
        pin.updateFramePlacements(model, data)
        Jf = [pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL).copy() for f in fids]
        if full:
            s["crba_upper"] = fmt(M[np.triu_indices(model.nv)])
            s["jacobian_world"] = fmt(J.T)  # column-major 6 x nv
            s["frame_jacobian_local"] = [fmt(j.T) for j in Jf]
        else:
            s["crba_diag"] = fmt(np.diag(M))
            s["crba_times_w"] = fmt(M @ w)
            s["jacobian_world_t_y"] = fmt(J.T @ y)
            s["frame_jacobian_local_t_y"] = [fmt(j.T @ y) for j in Jf]
        s["com"] = fmt(pin.centerOfMass(model, data, qn))
        s["com_jacobian"] = fmt(pin.jacobianCenterOfMass(model, data, qn).T) if full else fmt(pin.jacobianCenterOfMass(model, data, qn) @ w)
        s["kinetic_energy"] = float(pin.computeKineticEnergy(model, data, qn, v))
        s["potential_energy"] = float(pin.computePotentialEnergy(model, data, qn))
        # frame accelerations at a = 0: J-dot v (local spatial and classical world-aligned)
        pin.forwardKinematics(model, data, qn, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        s["frame_jdot_v_local"] = [fmt(pin.getFrameAcceleration(model, data, f, pin.ReferenceFrame.LOCAL).vector) for f in fids]
        s["frame_jdot_v_lwa"] = [fmt(pin.getFrameClassicalAcceleration(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector) for f in fids]
        states.append(s)
    return {
        "generator": "scripts/reference/skeleton_pinocchio.py",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "seed": seed,
        "nq": model.nq, "nv": model.nv, "njoints": model.njoints,
        "frames": [f["name"] for f in desc["frames"]],
        "first_q": first_q,
        "states": states,
    }


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, desc, seed, full in (("humanoid32", humanoid32(), 1032, True), ("skeleton155", skeleton155(), 1155, False)):
        with open(os.path.join(OUT, f"{name}.model.json"), "w") as f:
            json.dump(desc, f, separators=(",", ":"))
        # build from the file just written, so both sides read the same numbers
        with open(os.path.join(OUT, f"{name}.model.json")) as f:
            desc = json.load(f)
        ref = reference(desc, seed, full)
        with open(os.path.join(OUT, f"{name}.pinocchio.json"), "w") as f:
            json.dump(ref, f, separators=(",", ":"))
        print(f"{name}: nq {ref['nq']} nv {ref['nv']} joints {ref['njoints'] - 1}", file=sys.stderr)


if __name__ == "__main__":
    main()
