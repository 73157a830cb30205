#!/usr/bin/env python3
"""Reference fixture for study B's ICA reconstruction sweep (`apps::neuromuscular::ica`).

The reconstruction of a data matrix from all N components of an N-component FastICA is its
rank-N PCA projection (the ICA rotation does not change the whitened subspace). This script
computes that projection independently with numpy's SVD on the static-optimisation muscle
forces of gait2392 (assets/reference/so/gait2392_opensim46_force.sto, OpenSim 4.6; the 92
muscle columns, the reserve actuators FX..MZ dropped) and writes, per N:
  relative_frobenius = ||F - F_N||_F / ||F - mean||_F,
  mean_relative / max_relative = mean / max over wires of RMS_t(F_N - F) / max_t |F|,
and the numerical rank (numpy.linalg.matrix_rank of the centred matrix).

Output: assets/reference/neuromuscular/gait2392_so_pca_truncation.csv
Run:    /work/venvs/innerv/bin/python scripts/reference/neuromuscular_pca_truncation.py
"""
import os

import numpy as np

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
STO = os.path.join(ROOT, "assets", "reference", "so", "gait2392_opensim46_force.sto")
OUT = os.path.join(ROOT, "assets", "reference", "neuromuscular", "gait2392_so_pca_truncation.csv")
RESERVES = {"FX", "FY", "FZ", "MX", "MY", "MZ"}

with open(STO) as f:
    lines = f.read().splitlines()
start = next(i for i, l in enumerate(lines) if l.strip() == "endheader") + 1
labels = lines[start].split("\t")
rows = [list(map(float, l.split())) for l in lines[start + 1:] if l.strip()]
data = np.array(rows)
cols = [j for j, name in enumerate(labels) if name != "time" and name not in RESERVES]
F = data[:, cols].T  # wires x frames
p, n = F.shape
mean = F.mean(axis=1, keepdims=True)
Fc = F - mean
U, s, Vt = np.linalg.svd(Fc, full_matrices=False)
rank = int(np.linalg.matrix_rank(Fc))
peak = np.abs(F).max(axis=1)
norm = np.linalg.norm(Fc)
with open(OUT, "w") as out:
    out.write(f"# numpy {np.__version__}; {p} wires x {n} frames; numerical rank {rank}\n")
    out.write("n_components,relative_frobenius,mean_relative,max_relative\n")
    for k in [1, 2, 5, 10, 20, 40, 60, 80, rank]:
        Fk = mean + (U[:, :k] * s[:k]) @ Vt[:k]
        rel = np.sqrt(((Fk - F) ** 2).mean(axis=1)) / peak
        out.write(f"{k},{np.linalg.norm(F - Fk) / norm:.12e},{rel.mean():.12e},{rel.max():.12e}\n")
print(f"wrote {OUT}: {p} wires x {n} frames, rank {rank}")
