#!/usr/bin/env python3
"""HiGHS cold-start time on the 1190-wire x 155-DOF relaxed tension LP, and the ratio to clarabel.

The instance is optim::sample::tension_instance(13, 1190, 155), rebuilt bit-for-bit by
scripts/reference/optim_tension_highs.py (the same instance as benches/optim.rs
`tension_1190x155/lp_frame` and the HiGHS fixture). "Cold start" = a new Highs object,
passModel of the prebuilt LP (paper convention, explicit delta >= 0), run (HiGHS's default
choice of method; simplex for this LP), timed with time.perf_counter; the Python-side
construction of the matrix is not timed. The median of REPS runs is printed.

If criterion results exist (run `cargo bench --bench optim` first), the clarabel median of
`tension_1190x155/lp_frame` is read from <target>/criterion/.../new/estimates.json
(target = $CARGO_TARGET_DIR or ./target) and the ratio is printed.

Usage (from the repository root):
    /work/venvs/optim/bin/python scripts/bench/optim_highs.py [REPS]
"""

import json
import os
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "scripts", "reference"))

import highspy  # noqa: E402
import optim_tension_highs as ref  # noqa: E402


def main():
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    inst = ref.tension_instance(13, 1190, 155)
    variants = [
        ("literal LP (paper convention, dense E_G rows), feasibility tol 1e-10 (as the fixture)",
         lambda: ref.solve_lp_paper_convention(inst, tight=True)),
        ("literal LP, HiGHS default options", lambda: ref.solve_lp_paper_convention(inst, tight=False)),
        ("sparse LP (as passed to clarabel: group means, torque residual), HiGHS default options",
         lambda: ref.solve_lp_sparse(inst, tight=False)),
    ]
    best = None
    for name, run in variants:
        times, obj = [], None
        for _ in range(reps):
            o, status, secs, _ = run()
            assert status == "Optimal", status
            obj = o
            times.append(secs)
        med = statistics.median(times)
        best = med if best is None else min(best, med)
        print(f"HiGHS {highspy.Highs().version()} cold start, {name}: median of {reps} {med*1e3:.1f} ms "
              f"(min {min(times)*1e3:.1f}, max {max(times)*1e3:.1f}); objective {obj:.10g}")
    med = best
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    est = os.path.join(target, "criterion", "tension_1190x155", "lp_frame", "new", "estimates.json")
    if os.path.exists(est):
        with open(est) as f:
            clarabel = json.load(f)["median"]["point_estimate"] * 1e-9
        print(f"clarabel (criterion median, {est}): {clarabel*1e3:.1f} ms; "
              f"fastest HiGHS variant / clarabel = {med/clarabel:.2f}")
    else:
        print(f"no criterion estimate at {est}: run `cargo bench --bench optim` for the ratio")


if __name__ == "__main__":
    main()
