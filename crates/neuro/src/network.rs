//! The anatomically masked three-layer network of study B.
//!
//! Input layer: the N_ICA independent signals `x` (n_in). Middle layer: one neuron per spinal
//! ramus, fully connected to the input, `h = σ₁(W₁ x + b₁)` (n_mid). Output layer: one neuron
//! per wire, connected only to the rami that innervate it (the connectivity `C`),
//! `y = σ₂((C ⊙ W₂) h + b₂)` (n_out). Only the allowed middle→output weights are stored, so a
//! forbidden weight is structurally zero and cannot drift.
//!
//! The loss over T frames is `L = Σ (y − t)² / (2 T n_out) + λ/2 (‖W₁‖² + ‖W₂‖²)`.
//! Model/Data split: [`MaskedNetwork`] holds structure and parameters, [`NetworkData`] all
//! per-frame buffers, sized once for a [`TrainingSet`].

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, get_global_parallelism};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::elementwise;
use serde::{Deserialize, Serialize};

use crate::connectivity::Connectivity;
use crate::error::{NeuroError, Result};
use crate::linalg::{check_finite, check_shape};
use crate::metrics::ChannelErrors;

/// Neuron activation function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Activation {
    /// `σ(u) = u`.
    Linear,
    /// `σ(u) = tanh u`. Default.
    #[default]
    Tanh,
    /// `σ(u) = 1/(1 + e^{−u})`.
    Sigmoid,
}

impl Activation {
    /// `u ← σ(u)` element-wise (vectorised kernels, see `crate::elementwise`).
    #[inline]
    fn apply_in_place(self, u: &mut [f64]) {
        match self {
            Activation::Linear => {}
            Activation::Tanh => elementwise::tanh_in_place(u),
            Activation::Sigmoid => elementwise::sigmoid_in_place(u),
        }
    }

    /// Derivative expressed through the output `a = σ(u)`.
    #[inline]
    fn derivative_from_output(self, a: f64) -> f64 {
        match self {
            Activation::Linear => 1.0,
            Activation::Tanh => 1.0 - a * a,
            Activation::Sigmoid => a * (1.0 - a),
        }
    }
}

/// The masked network: structure and parameters.
///
/// Parameter vector layout (length [`MaskedNetwork::nparam`]):
/// `[W₁ᵀ (n_in × n_mid, column-major: entry (input i, ramus r) at i + r·n_in) | b₁ (n_mid) |
/// W₂ allowed entries (nnz, in [`Connectivity`] entry order) | b₂ (n_out)]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaskedNetwork {
    ninput: usize,
    connectivity: Connectivity,
    /// Activation of the middle (ramus) layer.
    pub hidden_activation: Activation,
    /// Activation of the output (wire) layer.
    pub output_activation: Activation,
    params: Vec<f64>,
}

impl MaskedNetwork {
    /// A network with `ninput` inputs and the rami/wires of `connectivity`, weights drawn
    /// uniformly with variance 1/fan-in (LeCun) from `seed`, biases zero.
    ///
    /// ```
    /// use neuro::{Activation, Connectivity, MaskedNetwork};
    /// let c = Connectivity::from_pairs(2, 3, &[(0, 0), (0, 1), (1, 2)]).unwrap();
    /// let net = MaskedNetwork::new(4, c, Activation::Tanh, Activation::Linear, 7).unwrap();
    /// assert_eq!(net.nparam(), 4 * 2 + 2 + 3 + 3);
    /// assert_eq!(net.output_weight(1, 0), None); // ramus 1 does not reach wire 0
    /// ```
    ///
    /// # Errors
    /// [`NeuroError::InvalidSetting`] if `ninput` or the number of rami or wires is zero.
    pub fn new(
        ninput: usize,
        connectivity: Connectivity,
        hidden_activation: Activation,
        output_activation: Activation,
        seed: u64,
    ) -> Result<Self> {
        for (name, v) in [
            ("n_input", ninput),
            ("n_rami", connectivity.nramus()),
            ("n_wires", connectivity.nwire()),
        ] {
            if v == 0 {
                return Err(NeuroError::InvalidSetting {
                    name,
                    value: "0".into(),
                    reason: "must be ≥ 1",
                });
            }
        }
        let nmid = connectivity.nramus();
        let nout = connectivity.nwire();
        let nnz = connectivity.nnz();
        let mut params = vec![0.0; ninput * nmid + nmid + nnz + nout];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a1 = (3.0 / ninput as f64).sqrt();
        for p in &mut params[..ninput * nmid] {
            *p = a1 * (2.0 * rng.random::<f64>() - 1.0);
        }
        let off = ninput * nmid + nmid;
        for w in 0..nout {
            let fan_in = connectivity.wire_rami(w).len().max(1) as f64;
            let a2 = (3.0 / fan_in).sqrt();
            for e in connectivity.wire_entries(w) {
                params[off + e] = a2 * (2.0 * rng.random::<f64>() - 1.0);
            }
        }
        Ok(Self {
            ninput,
            connectivity,
            hidden_activation,
            output_activation,
            params,
        })
    }

    /// Number of inputs n_in.
    pub fn ninput(&self) -> usize {
        self.ninput
    }
    /// Number of middle (ramus) neurons n_mid.
    pub fn nhidden(&self) -> usize {
        self.connectivity.nramus()
    }
    /// Number of outputs (wires) n_out.
    pub fn noutput(&self) -> usize {
        self.connectivity.nwire()
    }
    /// The connectivity mask.
    pub fn connectivity(&self) -> &Connectivity {
        &self.connectivity
    }
    /// Number of parameters.
    pub fn nparam(&self) -> usize {
        self.params.len()
    }
    /// The parameter vector (layout in the type docs).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Replaces the parameter vector.
    ///
    /// # Errors
    /// [`NeuroError::ShapeMismatch`] on a wrong length, [`NeuroError::NonFinite`].
    pub fn set_params(&mut self, params: &[f64]) -> Result<()> {
        if params.len() != self.params.len() {
            return Err(NeuroError::ShapeMismatch {
                what: "parameter vector",
                expected_rows: self.params.len(),
                expected_cols: 1,
                found_rows: params.len(),
                found_cols: 1,
            });
        }
        check_finite(
            "parameters",
            MatRef::from_column_major_slice(params, params.len(), 1),
        )?;
        self.params.copy_from_slice(params);
        Ok(())
    }

    fn offsets(&self) -> (usize, usize, usize) {
        let w1 = self.ninput * self.nhidden();
        (
            w1,
            w1 + self.nhidden(),
            w1 + self.nhidden() + self.connectivity.nnz(),
        )
    }

    /// Weight from input `input` to ramus `ramus` (W₁ entry), if both are in range.
    pub fn input_weight(&self, ramus: usize, input: usize) -> Option<f64> {
        (ramus < self.nhidden() && input < self.ninput)
            .then(|| self.params[input + ramus * self.ninput])
    }

    /// Weight from ramus `ramus` to wire `wire`, `None` where the mask forbids it.
    pub fn output_weight(&self, ramus: usize, wire: usize) -> Option<f64> {
        let (_, w2, _) = self.offsets();
        self.connectivity
            .entry(ramus, wire)
            .map(|e| self.params[w2 + e])
    }

    /// Allowed middle→output weights in entry order (length nnz).
    pub fn output_weights(&self) -> &[f64] {
        let (_, w2, b2) = self.offsets();
        &self.params[w2..b2]
    }

    /// Dense `C ⊙ W₂` (n_out × n_mid), zero where the mask forbids a connection.
    pub fn dense_output_weights(&self) -> Mat<f64> {
        let mut m = Mat::zeros(self.noutput(), self.nhidden());
        let w = self.output_weights();
        for (e, (r, j)) in self.connectivity.pairs().enumerate() {
            m[(j, r)] = w[e];
        }
        m
    }

    /// Outputs (n_out × T) for inputs (n_in × T).
    ///
    /// # Errors
    /// [`NeuroError::ShapeMismatch`], [`NeuroError::NonFinite`].
    pub fn predict(&self, inputs: MatRef<'_, f64>) -> Result<Mat<f64>> {
        check_shape("inputs", inputs, self.ninput, inputs.ncols())?;
        check_finite("inputs", inputs)?;
        let set = TrainingSet::from_inputs(inputs);
        let mut data = NetworkData::new(self, set.nframe());
        forward(self, &self.params, &set, &mut data);
        let t = set.nframe();
        Ok(Mat::from_fn(self.noutput(), t, |j, f| {
            data.output[f + j * t]
        }))
    }

    /// Per-wire errors of the predictions on `set` ([`ChannelErrors`]: RMS error over the
    /// wire's peak |target|; the maximum and mean are the paper's "maximum/average error").
    ///
    /// # Errors
    /// [`NeuroError::ShapeMismatch`] if `set` does not fit the network.
    pub fn evaluate(&self, set: &TrainingSet) -> Result<ChannelErrors> {
        self.check_set(set)?;
        let mut data = NetworkData::new(self, set.nframe());
        forward(self, &self.params, set, &mut data);
        let t = set.nframe();
        let y = MatRef::from_column_major_slice(&data.output, t, self.noutput());
        ChannelErrors::between(set.targets().transpose(), y.transpose())
    }

    /// Loss on `set` and its gradient with respect to the parameters (written to `grad`,
    /// length [`Self::nparam`]), with L2 weight `l2` on the weights (not the biases).
    ///
    /// # Errors
    /// [`NeuroError::ShapeMismatch`] for `set`, `data` or `grad` not sized for this network.
    pub fn loss_and_gradient(
        &self,
        set: &TrainingSet,
        data: &mut NetworkData,
        l2: f64,
        grad: &mut [f64],
    ) -> Result<f64> {
        self.check_set(set)?;
        data.check(self, set.nframe())?;
        if grad.len() != self.nparam() {
            return Err(NeuroError::ShapeMismatch {
                what: "gradient",
                expected_rows: self.nparam(),
                expected_cols: 1,
                found_rows: grad.len(),
                found_cols: 1,
            });
        }
        Ok(loss_and_gradient(self, &self.params, set, data, l2, grad))
    }

    /// Checks that `set` has this network's input and output sizes.
    pub(crate) fn check_set(&self, set: &TrainingSet) -> Result<()> {
        check_shape(
            "training inputs (frames × inputs)",
            set.inputs(),
            set.nframe(),
            self.ninput,
        )?;
        let targets = set.targets.as_ref().map(|t| t.as_ref());
        match targets {
            Some(t) => check_shape(
                "training targets (frames × wires)",
                t,
                set.nframe(),
                self.noutput(),
            ),
            None => Err(NeuroError::ShapeMismatch {
                what: "training targets (frames × wires)",
                expected_rows: set.nframe(),
                expected_cols: self.noutput(),
                found_rows: 0,
                found_cols: 0,
            }),
        }
    }
}

/// Inputs and targets of a training problem, stored frames-major (T × n) so that every
/// neuron's time series is contiguous.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    inputs: Mat<f64>,
    targets: Option<Mat<f64>>,
}

impl TrainingSet {
    /// From inputs (n_in × T, e.g. the ICA sources) and targets (n_out × T, e.g. the tensions).
    ///
    /// # Errors
    /// [`NeuroError::ShapeMismatch`] if the frame counts differ, [`NeuroError::NonFinite`],
    /// [`NeuroError::EmptyData`] for zero frames.
    pub fn new(inputs: MatRef<'_, f64>, targets: MatRef<'_, f64>) -> Result<Self> {
        check_shape("targets", targets, targets.nrows(), inputs.ncols())?;
        if inputs.ncols() == 0 || inputs.nrows() == 0 || targets.nrows() == 0 {
            return Err(NeuroError::EmptyData {
                channels: inputs.nrows(),
                frames: inputs.ncols(),
            });
        }
        check_finite("inputs", inputs)?;
        check_finite("targets", targets)?;
        Ok(Self {
            inputs: inputs.transpose().to_owned(),
            targets: Some(targets.transpose().to_owned()),
        })
    }

    fn from_inputs(inputs: MatRef<'_, f64>) -> Self {
        Self {
            inputs: inputs.transpose().to_owned(),
            targets: None,
        }
    }

    /// Number of frames T.
    pub fn nframe(&self) -> usize {
        self.inputs.nrows()
    }
    /// Inputs, T × n_in.
    pub fn inputs(&self) -> MatRef<'_, f64> {
        self.inputs.as_ref()
    }
    /// Targets, T × n_out (empty for a prediction-only set).
    pub fn targets(&self) -> MatRef<'_, f64> {
        match &self.targets {
            Some(t) => t.as_ref(),
            None => MatRef::from_column_major_slice(&[], 0, 0),
        }
    }
}

/// Per-frame buffers of the network for T frames (all column-major, T rows).
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkData {
    /// Frames T.
    pub nframe: usize,
    /// Middle-layer activations `h`, T × n_mid.
    pub hidden: Vec<f64>,
    /// Output activations `y`, T × n_out.
    pub output: Vec<f64>,
    /// Back-propagated error at the output pre-activations, T × n_out.
    pub delta_output: Vec<f64>,
    /// Back-propagated error at the middle pre-activations, T × n_mid.
    pub delta_hidden: Vec<f64>,
    /// Loss contribution of each wire, n_out.
    pub wire_loss: Vec<f64>,
}

impl NetworkData {
    /// Buffers for `network` on `nframe` frames.
    pub fn new(network: &MaskedNetwork, nframe: usize) -> Self {
        let (m, o) = (network.nhidden(), network.noutput());
        Self {
            nframe,
            hidden: vec![0.0; nframe * m],
            output: vec![0.0; nframe * o],
            delta_output: vec![0.0; nframe * o],
            delta_hidden: vec![0.0; nframe * m],
            wire_loss: vec![0.0; o],
        }
    }

    fn check(&self, network: &MaskedNetwork, nframe: usize) -> Result<()> {
        if self.nframe != nframe
            || self.hidden.len() != nframe * network.nhidden()
            || self.output.len() != nframe * network.noutput()
        {
            return Err(NeuroError::ShapeMismatch {
                what: "network data (frames × outputs)",
                expected_rows: nframe,
                expected_cols: network.noutput(),
                found_rows: self.nframe,
                found_cols: self.output.len() / self.nframe.max(1),
            });
        }
        Ok(())
    }
}

/// Middle layer: `h = σ₁(X W₁ᵀ + b₁)` into `data.hidden`.
fn forward_hidden(net: &MaskedNetwork, params: &[f64], set: &TrainingSet, data: &mut NetworkData) {
    let (t, nin, m) = (set.nframe(), net.ninput, net.nhidden());
    let (o_b1, _, _) = net.offsets();
    let w1t = MatRef::from_column_major_slice(&params[..o_b1], nin, m);
    matmul(
        MatMut::from_column_major_slice_mut(&mut data.hidden, t, m),
        Accum::Replace,
        set.inputs(),
        w1t,
        1.0,
        get_global_parallelism(),
    );
    let b1 = &params[o_b1..o_b1 + m];
    let act = net.hidden_activation;
    data.hidden
        .par_chunks_mut(t)
        .zip(b1.par_iter())
        .for_each(|(col, &b)| {
            col.iter_mut().for_each(|v| *v += b);
            act.apply_in_place(col);
        });
}

/// Output of wire `j` into `out` (length T).
#[inline]
fn wire_output(net: &MaskedNetwork, params: &[f64], hidden: &[f64], j: usize, out: &mut [f64]) {
    let t = out.len();
    let (_, o_w2, o_b2) = net.offsets();
    out.fill(params[o_b2 + j]);
    for e in net.connectivity.wire_entries(j) {
        let w = params[o_w2 + e];
        let r = net.connectivity.entry_ramus(e);
        let h = &hidden[r * t..(r + 1) * t];
        out.iter_mut().zip(h).for_each(|(y, &hv)| *y += w * hv);
    }
    let act = net.output_activation;
    act.apply_in_place(out);
}

/// Forward pass into `data.hidden` and `data.output`.
pub(crate) fn forward(
    net: &MaskedNetwork,
    params: &[f64],
    set: &TrainingSet,
    data: &mut NetworkData,
) {
    forward_hidden(net, params, set, data);
    let t = set.nframe();
    let hidden = &data.hidden;
    data.output
        .par_chunks_mut(t)
        .enumerate()
        .for_each(|(j, out)| wire_output(net, params, hidden, j, out));
}

/// Per-wire pass: output, loss, output delta, and the gradient of the wire's weights and bias.
struct WireSlices<'a> {
    out: &'a mut [f64],
    delta: &'a mut [f64],
    loss: &'a mut [f64],
    grad_w2: &'a mut [f64],
    grad_b2: &'a mut [f64],
}

#[allow(clippy::too_many_arguments)]
fn wire_pass(
    net: &MaskedNetwork,
    params: &[f64],
    hidden: &[f64],
    targets: MatRef<'_, f64>,
    scale: f64,
    l2: f64,
    wires: std::ops::Range<usize>,
    s: WireSlices<'_>,
) {
    let t = targets.nrows();
    let ptr = net.connectivity.wire_ptr();
    if wires.len() > 8 {
        // split the wire range in two halves and recurse in parallel (no allocation)
        let mid = wires.start + wires.len() / 2;
        let nleft = mid - wires.start;
        let (out_l, out_r) = s.out.split_at_mut(nleft * t);
        let (d_l, d_r) = s.delta.split_at_mut(nleft * t);
        let (l_l, l_r) = s.loss.split_at_mut(nleft);
        let (gw_l, gw_r) = s.grad_w2.split_at_mut(ptr[mid] - ptr[wires.start]);
        let (gb_l, gb_r) = s.grad_b2.split_at_mut(nleft);
        rayon::join(
            || {
                let sl = WireSlices {
                    out: out_l,
                    delta: d_l,
                    loss: l_l,
                    grad_w2: gw_l,
                    grad_b2: gb_l,
                };
                wire_pass(
                    net,
                    params,
                    hidden,
                    targets,
                    scale,
                    l2,
                    wires.start..mid,
                    sl,
                )
            },
            || {
                let sr = WireSlices {
                    out: out_r,
                    delta: d_r,
                    loss: l_r,
                    grad_w2: gw_r,
                    grad_b2: gb_r,
                };
                wire_pass(net, params, hidden, targets, scale, l2, mid..wires.end, sr)
            },
        );
        return;
    }
    let (_, o_w2, _) = net.offsets();
    let act = net.output_activation;
    let base = ptr[wires.start];
    for (local, j) in wires.enumerate() {
        let out = &mut s.out[local * t..(local + 1) * t];
        let delta = &mut s.delta[local * t..(local + 1) * t];
        wire_output(net, params, hidden, j, out);
        let target = targets.col(j);
        let mut sq = 0.0;
        let mut gb = 0.0;
        for f in 0..t {
            let e = out[f] - target[f];
            sq += e * e;
            let d = scale * e * act.derivative_from_output(out[f]);
            delta[f] = d;
            gb += d;
        }
        s.loss[local] = 0.5 * scale * sq;
        s.grad_b2[local] = gb;
        for e in net.connectivity.wire_entries(j) {
            let r = net.connectivity.entry_ramus(e);
            let h = &hidden[r * t..(r + 1) * t];
            let g: f64 = delta.iter().zip(h).map(|(d, hv)| d * hv).sum();
            let w = params[o_w2 + e];
            s.grad_w2[e - base] = g + l2 * w;
            s.loss[local] += 0.5 * l2 * w * w;
        }
    }
}

/// Loss and full gradient at `params`; `data` and `grad` sized for `net` and `set`.
pub(crate) fn loss_and_gradient(
    net: &MaskedNetwork,
    params: &[f64],
    set: &TrainingSet,
    data: &mut NetworkData,
    l2: f64,
    grad: &mut [f64],
) -> f64 {
    let (t, nin, m, nout) = (set.nframe(), net.ninput, net.nhidden(), net.noutput());
    let (o_b1, o_w2, o_b2) = net.offsets();
    forward_hidden(net, params, set, data);
    let scale = 1.0 / (t * nout) as f64;

    // output layer, loss, output deltas, W₂ and b₂ gradients, wire by wire
    {
        let (g_head, g_b2) = grad.split_at_mut(o_b2);
        let g_w2 = &mut g_head[o_w2..];
        let slices = WireSlices {
            out: &mut data.output,
            delta: &mut data.delta_output,
            loss: &mut data.wire_loss,
            grad_w2: g_w2,
            grad_b2: g_b2,
        };
        wire_pass(
            net,
            params,
            &data.hidden,
            set.targets(),
            scale,
            l2,
            0..nout,
            slices,
        );
    }

    // middle-layer deltas, ramus by ramus: δh = σ₁′ ⊙ Σ_wires w δy
    let act = net.hidden_activation;
    let delta_out = &data.delta_output;
    let hidden = &data.hidden;
    let conn = &net.connectivity;
    let (g_w1, g_rest) = grad.split_at_mut(o_b1);
    let g_b1 = &mut g_rest[..m];
    data.delta_hidden
        .par_chunks_mut(t)
        .zip(g_b1.par_iter_mut())
        .enumerate()
        .for_each(|(r, (dh, gb))| {
            dh.fill(0.0);
            for &e in conn.ramus_entries(r) {
                let w = params[o_w2 + e];
                let j = conn.entry_wire(e);
                let d = &delta_out[j * t..(j + 1) * t];
                dh.iter_mut().zip(d).for_each(|(x, &dv)| *x += w * dv);
            }
            let h = &hidden[r * t..(r + 1) * t];
            let mut sum = 0.0;
            dh.iter_mut().zip(h).for_each(|(x, &hv)| {
                *x *= act.derivative_from_output(hv);
                sum += *x;
            });
            *gb = sum;
        });

    // ∇W₁ᵀ = Xᵀ δh (+ λ W₁ᵀ)
    matmul(
        MatMut::from_column_major_slice_mut(g_w1, nin, m),
        Accum::Replace,
        set.inputs().transpose(),
        MatRef::from_column_major_slice(&data.delta_hidden, t, m),
        1.0,
        get_global_parallelism(),
    );
    if l2 != 0.0 {
        g_w1.iter_mut()
            .zip(&params[..o_b1])
            .for_each(|(g, &w)| *g += l2 * w);
    }
    let mut loss: f64 = data.wire_loss.iter().sum();
    if l2 != 0.0 {
        loss += 0.5 * l2 * params[..o_b1].iter().map(|w| w * w).sum::<f64>();
    }
    loss
}
