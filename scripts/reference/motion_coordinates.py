#!/usr/bin/env python3
"""Reference fixtures for `musculoskeletal::motion` from OpenSim 4.6 (PyPI `opensim`).

Writes, under assets/reference/motion/:

* gait2392_ik_filtered.sto  -- subject01_walk1_ik.mot after Storage::pad(size/2) and
  Storage::lowpassIIR(6 Hz) (this includes the GCVSpline resampling OpenSim does when the time
  step is not uniform), in degrees, every row;
* gait2392_ik_spline_d{0,1,2}.sto -- after convertDegreesToRadians with subject01_simbody.osim,
  GCVSplineSet(5, storage) evaluated (value, first and second derivative) at the frame times the
  InverseDynamicsTool uses for time_range 0.4 .. 1.6 s;
* spline_nonuniform_d{0,1,2,3}_deg{3,5}.sto -- GCVSplineSet of degree 3 and 5 on a small
  non-uniform data set (below), evaluated between the knots;
* gait2392_grf_at_times.sto, walk3d_grf_at_times.sto -- ExternalForce::get{Force,Point,Torque}AtTime
  for every ExternalForce of the loads file, at the listed times.

Every number is written with 17 significant digits. Run:
    /work/venvs/motion/bin/python scripts/reference/motion_coordinates.py
"""
import math
import os

import opensim as osim

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT = os.path.join(ROOT, "assets", "reference", "motion")
G = os.path.join(ROOT, "assets", "opensim", "gait2392")
W = os.path.join(ROOT, "assets", "opensim", "walk3d")


def write_sto(path, name, labels, rows, in_degrees):
    with open(path, "w") as f:
        f.write(f"{name}\nversion=1\nnRows={len(rows)}\nnColumns={len(labels)}\n")
        f.write(f"inDegrees={'yes' if in_degrees else 'no'}\n")
        f.write("generator=scripts/reference/motion_coordinates.py with opensim "
                f"{osim.__version__}\nendheader\n")
        f.write("\t".join(labels) + "\n")
        for r in rows:
            f.write("\t".join(f"{v:.17g}" for v in r) + "\n")


def storage_rows(sto):
    rows = []
    for i in range(sto.getSize()):
        sv = sto.getStateVector(i)
        d = sv.getData()
        rows.append([sv.getTime()] + [d.get(j) for j in range(d.getSize())])
    return rows


def labels_of(sto):
    lab = sto.getColumnLabels()
    return [lab.get(i) for i in range(lab.getSize())]


def coordinates():
    sto = osim.Storage(os.path.join(G, "subject01_walk1_ik.mot"))
    sto.pad(sto.getSize() // 2)
    sto.lowpassIIR(6.0)
    labels = labels_of(sto)
    write_sto(os.path.join(OUT, "gait2392_ik_filtered.sto"), "filtered", labels,
              storage_rows(sto), True)

    model = osim.Model(os.path.join(G, "subject01_simbody.osim"))
    model.initSystem()  # the engine needs a built system to classify coordinates
    model.getSimbodyEngine().convertDegreesToRadians(sto)
    splines = osim.GCVSplineSet(5, sto)
    first, last = sto.getFirstTime(), sto.getLastTime()
    t0 = max(first, 0.4)
    t1 = min(last, 1.6)
    i0, i1 = sto.findIndex(t0), sto.findIndex(t1)
    times = [sto.getStateVector(i).getTime() for i in range(i0, i1 + 1)]
    for d in range(3):
        rows = []
        for t in times:
            rows.append([t] + [splines.evaluate(j, d, t) for j in range(splines.getSize())])
        write_sto(os.path.join(OUT, f"gait2392_ik_spline_d{d}.sto"), f"deriv{d}", labels,
                  rows, False)


def nonuniform():
    # a small, non-uniform data set: t_i = i + 0.3 sin(i), y = sin(t) + 0.1 t^2
    n = 17
    ts = [i * 0.25 + 0.07 * math.sin(3.0 * i) for i in range(n)]
    sto = osim.Storage()
    lab = osim.ArrayStr()
    for s in ["time", "a", "b"]:
        lab.append(s)
    sto.setColumnLabels(lab)
    for t in ts:
        v = osim.Vector(2, 0.0)
        v.set(0, math.sin(t) + 0.1 * t * t)
        v.set(1, math.exp(-t) * math.cos(2.0 * t))
        sto.append(t, v)
    write_sto(os.path.join(OUT, "spline_nonuniform_data.sto"), "data", ["time", "a", "b"],
              storage_rows(sto), False)
    # evaluation points: between knots, at knots, at both ends
    ev = [ts[0], ts[-1]] + ts[3:6] + [0.5 * (ts[i] + ts[i + 1]) for i in range(n - 1)] + \
         [ts[i] + 0.2 * (ts[i + 1] - ts[i]) for i in range(n - 1)]
    ev.sort()
    for deg in (3, 5):
        splines = osim.GCVSplineSet(deg, sto)
        for d in range(4):
            rows = [[t] + [splines.evaluate(j, d, t) for j in range(2)] for t in ev]
            write_sto(os.path.join(OUT, f"spline_nonuniform_d{d}_deg{deg}.sto"),
                      f"deg{deg}_d{d}", ["time", "a", "b"], rows, False)


def loads(model_path, xml_path, times, out_name):
    model = osim.Model(model_path)
    el = osim.ExternalLoads(xml_path, True)
    model.addModelComponent(el)
    model.initSystem()
    labels = ["time"]
    forces = []
    for i in range(el.getSize()):
        ef = el.get(i)
        forces.append(ef)
        for q in ("force", "point", "torque"):
            for c in "xyz":
                labels.append(f"{ef.getName()}_{q}_{c}")
    rows = []
    for t in times:
        r = [t]
        for ef in forces:
            for v in (ef.getForceAtTime(t), ef.getPointAtTime(t), ef.getTorqueAtTime(t)):
                r += [v.get(0), v.get(1), v.get(2)]
        rows.append(r)
    write_sto(os.path.join(OUT, out_name), "external_loads", labels, rows, False)


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    coordinates()
    nonuniform()
    gt = [0.0, 0.0017, 0.35, 0.4, 0.41666, 0.5, 0.7777, 1.0, 1.23456, 1.6, 2.0, 2.4983, 2.5]
    loads(os.path.join(G, "subject01_simbody.osim"), os.path.join(G, "subject01_walk1_grf.xml"),
          gt, "gait2392_grf_at_times.sto")
    wt = [0.0, 0.45, 0.5, 0.73333, 1.0, 1.2, 1.5, 1.8, 2.0]
    loads(os.path.join(W, "subject_walk_scaled.osim"), os.path.join(W, "grf_walk.xml"),
          wt, "walk3d_grf_at_times.sto")
