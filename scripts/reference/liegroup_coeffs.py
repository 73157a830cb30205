#!/usr/bin/env python3
"""High-precision golden values of the SO(3)/SE(3) Jacobian coefficient functions.

Writes assets/reference/liegroup/coeffs.csv: for each double-precision angle theta (printed
with repr, so the exact binary value is what was evaluated), the coefficients

  a  = (1 - cos t)/t^2            b  = (t - sin t)/t^3
  c  = 1/t^2 - cot(t/2)/(2 t)     q1 = (t^2 + 2 cos t - 2)/(2 t^4)
  q2 = (2 t - 3 sin t + t cos t)/(2 t^5)

computed with mpmath at 120 decimal digits and rounded to 21 significant digits.
Also prints the Taylor coefficients (in x = t^2) used by crates/liegroup/src/coeffs.rs.

Usage: python scripts/reference/liegroup_coeffs.py   (needs `pip install mpmath`)
"""
import math
import os
import random

import mpmath as mp

mp.mp.dps = 120


def coeffs(t):
    t = mp.mpf(t)
    s, c = mp.sin(t), mp.cos(t)
    a = (1 - c) / t**2
    b = (t - s) / t**3
    cc = 1 / t**2 - mp.cot(t / 2) / (2 * t)
    q1 = (t**2 + 2 * c - 2) / (2 * t**4)
    q2 = (2 * t - 3 * s + t * c) / (2 * t**5)
    return a, b, cc, q1, q2


def series():
    """Exact Taylor coefficients in x = theta^2, as 17-digit decimal literals."""
    f = mp.factorial
    a = [(-1) ** k / f(2 * k + 2) for k in range(16)]
    b = [(-1) ** k / f(2 * k + 3) for k in range(16)]
    c = [(-1) ** (n + 1) * mp.bernoulli(2 * n) / f(2 * n) for n in range(1, 30)]
    q1 = [(-1) ** j / f(2 * j + 4) for j in range(16)]
    q2 = [(-1) ** j * (j + 1) / f(2 * j + 5) for j in range(16)]
    return dict(a=a, b=b, c=c, q1=q1, q2=q2)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = os.path.join(here, "..", "..", "assets", "reference", "liegroup", "coeffs.csv")
    rng = random.Random(20261213)
    thetas = set()
    # log-spaced over [1e-8, 1], uniform over [1, pi], and the edge points
    for i in range(700):
        thetas.add(10 ** (-8 + 8 * i / 699))
    for i in range(300):
        thetas.add(1 + (math.pi - 1) * i / 299)
    for _ in range(200):
        thetas.add(10 ** rng.uniform(-8, math.log10(math.pi)))
    thetas |= {1e-8, 1e-4, 1e-2, 0.1, 1.0, 2.0, 3.0, math.pi - 1e-6, math.pi - 1e-9, math.pi}
    with open(out + ".tmp", "w") as fh:
        fh.write("theta,a,b,c,q1,q2\n")
        for t in sorted(thetas):
            vals = coeffs(t)
            fh.write(repr(t) + "," + ",".join(mp.nstr(v, 21, min_fixed=-1, max_fixed=-1) for v in vals) + "\n")
    os.replace(out + ".tmp", out)
    for name, cs in series().items():
        print(name, "=", "[" + ", ".join(mp.nstr(v, 17, min_fixed=-1, max_fixed=-1) for v in cs) + "]")


if __name__ == "__main__":
    main()
