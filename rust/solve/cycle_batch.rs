//! A batch of cycling trajectories (`cycle`): every row validated once (a bad one named by its
//! index), then solved in parallel on the current rayon pool, one trajectory per task.

use crate::error::CoreError;
use crate::models::burst::Burst;
use crate::models::carrier::Firing;
use crate::models::carrier::{Carrier, Host};
use crate::models::gas_port::{PortDrive, N_PORT};
use crate::models::path_loads::{PathLoads, N_LOADS};
use crate::models::shoulder_pad::{ShoulderPad, N_PAD};
use crate::observe::cycle::CycleReport;
use crate::observe::shots::shot_values;
use crate::observe::summary::Summary;
use crate::solve::config::SolveConfig;
use crate::solve::cycle::{check_cycle, CycleInput, CycleOut};
use crate::solve::cycle_lanes::{solve_cycle_rows, CYCLE_LANES};

/// A batch of cycling trajectories: one model row and one carrier row each.
pub struct CycleBatch<'a> {
    /// Row-major (n, P) model rows ([`crate::solve::batch::RowModel`] order).
    pub params: &'a [f64],
    /// Row-major (n, [`crate::models::carrier::N_CARRIER`]) carrier rows.
    pub carriers: &'a [f64],
    /// Row-major (n, [`N_PORT`]) port-drive rows (none: the carrier's impulse drive) and
    /// (n, [`N_LOADS`]) rows of loads along the path (none: no loads).
    pub ports: Option<&'a [f64]>,
    pub loads: Option<&'a [f64]>,
    /// Row-major (n, [`N_PAD`]) shoulder-pad rows (none: the linear shoulder).
    pub pads: Option<&'a [f64]>,
    /// The shared burst, and optional row-major per-row burst values
    /// ([`crate::solve::batch::burst_for_row`]).
    pub burst: &'a Burst,
    pub burst_rows: Option<&'a [f64]>,
    pub firing: &'a Firing,
    pub cfg: SolveConfig,
    /// Sorted sample times (s), empty for none.
    pub t_eval: &'a [f64],
}

/// One validated row of a cycling batch: its model, carrier, port drive, loads and burst.
pub struct CycleRow<M> {
    pub model: M,
    pub carrier: Carrier,
    pub port: Option<PortDrive>,
    pub loads: PathLoads,
    pub pad: Option<ShoulderPad>,
    pub burst: Burst,
}

impl<M> CycleRow<M> {
    /// The row's inputs to one cycling solve, with the batch's `firing` and `cfg`.
    pub fn input<'a>(&'a self, firing: &'a Firing, cfg: &'a SolveConfig) -> CycleInput<'a, M> {
        CycleInput {
            model: &self.model,
            carrier: &self.carrier,
            port: self.port.as_ref(),
            loads: &self.loads,
            pad: self.pad.as_ref(),
            burst: &self.burst,
            firing,
            cfg,
        }
    }
}

/// Where a cycling batch writes, row by row: a summary and a report each, rounds x
/// shot_values shot values and len(t_eval) x NF samples.
pub struct CycleBatchOut<'a> {
    pub summaries: &'a mut [Summary],
    pub reports: &'a mut [CycleReport],
    pub shot_angles: &'a mut [f64],
    pub samples: Option<&'a mut [f64]>,
}

impl CycleBatch<'_> {
    /// Every row's model and carrier, checked (a bad row named by its index).
    pub fn validate<M: crate::solve::batch::RowModel<N> + Host<N>, const N: usize>(
        &self,
    ) -> Result<Vec<CycleRow<M>>, CoreError> {
        let p = M::N_PARAMS;
        let n = self.params.len() / p.max(1);
        if self.params.len() != n * p || self.carriers.len() != n * crate::models::carrier::N_CARRIER {
            return Err(CoreError::InvalidInput(format!(
                "{} model values and {} carrier values do not make rows of {p} and {}",
                self.params.len(),
                self.carriers.len(),
                crate::models::carrier::N_CARRIER
            )));
        }
        for (what, rows, w) in
            [("port-drive", self.ports, N_PORT), ("load", self.loads, N_LOADS), ("pad", self.pads, N_PAD)]
        {
            if rows.is_some_and(|r| r.len() != n * w) {
                return Err(CoreError::InvalidInput(format!("{what} rows need shape ({n}, {w})")));
            }
        }
        if self.burst_rows.is_some_and(|b| b.len() != n * crate::solve::batch::N_BURST_COLS) {
            return Err(CoreError::InvalidInput(format!(
                "per-row burst values need shape ({n}, {})",
                crate::solve::batch::N_BURST_COLS
            )));
        }
        crate::solve::batch::check_t_eval(self.t_eval, self.cfg.t_end)?;
        self.cfg.validate()?;
        let mut rows = crate::error::try_vec_with_capacity("the cycling rows", n)?;
        for i in 0..n {
            let row = || -> Result<CycleRow<M>, CoreError> {
                let model = M::from_row(&self.params[i * p..(i + 1) * p], self.cfg.gravity)?;
                let nc = crate::models::carrier::N_CARRIER;
                let carrier = Carrier::from_slice(&self.carriers[i * nc..(i + 1) * nc])?;
                let port = self.ports.map(|r| PortDrive::from_slice(&r[i * N_PORT..(i + 1) * N_PORT])).transpose()?;
                let loads = match self.loads {
                    Some(r) => PathLoads::from_slice(&r[i * N_LOADS..(i + 1) * N_LOADS])?,
                    None => PathLoads::default(),
                };
                let pad = self.pads.map(|r| ShoulderPad::from_slice(&r[i * N_PAD..(i + 1) * N_PAD])).transpose()?;
                let burst = crate::solve::batch::burst_for_row(self.burst, self.burst_rows, i);
                let w = model.weapon();
                check_cycle(&carrier, port.as_ref(), &loads, &burst, self.firing, w.ma, model.initial_state()[1], w.g)?;
                Ok(CycleRow { model, carrier, port, loads, pad, burst })
            };
            rows.push(row().map_err(|e| e.in_row(i))?);
        }
        Ok(rows)
    }
}

/// Rows a lane walk takes at a time (a few groups of lanes: enough to keep the lanes full,
/// few enough to share a batch between threads).
const ROWS_PER_WALK: usize = 4 * CYCLE_LANES;

/// Solve validated rows on the current rayon pool, a lane walk per chunk of rows
/// (`crate::solve::cycle_lanes`); false if `stop` was set first.
pub fn run_cycles<M: Host<N>, const N: usize, const NF: usize>(
    batch: &CycleBatch<'_>,
    rows: &[CycleRow<M>],
    out: CycleBatchOut<'_>,
    stop: &std::sync::atomic::AtomicBool,
) -> bool {
    use rayon::prelude::*;
    use std::sync::atomic::Ordering;
    let (w, n_t) = (shot_values(M::DOF) * batch.burst.rounds, batch.t_eval.len());
    let inputs: Vec<CycleInput<'_, M>> = rows.iter().map(|row| row.input(batch.firing, &batch.cfg)).collect();
    let mut samples: Vec<Option<&mut [f64]>> = match out.samples {
        Some(s) if n_t > 0 => s.chunks_mut(n_t * NF).map(Some).collect(),
        _ => (0..rows.len()).map(|_| None).collect(),
    };
    let mut outs: Vec<CycleOut<'_>> = out
        .shot_angles
        .chunks_mut(w.max(1))
        .zip(samples.iter_mut())
        .map(|(shots, samples)| CycleOut { shot_angles: shots, t_eval: batch.t_eval, samples: samples.take() })
        .collect();
    outs.truncate(rows.len());
    let mut results: Vec<(Summary, CycleReport)> = vec![(Summary::default(), CycleReport::failed()); rows.len()];
    let mut chunks: Vec<Vec<CycleOut<'_>>> = Vec::new();
    let mut outs = outs.into_iter();
    for _ in (0..rows.len()).step_by(ROWS_PER_WALK) {
        chunks.push(outs.by_ref().take(ROWS_PER_WALK).collect());
    }
    let halt = || stop.load(Ordering::Relaxed);
    inputs
        .par_chunks(ROWS_PER_WALK)
        .zip(results.par_chunks_mut(ROWS_PER_WALK))
        .zip(chunks.into_par_iter())
        .for_each(|((inputs, results), outs)| solve_cycle_rows::<M, N, NF>(inputs, outs, results, &halt));
    for ((summary, report), (s, r)) in out.summaries.iter_mut().zip(out.reports.iter_mut()).zip(results) {
        *summary = s;
        *report = r;
    }
    !stop.load(Ordering::Relaxed)
}
