//! OpenSim's coordinate processing: reflective padding (`Storage::pad`), the zero-phase
//! third-order Butterworth low-pass (`Storage::lowpassIIR` / `Signal::LowpassIIR`), spline
//! resampling of non-uniform time columns (`Storage::resample`), and the InverseDynamicsTool
//! pipeline that ends in a quintic GCV spline giving q, q̇, q̈ at the frame times.

use serde::{Deserialize, Serialize};

use super::error::{MotionError, Result};
use super::gcv_spline::{GcvBasis, GcvSplineSet, Smoothing};
use super::storage::Storage;

/// OpenSim's `Storage::MAX_RESAMPLE_SIZE`: resampling never produces more rows than this.
const MAX_RESAMPLE_SIZE: f64 = 100_000.0;

/// Pads a signal with `pad` points at each end by reflecting and negating about the end values
/// (`s[−k] = 2 s[0] − s[k]`), which keeps value and slope continuous (`Signal::Pad`). A pad
/// larger than the signal is applied in several rounds, as OpenSim does.
pub fn pad_signal(signal: &[f64], pad: usize) -> Vec<f64> {
    let mut s = signal.to_vec();
    if pad == 0 || s.is_empty() {
        return s;
    }
    let target = s.len() + 2 * pad;
    let mut p = pad;
    while s.len() < target {
        let size = s.len();
        if size < 2 {
            // a single point: reflection repeats it
            s = vec![s[0]; target];
            break;
        }
        let p_now = p.min(size - 1);
        let mut out = Vec::with_capacity(size + 2 * p_now);
        for i in 0..p_now {
            out.push(2.0 * s[0] - s[p_now - i]);
        }
        out.extend_from_slice(&s);
        for i in 0..p_now {
            out.push(2.0 * s[size - 1] - s[size - 2 - i]);
        }
        s = out;
        p = (target - s.len()) / 2;
    }
    s
}

/// Filter coefficients of OpenSim's third-order Butterworth low-pass for sample interval `dt`
/// (s) and cutoff `fc` (Hz), after the bilinear-transform frequency warping
/// `wa = tan(π fc dt)`: returns `(a[0..4], b[0..4])` with `b[0] = 1`.
fn butterworth3(dt: f64, fc: f64) -> ([f64; 4], [f64; 4]) {
    let wc = 2.0 * std::f64::consts::PI * fc;
    let wa = (wc * dt / 2.0).tan();
    let wa2 = wa * wa;
    let wa3 = wa * wa * wa;
    let denom = (wa + 1.0) * (wa * wa + wa + 1.0);
    let a = [
        wa3 / denom,
        3.0 * wa3 / denom,
        3.0 * wa3 / denom,
        wa3 / denom,
    ];
    let b = [
        1.0,
        (3.0 * wa3 + 2.0 * wa2 - 2.0 * wa - 3.0) / denom,
        (3.0 * wa3 - 2.0 * wa2 - 2.0 * wa + 3.0) / denom,
        (wa - 1.0) * (wa2 - wa + 1.0) / denom,
    ];
    (a, b)
}

/// Zero-phase low-pass: the third-order Butterworth run forward then backward over `signal`
/// sampled every `dt` s, as `Signal::LowpassIIR` (the first three samples of each pass seed
/// the recursion unfiltered). A cutoff at or above half the sampling rate is lowered to
/// 0.49 × the sampling rate, as OpenSim does; the cutoff used is returned.
///
/// # Errors
/// [`MotionError::InvalidArgument`] for `dt ≤ 0`, a cutoff ≤ 0 or non-finite values;
/// [`MotionError::TooFewSamples`] for fewer than 4 samples.
///
/// # Example
/// A constant passes unchanged:
/// ```
/// use musculoskeletal::motion::lowpass_iir;
/// let mut s = vec![2.5; 50];
/// lowpass_iir(&mut s, 0.01, 6.0).unwrap();
/// assert!(s.iter().all(|v| (v - 2.5).abs() < 1e-12));
/// ```
pub fn lowpass_iir(signal: &mut [f64], dt: f64, cutoff_hz: f64) -> Result<f64> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(MotionError::InvalidArgument {
            what: "low-pass filter sample interval".into(),
            message: format!("{dt} s must be > 0"),
        });
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
        return Err(MotionError::InvalidArgument {
            what: "low-pass filter cutoff".into(),
            message: format!("{cutoff_hz} Hz must be > 0"),
        });
    }
    let n = signal.len();
    if n < 4 {
        return Err(MotionError::TooFewSamples {
            what: "low-pass filter".into(),
            found: n,
            needed: 4,
        });
    }
    let fs = 1.0 / dt;
    let fc = if cutoff_hz >= 0.5 * fs {
        0.49 * fs
    } else {
        cutoff_hz
    };
    let (a, b) = butterworth3(dt, fc);
    let pass = |sig: &[f64], out: &mut [f64]| {
        out[..4].copy_from_slice(&sig[..4]);
        for i in 3..sig.len() {
            out[i] = a[0] * sig[i] + a[1] * sig[i - 1] + a[2] * sig[i - 2] + a[3] * sig[i - 3]
                - b[1] * out[i - 1]
                - b[2] * out[i - 2]
                - b[3] * out[i - 3];
        }
    };
    let mut forward = vec![0.0; n];
    pass(signal, &mut forward);
    forward.reverse();
    pass(&forward, signal);
    signal.reverse();
    Ok(fc)
}

impl Storage {
    /// Pads every column (and the time column) with `pad` reflected points at each end
    /// (`Storage::pad`; the InverseDynamicsTool uses `pad = nrow / 2`).
    ///
    /// # Errors
    /// [`MotionError::Time`] if the reflected time column is not increasing (only possible for
    /// a table with repeated times).
    pub fn pad(&mut self, pad: usize) -> Result<()> {
        if pad == 0 || self.nrow() == 0 {
            return Ok(());
        }
        let time = pad_signal(self.time(), pad);
        let nrow = time.len();
        let ncol = self.ncol();
        let mut values = vec![0.0; nrow * ncol];
        let mut column = Vec::with_capacity(self.nrow());
        for j in 0..ncol {
            column.clear();
            column.extend(self.column(j));
            for (i, v) in pad_signal(&column, pad).into_iter().enumerate() {
                values[i * ncol + j] = v;
            }
        }
        self.replace_data(time, values)
    }

    /// Smallest time step (`Storage::getMinTimeStep`; +∞ for fewer than 2 rows).
    pub fn min_time_step(&self) -> f64 {
        self.time()
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min)
    }

    /// Resamples every column at a uniform step `dt` with GCV splines of `degree`
    /// (`Storage::resample`): times `t₀, t₀ + dt, …` accumulated by repeated addition, up to the
    /// last time; at most 100 000 rows (the step is enlarged otherwise). Returns the step used.
    ///
    /// # Errors
    /// As [`crate::motion::GcvSpline::fit`]; [`MotionError::InvalidArgument`] for `dt ≤ 0`.
    pub fn resample(&mut self, dt: f64, degree: usize) -> Result<f64> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MotionError::InvalidArgument {
                what: format!("resampling table `{}`", self.name()),
                message: format!("time step {dt} must be > 0"),
            });
        }
        if self.nrow() <= 1 {
            return Ok(dt);
        }
        let (first, last) = (self.time()[0], self.time()[self.nrow() - 1]);
        let mut dt = dt;
        if (last - first) / dt > MAX_RESAMPLE_SIZE {
            dt = (last - first) / MAX_RESAMPLE_SIZE;
        }
        let splines = GcvSplineSet::fit(degree, self)?;
        let ncol = self.ncol();
        let mut time = Vec::new();
        let mut values = Vec::new();
        let mut row = vec![0.0; ncol];
        let mut t = first;
        while t <= last {
            splines.evaluate_into(0, t, &mut row);
            time.push(t);
            values.extend_from_slice(&row);
            t += dt;
        }
        self.replace_data(time, values)?;
        Ok(dt)
    }

    /// Low-pass filters every column at `cutoff_hz` (`Storage::lowpassIIR`): a time column that
    /// is not uniform (mean step exceeding the smallest step by more than machine ε) is first
    /// resampled at the smallest step with quintic GCV splines. Returns the cutoff used (lowered
    /// to 0.49 × the sampling rate if it was at or above the Nyquist frequency).
    ///
    /// # Errors
    /// [`MotionError::Time`] for repeated times; [`MotionError::TooFewSamples`] for fewer than
    /// 4 rows; as [`lowpass_iir`].
    pub fn lowpass_iir(&mut self, cutoff_hz: f64) -> Result<f64> {
        let n = self.nrow();
        if n < 4 {
            return Err(MotionError::TooFewSamples {
                what: format!("low-pass filter of table `{}`", self.name()),
                found: n,
                needed: 4,
            });
        }
        let mut dt = self.min_time_step();
        if dt < f64::EPSILON {
            let i = self
                .time()
                .windows(2)
                .position(|w| w[1] < w[0] + f64::EPSILON)
                .map_or(1, |i| i + 1);
            return Err(MotionError::Time {
                path: self.source().map(|p| p.to_path_buf()),
                row: i,
                time: self.time()[i],
                previous: self.time()[i - 1],
            });
        }
        let avg = (self.time()[n - 1] - self.time()[0]) / (n - 1) as f64;
        if avg - dt > f64::EPSILON {
            dt = self.resample(dt, 5)?;
        }
        let nrow = self.nrow();
        let ncol = self.ncol();
        let mut values = self.values().to_vec();
        let mut column = vec![0.0; nrow];
        let mut used = cutoff_hz;
        for j in 0..ncol {
            for (i, c) in column.iter_mut().enumerate() {
                *c = values[i * ncol + j];
            }
            used = lowpass_iir(&mut column, dt, cutoff_hz)?;
            for (i, c) in column.iter().enumerate() {
                values[i * ncol + j] = *c;
            }
        }
        let time = self.time().to_vec();
        self.replace_data(time, values)?;
        Ok(used)
    }

    /// Index of the last row at or before `t` (0 if `t` precedes the first row), as
    /// `Storage::findIndex`.
    pub fn find_index(&self, t: f64) -> usize {
        self.time().partition_point(|&x| x <= t).saturating_sub(1)
    }
}

/// Coordinates prepared the way OpenSim's InverseDynamicsTool prepares them: optionally padded
/// and low-pass filtered, converted to radians, and fitted with quintic GCV splines, plus the
/// frame times at which the tool evaluates them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcessedCoordinates {
    /// The processed table (radians for rotational columns; padded and resampled if filtered).
    pub table: Storage,
    /// One quintic spline per column of `table`.
    pub splines: GcvSplineSet,
    /// Times of the output frames: the rows of `table` from the last row at or before the
    /// start of the range to the last row at or before its end.
    pub frame_times: Vec<f64>,
    /// The cutoff actually used (Hz), if filtered.
    pub cutoff_used: Option<f64>,
}

impl ProcessedCoordinates {
    /// Processes `coordinates` like `InverseDynamicsTool::run`:
    /// 1. if `cutoff_hz` is given: `pad(nrow / 2)` then [`Storage::lowpass_iir`];
    /// 2. if the table is in degrees: converts the columns for which `is_rotational(label)`
    ///    holds to radians;
    /// 3. fits [`GcvSplineSet`] of degree 5;
    /// 4. frame times: the rows from `find_index(max(first, t0))` to
    ///    `find_index(min(last, t1))`.
    ///
    /// # Errors
    /// [`MotionError::InvalidArgument`] for an inverted or NaN time range (infinite ends are
    /// fine); as
    /// [`Storage::lowpass_iir`] and [`GcvSplineSet::fit`].
    ///
    /// # Example
    /// ```
    /// use musculoskeletal::motion::{ProcessedCoordinates, Storage};
    /// let t: Vec<f64> = (0..40).map(|i| i as f64 * 0.01).collect();
    /// let v: Vec<f64> = t.iter().map(|t| 10.0 * t).collect(); // 10 deg/s
    /// let q = Storage::new("q", vec!["knee".into()], t, v, true).unwrap();
    /// let p = ProcessedCoordinates::new(&q, None, |_| true, (0.1, 0.3)).unwrap();
    /// let qdot = p.splines.splines[0].evaluate(1, p.frame_times[3]);
    /// assert!((qdot - 10f64.to_radians()).abs() < 1e-9);
    /// ```
    pub fn new(
        coordinates: &Storage,
        cutoff_hz: Option<f64>,
        is_rotational: impl Fn(&str) -> bool,
        time_range: (f64, f64),
    ) -> Result<Self> {
        let (t0, t1) = time_range;
        // infinite ends are allowed: OpenSim's default range is (−∞, ∞)
        if t0.is_nan() || t1.is_nan() || t0 > t1 {
            return Err(MotionError::InvalidArgument {
                what: "time range".into(),
                message: format!("[{t0}, {t1}] is not an ordered pair of times"),
            });
        }
        let mut table = coordinates.clone();
        let mut cutoff_used = None;
        if let Some(fc) = cutoff_hz {
            let half = table.nrow() / 2;
            table.pad(half)?;
            cutoff_used = Some(table.lowpass_iir(fc)?);
        }
        table.convert_degrees_to_radians(is_rotational);
        let splines = GcvSplineSet::fit(5, &table)?;
        let time = table.time();
        let first = time[0];
        let last = time[time.len() - 1];
        let start = table.find_index(first.max(t0));
        let end = table.find_index(last.min(t1));
        let frame_times = time[start..=end.max(start)].to_vec();
        Ok(ProcessedCoordinates {
            table,
            splines,
            frame_times,
            cutoff_used,
        })
    }

    /// Values (`deriv = 0`), velocities (1) or accelerations (2) of every column at `t`, into
    /// `out` (length = number of columns). Does not allocate.
    pub fn evaluate_into(&self, deriv: usize, t: f64, out: &mut [f64]) {
        self.splines.evaluate_into(deriv, t, out);
    }
}

/// Fits cubic interpolating GCV splines (degree 3, error variance 0) to selected columns of a
/// table — what OpenSim's `ExternalForce` does with its data columns.
pub(crate) fn cubic_splines(
    table: &Storage,
    columns: &[usize],
) -> Result<Vec<super::gcv_spline::GcvSpline>> {
    let what = format!("table `{}`", table.name());
    let basis = GcvBasis::new(3, table.time(), &what)?;
    let data: Vec<Vec<f64>> = columns.iter().map(|&j| table.column(j).collect()).collect();
    let refs: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
    // columns four at a time, sharing the band decompositions (as GcvSplineSet::fit)
    basis.fit_columns(&refs, Smoothing::ErrorVariance(0.0), |k| {
        format!("{what} column `{}`", table.labels()[columns[k]])
    })
}
