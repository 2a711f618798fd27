//! The cycling lane walk (solve/cycle_lanes.rs, behind every cycling batch) against the
//! scalar reference (solve/cycle.rs `solve_cycle`): every row's summary, report, shots and
//! samples to the bit, on 1, 2 and 7 threads, over the mechanism's features and both models;
//! and the batches never touch the scalar reference.

use std::sync::atomic::AtomicBool;

use shoulderfire::method::rk::scalar_integrators;
use shoulderfire::method::rk::Method;
use shoulderfire::models::carrier::{Carrier, FireMode, Firing, Host};
use shoulderfire::models::gas_port::PortDrive;
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::models::path_loads::N_LOADS;
use shoulderfire::models::planar::{Planar, N_PLANAR};
use shoulderfire::models::spatial::{Spatial, SpatialParams, N_SPATIAL};
use shoulderfire::observe::cycle::{CycleReport, Outcome};
use shoulderfire::observe::shots::shot_values;
use shoulderfire::solve::batch::RowModel;
use shoulderfire::solve::cycle::{scalar_cycle_solves, solve_cycle, CycleOut};
use shoulderfire::solve::cycle_batch::{run_cycles, CycleBatch, CycleBatchOut};
use shoulderfire::{Burst, Options, Params, SolveConfig, Summary};

#[path = "../../examples/common/rows.rs"]
#[allow(dead_code)] // the benches' fixtures: this test takes the port drive's only
mod rows;

/// A fixed LCG in [0, 1): the same rows every run.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The rows of a case: model rows (K1, K2, C1, C2 in +-40 %, a delayed aim control on every
/// third), carriers (J_c varied), and the optional port, load and pad rows.
struct Case {
    name: &'static str,
    params: Vec<f64>,
    carriers: Vec<f64>,
    ports: Option<Vec<f64>>,
    loads: Option<Vec<f64>>,
    pads: Option<Vec<f64>>,
    burst: Burst,
    firing: Firing,
    cfg: SolveConfig,
    t_eval: Vec<f64>,
}

const ROWS: usize = 37;

/// The step limit of the case that some rows reach (6 automatic rounds take 260-400 steps).
const STEP_LIMIT: u64 = 320;

fn model_rows(base: Vec<f64>, rng: &mut Lcg) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 0..ROWS {
        let mut row = base.clone();
        for col in [4, 5, 6, 7] {
            row[col] *= 0.6 + 0.8 * rng.next();
        }
        if i % 3 == 1 {
            // tau_c, Kp_theta, Kd_theta, Tmax_theta: the trained shooter's pitch loop.
            row[N_PARAMS - 4..N_PARAMS].copy_from_slice(&[0.15, 259.7, 0.0, 20.0]);
        }
        out.extend(row);
    }
    out
}

fn carriers(carrier: Carrier, rng: &mut Lcg) -> Vec<f64> {
    (0..ROWS).flat_map(|_| Carrier { j_c: carrier.j_c * (0.85 + 0.3 * rng.next()), ..carrier }.to_array()).collect()
}

/// Loads along the path: none, typical, a pick-up, or heavy enough to stick, by row.
fn loads() -> Vec<f64> {
    let typical = [25.0, 0.005, 0.045, 30.0, 0.02, 15.0, 0.008, 5.0, 0.0];
    let pickup = [25.0, 0.005, 0.045, 30.0, 0.02, 15.0, 0.008, 5.0, 0.07];
    let stuck = [250.0, 0.005, 0.045, 300.0, 0.02, 15.0, 0.008, 60.0, 0.0];
    (0..ROWS).flat_map(|i| [[0.0; N_LOADS], typical, pickup, stuck][i % 4]).collect()
}

/// The linear shoulder, a one-sided pad, and a pad with a grip, by row.
fn pads() -> Vec<f64> {
    (0..ROWS).flat_map(|i| [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2000.0, 20.0]][i % 3]).collect()
}

/// The 20-inch rifle-gas upper's port drive (the engine bench's) with a 6-round burst.
fn port() -> (PortDrive, Burst) {
    let (port, burst) = rows::rifle_gas_port(6);
    (port, burst)
}

fn automatic() -> Firing {
    Firing { mode: FireMode::Automatic, pulls: vec![], early_end: true }
}

fn cfg(method: Method) -> SolveConfig {
    SolveConfig { t_end: 2.0, opts: Options { method, ..Options::default() }, ..SolveConfig::default() }
}

fn cases() -> Vec<(Case, bool)> {
    let mut rng = Lcg(0x5EED);
    let planar = Params::default().to_array().to_vec();
    let spatial = SpatialParams::default().to_row();
    let (port, port_burst) = port();
    let port_carrier = Carrier { m_c: 14.5 * 0.028349523125, s_max: 0.095, s_feed: 0.0805, ..Carrier::default() };
    let semi_pulls: Vec<f64> = (0..6).map(|k| 0.2 * k as f64).collect();
    let rounds = Burst { rounds: 6, ..Burst::default() };
    let samples: Vec<f64> = (0..40).map(|k| 0.01 * k as f64).collect();
    vec![
        (
            Case {
                name: "planar: loads, pads, samples",
                params: model_rows(planar.clone(), &mut rng),
                carriers: carriers(Carrier::default(), &mut rng),
                ports: None,
                loads: Some(loads()),
                pads: Some(pads()),
                burst: rounds.clone(),
                firing: automatic(),
                cfg: cfg(Method::Dopri5),
                t_eval: samples.clone(),
            },
            false,
        ),
        (
            Case {
                name: "planar: round one's impulse alone, DOP853",
                params: model_rows(planar.clone(), &mut rng),
                carriers: carriers(Carrier::default(), &mut rng),
                ports: None,
                loads: None,
                pads: None,
                burst: rounds.clone(),
                firing: automatic(),
                cfg: cfg(Method::Dop853),
                t_eval: vec![],
            },
            false,
        ),
        (
            Case {
                name: "planar: the port drive with loads and pads",
                params: model_rows(planar.clone(), &mut rng),
                carriers: carriers(port_carrier, &mut rng),
                ports: Some((0..ROWS).flat_map(|_| port.to_array()).collect()),
                loads: Some(loads()),
                pads: Some(pads()),
                burst: port_burst.clone(),
                firing: automatic(),
                cfg: cfg(Method::Dopri5),
                t_eval: samples.clone(),
            },
            false,
        ),
        (
            Case {
                name: "planar: semi-automatic pulls",
                params: model_rows(planar.clone(), &mut rng),
                carriers: carriers(Carrier::default(), &mut rng),
                ports: None,
                loads: Some(loads()),
                pads: None,
                burst: rounds.clone(),
                firing: Firing { mode: FireMode::Semi, pulls: semi_pulls, early_end: true },
                cfg: cfg(Method::Dopri5),
                t_eval: vec![],
            },
            false,
        ),
        (
            Case {
                // Rows that cannot step end while their neighbours are between the check
                // and their attempt: the lanes refilled are checked alone.
                name: "planar: a step limit that some rows reach",
                params: model_rows(planar, &mut rng),
                carriers: carriers(Carrier::default(), &mut rng),
                ports: None,
                loads: Some(loads()),
                pads: None,
                burst: rounds.clone(),
                firing: automatic(),
                cfg: SolveConfig {
                    opts: Options { max_steps: STEP_LIMIT, ..Options::default() },
                    ..cfg(Method::Dopri5)
                },
                t_eval: vec![],
            },
            false,
        ),
        (
            Case {
                name: "spatial: loads, pads, samples",
                params: model_rows(spatial.clone(), &mut rng),
                carriers: carriers(Carrier::default(), &mut rng),
                ports: None,
                loads: Some(loads()),
                pads: Some(pads()),
                burst: rounds,
                firing: automatic(),
                cfg: cfg(Method::Dopri5),
                t_eval: samples,
            },
            true,
        ),
        (
            Case {
                name: "spatial: the port drive, DOP853",
                params: model_rows(spatial, &mut rng),
                carriers: carriers(port_carrier, &mut rng),
                ports: Some((0..ROWS).flat_map(|_| port.to_array()).collect()),
                loads: Some(loads()),
                pads: None,
                burst: port_burst,
                firing: automatic(),
                cfg: cfg(Method::Dop853),
                t_eval: vec![],
            },
            true,
        ),
    ]
}

/// Every row's outputs, rendered so that equal text is equal bits (`{:?}` prints each f64's
/// shortest round-trip form; the arrays as raw bits).
type Rendered = Vec<String>;

fn render(summary: &Summary, report: &CycleReport, shots: &[f64], samples: &[f64]) -> String {
    let bits = |v: &[f64]| v.iter().map(|x| format!("{:x}", x.to_bits())).collect::<Vec<_>>().join(",");
    format!("{summary:?}\n{report:?}\n{}\n{}", bits(shots), bits(samples))
}

fn reference<M: RowModel<N> + Host<N>, const N: usize, const NF: usize>(case: &Case) -> (Rendered, Vec<i32>) {
    let batch = batch_of(case);
    let rows = batch.validate::<M, N>().expect("valid rows");
    let w = shot_values(M::DOF) * case.burst.rounds;
    let before = scalar_cycle_solves();
    let mut outcomes = Vec::new();
    let rendered = rows
        .iter()
        .map(|row| {
            let input = row.input(&case.firing, &case.cfg);
            let (mut shots, mut samples) = (vec![0.0; w], vec![0.0; case.t_eval.len() * NF]);
            let out = CycleOut { shot_angles: &mut shots, t_eval: &case.t_eval, samples: Some(&mut samples) };
            let (s, r) = solve_cycle::<M, N, NF>(&input, out);
            outcomes.push(r.outcome.code());
            render(&s, &r, &shots, &samples)
        })
        .collect();
    // The counter counts the reference's solves (so that its staying put below means something).
    assert_eq!(scalar_cycle_solves(), before + rows.len() as u64);
    (rendered, outcomes)
}

/// Row `i` of `case` as a case of its own.
fn row_alone(case: &Case, i: usize) -> Case {
    let rows = |v: &[f64]| {
        let w = v.len() / ROWS;
        v[i * w..(i + 1) * w].to_vec()
    };
    Case {
        name: case.name,
        params: rows(&case.params),
        carriers: rows(&case.carriers),
        ports: case.ports.as_deref().map(rows),
        loads: case.loads.as_deref().map(rows),
        pads: case.pads.as_deref().map(rows),
        burst: case.burst.clone(),
        firing: case.firing.clone(),
        cfg: case.cfg,
        t_eval: case.t_eval.clone(),
    }
}

fn batch_of(case: &Case) -> CycleBatch<'_> {
    CycleBatch {
        params: &case.params,
        carriers: &case.carriers,
        ports: case.ports.as_deref(),
        loads: case.loads.as_deref(),
        pads: case.pads.as_deref(),
        burst: &case.burst,
        burst_rows: None,
        firing: &case.firing,
        cfg: case.cfg,
        t_eval: &case.t_eval,
    }
}

fn on_lanes<M: RowModel<N> + Host<N>, const N: usize, const NF: usize>(case: &Case, threads: usize) -> Rendered {
    let batch = batch_of(case);
    let rows = batch.validate::<M, N>().expect("valid rows");
    let n = rows.len();
    let w = shot_values(M::DOF) * case.burst.rounds;
    let (mut summaries, mut reports) = (vec![Summary::default(); n], vec![CycleReport::failed(); n]);
    let (mut shots, mut samples) = (vec![0.0; n * w], vec![0.0; n * case.t_eval.len() * NF]);
    let out = CycleBatchOut {
        summaries: &mut summaries,
        reports: &mut reports,
        shot_angles: &mut shots,
        samples: Some(&mut samples),
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    assert!(pool.install(|| run_cycles::<M, N, NF>(&batch, &rows, out, &AtomicBool::new(false))));
    let m = case.t_eval.len() * NF;
    (0..n)
        .map(|i| render(&summaries[i], &reports[i], &shots[i * w..(i + 1) * w], &samples[i * m..(i + 1) * m]))
        .collect()
}

/// The case's rows on lanes against their reference; the outcomes they reached.
fn check<M: RowModel<N> + Host<N>, const N: usize, const NF: usize>(case: &Case) -> Vec<i32> {
    let (want, outcomes) = reference::<M, N, NF>(case);
    let before = scalar_cycle_solves();
    let integrators = scalar_integrators();
    for threads in [1, 2, 7] {
        let got = on_lanes::<M, N, NF>(case, threads);
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "{}: row {i} on {threads} threads", case.name);
        }
    }
    // A batch of one row (a lone simulate()) walks one lane.
    for i in [0, 1] {
        let one = on_lanes::<M, N, NF>(&row_alone(case, i), 1);
        assert_eq!(one[0], want[i], "{}: row {i} alone", case.name);
    }
    assert_eq!(scalar_cycle_solves(), before, "{}: a batch ran the scalar reference", case.name);
    // Nor its attempt loop: the lanes share one step control, the fixed-rate engine's.
    assert_eq!(scalar_integrators(), integrators, "{}: a batch made a scalar integrator", case.name);
    outcomes
}

/// One test, so that no other test of this binary moves the scalar reference's counter
/// while a batch runs. The rows reach every outcome but a cut one: complete bursts, a
/// stuck carrier and short strokes (a weak J_c on the heavy loads).
#[test]
fn every_cycling_batch_row_is_its_scalar_reference_to_the_bit_on_any_thread_count() {
    let mut outcomes = std::collections::BTreeSet::new();
    for (case, spatial) in cases() {
        let seen = match (spatial, case.ports.is_some()) {
            (false, false) => check::<Planar, N_PLANAR, { N_PLANAR + 2 }>(&case),
            (false, true) => check::<Planar, N_PLANAR, { N_PLANAR + 3 }>(&case),
            (true, false) => check::<Spatial, N_SPATIAL, { N_SPATIAL + 2 }>(&case),
            (true, true) => check::<Spatial, N_SPATIAL, { N_SPATIAL + 3 }>(&case),
        };
        outcomes.extend(seen);
        if case.cfg.opts.max_steps == STEP_LIMIT {
            let (rows, _) = reference::<Planar, N_PLANAR, { N_PLANAR + 2 }>(&case);
            let limited = rows.iter().filter(|r| r.contains("MaxStepsReached")).count();
            assert!(limited > 0 && limited < ROWS, "{limited} of {ROWS} rows at the step limit");
        }
    }
    assert!(outcomes.contains(&Outcome::Complete.code()) && outcomes.contains(&Outcome::Stuck.code()), "{outcomes:?}");
}
