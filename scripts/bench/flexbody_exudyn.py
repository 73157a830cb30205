"""Side-by-side timing: flexbody vs Exudyn on the same flexible pendulum.

Model (both): 1 m beam, 10 two-node elements, pinned at node 0, gravity, generalized-alpha
rho_inf = 0.9, h = 5e-4 s, 2000 steps, Newton tolerance 1e-10 relative.
flexbody: criterion bench `flexbody/flexible_pendulum_10el` (benches/flexbody.rs,
FFRF Timoshenko elements, 33 coordinates).
Exudyn: ObjectBeamGeometricallyExact2D (scripts/reference/flexbody_exudyn_pendulum.py),
33 coordinates; median of 5 SolveDynamic calls.

Run from the workspace root:
  /work/venvs/flexbody/bin/python scripts/bench/flexbody_exudyn.py
Prints the medians, the ratio and /proc/loadavg.
"""
import os
import re
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "reference"))
import flexbody_exudyn_pendulum as ref  # noqa: E402


def exudyn_median(runs=5):
    times = []
    for _ in range(runs):
        sc, mbs, _ = ref.build()
        s = ref.settings()
        t0 = time.perf_counter()
        mbs.SolveDynamic(s)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def flexbody_median():
    out = subprocess.run(
        ["cargo", "bench", "--bench", "flexbody", "--", "flexible_pendulum_10el", "--noplot"],
        capture_output=True, text=True, check=True).stdout
    m = re.search(r"flexible_pendulum_10el\s+time:\s+\[([\d.]+) (\w+) ([\d.]+) (\w+)", out)
    if not m:
        raise RuntimeError(out)
    scale = {"s": 1.0, "ms": 1e-3, "µs": 1e-6, "us": 1e-6, "ns": 1e-9}[m.group(4)]
    return float(m.group(3)) * scale


def main():
    load0 = open("/proc/loadavg").read().strip()
    ex = exudyn_median()
    fb = flexbody_median()
    load1 = open("/proc/loadavg").read().strip()
    print(f"exudyn   flexible pendulum 10 el, 2000 steps: median {ex * 1e3:.1f} ms")
    print(f"flexbody flexible pendulum 10 el, 2000 steps: median {fb * 1e3:.1f} ms")
    print(f"ratio exudyn / flexbody = {ex / fb:.2f}")
    print(f"loadavg before: {load0}; after: {load1}")


if __name__ == "__main__":
    main()
