"""Peer timing in one run: OpenSim 4.6 Scholz2015GeometryPath vs this crate on a wire over
one sphere (re-solved each evaluation), printing the ratios.

OpenSim side (Python binding): a sphere on a slider body, each evaluation sets the slider
coordinate, realizes Position and reads the PathSpring length; the time of a cached
getLength call is printed as the binding's call overhead. Rust side: criterion medians of
`wrapping/sphere_newton_warm_path` (same solver family, warm-started, tolerance 1e-12),
`wrapping/sphere_newton_tol_0p1deg_warm_path` (Simbody's default 0.1° tolerance) and
`wrapping/sphere_closed_form_path`.

Usage (from the repository root):
  /work/venvs/wrapping/bin/python scripts/bench/wrapping_scholz2015.py
"""

import os
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts/reference"))

from wrapping_scholz2015 import timing  # noqa: E402


def criterion_median(name):
    est = ROOT / os.environ.get("CARGO_TARGET_DIR", "target") / "criterion" / name / "new" / "estimates.json"
    import json
    return json.loads(est.read_text())["median"]["point_estimate"] * 1e-9


def main():
    osim = timing()
    env = dict(os.environ)
    subprocess.run(["cargo", "bench", "--bench", "wrapping", "--", "wrapping/sphere"],
                   cwd=ROOT, env=env, check=True)
    newton = criterion_median("wrapping_sphere_newton_warm_path")
    newton_tol = criterion_median("wrapping_sphere_newton_tol_0p1deg_warm_path")
    closed = criterion_median("wrapping_sphere_closed_form_path")
    print(f"OpenSim Scholz2015 sphere length evaluation: {osim['sphere_length_eval_s'] * 1e6:.2f} µs "
          f"(binding call overhead, cached getLength: {osim['cached_getLength_call_s'] * 1e6:.3f} µs)")
    print(f"wrapping Newton (warm), sphere: {newton * 1e6:.3f} µs → ratio {osim['sphere_length_eval_s'] / newton:.0f}×")
    print(f"wrapping Newton (warm, Simbody's 0.1° tolerance), sphere: {newton_tol * 1e6:.3f} µs → ratio "
          f"{osim['sphere_length_eval_s'] / newton_tol:.0f}×")
    print(f"wrapping closed form, sphere:   {closed * 1e6:.3f} µs → ratio {osim['sphere_length_eval_s'] / closed:.0f}×")


if __name__ == "__main__":
    main()
