//! Many cells at once: a batch of seeded trials across threads, with a
//! result that does not depend on the thread count.
//!
//! Teaching, learning curves and success rates need many fine-positionings,
//! and the simulated cell spends nearly all of a step drawing the hand
//! camera's image. [`run_batch`] runs trial `i` of `0..trials` on one of
//! `threads` worker threads; each worker owns one [`Renderer`] (a renderer
//! is the expensive part to create, and the cells of one thread take turns
//! with it), and every trial gets a fresh [`Testbed`] from the caller's
//! `testbed(i)`, so no trial sees what an earlier one left behind: the arm's
//! joints (the inverse kinematics starts from them), parts a grasp moved,
//! the physics' contact caches. The results come back in trial order, equal
//! for any thread count (`tests/sim/batch.rs` checks it bit for bit).
//!
//! On a CPU without a GPU what the threads buy depends on Mesa's backend.
//! Through GL, llvmpipe keeps one rasteriser per process (per EGL display,
//! shared by every context behind a lock), and it already spreads each
//! frame over every core, so the workers' frames queue for it: 100
//! fine-positionings of the slat (338 images, 320×240) took 1.79 s on one
//! worker and 1.41 s on two (1.27×) on a 2-core machine (`cargo bench
//! --bench batch`). Through Vulkan (lavapipe, `mesa-vulkan-drivers`), each
//! renderer's device has a rasteriser of its own: 1.98 s and 1.04 s
//! (1.90×), the fastest batch either way. The renderer per worker (not one
//! shared behind a lock) keeps the frames, nearly all of a trial, from
//! queueing behind each other where the driver allows it.
//!
//! Each lavapipe device also spreads its frames over `LP_NUM_THREADS`
//! rasteriser threads (default: one per core), so two workers on two cores
//! run four of them besides their own. With `LP_NUM_THREADS=0` each device
//! rasterises on its own queue thread instead, and the workers' frames no
//! longer compete: on a 2-core AVX2 machine the batch above took 2.26 s on
//! one worker and 1.67 s on two with the default, 3.22 s and 1.55 s with
//! `LP_NUM_THREADS=0` (2.07×, and the fastest batch measured there). GL
//! does not gain from it, as its one rasteriser queues the frames either
//! way (2.04 / 1.78 s by default, 2.30 / 2.10 s with it). So on a CPU
//! without a GPU, a batch on as many workers as cores runs fastest with
//! `WGPU_BACKEND=vulkan LP_NUM_THREADS=0`, and a single cell with the
//! defaults. wgpu and Mesa read both from the environment as a renderer
//! is created (Mesa's GL once per process), so they are set there, not by
//! the crate: changing the environment while other threads run is unsound.
//!
//! A taught servo is shared by reference: [`SupervisedServo`] is `Sync`,
//! and its [`run`](crate::servo::SupervisedServo::run) takes `&self`.
//!
//! [`SupervisedServo`]: crate::servo::SupervisedServo
//!
#![cfg_attr(feature = "sim", doc = "```no_run")]
#![cfg_attr(not(feature = "sim"), doc = "```ignore")]
//! use eyeinhand::nalgebra::{Isometry3, Vector3};
//! use eyeinhand::prelude::*;
//! use eyeinhand::servo::{SupervisedConfig, SupervisedServo};
//! use eyeinhand::sim::{DEFAULT_APPROACH, parts::catalogue, run_batch};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let scenario = Scenario::builder().parts(vec![catalogue()[6].clone()]).seed(1).build()?;
//! let approach = Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH);
//! // Teach once, at the goal.
//! let mut cell = Cell::new(Testbed::new(scenario.clone())?, Renderer::new(RenderConfig::default())?);
//! Truth::place_tool(cell.testbed_mut(), &approach)?;
//! let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &SupervisedConfig::default())?;
//! // Eight seeded coarse starts on two threads; the final errors in trial order.
//! let errors = run_batch(8, 2, &RenderConfig::default(), |_| Testbed::new(scenario.clone()), |i, cell| {
//!     let dx = 1e-3 * (i as f64 - 3.5);
//!     let start = approach * Isometry3::new(Vector3::new(dx, -dx, 0.0), Vector3::zeros());
//!     Truth::place_tool(cell.testbed_mut(), &start)?;
//!     servo.run(cell)?;
//!     Ok::<_, Box<dyn std::error::Error + Send + Sync>>(Truth::error(cell.testbed()).distance)
//! })?;
//! assert_eq!(errors.len(), 8);
//! # Ok(())
//! # }
//! ```

use super::render::{RenderConfig, RenderError, Renderer};
use super::{Cell, Testbed};

/// The most worker threads [`run_batch`] starts: 256.
pub const MAX_BATCH_THREADS: usize = 256;

/// Why a batch stopped: a worker's renderer could not be created, the
/// thread count is out of range, or a trial (or its testbed) failed with
/// the caller's error `E`.
#[derive(Debug, thiserror::Error)]
pub enum BatchError<E> {
    /// A worker's renderer could not be created.
    #[error("renderer for a batch worker: {0}")]
    Render(#[from] RenderError),
    /// `threads` was 0 or above [`MAX_BATCH_THREADS`].
    #[error("threads must lie in 1..={MAX_BATCH_THREADS}, got {0}")]
    Threads(usize),
    /// Trial `trial` (the lowest-numbered one that failed) returned an
    /// error.
    #[error("trial {trial}: {error}")]
    Trial {
        /// The trial's index.
        trial: usize,
        /// Its error.
        error: E,
    },
}

/// What one worker did: its trials' indices and results, or its first
/// error.
type Worked<T, E> = Result<Vec<(usize, T)>, BatchError<E>>;

/// Runs `trial(i, cell)` for `i` in `0..trials` on `threads` worker
/// threads (each with its own renderer from `render`), each on a cell of a
/// fresh `testbed(i)`; returns the results in trial order. Trial `i` runs
/// on worker `i mod threads`. The first error (by trial index) is returned;
/// a worker stops at its own first error, the others finish their trials.
pub fn run_batch<T, E, S, F>(
    trials: usize,
    threads: usize,
    render: &RenderConfig,
    testbed: S,
    trial: F,
) -> Result<Vec<T>, BatchError<E>>
where
    T: Send,
    E: Send + From<super::SimError>,
    S: Fn(usize) -> Result<Testbed, super::SimError> + Sync,
    F: Fn(usize, &mut Cell) -> Result<T, E> + Sync,
{
    if !(1..=MAX_BATCH_THREADS).contains(&threads) {
        return Err(BatchError::Threads(threads));
    }
    let workers = threads.min(trials.max(1));
    let worker = |k: usize| -> Worked<T, E> {
        let mut renderer = Renderer::new(render.clone())?;
        let mut done = Vec::new();
        for i in (k..trials).step_by(workers) {
            let fail = |error: E| BatchError::Trial { trial: i, error };
            let bed = testbed(i).map_err(|e| fail(E::from(e)))?;
            let mut cell = Cell::new(bed, renderer);
            let result = trial(i, &mut cell);
            renderer = cell.into_parts().1;
            done.push((i, result.map_err(fail)?));
        }
        Ok(done)
    };
    let outcomes: Vec<Worked<T, E>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (1..workers)
            .map(|k| scope.spawn(move || worker(k)))
            .collect();
        let mut outcomes = vec![worker(0)];
        for h in handles {
            outcomes.push(h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
        }
        outcomes
    });
    let mut slots: Vec<Option<T>> = (0..trials).map(|_| None).collect();
    let mut first_error: Option<BatchError<E>> = None;
    for outcome in outcomes {
        match outcome {
            Ok(done) => {
                for (i, t) in done {
                    slots[i] = Some(t);
                }
            }
            Err(e) => {
                let index = |e: &BatchError<E>| match e {
                    BatchError::Trial { trial, .. } => *trial,
                    _ => 0,
                };
                if first_error.as_ref().is_none_or(|f| index(&e) < index(f)) {
                    first_error = Some(e);
                }
            }
        }
    }
    if let Some(e) = first_error {
        return Err(e);
    }
    Ok(slots.into_iter().flatten().collect())
}
