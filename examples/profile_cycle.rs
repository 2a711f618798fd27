//! A fixed workload for profilers (perf, callgrind): N shooters (K1, K2, C1, C2 uniform in
//! +-50 %) firing 10 automatic rounds, the operating group timing the shots
//! (docs/mechanism.md), on this thread: on the lane walk that every cycling batch runs
//! (`solve::cycle_lanes`), or with `scalar` one trajectory after another on the scalar
//! reference. With `fixed` the same shooters fire 10 rounds at 857 rpm on the lane engine
//! instead, for comparison.
//!   cargo build --profile profiling --example profile_cycle
//!   valgrind --tool=callgrind target/profiling/examples/profile_cycle 200
use shoulderfire::models::carrier::{Carrier, FireMode, Firing};
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::models::planar::N_PLANAR;
use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput};
use shoulderfire::solve::cycle::{solve_cycle, CycleInput, CycleOut};
use shoulderfire::{Burst, Gravity, Params, Planar, SolveConfig, Summary};

#[path = "common/rows.rs"]
mod rows;

fn main() {
    let n: usize = std::env::args().nth(1).map_or(1_000, |a| a.parse().expect("N"));
    let fixed = std::env::args().any(|a| a == "fixed");
    let params = rows::random_params(n);
    if fixed {
        let burst = Burst { rounds: 10, rate_rpm: 857.0, ..Burst::default() };
        let cfg = SolveConfig { t_end: Burst::t_end_after(10, 857.0), ..SolveConfig::default() };
        let input = BatchInput { params: &params, burst: &burst, burst_rows: None, cfg, t_eval: None };
        let (mut summaries, mut shots) = (vec![Summary::default(); n], vec![0.0; n * 20]);
        let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
        run_batch_with_threads::<Planar, N_PLANAR>(&input, &mut out, Some(1)).expect("valid rows");
        println!("fixed: mean theta_end {}", summaries.iter().map(|s| s.theta_end).sum::<f64>() / n as f64);
        return;
    }
    let burst = Burst { rounds: 10, ..Burst::default() };
    let (carrier, firing) = (Carrier::default(), Firing { mode: FireMode::Automatic, pulls: vec![], early_end: true });
    let cfg = SolveConfig { t_end: 2.0, ..SolveConfig::default() };
    if !std::env::args().any(|a| a == "scalar") {
        lane_walk(&params, &burst, &carrier, &firing, cfg);
        return;
    }
    let (mut angles, mut sum, mut nfev) = (vec![0.0; 20], 0.0, 0);
    for row in params.chunks(N_PARAMS) {
        let model = Planar::new(&Params::from_slice(row).expect("a valid row"), Gravity::Compensated).expect("valid");
        let loads = Default::default();
        let input = CycleInput {
            model: &model,
            carrier: &carrier,
            port: None,
            loads: &loads,
            pad: None,
            burst: &burst,
            firing: &firing,
            cfg: &cfg,
        };
        let (summary, _) = solve_cycle::<Planar, N_PLANAR, 6>(
            &input,
            CycleOut { shot_angles: &mut angles, t_eval: &[], samples: None },
        );
        sum += summary.theta_end;
        nfev += summary.stats.nfev;
    }
    println!("automatic: mean theta_end {}, mean nfev {}", sum / n as f64, nfev as f64 / n as f64);
}

/// The same rows as one cycling batch on one thread (the lane walk).
fn lane_walk(params: &[f64], burst: &Burst, carrier: &Carrier, firing: &Firing, cfg: SolveConfig) {
    use shoulderfire::observe::cycle::CycleReport;
    use shoulderfire::solve::cycle_batch::{run_cycles, CycleBatch, CycleBatchOut};
    let n = params.len() / N_PARAMS;
    let carriers: Vec<f64> = (0..n).flat_map(|_| carrier.to_array()).collect();
    let batch = CycleBatch {
        params,
        carriers: &carriers,
        ports: None,
        loads: None,
        pads: None,
        burst,
        burst_rows: None,
        firing,
        cfg,
        t_eval: &[],
    };
    let rows = batch.validate::<Planar, N_PLANAR>().expect("valid rows");
    let (mut summaries, mut reports) = (vec![Summary::default(); n], vec![CycleReport::failed(); n]);
    let mut shots = vec![0.0; n * 20];
    let out =
        CycleBatchOut { summaries: &mut summaries, reports: &mut reports, shot_angles: &mut shots, samples: None };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
    let stop = std::sync::atomic::AtomicBool::new(false);
    pool.install(|| run_cycles::<Planar, N_PLANAR, 6>(&batch, &rows, out, &stop));
    let nfev: u64 = summaries.iter().map(|s| s.stats.nfev).sum();
    let theta = summaries.iter().map(|s| s.theta_end).sum::<f64>() / n as f64;
    println!("automatic (lane walk): mean theta_end {theta}, mean nfev {}", nfev as f64 / n as f64);
}
