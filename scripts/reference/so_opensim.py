#!/usr/bin/env python3
"""OpenSim 4.6 static optimisation of gait2392 subject01_walk1, as shipped fixtures.

Runs OpenSim's AnalyzeTool with the example's setup_static_optimization.xml (p = 2,
step_interval 10, 0.5-1.999 s, weak pelvis residuals, measured ground forces) on a temporary
copy of assets/opensim/gait2392/so/ and writes, to assets/reference/so/:

* gait2392_opensim46_activation.sto - OpenSim 4.6's activations and residual controls;
* gait2392_opensim46_force.sto      - OpenSim 4.6's actuator forces (the external-force
  columns of its ForceReporter output are dropped);

both with 10 significant digits (the solver's own convergence tolerance is 1e-4). The Rust
test crates/apps/tests/so_opensim.rs compares `sinew so` with these and with the example's
shipped reference (so/reference/, an earlier OpenSim 4.x run).

Usage (from the repository root):
    python3 -m venv /work/venvs/so && /work/venvs/so/bin/pip install opensim==4.6
    /work/venvs/so/bin/python scripts/reference/so_opensim.py
"""

import os
import shutil
import sys
import tempfile
import time

import opensim as osim

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def read_sto(path):
    with open(path) as f:
        lines = f.read().splitlines()
    i = next(k for k, line in enumerate(lines) if line.strip() == "endheader")
    return lines[:i], lines[i + 1].split("\t"), [[float(v) for v in l.split()] for l in lines[i + 2:] if l.strip()]


def write_sto(path, name, labels, rows):
    with open(path, "w") as f:
        f.write(f"{name}\nversion=1\nnRows={len(rows)}\nnColumns={len(labels)}\ninDegrees=no\n")
        f.write(f"generator=scripts/reference/so_opensim.py (OpenSim {osim.__version__})\nendheader\n")
        f.write("\t".join(labels) + "\n")
        for r in rows:
            f.write("\t".join(f"{v:.10g}" for v in r) + "\n")


def main():
    src = os.path.join(ROOT, "assets", "opensim", "gait2392", "so")
    work = tempfile.mkdtemp(prefix="so46_")
    for name in os.listdir(src):
        if os.path.isfile(os.path.join(src, name)):
            shutil.copy(os.path.join(src, name), work)
    os.chdir(work)
    tool = osim.AnalyzeTool("setup_static_optimization.xml")
    tool.setResultsDir(os.path.join(work, "out"))
    t0 = time.perf_counter()
    tool.run()
    print(f"OpenSim {osim.__version__} AnalyzeTool: {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    out = os.path.join(ROOT, "assets", "reference", "so")
    os.makedirs(out, exist_ok=True)
    _, labels, rows = read_sto(os.path.join(work, "out", "subject01_StaticOptimization_activation.sto"))
    write_sto(os.path.join(out, "gait2392_opensim46_activation.sto"), "Static Optimization", labels, rows)
    nact = len(labels)
    _, flabels, frows = read_sto(os.path.join(work, "out", "subject01_StaticOptimization_force.sto"))
    assert flabels[:nact] == labels
    write_sto(os.path.join(out, "gait2392_opensim46_force.sto"), "Static Optimization", labels, [r[:nact] for r in frows])


if __name__ == "__main__":
    main()
