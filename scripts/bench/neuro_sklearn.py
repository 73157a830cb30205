#!/usr/bin/env python3
"""Side-by-side timing: neuro::fast_ica vs scikit-learn FastICA on the same matrix.

The matrix is the issue's size: 1190 channels x 1344 frames (120 Laplace/uniform sources mixed
by a Gaussian 1190x120 matrix plus 1 % noise), reduced to 94 components, logcosh, symmetric,
the same initial matrix w_init for both, tol 1e-4, max_iter 200 (sklearn defaults).
Both are timed end to end (centring, whitening, iteration, unmixing/mixing/sources) over
`--reps` runs; the script prints the medians of wall and CPU time (all threads; steadier
than wall time on a loaded machine), the ratios sklearn/neuro, the iterations each needed
and the machine load.

Run:  /work/venvs/neuro/bin/python scripts/bench/neuro_sklearn.py [--reps 5]
(builds the `neuro_timing` example with `cargo build --release -p neuro --example neuro_timing`).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import sklearn
from sklearn.decomposition import FastICA

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))

ap = argparse.ArgumentParser()
ap.add_argument("--reps", type=int, default=5)
ap.add_argument("--channels", type=int, default=1190)
ap.add_argument("--frames", type=int, default=1344)
ap.add_argument("--components", type=int, default=94)
ap.add_argument("--sources", type=int, default=120)
args = ap.parse_args()
p, n, k, m = args.channels, args.frames, args.components, args.sources

rng = np.random.default_rng(8)
S = np.vstack([rng.laplace(size=n) if i % 2 == 0 else rng.uniform(-1, 1, size=n) for i in range(m)])
A = rng.normal(size=(p, m))
X = A @ S + 0.01 * rng.normal(size=(p, n))
w_init = rng.normal(size=(k, k))
TOL, MAX_ITER = 1e-4, 200

tmp = tempfile.mkdtemp(prefix="neuro_bench_")
xf, wf = os.path.join(tmp, "x.f64"), os.path.join(tmp, "w.f64")
X.astype("<f8").tofile(xf)
w_init.astype("<f8").tofile(wf)

env = dict(os.environ)
env.setdefault("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
subprocess.run(["cargo", "build", "--release", "-q", "-p", "neuro", "--example", "neuro_timing"], cwd=ROOT, env=env, check=True)
exe = os.path.join(env["CARGO_TARGET_DIR"], "release", "examples", "neuro_timing")
out = subprocess.run([exe, xf, str(p), str(n), wf, str(k), str(args.reps), str(TOL), str(MAX_ITER)],
                     capture_output=True, text=True, check=True).stdout
rust = json.loads(out)

def run_sklearn(solver):
    wall, cpu, n_iter = [], [], None
    for _ in range(args.reps):
        ica = FastICA(n_components=k, whiten="unit-variance", whiten_solver=solver, w_init=w_init, tol=TOL, max_iter=MAX_ITER)
        t0, c0 = time.perf_counter(), time.process_time()
        ica.fit_transform(X.T)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        n_iter = ica.n_iter_
    return wall, cpu, n_iter


sk_times, sk_cpu, sk_iter = run_sklearn("svd")
sk_eigh, sk_eigh_cpu, _ = run_sklearn("eigh")

med = lambda v: float(np.median(v))
with open("/proc/loadavg") as f:
    load = f.read().split()[:3]
print(f"FastICA {p}x{n} -> {k}, logcosh symmetric, tol {TOL}, same w_init; {args.reps} reps; loadavg {' '.join(load)}")
print(f"  neuro  : median {med(rust['seconds']):.3f} s wall, {med(rust['cpu_seconds']):.2f} s CPU "
      f"(whitening alone {med(rust['whiten_seconds']):.3f} s wall), {rust['iterations']} iterations, {rust['threads']} threads")
print(f"  sklearn {sklearn.__version__} svd : median {med(sk_times):.3f} s wall, {med(sk_cpu):.2f} s CPU, {sk_iter} iterations")
print(f"  sklearn {sklearn.__version__} eigh: median {med(sk_eigh):.3f} s wall, {med(sk_eigh_cpu):.2f} s CPU")
print(f"  ratio sklearn(svd)/neuro  = {med(sk_times) / med(rust['seconds']):.2f} wall, {med(sk_cpu) / med(rust['cpu_seconds']):.2f} CPU")
print(f"  ratio sklearn(eigh)/neuro = {med(sk_eigh) / med(rust['seconds']):.2f} wall, {med(sk_eigh_cpu) / med(rust['cpu_seconds']):.2f} CPU")
with open("/proc/loadavg") as f:
    print(f"  loadavg at the end {' '.join(f.read().split()[:3])}")
