//! Deterministic, physically shaped sample instances for tests, benchmarks and the HiGHS
//! fixtures.
//!
//! Every number comes from [`SplitMix64`] and plain `+ − × /` in a fixed order, so
//! `scripts/reference/optim_tension_highs.py` rebuilds bit-identical instances in Python
//! (no transcendental functions, whose last bit could differ between libms).
//!
//! **Tension instance** `tension_instance(seed, nwire, ndof)` (`ndof ≥ 7`; DOFs 0–5 are the
//! root and carry no wire), for each wire j in order, drawing uniforms u ∈ [0, 1):
//! 1. `span = min(1 + ⌊6u⌋, ndof − 6)` consecutive DOFs,
//! 2. `start = 6 + ⌊u·(ndof − 6 − span + 1)⌋`,
//! 3. one moment arm `0.05·(2u − 1)` m per spanned DOF, in DOF order,
//! 4. `f_max = 100 + 2900u` N, 5. activation `0.3u`, 6. `f* = 0.05·f_max·u` N;
//!
//! then `τ' = R·(activation·f_max)` (accumulated wire by wire, DOF by DOF) and, drawn last,
//! a root residual `τ'_i = 2u − 1` N·m for i = 0..5 that no wire can balance. Groups:
//! the wires sharing a start DOF (increasing DOF, members increasing), groups of one dropped.
//! Weights: `a_s = 100` per N·m, `a_f = 1/f_max` per N, `a_m = 1e-3` per N.
//!
//! **Static-optimisation instance** `static_opt_instance(seed, ndof, nmuscle)`: the same
//! wire recipe on DOFs 6.. (moment arms, `F_act = f_max`, `F_pas = 0.02·f_max·u`), plus one
//! reserve per root DOF 0–5 (optimal force 100, unbounded, weight 1), and τ from
//! activations `0.3u` plus root torques `20·(2u − 1)`.
//!
//! **Eye-size instance** `static_opt_eye_instance(seed)`: 3 DOFs, 6 muscles in antagonist
//! pairs (pair k pulls DOF k with arms ±(0.010 + 0.003u) m, cross arms 0.003·(2u − 1) m),
//! `F_act = 50 + 100u` N, `F_pas = 2u` N, τ = 0.4·(2u − 1) N·m per DOF, activations in
//! [0.01, 1], no reserves — the shape of the eye study's static optimisation.

use crate::matrix::SparseMatrix;
use crate::static_opt::{Reserve, StaticOptFrame, StaticOptModel};
use crate::tension::{TensionFrame, TensionModel};

/// The SplitMix64 generator (Steele, Lea, Flood 2014), as in `java.util.SplittableRandom`.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits times 2⁻⁵³.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

struct Wires {
    matrix: SparseMatrix,
    start: Vec<usize>,
    f_max: Vec<f64>,
    activation: Vec<f64>,
    extra: Vec<f64>,
}

fn wires(rng: &mut SplitMix64, nwire: usize, ndof: usize, extra_scale_by_fmax: f64) -> Wires {
    let nfree = ndof.saturating_sub(6).max(1);
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    let (mut start, mut f_max, mut activation, mut extra) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..nwire {
        let span = (1 + (6.0 * rng.uniform()) as usize).min(nfree);
        let s = 6 + (rng.uniform() * (nfree - span + 1) as f64) as usize;
        for d in s..s + span {
            rowval.push(d);
            nzval.push(0.05 * (2.0 * rng.uniform() - 1.0));
        }
        colptr.push(rowval.len());
        start.push(s);
        let fm = 100.0 + 2900.0 * rng.uniform();
        f_max.push(fm);
        activation.push(0.3 * rng.uniform());
        extra.push(extra_scale_by_fmax * fm * rng.uniform());
    }
    Wires {
        matrix: SparseMatrix {
            nrows: ndof,
            ncols: nwire,
            colptr,
            rowval,
            nzval,
        },
        start,
        f_max,
        activation,
        extra,
    }
}

fn torque(w: &Wires, ndof: usize) -> Vec<f64> {
    let mut tau = vec![0.0; ndof];
    for j in 0..w.matrix.ncols {
        let f = w.activation[j] * w.f_max[j];
        for (d, r) in w.matrix.column(j) {
            tau[d] += r * f;
        }
    }
    tau
}

/// The tension model and frame of the recipe above (`ndof ≥ 7`, smaller values are raised
/// to 7).
pub fn tension_instance(seed: u64, nwire: usize, ndof: usize) -> (TensionModel, TensionFrame) {
    let ndof = ndof.max(7);
    let mut rng = SplitMix64(seed);
    let w = wires(&mut rng, nwire, ndof, 0.05);
    let mut tau = torque(&w, ndof);
    for t in tau.iter_mut().take(6) {
        *t = 2.0 * rng.uniform() - 1.0;
    }
    let mut groups = Vec::new();
    for d in 6..ndof {
        let g: Vec<usize> = (0..nwire).filter(|&j| w.start[j] == d).collect();
        if g.len() >= 2 {
            groups.push(g);
        }
    }
    let k = groups.iter().map(Vec::len).sum();
    let model = TensionModel {
        ndof,
        nwire,
        groups,
        a_s: vec![100.0; ndof],
        a_f: w.f_max.iter().map(|f| 1.0 / f).collect(),
        a_m: vec![1e-3; k],
    };
    let frame = TensionFrame {
        moment_arms: w.matrix,
        tau,
        f_max: w.f_max,
        f_star: w.extra,
    };
    (model, frame)
}

/// The static-optimisation model and frame of the recipe above, with 6 root reserves.
pub fn static_opt_instance(
    seed: u64,
    ndof: usize,
    nmuscle: usize,
) -> (StaticOptModel, StaticOptFrame) {
    let ndof = ndof.max(7);
    let mut rng = SplitMix64(seed);
    let w = wires(&mut rng, nmuscle, ndof, 0.02);
    let mut tau = torque(&w, ndof);
    // passive forces add to the required torque so that the activations stay those drawn
    for j in 0..nmuscle {
        for (d, r) in w.matrix.column(j) {
            tau[d] += r * w.extra[j];
        }
    }
    for t in tau.iter_mut().take(6) {
        *t = 20.0 * (2.0 * rng.uniform() - 1.0);
    }
    let mut model = StaticOptModel::new(ndof, nmuscle);
    model.reserves = (0..6).map(|d| Reserve::new(d, 100.0)).collect();
    let frame = StaticOptFrame {
        moment_arms: w.matrix,
        active_force: w.f_max,
        passive_force: w.extra,
        generalized_forces: tau,
        reserve_arms: None,
    };
    (model, frame)
}

/// The eye-size static-optimisation instance of the recipe above.
pub fn static_opt_eye_instance(seed: u64) -> (StaticOptModel, StaticOptFrame) {
    let mut rng = SplitMix64(seed);
    let mut arms = [0.0; 18];
    for dof in 0..3 {
        for m in 0..6 {
            let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
            arms[dof * 6 + m] = if m / 2 == dof {
                sign * (0.010 + 0.003 * rng.uniform())
            } else {
                0.003 * (2.0 * rng.uniform() - 1.0)
            };
        }
    }
    let mut model = StaticOptModel::new(3, 6);
    model.min_activation = vec![0.01; 6];
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for m in 0..6 {
        for dof in 0..3 {
            rowval.push(dof);
            nzval.push(arms[dof * 6 + m]);
        }
        colptr.push(rowval.len());
    }
    let frame = StaticOptFrame {
        moment_arms: SparseMatrix {
            nrows: 3,
            ncols: 6,
            colptr,
            rowval,
            nzval,
        },
        active_force: (0..6).map(|_| 50.0 + 100.0 * rng.uniform()).collect(),
        passive_force: (0..6).map(|_| 2.0 * rng.uniform()).collect(),
        generalized_forces: (0..3).map(|_| 0.4 * (2.0 * rng.uniform() - 1.0)).collect(),
        reserve_arms: None,
    };
    (model, frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // first outputs for seed 0 (java.util.SplittableRandom / Vigna's splitmix64.c)
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn instances_are_valid() {
        let (m, f) = tension_instance(1, 100, 30);
        m.validate().unwrap();
        f.validate(&m).unwrap();
        assert!(f.tau[..6].iter().all(|t| t.abs() <= 1.0));
        let (m, f) = static_opt_instance(2, 23, 92);
        m.validate().unwrap();
        f.validate(&m).unwrap();
        let (m, f) = static_opt_eye_instance(3);
        m.validate().unwrap();
        f.validate(&m).unwrap();
    }
}
