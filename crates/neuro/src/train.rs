//! Full-batch training of the [`MaskedNetwork`] with Adam or L-BFGS.
//!
//! Both optimizers work on the flat parameter vector; all buffers (the [`NetworkData`], the
//! optimizer state and the loss history) are allocated before the first epoch, so the epochs
//! themselves do not allocate. Training is deterministic: the same network, data and settings
//! give bit-identical weights.

use serde::{Deserialize, Serialize};

use crate::error::{NeuroError, Result};
use crate::network::{MaskedNetwork, NetworkData, TrainingSet, loss_and_gradient};

/// Adam (Kingma & Ba 2015) settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdamSettings {
    /// Step size. Default 1e-2.
    pub learning_rate: f64,
    /// First-moment decay. Default 0.9.
    pub beta1: f64,
    /// Second-moment decay. Default 0.999.
    pub beta2: f64,
    /// Denominator guard. Default 1e-8.
    pub epsilon: f64,
}

impl Default for AdamSettings {
    fn default() -> Self {
        Self {
            learning_rate: 1e-2,
            beta1: 0.9,
            beta2: 0.999,
            epsilon: 1e-8,
        }
    }
}

/// L-BFGS (Nocedal 1980) settings; the line search is backtracking with the Armijo condition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LbfgsSettings {
    /// Number of correction pairs kept. Default 10.
    pub memory: usize,
    /// Armijo sufficient-decrease constant. Default 1e-4.
    pub armijo: f64,
    /// Largest number of step halvings per line search. Default 40.
    pub max_backtracks: usize,
}

impl Default for LbfgsSettings {
    fn default() -> Self {
        Self {
            memory: 10,
            armijo: 1e-4,
            max_backtracks: 40,
        }
    }
}

/// The optimizer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Optimizer {
    /// Adam; one epoch = one gradient step.
    Adam(AdamSettings),
    /// L-BFGS; one epoch = one quasi-Newton iteration (one or more loss evaluations).
    Lbfgs(LbfgsSettings),
}

impl Default for Optimizer {
    fn default() -> Self {
        Optimizer::Lbfgs(LbfgsSettings::default())
    }
}

/// Training settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainSettings {
    /// Optimizer. Default L-BFGS.
    pub optimizer: Optimizer,
    /// Epoch limit. Default 200 (the paper's learning iterations).
    pub epochs: usize,
    /// L2 weight λ on the weights (not the biases). Default 0.
    pub l2: f64,
    /// Stop when the gradient's largest entry falls below this. Default 1e-12.
    pub grad_tol: f64,
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            optimizer: Optimizer::default(),
            epochs: 200,
            l2: 0.0,
            grad_tol: 1e-12,
        }
    }
}

impl TrainSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, value: f64, reason: &'static str| {
            Err(NeuroError::InvalidSetting {
                name,
                value: value.to_string(),
                reason,
            })
        };
        if !(self.l2 >= 0.0 && self.l2.is_finite()) {
            return bad("l2", self.l2, "must be finite and ≥ 0");
        }
        if self.grad_tol.is_nan() || self.grad_tol < 0.0 {
            return bad("grad_tol", self.grad_tol, "must be ≥ 0");
        }
        match self.optimizer {
            Optimizer::Adam(a) => {
                if !(a.learning_rate > 0.0 && a.learning_rate.is_finite()) {
                    return bad(
                        "adam.learning_rate",
                        a.learning_rate,
                        "must be finite and > 0",
                    );
                }
                if !(0.0..1.0).contains(&a.beta1) {
                    return bad("adam.beta1", a.beta1, "must be in [0, 1)");
                }
                if !(0.0..1.0).contains(&a.beta2) {
                    return bad("adam.beta2", a.beta2, "must be in [0, 1)");
                }
                if a.epsilon.is_nan() || a.epsilon <= 0.0 {
                    return bad("adam.epsilon", a.epsilon, "must be > 0");
                }
            }
            Optimizer::Lbfgs(l) => {
                if l.memory == 0 {
                    return bad("lbfgs.memory", 0.0, "must be ≥ 1");
                }
                if !(l.armijo > 0.0 && l.armijo < 1.0) {
                    return bad("lbfgs.armijo", l.armijo, "must be in (0, 1)");
                }
            }
        }
        Ok(())
    }
}

/// Why training stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrainStatus {
    /// The gradient fell below `grad_tol`.
    Converged,
    /// The epoch limit was reached.
    MaxEpochs,
    /// L-BFGS found no decreasing step even along the steepest descent: the loss is at its
    /// floor in floating point. The parameters are those of the last accepted step.
    LineSearchStalled,
}

/// Outcome of [`train`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Why training stopped.
    pub status: TrainStatus,
    /// Epochs done.
    pub epochs: usize,
    /// Loss evaluations (each with its gradient).
    pub evaluations: usize,
    /// Loss before the first epoch and after each epoch.
    pub loss_history: Vec<f64>,
    /// Final loss.
    pub final_loss: f64,
}

/// Trains `network` on `set` in place.
///
/// # Example
/// ```
/// use faer::Mat;
/// use neuro::{Activation, Connectivity, MaskedNetwork, TrainSettings, TrainingSet, train};
/// let c = Connectivity::from_pairs(2, 3, &[(0, 0), (0, 1), (1, 1), (1, 2)]).unwrap();
/// let teacher = MaskedNetwork::new(2, c.clone(), Activation::Tanh, Activation::Linear, 1).unwrap();
/// let x = Mat::from_fn(2, 50, |i, j| ((i + 1) as f64 * j as f64 * 0.1).sin());
/// let y = teacher.predict(x.as_ref()).unwrap();
/// let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
/// let mut student = MaskedNetwork::new(2, c, Activation::Tanh, Activation::Linear, 2).unwrap();
/// let report = train(&mut student, &set, &TrainSettings::default()).unwrap();
/// assert!(report.final_loss < 1e-3 * report.loss_history[0]);
/// ```
///
/// # Errors
/// Invalid settings, [`NeuroError::ShapeMismatch`] if `set` does not fit the network.
pub fn train(
    network: &mut MaskedNetwork,
    set: &TrainingSet,
    settings: &TrainSettings,
) -> Result<TrainReport> {
    settings.validate()?;
    network.check_set(set)?;
    let mut data = NetworkData::new(network, set.nframe());
    let mut x = network.params().to_vec();
    let report = match settings.optimizer {
        Optimizer::Adam(a) => adam(network, set, &mut data, settings, a, &mut x),
        Optimizer::Lbfgs(l) => lbfgs(network, set, &mut data, settings, l, &mut x),
    };
    network.set_params(&x)?;
    Ok(report)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn adam(
    net: &MaskedNetwork,
    set: &TrainingSet,
    data: &mut NetworkData,
    s: &TrainSettings,
    a: AdamSettings,
    x: &mut [f64],
) -> TrainReport {
    let n = x.len();
    let mut g = vec![0.0; n];
    let mut m = vec![0.0; n];
    let mut v = vec![0.0; n];
    let mut history = Vec::with_capacity(s.epochs + 1);
    let mut loss = loss_and_gradient(net, x, set, data, s.l2, &mut g);
    history.push(loss);
    let mut status = TrainStatus::MaxEpochs;
    let (mut b1t, mut b2t) = (1.0, 1.0);
    let mut epochs = 0;
    while epochs < s.epochs {
        if max_abs(&g) <= s.grad_tol {
            status = TrainStatus::Converged;
            break;
        }
        epochs += 1;
        b1t *= a.beta1;
        b2t *= a.beta2;
        let step = a.learning_rate * (1.0 - b2t).sqrt() / (1.0 - b1t);
        for i in 0..n {
            m[i] = a.beta1 * m[i] + (1.0 - a.beta1) * g[i];
            v[i] = a.beta2 * v[i] + (1.0 - a.beta2) * g[i] * g[i];
            x[i] -= step * m[i] / (v[i].sqrt() + a.epsilon);
        }
        loss = loss_and_gradient(net, x, set, data, s.l2, &mut g);
        history.push(loss);
    }
    TrainReport {
        status,
        epochs,
        evaluations: epochs + 1,
        loss_history: history,
        final_loss: loss,
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[allow(clippy::needless_range_loop)]
fn lbfgs(
    net: &MaskedNetwork,
    set: &TrainingSet,
    data: &mut NetworkData,
    s: &TrainSettings,
    l: LbfgsSettings,
    x: &mut [f64],
) -> TrainReport {
    let n = x.len();
    let mem = l.memory;
    let mut g = vec![0.0; n];
    let mut g_new = vec![0.0; n];
    let mut x_new = vec![0.0; n];
    let mut dir = vec![0.0; n];
    let mut s_hist = vec![0.0; mem * n];
    let mut y_hist = vec![0.0; mem * n];
    let mut rho = vec![0.0; mem];
    let mut alpha = vec![0.0; mem];
    let mut count = 0usize; // pairs stored
    let mut head = 0usize; // next slot
    let mut history = Vec::with_capacity(s.epochs + 1);
    let mut loss = loss_and_gradient(net, x, set, data, s.l2, &mut g);
    history.push(loss);
    let mut evaluations = 1;
    let mut status = TrainStatus::MaxEpochs;
    let mut epochs = 0;
    while epochs < s.epochs {
        if max_abs(&g) <= s.grad_tol {
            status = TrainStatus::Converged;
            break;
        }
        // two-loop recursion: dir = −H g
        dir.copy_from_slice(&g);
        for k in 0..count {
            let slot = (head + mem - 1 - k) % mem;
            let sk = &s_hist[slot * n..(slot + 1) * n];
            let yk = &y_hist[slot * n..(slot + 1) * n];
            alpha[slot] = rho[slot] * dot(sk, &dir);
            dir.iter_mut()
                .zip(yk)
                .for_each(|(d, &y)| *d -= alpha[slot] * y);
        }
        if count > 0 {
            let slot = (head + mem - 1) % mem;
            let sk = &s_hist[slot * n..(slot + 1) * n];
            let yk = &y_hist[slot * n..(slot + 1) * n];
            let gamma = dot(sk, yk) / dot(yk, yk);
            dir.iter_mut().for_each(|d| *d *= gamma);
        }
        for k in (0..count).rev() {
            let slot = (head + mem - 1 - k) % mem;
            let sk = &s_hist[slot * n..(slot + 1) * n];
            let yk = &y_hist[slot * n..(slot + 1) * n];
            let beta = rho[slot] * dot(yk, &dir);
            dir.iter_mut()
                .zip(sk)
                .for_each(|(d, &sv)| *d += (alpha[slot] - beta) * sv);
        }
        dir.iter_mut().for_each(|d| *d = -*d);
        let mut slope = dot(&g, &dir);
        if slope.is_nan() || slope >= 0.0 {
            // not a descent direction: restart from steepest descent
            count = 0;
            dir.iter_mut().zip(&g).for_each(|(d, &gv)| *d = -gv);
            slope = -dot(&g, &g);
        }
        // first step without curvature information: unit-length move
        let mut step = if count == 0 {
            (1.0 / max_abs(&g)).min(1.0)
        } else {
            1.0
        };

        // backtracking line search (Armijo)
        let mut accepted = false;
        let mut new_loss = loss;
        for _ in 0..=l.max_backtracks {
            x_new
                .iter_mut()
                .zip(x.iter())
                .zip(&dir)
                .for_each(|((xn, &xv), &d)| *xn = xv + step * d);
            new_loss = loss_and_gradient(net, &x_new, set, data, s.l2, &mut g_new);
            evaluations += 1;
            if new_loss.is_finite() && new_loss <= loss + l.armijo * step * slope {
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            if count == 0 {
                status = TrainStatus::LineSearchStalled;
                break;
            }
            // drop the curvature memory and retry along the gradient next epoch
            count = 0;
            continue;
        }
        epochs += 1;
        // curvature pair
        let slot = head;
        let (sy, yy) = {
            let sk = &mut s_hist[slot * n..(slot + 1) * n];
            let yk = &mut y_hist[slot * n..(slot + 1) * n];
            for i in 0..n {
                sk[i] = x_new[i] - x[i];
                yk[i] = g_new[i] - g[i];
            }
            (dot(sk, yk), dot(yk, yk))
        };
        if sy
            > 1e-12
                * yy.sqrt()
                * dot(
                    &s_hist[slot * n..(slot + 1) * n],
                    &s_hist[slot * n..(slot + 1) * n],
                )
                .sqrt()
            && sy > 0.0
        {
            rho[slot] = 1.0 / sy;
            head = (head + 1) % mem;
            count = (count + 1).min(mem);
        }
        x.copy_from_slice(&x_new);
        g.copy_from_slice(&g_new);
        loss = new_loss;
        history.push(loss);
    }
    TrainReport {
        status,
        epochs,
        evaluations,
        loss_history: history,
        final_loss: loss,
    }
}
