//! N trajectories in parallel (rayon), written into caller-owned buffers.
//! Each row is solved independently in a fixed order of operations, so results
//! are bit-identical whatever the thread count or scheduling.

use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::CoreError;
use crate::models::burst::Burst;
use crate::models::device::Device;
use crate::models::dynamics::Dynamics;
use crate::models::gravity::Gravity;
use crate::models::params::{Params, N_PARAMS, PARAM_NAMES};
use crate::models::planar::{Planar, N_PLANAR};
use crate::models::spatial::{Spatial, SpatialParams, N_SPATIAL, N_SPATIAL_PARAMS, YAW_PARAM_NAMES};
use crate::observe::shots::shot_values;
use crate::observe::summary::Summary;
use crate::solve::config::SolveConfig;
use crate::solve::lanes::{solve_rows, LaneOut, RowSource, Run};
use crate::solve::simulate::check_burst_fits;

/// Per-row burst columns, in this order: impulse (N s), duration (s), rate_rpm (1/min),
/// barrel_time (s), muzzle_velocity (m/s), and the device's eta, kappa_v, kappa_h (1).
pub const N_BURST_COLS: usize = 8;

/// Sample times must be finite, sorted and inside [0, t_end] (s).
pub fn check_t_eval(t: &[f64], t_end: f64) -> Result<(), CoreError> {
    for (i, &ti) in t.iter().enumerate() {
        if !(ti.is_finite() && (0.0..=t_end).contains(&ti)) {
            return Err(CoreError::InvalidInput(format!("`t_eval[{i}]` = {ti} lies outside [0, t_end = {t_end}]")));
        }
        if i > 0 && ti < t[i - 1] {
            return Err(CoreError::InvalidInput(format!(
                "`t_eval` must be sorted, but t_eval[{i}] = {ti} < t_eval[{}] = {}",
                i - 1,
                t[i - 1]
            )));
        }
    }
    Ok(())
}

/// A model a batch can solve: built from one row of the parameter matrix.
pub trait RowModel<const N: usize>: Dynamics<N> {
    /// Values per parameter row.
    const N_PARAMS: usize;
    /// The names of a row's values, in order (SI units, see docs/model.md).
    fn param_names() -> Vec<&'static str>;
    /// Check one row's values (length and domain).
    fn check_row(row: &[f64]) -> Result<(), CoreError>;
    /// The model of a row that passed [`RowModel::check_row`].
    fn from_valid_row(row: &[f64], gravity: Gravity) -> Self;
    /// The model of a row, checked first.
    fn from_row(row: &[f64], gravity: Gravity) -> Result<Self, CoreError> {
        Self::check_row(row)?;
        Ok(Self::from_valid_row(row, gravity))
    }
}

impl RowModel<N_PLANAR> for Planar {
    const N_PARAMS: usize = N_PARAMS;

    fn param_names() -> Vec<&'static str> {
        PARAM_NAMES.to_vec()
    }

    fn check_row(row: &[f64]) -> Result<(), CoreError> {
        Params::from_slice(row).map(|_| ())
    }

    fn from_valid_row(row: &[f64], gravity: Gravity) -> Self {
        Planar::from_valid(&Params::from_slice_unchecked(row).expect("row length checked"), gravity)
    }
}

impl RowModel<N_SPATIAL> for Spatial {
    const N_PARAMS: usize = N_SPATIAL_PARAMS;

    fn param_names() -> Vec<&'static str> {
        PARAM_NAMES.iter().chain(YAW_PARAM_NAMES.iter()).copied().collect()
    }

    fn check_row(row: &[f64]) -> Result<(), CoreError> {
        SpatialParams::from_slice(row).map(|_| ())
    }

    fn from_valid_row(row: &[f64], gravity: Gravity) -> Self {
        Spatial::from_valid(&SpatialParams::from_slice_unchecked(row).expect("row length checked"), gravity)
    }
}

/// What a batch reads.
pub struct BatchInput<'a> {
    /// Row-major (N, P) parameter matrix: P = [`RowModel::N_PARAMS`] of the model solved
    /// ([`crate::models::params::PARAM_NAMES`] order, then the model's own fields).
    pub params: &'a [f64],
    /// The shared burst: shape, rounds, and the values used where `burst_rows` is None.
    pub burst: &'a Burst,
    /// Optional row-major (N, N_BURST_COLS) per-row burst values.
    pub burst_rows: Option<&'a [f64]>,
    pub cfg: SolveConfig,
    /// Optional sorted sample times in [0, t_end] (s).
    pub t_eval: Option<&'a [f64]>,
}

/// Where a batch writes: N summaries, N x rounds x [`shot_values`]
/// shot values and N x len(t_eval) x state-size samples.
pub struct BatchOutput<'a> {
    pub summaries: &'a mut [Summary],
    pub shot_angles: &'a mut [f64],
    pub samples: Option<&'a mut [f64]>,
}

/// Row `row`'s burst: `template` with the row's values of `rows` (row-major, N_BURST_COLS
/// per row: impulse, duration, rate_rpm, barrel_time, muzzle_velocity, eta, kappa_v,
/// kappa_h), or `template` itself without per-row values.
pub fn burst_for_row(template: &Burst, rows: Option<&[f64]>, row: usize) -> Burst {
    match rows {
        None => template.clone(),
        Some(b) => {
            let r = &b[row * N_BURST_COLS..(row + 1) * N_BURST_COLS];
            Burst {
                impulse: r[0],
                duration: r[1],
                rate_rpm: r[2],
                barrel_time: r[3],
                muzzle_velocity: r[4],
                device: Device { eta: r[5], kappa_v: r[6], kappa_h: r[7] },
                ..template.clone()
            }
        }
    }
}

impl BatchInput<'_> {
    fn burst_for_row(&self, row: usize) -> Burst {
        burst_for_row(self.burst, self.burst_rows, row)
    }

    /// Validate every input once for model `M`; a bad row is reported with its index.
    /// The returned [`ValidBatch`] is what the engine solves, so no row is checked twice.
    pub fn validate<M: RowModel<N>, const N: usize>(&self) -> Result<ValidBatch<'_, M>, CoreError> {
        self.cfg.validate()?;
        let p = M::N_PARAMS;
        if self.params.len() % p != 0 {
            return Err(CoreError::InvalidInput(format!(
                "the parameter matrix needs {p} columns, got {} values",
                self.params.len()
            )));
        }
        let n = self.params.len() / p;
        if let Some(b) = self.burst_rows {
            if b.len() != n * N_BURST_COLS {
                return Err(CoreError::InvalidInput(format!(
                    "per-row burst values need shape ({n}, {N_BURST_COLS}), got {} values",
                    b.len()
                )));
            }
        }
        if let Some(t) = self.t_eval {
            check_t_eval(t, self.cfg.t_end)?;
        }
        if self.burst_rows.is_none() {
            check_burst_fits(self.burst, self.cfg.t_end)?;
        }
        for row in 0..n {
            M::check_row(&self.params[row * p..(row + 1) * p]).map_err(|e| e.in_row(row))?;
            if self.burst_rows.is_some() {
                check_burst_fits(&self.burst_for_row(row), self.cfg.t_end).map_err(|e| e.in_row(row))?;
            }
        }
        Ok(ValidBatch { input: self, rows: n, model: PhantomData })
    }
}

/// A batch whose every row passed [`BatchInput::validate`] for model `M`: only it can be
/// solved, and its rows are built without checking them again.
pub struct ValidBatch<'a, M> {
    input: &'a BatchInput<'a>,
    rows: usize,
    model: PhantomData<fn() -> M>,
}

impl<M> Clone for ValidBatch<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for ValidBatch<'_, M> {}

impl<M> std::fmt::Debug for ValidBatch<'_, M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ValidBatch").field("rows", &self.rows).finish()
    }
}

impl<'a, M> ValidBatch<'a, M> {
    pub fn input(&self) -> &'a BatchInput<'a> {
        self.input
    }

    pub fn rows(&self) -> usize {
        self.rows
    }
}

impl<M: RowModel<N>, const N: usize> RowSource<N> for ValidBatch<'_, M> {
    type Model = M;

    fn row(&self, row: usize) -> (M, Burst) {
        let input = self.input;
        let p = M::N_PARAMS;
        (M::from_valid_row(&input.params[row * p..(row + 1) * p], input.cfg.gravity), input.burst_for_row(row))
    }
}

/// Rows per parallel task: enough to keep every SIMD lane busy to the end of a
/// task, few enough for rayon to balance the threads.
const TASK_ROWS: usize = 256;

/// Run a batch on the current rayon pool. Inputs are validated first (sequentially,
/// cheap); nothing is written for invalid input.
pub fn run_batch<M: RowModel<N>, const N: usize>(
    input: &BatchInput<'_>,
    output: &mut BatchOutput<'_>,
) -> Result<(), CoreError> {
    let never = AtomicBool::new(false);
    run_batch_until(&input.validate::<M, N>()?, output, &never).map(|_| ())
}

/// [`run_batch`] that stops soon after `stop` is set (every lane checks it every few
/// microseconds of work); Ok(false) then, with the outputs incomplete.
pub fn run_batch_until<M: RowModel<N>, const N: usize>(
    valid: &ValidBatch<'_, M>,
    output: &mut BatchOutput<'_>,
    stop: &AtomicBool,
) -> Result<bool, CoreError> {
    let input = valid.input();
    let n = valid.rows();
    let rounds = input.burst.rounds;
    let w = shot_values(M::DOF);
    let n_t = input.t_eval.map_or(0, <[f64]>::len);
    if output.summaries.len() != n || output.shot_angles.len() != n * rounds * w {
        return Err(CoreError::InvalidInput("batch output buffers have the wrong length".into()));
    }
    let t_eval = input.t_eval.unwrap_or(&[]);
    let summaries = &mut *output.summaries;
    let shots = &mut *output.shot_angles;
    let run = |task: usize, summaries: &mut [Summary], shots: &mut [f64], samples: Option<&mut [f64]>| {
        let start = task * TASK_ROWS;
        let range = start..start + summaries.len();
        let out = LaneOut { summaries, shot_angles: shots, samples };
        let poll = || !stop.load(Ordering::Relaxed);
        if !solve_rows(Run {
            rows: valid,
            range,
            cfg: &input.cfg,
            t_eval,
            rounds,
            out,
            on_step: |_, _, _: &_| {},
            poll,
        }) {
            stop.store(true, Ordering::Relaxed);
        }
    };
    match output.samples.as_deref_mut() {
        Some(samples) if n_t > 0 => {
            if samples.len() != n * n_t * N {
                return Err(CoreError::InvalidInput("batch sample buffer has the wrong length".into()));
            }
            summaries
                .par_chunks_mut(TASK_ROWS)
                .zip(shots.par_chunks_mut(TASK_ROWS * rounds * w))
                .zip(samples.par_chunks_mut(TASK_ROWS * n_t * N))
                .enumerate()
                .for_each(|(task, ((s, sh), sa))| run(task, s, sh, Some(sa)));
        }
        _ => {
            summaries
                .par_chunks_mut(TASK_ROWS)
                .zip(shots.par_chunks_mut(TASK_ROWS * rounds * w))
                .enumerate()
                .for_each(|(task, (s, sh))| run(task, s, sh, None));
        }
    }
    Ok(!stop.load(Ordering::Relaxed))
}

/// Run a batch on the shared pool of `threads` threads (None: the default count).
pub fn run_batch_with_threads<M: RowModel<N>, const N: usize>(
    input: &BatchInput<'_>,
    output: &mut BatchOutput<'_>,
    threads: Option<usize>,
) -> Result<(), CoreError> {
    let pool = crate::solve::pool::pool(threads)?;
    pool.install(|| run_batch::<M, N>(input, output))
}
