//! Criterion benches of the pure core. Compare a change with main:
//!   git switch main && cargo bench --bench engine -- --save-baseline main
//!   git switch my-branch && cargo bench --bench engine -- --baseline main
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use shoulderfire::models::device::Gas;
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::models::spatial::{Spatial, SpatialParams, N_SPATIAL};
use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput};
use shoulderfire::{solve, Burst, Gravity, Params, Planar, PlanarState, SolveConfig, Summary};

fn rhs(c: &mut Criterion) {
    let model = Planar::new(&Params::default(), Gravity::Compensated).unwrap();
    let y = PlanarState::new(0.19, 0.01, -0.8, 0.2);
    c.bench_function("rhs", |b| b.iter(|| model.rhs(Gas::axial(black_box(1000.0)).into(), black_box(&y))));
}

fn trajectory(c: &mut Criterion) {
    let (p, burst, cfg) = (Params::default(), Burst::default(), SolveConfig::default());
    c.bench_function("trajectory_default", |b| {
        b.iter(|| solve(black_box(&p), black_box(&burst), black_box(&cfg)).unwrap())
    });
}

#[path = "../examples/common/rows.rs"]
mod rows;
use rows::random_params;

fn batch(c: &mut Criterion) {
    let burst = Burst::default();
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    for n in [10_000usize, 100_000] {
        let params = random_params(n);
        group.throughput(Throughput::Elements(n as u64));
        for threads in [1usize, 2] {
            let input = BatchInput {
                params: &params,
                burst: &burst,
                burst_rows: None,
                cfg: SolveConfig::default(),
                t_eval: None,
            };
            let mut summaries = vec![Summary::default(); n];
            let mut shots = vec![0.0; n * burst.rounds * 2];
            group.bench_with_input(BenchmarkId::new(format!("{threads}_threads"), n), &n, |b, _| {
                b.iter(|| {
                    let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
                    run_batch_with_threads::<Planar, 4>(&input, &mut out, Some(threads)).unwrap()
                })
            });
        }
    }
    group.finish();
}

/// The spatial model on the same rows (yaw fields at MODEL.md's defaults), beside the
/// planar `batch/2_threads/100000`: issue 11 asks for at least half its throughput.
fn batch_spatial(c: &mut Criterion) {
    let burst = Burst::default();
    let n = 100_000;
    let yaw = SpatialParams::default();
    let params: Vec<f64> = random_params(n)
        .chunks(N_PARAMS)
        .flat_map(|row| row.iter().copied().chain([yaw.e, yaw.it, yaw.k3, yaw.c3, yaw.psi0]))
        .collect();
    let input =
        BatchInput { params: &params, burst: &burst, burst_rows: None, cfg: SolveConfig::default(), t_eval: None };
    let mut summaries = vec![Summary::default(); n];
    let mut shots = vec![0.0; n * burst.rounds * 4];
    let mut group = c.benchmark_group("batch_spatial");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function(BenchmarkId::new("2_threads", n), |b| {
        b.iter(|| {
            let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
            run_batch_with_threads::<Spatial, N_SPATIAL>(&input, &mut out, Some(2)).unwrap()
        })
    });
    group.finish();
}

/// The lane engine against the scalar integrator on the same 10^4 rows, one thread
/// each, for both pairs (issue 15's target is their ratio; `--example lanes_vs_scalar`
/// prints it). DOPRI5 keeps the bench names of earlier baselines.
fn lanes_vs_scalar(c: &mut Criterion) {
    use shoulderfire::method::rk::{Method, Options};
    use shoulderfire::solve::simulate::solve_scalar;
    let (burst, n) = (Burst::default(), 10_000usize);
    let params = random_params(n);
    let mut group = c.benchmark_group("lanes_vs_scalar");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    for (method, suffix) in [(Method::Dopri5, ""), (Method::Dop853, "_dop853")] {
        let cfg = SolveConfig { opts: Options { method, ..Options::default() }, ..SolveConfig::default() };
        let scalar_name = if suffix.is_empty() { "scalar_dopri5".to_string() } else { format!("scalar{suffix}") };
        group.bench_function(scalar_name, |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for row in params.chunks(N_PARAMS) {
                    let model = Planar::new(&Params::from_slice(row).unwrap(), Gravity::Compensated).unwrap();
                    sum += solve_scalar(&model, &burst, &cfg).1[1];
                }
                black_box(sum)
            })
        });
        let input = BatchInput { params: &params, burst: &burst, burst_rows: None, cfg, t_eval: None };
        let mut summaries = vec![Summary::default(); n];
        let mut shots = vec![0.0; n * burst.rounds * 2];
        group.bench_function(format!("lane_engine{suffix}"), |b| {
            b.iter(|| {
                let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
                run_batch_with_threads::<Planar, 4>(&input, &mut out, Some(1)).unwrap()
            })
        });
    }
    group.finish();
}

#[path = "../examples/common/yardstick.rs"]
mod plain;

/// The lane engine against the independent plain scalar DOPRI5 (`examples/common/yardstick.rs`)
/// on the same 10^4 rows, default scenario and rtol 1e-6, on 1 and 2 threads
/// (`--example yardstick` prints the ratios with the scalar integrator's too).
fn yardstick(c: &mut Criterion) {
    use rayon::prelude::*;
    let (burst, n, cfg) = (Burst::default(), 10_000usize, SolveConfig::default());
    let params = random_params(n);
    let models: Vec<Planar> = params
        .chunks(N_PARAMS)
        .map(|r| Planar::new(&Params::from_slice(r).unwrap(), Gravity::Compensated).unwrap())
        .collect();
    let mut group = c.benchmark_group("yardstick");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    let (rtol, atol, t_end) = (cfg.opts.rtol, cfg.opts.atol, cfg.t_end);
    let input = BatchInput { params: &params, burst: &burst, burst_rows: None, cfg, t_eval: None };
    let mut summaries = vec![Summary::default(); n];
    let mut shots = vec![0.0; n * burst.rounds * 2];
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_function(format!("plain_dopri5_{threads}_threads"), |b| {
            b.iter(|| {
                pool.install(|| models.par_iter().map(|m| plain::yardstick(m, &burst, t_end, rtol, atol)).sum::<f64>())
            })
        });
        group.bench_function(format!("lane_engine_{threads}_threads"), |b| {
            b.iter(|| {
                let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
                run_batch_with_threads::<Planar, 4>(&input, &mut out, Some(threads)).unwrap()
            })
        });
    }
    group.finish();
}

/// The operating group (issue 36): 1,000 shooters firing 10 rounds, automatic (the mechanism
/// times the shots, about 857 rpm) against a fixed-rate burst of the same rounds at the same
/// rate, on the lane engine and on the plain scalar integrator, one thread each.
fn operating_group(c: &mut Criterion) {
    use shoulderfire::models::carrier::Firing;
    use shoulderfire::models::carrier::{Carrier, FireMode};
    use shoulderfire::solve::simulate::solve_scalar;
    let n = 1_000usize;
    let params = random_params(n);
    let fixed = Burst { rounds: 10, rate_rpm: 857.0, ..Burst::default() };
    let cfg = SolveConfig { t_end: Burst::t_end_after(10, 857.0), ..SolveConfig::default() };
    let mut group = c.benchmark_group("operating_group");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    let input = BatchInput { params: &params, burst: &fixed, burst_rows: None, cfg, t_eval: None };
    let mut summaries = vec![Summary::default(); n];
    let mut shots = vec![0.0; n * fixed.rounds * 2];
    group.bench_function("fixed_lane_engine", |b| {
        b.iter(|| {
            let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
            run_batch_with_threads::<Planar, 4>(&input, &mut out, Some(1)).unwrap()
        })
    });
    let models: Vec<Planar> = params
        .chunks(N_PARAMS)
        .map(|row| Planar::new(&Params::from_slice(row).unwrap(), Gravity::Compensated).unwrap())
        .collect();
    group.bench_function("fixed_scalar", |b| {
        b.iter(|| black_box(models.iter().map(|m| solve_scalar(m, &fixed, &cfg).1[1]).sum::<f64>()))
    });
    let automatic = Burst { rounds: 10, ..Burst::default() };
    let (carrier, firing) = (Carrier::default(), Firing { mode: FireMode::Automatic, pulls: vec![], early_end: true });
    let loads = shoulderfire::models::path_loads::PathLoads::default();
    let cfg = SolveConfig { t_end: 2.0, ..SolveConfig::default() };
    let rows = rows::CyclingRows {
        params: &params,
        carrier: &carrier,
        port: None,
        loads: &loads,
        burst: &automatic,
        firing: &firing,
        cfg,
    };
    group.bench_function("automatic_cycle", |b| b.iter(|| black_box(rows.solve_scalar(&models))));
    group.finish();
    port_drive(c, &models, &params);
}

/// The port drive's cost (issue 46: at most 1.3x the impulse drive's): ten automatic rounds
/// on the carbine lower with its loads along the path, driven by the 20-inch rifle-gas
/// upper's chamber against the typed impulse J_c = 3 N s on the same path and against the
/// impulse that fires at the port's rate ([`rows::J_C_AT_PORT_RATE`]), on the scalar
/// reference and on the lane walk. The numbers mirror the Python presets (`GasPort()`,
/// `LOWERS["carbine"]`, `TYPICAL_LOADS`).
fn port_drive(c: &mut Criterion, models: &[Planar], params: &[f64]) {
    use shoulderfire::models::carrier::{Carrier, FireMode, Firing};
    let (models, params) = (&models[..200], &params[..200 * N_PARAMS]);
    let (port, burst) = rows::rifle_gas_port(10);
    let (carrier, loads) = rows::carbine_path();
    let firing = Firing { mode: FireMode::Automatic, pulls: vec![], early_end: true };
    let cfg = SolveConfig { t_end: 2.0, ..SolveConfig::default() };
    let mut group = c.benchmark_group("port_drive");
    group.sample_size(10);
    group.throughput(Throughput::Elements(models.len() as u64));
    // The same gun in round one's terms: the impulse that gives the port drive's rate.
    let at_port_rate = Carrier { j_c: rows::J_C_AT_PORT_RATE, ..carrier };
    let cases = [
        ("impulse_same_path", None, &carrier),
        ("impulse_at_port_rate", None, &at_port_rate),
        ("port_same_path", Some(&port), &carrier),
    ];
    let rows_of = |drive, carrier| rows::CyclingRows {
        params,
        carrier,
        port: drive,
        loads: &loads,
        burst: &burst,
        firing: &firing,
        cfg,
    };
    for (name, drive, carrier) in cases {
        let rows = rows_of(drive, carrier);
        group.bench_function(name, |bench| bench.iter(|| black_box(rows.solve_scalar(models))));
    }
    // The same rows as one batch on the lane walk, the production path (one thread).
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for (name, drive, carrier) in cases {
        let rows = rows_of(drive, carrier);
        group.bench_function(format!("{name}_lane_walk"), |bench| bench.iter(|| black_box(rows.solve(&pool))));
    }
    group.finish();
}

/// The range card's hit kernel on one range of a population (issue 38's setting: 5-round
/// bursts on the standing silhouette, 13 x 12 shift nodes per burst, 1 thread), and its
/// Phi against libm's erfc.
fn hit_kernel(c: &mut Criterion) {
    use shoulderfire::impact::hits::HitProblem;
    use shoulderfire::impact::normal::phi_of_offsets;
    let (rows, rounds, nh, nv) = (2_000usize, 5usize, 13usize, 12usize);
    let rule = |n: usize, sd: f64| -> (Vec<f64>, Vec<f64>) {
        let z: Vec<f64> = (0..n).map(|i| sd * 4.5 * (2.0 * i as f64 / (n - 1) as f64 - 1.0)).collect();
        let w: Vec<f64> = z.iter().map(|z| (-0.5 * (z / sd).powi(2)).exp()).collect();
        let total: f64 = w.iter().sum();
        (z, w.iter().map(|w| w / total).collect())
    };
    let ((zh, wh), (zv, wv)) = (rule(nh, 0.3), rule(nv, 0.25));
    let tile = |v: &[f64]| -> Vec<f64> { (0..rows).flat_map(|_| v.iter().copied()).collect() };
    let means: Vec<f64> = (0..rows * rounds * 2).map(|i| 0.1 * ((i * 7919 % 101) as f64 / 101.0 - 0.5)).collect();
    let shot_sd: Vec<f64> = (0..rows).flat_map(|_| [0.3, 0.25]).collect();
    let rects = [-0.2, 0.2, -0.836889, -0.036889, -0.25, 0.25, -0.036889, 0.623111, -0.11, 0.11, 0.623111, 0.883111];
    let (nodes_h, weights_h, nodes_v, weights_v) = (tile(&zh), tile(&wh), tile(&zv), tile(&wv));
    let problem = HitProblem {
        means: &means,
        shot_sd: &shot_sd,
        nodes_h: &nodes_h,
        weights_h: &weights_h,
        nodes_v: &nodes_v,
        weights_v: &weights_v,
        rects: &rects,
        min_pair_weight: shoulderfire::impact::hits::NEGLIGIBLE_WEIGHT,
        rows,
        rounds,
    };
    let mut group = c.benchmark_group("hit_kernel");
    group.throughput(Throughput::Elements(rows as u64));
    let mut out = vec![0.0; rows * (rounds + 1)];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    group.bench_function("distribution_1_thread", |b| b.iter(|| pool.install(|| problem.distribution(&mut out))));
    let centres: Vec<f64> = (0..1000).map(|i| -3.0 + 6.0 * i as f64 / 1000.0).collect();
    let mut phis = vec![0.0; centres.len()];
    group.throughput(Throughput::Elements(centres.len() as u64));
    group.bench_function("phi_lanes_1000", |b| b.iter(|| phi_of_offsets(black_box(0.1), &centres, 0.7, &mut phis)));
    group.bench_function("phi_libm_1000", |b| {
        b.iter(|| {
            for (o, c) in phis.iter_mut().zip(&centres) {
                *o = 0.5 * libm::erfc(-std::f64::consts::FRAC_1_SQRT_2 * ((black_box(0.1) - c) / 0.7));
            }
        })
    });
    group.finish();
}

/// The cycling right-hand side (issue 48's kernel): eight trajectories of different
/// shooters out of battery, one after another on the scalar path against side by side on
/// 8 and 4 lanes, and the same with the lanes in all four phases (each phase's kernel then
/// runs over every lane). The ratio is the ceiling of a cycling lane engine's stage work.
fn cycle_rhs(c: &mut Criterion) {
    use shoulderfire::models::carrier::{Carrier, Host};
    use shoulderfire::models::dynamics::Drive;
    use shoulderfire::models::planar::N_PLANAR;
    use shoulderfire::on_widest_vectors;
    use shoulderfire::solve::cycle::Phase;
    use shoulderfire::solve::cycle_rhs::{full_rhs_one, StageInputs};
    const NF: usize = CYCLE_NF;
    let params = random_params(8);
    let models: Vec<Planar> = params
        .chunks(N_PARAMS)
        .map(|r| Planar::new(&Params::from_slice(r).unwrap(), Gravity::Compensated).unwrap())
        .collect();
    let inputs = |mixed: bool| -> [StageInputs; 8] {
        let phases = [Phase::Free, Phase::Contact, Phase::Locked, Phase::Stuck];
        std::array::from_fn(|l| StageInputs {
            phase: if mixed { phases[l % 4] } else { Phase::Free },
            carrier: Carrier::default().coeffs(),
            weapon: models[l].weapon(),
            s: 0.01 + 0.005 * l as f64,
            sd: 3.0 - 0.2 * l as f64,
            f_c: 50.0 * l as f64,
            f_b: 0.0,
            extra: 0.0,
            chamber: 0.0,
        })
    };
    let y: [[f64; 8]; NF] =
        std::array::from_fn(|i| std::array::from_fn(|l| 1e-3 * (1.0 + i as f64) * (1.0 + 0.1 * l as f64)));
    let axial: [f64; 8] = std::array::from_fn(|l| 1000.0 + 100.0 * l as f64);
    let mut group = c.benchmark_group("cycle_rhs");
    group.throughput(Throughput::Elements(8));
    for (name, mixed) in [("free", false), ("four_phases", true)] {
        let inp = inputs(mixed);
        group.bench_function(BenchmarkId::new("scalar_8", name), |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for l in 0..8 {
                    let drive: Drive = Gas::axial(axial[l]).into();
                    let yl = nalgebra::SVector::<f64, NF>::from_fn(|i, _| y[i][l]);
                    sum +=
                        full_rhs_one::<Planar, N_PLANAR, NF>(&models[l], drive, black_box(&yl), &inp[l])[N_PLANAR + 1];
                }
                black_box(sum)
            })
        });
        let (m, i, yy, a) = (&models[..], &inp[..], &y, &axial);
        let (c8, c4) = (&planar_lanes::<8>(&models)[..], &planar_lanes::<4>(&models)[..]);
        group.bench_function(BenchmarkId::new("lanes_8", name), |b| {
            b.iter(|| black_box(on_widest_vectors!(lanes8(m: &[Planar], c8: &[PlanarLanes<8>], i: &[StageInputs], yy: &[[f64; 8]; NF], a: &[f64; 8]) -> f64)))
        });
        group.bench_function(BenchmarkId::new("lanes_4", name), |b| {
            b.iter(|| black_box(on_widest_vectors!(lanes4(m: &[Planar], c4: &[PlanarLanes<4>], i: &[StageInputs], yy: &[[f64; 8]; NF], a: &[f64; 8]) -> f64)))
        });
    }
    group.finish();
}

/// Eight trajectories' cycling right-hand sides, L lanes at a time (`cycle_rhs`).
#[inline(always)]
fn cycle_rhs_lanes<const L: usize>(
    models: &[Planar],
    coefs: &[PlanarLanes<L>],
    inp: &[shoulderfire::solve::cycle_rhs::StageInputs],
    y: &[[f64; 8]; CYCLE_NF],
    axial: &[f64; 8],
) -> f64 {
    use shoulderfire::method::simd::F;
    use shoulderfire::models::control::Aim;
    use shoulderfire::models::dynamics::Drive;
    use shoulderfire::models::planar::N_PLANAR;
    use shoulderfire::solve::cycle_rhs::{full_rhs_lanes, StageInputs};
    let mut sum = 0.0;
    for (block, start) in (0..8).step_by(L).enumerate() {
        let refs: [&Planar; L] = std::array::from_fn(|l| &models[start + l]);
        let coef = &coefs[block];
        let zero = F([0.0; L]);
        let gas = Gas { axial: F(std::array::from_fn(|l| axial[start + l])), normal_v: zero, normal_h: zero };
        let drive = Drive { gas, aim: Aim { pitch: F([-0.0; L]), yaw: F([-0.0; L]) } };
        let yl: [[f64; L]; CYCLE_NF] = std::array::from_fn(|i| std::array::from_fn(|l| y[i][start + l]));
        let inl: [StageInputs; L] = std::array::from_fn(|l| inp[start + l]);
        sum +=
            full_rhs_lanes::<Planar, N_PLANAR, CYCLE_NF, L>(&refs, coef, drive, black_box(&yl), &inl)[N_PLANAR + 1][0];
    }
    sum
}

#[inline(always)]
fn lanes8(
    m: &[Planar],
    c: &[PlanarLanes<8>],
    i: &[shoulderfire::solve::cycle_rhs::StageInputs],
    yy: &[[f64; 8]; CYCLE_NF],
    a: &[f64; 8],
) -> f64 {
    cycle_rhs_lanes::<8>(m, c, i, yy, a)
}

#[inline(always)]
fn lanes4(
    m: &[Planar],
    c: &[PlanarLanes<4>],
    i: &[shoulderfire::solve::cycle_rhs::StageInputs],
    yy: &[[f64; 8]; CYCLE_NF],
    a: &[f64; 8],
) -> f64 {
    cycle_rhs_lanes::<4>(m, c, i, yy, a)
}

/// The planar model's coefficients in L lanes.
type PlanarLanes<const L: usize> =
    <Planar as shoulderfire::models::dynamics::Dynamics<{ shoulderfire::models::planar::N_PLANAR }>>::Lanes<L>;

/// Lane blocks of eight models' coefficients, L lanes a block (built once, as a lane engine does).
fn planar_lanes<const L: usize>(models: &[Planar]) -> Vec<PlanarLanes<L>> {
    use shoulderfire::models::dynamics::Dynamics;
    models
        .chunks(L)
        .map(|block| {
            let mut coef = <Planar as Dynamics<{ shoulderfire::models::planar::N_PLANAR }>>::zero_lanes::<L>();
            for (l, m) in block.iter().enumerate() {
                m.set_lane(&mut coef, l);
            }
            coef
        })
        .collect()
}

/// The planar cycling state: the model's and (s, s_dot).
const CYCLE_NF: usize = shoulderfire::models::planar::N_PLANAR + 2;

criterion_group!(
    benches,
    rhs,
    trajectory,
    batch,
    batch_spatial,
    lanes_vs_scalar,
    yardstick,
    operating_group,
    hit_kernel,
    cycle_rhs
);
criterion_main!(benches);
