#!/usr/bin/env python3
"""Round trip of a `.sto` written by sinew's `Storage::write_sto` through OpenSim 4.6.

Reads assets/reference/motion/roundtrip_written_by_sinew.sto (regenerate it with
`SINEW_WRITE_MOTION_FIXTURES=1 cargo test -p musculoskeletal --test motion_storage`) with
`opensim.Storage` and with `opensim.TimeSeriesTable`, and writes the values each one read, with
17 significant digits, to roundtrip_read_by_opensim_{storage,table}.sto. The Rust test
`opensim_reads_our_sto_back` requires them to equal the written values bit for bit.
"""
import os

import opensim as osim

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "reference", "motion")
SRC = os.path.join(OUT, "roundtrip_written_by_sinew.sto")


def write(path, name, labels, times, rows, in_degrees):
    with open(path, "w") as f:
        f.write(f"{name}\nversion=1\nnRows={len(times)}\nnColumns={len(labels) + 1}\n")
        f.write(f"inDegrees={'yes' if in_degrees else 'no'}\n")
        f.write(f"generator=scripts/reference/motion_roundtrip.py with opensim {osim.__version__}\n")
        f.write("endheader\n" + "\t".join(["time"] + labels) + "\n")
        for t, r in zip(times, rows):
            f.write("\t".join(f"{v:.17g}" for v in [t] + r) + "\n")


sto = osim.Storage(SRC)
lab = sto.getColumnLabels()
labels = [lab.get(i) for i in range(1, lab.getSize())]
times, rows = [], []
for i in range(sto.getSize()):
    sv = sto.getStateVector(i)
    d = sv.getData()
    times.append(sv.getTime())
    rows.append([d.get(j) for j in range(d.getSize())])
write(os.path.join(OUT, "roundtrip_read_by_opensim_storage.sto"), "opensim.Storage", labels,
      times, rows, sto.isInDegrees())

table = osim.TimeSeriesTable(SRC)
labels = list(table.getColumnLabels())
times = list(table.getIndependentColumn())
mat = table.getMatrix()
rows = [[mat.getElt(i, j) for j in range(mat.ncol())] for i in range(mat.nrow())]
in_deg = table.getTableMetaDataAsString("inDegrees") == "yes"
write(os.path.join(OUT, "roundtrip_read_by_opensim_table.sto"), "opensim.TimeSeriesTable",
      labels, times, rows, in_deg)
print("Storage and TimeSeriesTable read", len(times), "rows,", len(labels), "columns")
