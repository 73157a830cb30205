//! Batched solving over frames with rayon.

use rayon::prelude::*;

use crate::conic::ProblemBuilder;
use crate::error::Result;

/// Applies `solve_frame` to every frame in parallel on the current rayon pool, one
/// [`ProblemBuilder`] per worker (buffers reused across that worker's frames). Each frame is
/// an independent, deterministic single-threaded clarabel solve, so the output is in frame
/// order and bit-identical at any thread count. Errors are tagged with their frame index.
///
/// # Example
/// ```
/// use optim::{solve, solve_batch, ProblemBuilder, SolverSettings};
/// // frame k: min x² s.t. x ≥ k  → x = k
/// let frames = [1.0, 2.0, 3.0];
/// let out = solve_batch(&frames, |pb: &mut ProblemBuilder, &k: &f64| {
///     pb.reset(1);
///     pb.add_quadratic(0, 0, 1.0)?;
///     pb.greater_equal([(0, 1.0)], k)?;
///     Ok(solve(pb.assemble(), &SolverSettings::default())?.x[0])
/// });
/// for (k, x) in frames.iter().zip(out) {
///     assert!((x? - k).abs() < 1e-7);
/// }
/// # Ok::<(), optim::OptimError>(())
/// ```
pub fn solve_batch<F, R, S>(frames: &[F], solve_frame: S) -> Vec<Result<R>>
where
    F: Sync,
    R: Send,
    S: Fn(&mut ProblemBuilder, &F) -> Result<R> + Sync + Send,
{
    frames
        .par_iter()
        .enumerate()
        .map_init(
            || ProblemBuilder::new(0),
            |pb, (i, f)| solve_frame(pb, f).map_err(|e| e.in_frame(i)),
        )
        .collect()
}

/// Runs `f` on a fresh rayon pool of `threads` workers (0: rayon's default), e.g. to run a
/// batch on a chosen number of cores:
/// `in_pool(2, || tension_batch(&model, &frames, objective, &settings))`.
///
/// # Errors
/// [`OptimError::Setup`](crate::OptimError::Setup) if the pool cannot be built.
///
/// # Example
/// ```
/// let n = optim::batch::in_pool(2, optim::batch::current_threads)?;
/// assert_eq!(n, 2);
/// # Ok::<(), optim::OptimError>(())
/// ```
pub fn in_pool<R, F>(threads: usize, f: F) -> Result<R>
where
    R: Send,
    F: FnOnce() -> R + Send,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::OptimError::Setup {
            frame: crate::FrameTag(None),
            message: e.to_string(),
        })?;
    Ok(pool.install(f))
}

/// Number of worker threads of the current rayon pool (inside [`in_pool`]: its size).
pub fn current_threads() -> usize {
    rayon::current_num_threads()
}
