#!/usr/bin/env python3
"""HiGHS reference objectives for the relaxed tension LP (and its QP variant) of the `optim` crate.

Writes assets/reference/optim/tension_highs.json.

The instances are NOT stored: they are rebuilt here bit-for-bit with the seed-free recipe of
crates/optim/src/sample.rs (SplitMix64 + plain arithmetic; see the module docs there), and the
JSON records checksums of the data so that the Rust test can prove it solved the same instance.

The LP is built *literally as written in the study-B paper / MISSION.md*, in the paper's sign
convention (tensions are pulls, f <= 0; J^T = -R where R is our moment-arm matrix; f_max <= 0;
f* <= 0), with explicit delta >= 0 (as column bounds):

    min  a_s.d_s + a_f.d_f + a_m.d_m
    s.t. -d_s <= tau' - J^T f <= d_s,   -d_f <= f - f* <= d_f,   f_max <= f <= 0,
         -d_m <= E_G f <= d_m  (row k of group m: mean(f_G) - f_k),   d >= 0

The Rust side solves the same problem in its own sign convention (0 <= f <= f_max) without the
implied d >= 0 rows, with clarabel. The QP variant (sum of squares of the same residuals,
0 <= f <= f_max) is solved with HiGHS's QP solver (passHessian).

Usage (from the repository root):

    python3 -m venv /work/venvs/optim && /work/venvs/optim/bin/pip install highspy numpy scipy
    /work/venvs/optim/bin/python scripts/reference/optim_tension_highs.py
"""

import json
import os
import time

import highspy
import numpy as np
import scipy.sparse as sp

MASK = (1 << 64) - 1


class SplitMix64:
    def __init__(self, seed):
        self.state = seed & MASK

    def next_u64(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self):
        return float(self.next_u64() >> 11) * (1.0 / 9007199254740992.0)


def tension_instance(seed, nwire, ndof):
    """Mirror of optim::sample::tension_instance (same draws, same order, same arithmetic)."""
    ndof = max(ndof, 7)
    rng = SplitMix64(seed)
    nfree = max(ndof - 6, 1)
    cols = []  # per wire: list of (dof, arm)
    start, f_max, act, f_star = [], [], [], []
    for _ in range(nwire):
        span = min(1 + int(6.0 * rng.uniform()), nfree)
        s = 6 + int(rng.uniform() * float(nfree - span + 1))
        col = []
        for d in range(s, s + span):
            col.append((d, 0.05 * (2.0 * rng.uniform() - 1.0)))
        cols.append(col)
        start.append(s)
        fm = 100.0 + 2900.0 * rng.uniform()
        f_max.append(fm)
        act.append(0.3 * rng.uniform())
        f_star.append(0.05 * fm * rng.uniform())
    tau = [0.0] * ndof
    for j in range(nwire):
        f = act[j] * f_max[j]
        for d, r in cols[j]:
            tau[d] += r * f
    for i in range(6):
        tau[i] = 1.0 * (2.0 * rng.uniform() - 1.0)
    groups = []
    for d in range(6, ndof):
        g = [j for j in range(nwire) if start[j] == d]
        if len(g) >= 2:
            groups.append(g)
    k = sum(len(g) for g in groups)
    return dict(
        ndof=ndof, nwire=nwire, cols=cols, tau=tau, f_max=f_max, f_star=f_star, groups=groups,
        a_s=[100.0] * ndof, a_f=[1.0 / f for f in f_max], a_m=[1e-3] * k,
    )


def checksums(inst):
    arms = [r for col in inst["cols"] for _, r in col]
    return dict(
        nnz=len(arms),
        sum_arms=float(sum(arms)),
        sum_abs_arms=float(sum(abs(r) for r in arms)),
        sum_tau=float(sum(inst["tau"])),
        sum_f_max=float(sum(inst["f_max"])),
        sum_f_star=float(sum(inst["f_star"])),
        ngroups=len(inst["groups"]),
        group_rows=len(inst["a_m"]),
    )


def moment_arms(inst):
    rows, cols, vals = [], [], []
    for j, col in enumerate(inst["cols"]):
        for d, r in col:
            rows.append(d)
            cols.append(j)
            vals.append(r)
    return sp.csr_matrix((vals, (rows, cols)), shape=(inst["ndof"], inst["nwire"]))


def group_matrix(inst):
    rows, cols, vals = [], [], []
    r = 0
    for g in inst["groups"]:
        inv = 1.0 / len(g)
        for k in range(len(g)):
            for i, w in enumerate(g):
                rows.append(r)
                cols.append(w)
                vals.append(inv - 1.0 if i == k else inv)
            r += 1
    return sp.csr_matrix((vals, (rows, cols)), shape=(r, inst["nwire"]))


def solve_lp_paper_convention(inst, tight=True):
    """The LP as written, f <= 0. Variables x = [f (M), d_s (N), d_f (M), d_m (K)]."""
    n, m = inst["ndof"], inst["nwire"]
    R = moment_arms(inst)
    Jt = -R  # J^T in the paper's convention
    E = group_matrix(inst)
    k = E.shape[0]
    tau = np.array(inst["tau"])
    fmax_p = -np.array(inst["f_max"])
    fstar_p = -np.array(inst["f_star"])
    I_n, I_m, I_k = sp.identity(n), sp.identity(m), sp.identity(k)
    Z = lambda r, c: sp.csr_matrix((r, c))
    # rows written as  lo <= A x <= hi :
    #  tau' - J^T f <= d_s   ->  -J^T f - d_s <= -tau'   and  -d_s <= tau' - J^T f -> J^T f - d_s <= tau'
    #  f - f* <= d_f  and  -(f - f*) <= d_f
    #  E f - d_m <= 0  and  -E f - d_m <= 0
    A = sp.vstack([
        sp.hstack([-Jt, -I_n, Z(n, m), Z(n, k)]),
        sp.hstack([Jt, -I_n, Z(n, m), Z(n, k)]),
        sp.hstack([I_m, Z(m, n), -I_m, Z(m, k)]),
        sp.hstack([-I_m, Z(m, n), -I_m, Z(m, k)]),
        sp.hstack([E, Z(k, n), Z(k, m), -I_k]),
        sp.hstack([-E, Z(k, n), Z(k, m), -I_k]),
    ]).tocsc()
    hi = np.concatenate([-tau, tau, fstar_p, -fstar_p, np.zeros(k), np.zeros(k)])
    lo = np.full(hi.shape, -highspy.kHighsInf)
    c = np.concatenate([np.zeros(m), inst["a_s"], inst["a_f"], inst["a_m"]])
    col_lo = np.concatenate([fmax_p, np.zeros(n + m + k)])
    col_hi = np.concatenate([np.zeros(m), np.full(n + m + k, highspy.kHighsInf)])
    return run_highs(c, col_lo, col_hi, A, lo, hi, None, tight)


def solve_lp_sparse(inst, tight=False):
    """The same LP in the sparse form the Rust crate passes to clarabel (our convention,
    0 <= f <= f_max): x = [f (M), d_s (N), d_f (M), d_m (K), fbar (G), e (N)] with
    R f + e = tau', |e| <= d_s, |f - f*| <= d_f, fbar_g = mean(f_G), |fbar_g - f_k| <= d_m."""
    n, m = inst["ndof"], inst["nwire"]
    R = moment_arms(inst)
    groups = inst["groups"]
    k, G = len(inst["a_m"]), len(groups)
    # group-mean rows (G) and member rows (K) over [f, fbar]
    mr, mc, mv = [], [], []
    er, ec, ev = [], [], []
    r = 0
    for g, members in enumerate(groups):
        mr.append(g); mc.append(m + g); mv.append(1.0)
        for w in members:
            mr.append(g); mc.append(w); mv.append(-1.0 / len(members))
            er += [r, r]; ec += [m + g, w]; ev += [1.0, -1.0]
            r += 1
    Mean = sp.csr_matrix((mv, (mr, mc)), shape=(G, m + G))
    Emem = sp.csr_matrix((ev, (er, ec)), shape=(k, m + G))
    Z = lambda a, b: sp.csr_matrix((a, b))
    I_n, I_m, I_k = sp.identity(n), sp.identity(m), sp.identity(k)
    nv = 2 * m + n + k + G + n

    def row(f_part, ds=None, df=None, dm=None, fbar=None, e=None, rows=0):
        blocks = [f_part if f_part is not None else Z(rows, m),
                  ds if ds is not None else Z(rows, n),
                  df if df is not None else Z(rows, m),
                  dm if dm is not None else Z(rows, k),
                  fbar if fbar is not None else Z(rows, G),
                  e if e is not None else Z(rows, n)]
        return sp.hstack(blocks)

    A = sp.vstack([
        row(R, e=I_n, rows=n),                                  # R f + e = tau'
        row(None, ds=-I_n, e=I_n, rows=n),                      # e - d_s <= 0
        row(None, ds=-I_n, e=-I_n, rows=n),                     # -e - d_s <= 0
        row(I_m, df=-I_m, rows=m),                              # f - d_f <= f*
        row(-I_m, df=-I_m, rows=m),                             # -f - d_f <= -f*
        row(Mean[:, :m], fbar=Mean[:, m:], rows=G),             # fbar - mean = 0
        row(Emem[:, :m], dm=-I_k, fbar=Emem[:, m:], rows=k),    # fbar - f_k - d_m <= 0
        row(-Emem[:, :m], dm=-I_k, fbar=-Emem[:, m:], rows=k),  # -(fbar - f_k) - d_m <= 0
    ]).tocsc()
    inf = highspy.kHighsInf
    tau = np.array(inst["tau"]); fstar = np.array(inst["f_star"])
    lo = np.concatenate([tau, np.full(2 * n, -inf), np.full(2 * m, -inf), np.zeros(G), np.full(2 * k, -inf)])
    hi = np.concatenate([tau, np.zeros(2 * n), fstar, -fstar, np.zeros(G), np.zeros(2 * k)])
    c = np.concatenate([np.zeros(m), inst["a_s"], inst["a_f"], inst["a_m"], np.zeros(G + n)])
    col_lo = np.concatenate([np.zeros(m), np.zeros(n + m + k), np.full(G + n, -inf)])
    col_hi = np.concatenate([np.array(inst["f_max"]), np.full(n + m + k + G + n, inf)])
    assert A.shape[1] == nv
    return run_highs(c, col_lo, col_hi, A, lo, hi, None, tight)


def solve_qp(inst):
    """Sum-of-squares variant, our convention. x = [f (M), e_s (N), e_m (K)]."""
    n, m = inst["ndof"], inst["nwire"]
    R = moment_arms(inst)
    E = group_matrix(inst)
    k = E.shape[0]
    tau = np.array(inst["tau"])
    a_f = np.array(inst["a_f"])
    fstar = np.array(inst["f_star"])
    Z = lambda r, c: sp.csr_matrix((r, c))
    A = sp.vstack([
        sp.hstack([R, sp.identity(n), Z(n, k)]),
        sp.hstack([E, Z(k, n), -sp.identity(k)]),
    ]).tocsc()
    lo = np.concatenate([tau, np.zeros(k)])
    hi = lo.copy()
    # HiGHS minimises c.x + 1/2 x.Q x
    q_diag = 2.0 * np.concatenate([a_f, inst["a_s"], inst["a_m"]])
    c = np.concatenate([-2.0 * a_f * fstar, np.zeros(n + k)])
    const = float(np.sum(a_f * fstar * fstar))
    col_lo = np.concatenate([np.zeros(m), np.full(n + k, -highspy.kHighsInf)])
    col_hi = np.concatenate([np.array(inst["f_max"]), np.full(n + k, highspy.kHighsInf)])
    obj, status, secs, x = run_highs(c, col_lo, col_hi, A, lo, hi, q_diag)
    return obj + const, status, secs, x


def run_highs(c, col_lo, col_hi, A, row_lo, row_hi, q_diag, tight=True):
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    if tight:
        h.setOptionValue("primal_feasibility_tolerance", 1e-10)
        h.setOptionValue("dual_feasibility_tolerance", 1e-10)
    lp = highspy.HighsLp()
    lp.num_col_ = len(c)
    lp.num_row_ = A.shape[0]
    lp.col_cost_ = np.asarray(c, dtype=float)
    lp.col_lower_ = np.asarray(col_lo, dtype=float)
    lp.col_upper_ = np.asarray(col_hi, dtype=float)
    lp.row_lower_ = np.asarray(row_lo, dtype=float)
    lp.row_upper_ = np.asarray(row_hi, dtype=float)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = A.indices.astype(np.int32)
    lp.a_matrix_.value_ = A.data.astype(float)
    t0 = time.perf_counter()
    h.passModel(lp)
    if q_diag is not None:
        nq = len(q_diag)
        h.passHessian(nq, nq, highspy.HessianFormat.kTriangular, np.arange(nq + 1, dtype=np.int32),
                      np.arange(nq, dtype=np.int32), np.asarray(q_diag, dtype=float))
    h.run()
    secs = time.perf_counter() - t0
    status = h.modelStatusToString(h.getModelStatus())
    obj = h.getInfo().objective_function_value
    x = list(h.getSolution().col_value)
    return obj, status, secs, x


INSTANCES = [
    # name, seed, nwire, ndof
    ("small", 11, 8, 9),
    ("wires100", 12, 100, 30),
    ("wires1190", 13, 1190, 155),
]


def main():
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out_dir = os.path.join(root, "assets", "reference", "optim")
    os.makedirs(out_dir, exist_ok=True)
    # SplitMix64 reference values (seed 0), also asserted in Rust
    r = SplitMix64(0)
    assert r.next_u64() == 0xE220A8397B1DCDAF and r.next_u64() == 0x6E789E6AA1B965F4
    records = []
    for name, seed, nwire, ndof in INSTANCES:
        inst = tension_instance(seed, nwire, ndof)
        lp_obj, lp_status, lp_secs, _ = solve_lp_paper_convention(inst)
        qp_obj, qp_status, qp_secs, _ = solve_qp(inst)
        assert lp_status == "Optimal" and qp_status == "Optimal", (lp_status, qp_status)
        rec = dict(name=name, seed=seed, nwire=nwire, ndof=ndof, checksums=checksums(inst),
                   lp_objective=lp_obj, qp_objective=qp_obj)
        records.append(rec)
        print(f"{name}: LP {lp_obj:.12g} ({lp_secs*1e3:.1f} ms), QP {qp_obj:.12g} ({qp_secs*1e3:.1f} ms)")
    doc = dict(
        generator="scripts/reference/optim_tension_highs.py",
        recipe="crates/optim/src/sample.rs (tension_instance)",
        solver=f"HiGHS {highspy.Highs().version()} via highspy (simplex for the LP, QP solver for the QP), "
               "primal/dual feasibility tolerance 1e-10",
        convention="LP built in the paper's sign convention (f <= 0, J^T = -R) with explicit delta >= 0",
        instances=records,
    )
    with open(os.path.join(out_dir, "tension_highs.json"), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
