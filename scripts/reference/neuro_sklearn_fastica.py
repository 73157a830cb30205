#!/usr/bin/env python3
"""Reference fixture for `neuro`'s FastICA: scikit-learn's FastICA on a fixed input.

Writes assets/reference/neuro/sklearn_fastica.json with
  - the data X (channels x frames), the true mixing A, the initial matrix w_init;
  - sklearn's whitened input X1 (top level) and, per case, the rotation W that sklearn's own
    `_ica_par` / `_ica_def` compute on X1 from w_init (the "same whitened input" check);
  - per case, the full-pipeline outputs of `FastICA(whiten='unit-variance', w_init=...)`:
    mean_, whitening_, components_, mixing_, sources (components x frames), n_iter_;
  - an Amari-index check matrix P with its normalised Amari index computed here.

Run:  /work/venvs/neuro/bin/python scripts/reference/neuro_sklearn_fastica.py
(scikit-learn 1.9.1, numpy; the versions used are recorded in the fixture).
"""
import json
import os
import sys

import numpy as np
import sklearn
from sklearn.decomposition import FastICA
from sklearn.decomposition import _fastica as fi

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "reference", "neuro", "sklearn_fastica.json")

rng = np.random.default_rng(20261213)
p, k, n = 8, 6, 500
t = np.arange(n)
S = np.vstack([
    rng.laplace(size=n),
    rng.uniform(-1, 1, size=n),
    np.sign(np.sin(0.07 * t)) + 0.1 * rng.normal(size=n),
    ((0.013 * t) % 1.0) - 0.5,
    rng.standard_t(5, size=n),
    rng.exponential(size=n) - 1.0,
])
A = rng.normal(size=(p, k))
X = A @ S + 0.01 * rng.normal(size=(p, n)) + rng.normal(size=(p, 1))  # channels x frames, with offsets
w_init = rng.normal(size=(k, k))

cases = [
    ("parallel", "logcosh"),
    ("parallel", "exp"),
    ("parallel", "cube"),
    ("deflation", "logcosh"),
    ("deflation", "exp"),
]
TOL, MAX_ITER = 1e-12, 2000


def amari(P):
    P = np.abs(P)
    m = P.shape[0]
    r = (P / P.max(axis=1, keepdims=True)).sum(axis=1) - 1
    c = (P / P.max(axis=0, keepdims=True)).sum(axis=0) - 1
    return (r.sum() + c.sum()) / (2 * m * (m - 1))


out = {
    "generator": "scripts/reference/neuro_sklearn_fastica.py",
    "sklearn_version": sklearn.__version__,
    "numpy_version": np.__version__,
    "tol": TOL,
    "max_iter": MAX_ITER,
    "channels": p,
    "components": k,
    "frames": n,
    "x": X.tolist(),
    "true_mixing": A.tolist(),
    "w_init": w_init.tolist(),
    "cases": [],
}

for algorithm, fun in cases:
    ica = FastICA(n_components=k, algorithm=algorithm, fun=fun, whiten="unit-variance",
                  whiten_solver="svd", w_init=w_init, tol=TOL, max_iter=MAX_ITER)
    S_hat = ica.fit_transform(X.T).T  # components x frames
    # the whitened input exactly as sklearn builds it, and the rotation on it
    XT = X - X.mean(axis=1, keepdims=True)
    X1 = ica.whitening_ @ XT * np.sqrt(n)
    g = {"logcosh": fi._logcosh, "exp": fi._exp, "cube": fi._cube}[fun]
    run = fi._ica_par if algorithm == "parallel" else fi._ica_def
    W, n_iter_w = run(X1, tol=TOL, g=g, fun_args={}, max_iter=MAX_ITER, w_init=w_init)
    case = {
        "algorithm": algorithm,
        "fun": fun,
        "n_iter": int(np.max(ica.n_iter_)) if np.ndim(ica.n_iter_) else int(ica.n_iter_),
        "mean": ica.mean_.tolist(),
        "whitening": ica.whitening_.tolist(),
        "components": ica.components_.tolist(),
        "mixing": ica.mixing_.tolist(),
        "sources": S_hat.tolist(),
        "rotation": W.tolist(),
        "rotation_n_iter": [int(x) for x in np.atleast_1d(n_iter_w)],
        "amari_vs_true": float(amari(ica.components_ @ A)),
    }
    if "whitened" not in out:
        out["whitened"] = X1.tolist()  # identical for every case (whitening does not depend on the algorithm)
    out["cases"].append(case)
    print(f"{algorithm:9s} {fun:7s}: n_iter {case['n_iter']}, Amari vs true {case['amari_vs_true']:.4f}", file=sys.stderr)

P = rng.normal(size=(5, 5))
P[np.arange(5), np.array([2, 0, 4, 1, 3])] += 6.0
out["amari_check"] = {"p": P.tolist(), "amari": float(amari(P))}

os.makedirs(os.path.dirname(OUT), exist_ok=True)
with open(OUT, "w") as f:
    json.dump(out, f)
print(f"wrote {os.path.normpath(OUT)} ({os.path.getsize(OUT)} bytes)", file=sys.stderr)
