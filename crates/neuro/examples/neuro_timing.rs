//! Times `neuro::fast_ica` on a matrix read from disk, for `scripts/bench/neuro_sklearn.py`.
//!
//! Usage: `neuro_timing <x.f64> <channels> <frames> <w_init.f64> <components> <reps> <tol> <max_iter>`
//! where the files hold little-endian f64 in row-major order (numpy `tofile`). Prints one JSON
//! line: `{"seconds": [...], "cpu_seconds": [...], "iterations": n, "whiten_seconds": [...]}`
//! (`cpu_seconds`: CPU time of the process, all threads, from `/proc/self/stat`; on a loaded
//! machine it is steadier than the wall time).
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::time::Instant;

use faer::Mat;
use neuro::{FastIcaSettings, fast_ica_with_init, whiten};

/// CPU time (user + system, all threads) of this process in seconds, or NaN off Linux.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // fields after the command name in parentheses: utime and stime are the 12th and 13th
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let tick = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
    match (tick(11), tick(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

fn read_f64(path: &str, rows: usize, cols: usize) -> Mat<f64> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(bytes.len(), rows * cols * 8, "{path}: size");
    let v: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
}

/// `neuro_timing network <reps>`: 200 Adam and L-BFGS epochs of 94 → 94 → 1190 on 338 frames.
fn network(reps: usize) {
    use neuro::*;
    let (nin, nmid, nout, t) = (94, 94, 1190, 338);
    let pairs: Vec<(usize, usize)> = (0..nout)
        .flat_map(|w| (0..1 + w % 3).map(move |c| ((w * 7 + c) % nmid, w)))
        .collect();
    let mask = Connectivity::from_pairs(nmid, nout, &pairs).unwrap();
    let x = Mat::from_fn(nin, t, |i, j| {
        ((j as f64) * 0.05 * (1.0 + 0.03 * i as f64)).sin()
    });
    let teacher =
        MaskedNetwork::new(nin, mask.clone(), Activation::Tanh, Activation::Linear, 5).unwrap();
    let y = teacher.predict(x.as_ref()).unwrap();
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
    for (name, optimizer) in [
        ("adam", Optimizer::Adam(AdamSettings::default())),
        ("lbfgs", Optimizer::Lbfgs(LbfgsSettings::default())),
    ] {
        let settings = TrainSettings {
            optimizer,
            epochs: 200,
            grad_tol: 0.0,
            ..Default::default()
        };
        let mut secs = Vec::new();
        let mut evals = 0;
        for _ in 0..reps {
            let mut net =
                MaskedNetwork::new(nin, mask.clone(), Activation::Tanh, Activation::Linear, 6)
                    .unwrap();
            let t0 = Instant::now();
            let r = train(&mut net, &set, &settings).unwrap();
            secs.push(t0.elapsed().as_secs_f64());
            evals = r.evaluations;
        }
        println!(
            "{{\"optimizer\": \"{name}\", \"seconds\": {secs:?}, \"evaluations\": {evals}, \"nnz\": {}}}",
            mask.nnz()
        );
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() == 3 && a[1] == "network" {
        network(a[2].parse().unwrap());
        return;
    }
    if a.len() != 9 {
        eprintln!(
            "usage: neuro_timing <x.f64> <channels> <frames> <w_init.f64> <components> <reps> <tol> <max_iter>"
        );
        std::process::exit(2);
    }
    let (p, n, k, reps): (usize, usize, usize, usize) = (
        a[2].parse().unwrap(),
        a[3].parse().unwrap(),
        a[5].parse().unwrap(),
        a[6].parse().unwrap(),
    );
    let x = read_f64(&a[1], p, n);
    let w0 = read_f64(&a[4], k, k);
    let settings = FastIcaSettings {
        n_components: Some(k),
        tol: a[7].parse().unwrap(),
        max_iter: a[8].parse().unwrap(),
        ..Default::default()
    };
    let mut seconds = Vec::new();
    let mut cpu = Vec::new();
    let mut whiten_seconds = Vec::new();
    let mut iterations = 0;
    for _ in 0..reps {
        let (t0, c0) = (Instant::now(), cpu_seconds());
        let ica = fast_ica_with_init(x.as_ref(), w0.as_ref(), &settings).expect("fast_ica");
        seconds.push(t0.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c0);
        iterations = ica.rotation.iterations[0];
        let t1 = Instant::now();
        let _ = whiten(x.as_ref(), k, &settings.whitening).expect("whiten");
        whiten_seconds.push(t1.elapsed().as_secs_f64());
    }
    println!(
        "{{\"seconds\": {seconds:?}, \"cpu_seconds\": {cpu:?}, \"iterations\": {iterations}, \"whiten_seconds\": {whiten_seconds:?}, \"threads\": {}}}",
        rayon::current_num_threads()
    );
}
