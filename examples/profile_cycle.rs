//! A fixed workload for profilers (perf, callgrind): N shooters (K1, K2, C1, C2 uniform in
//! +-50 %) firing 10 automatic rounds, the operating group timing the shots
//! (docs/mechanism.md), on this thread: on the lane walk that every cycling batch runs
//! (`solve::cycle_lanes`), or with `scalar` one trajectory after another on the scalar
//! reference. With `port` the 20-inch rifle-gas upper's chamber drives the carrier on the
//! carbine lower with its loads along the path, with `path` the typed impulse drives it on
//! that path (issue 46's pair), with `path-at-port-rate` the impulse that fires at the port's
//! rate. With `fixed` the same shooters fire 10 rounds at 857 rpm on
//! the lane engine instead, for comparison.
//!   cargo build --profile profiling --example profile_cycle
//!   valgrind --tool=callgrind target/profiling/examples/profile_cycle 200
use shoulderfire::models::carrier::{Carrier, FireMode, Firing};
use shoulderfire::models::gas_port::PortDrive;
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::models::path_loads::PathLoads;
use shoulderfire::models::planar::N_PLANAR;
use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput};
use shoulderfire::{Burst, Gravity, Params, Planar, SolveConfig, Summary};

#[path = "common/rows.rs"]
mod rows;

/// What drives the carrier, on which path.
struct Workload {
    burst: Burst,
    carrier: Carrier,
    port: Option<PortDrive>,
    loads: PathLoads,
    name: &'static str,
}

impl Workload {
    /// `params`' rows under this workload's drive and path.
    fn rows<'a>(&'a self, params: &'a [f64], firing: &'a Firing, cfg: SolveConfig) -> rows::CyclingRows<'a> {
        rows::CyclingRows {
            params,
            carrier: &self.carrier,
            port: self.port.as_ref(),
            loads: &self.loads,
            burst: &self.burst,
            firing,
            cfg,
        }
    }

    fn from_args() -> Self {
        let has = |word: &str| std::env::args().any(|a| a == word);
        let (port, burst) = rows::rifle_gas_port(10);
        let (carrier, loads) = rows::carbine_path();
        if has("port") {
            Workload { burst, carrier, port: Some(port), loads, name: "port drive" }
        } else if has("path-at-port-rate") {
            let carrier = Carrier { j_c: rows::J_C_AT_PORT_RATE, ..carrier };
            Workload { burst, carrier, port: None, loads, name: "impulse at the port's rate on its path" }
        } else if has("path") {
            Workload { burst, carrier, port: None, loads, name: "impulse on the port's path" }
        } else {
            let burst = Burst { rounds: 10, ..Burst::default() };
            Workload { burst, carrier: Carrier::default(), port: None, loads: PathLoads::default(), name: "automatic" }
        }
    }
}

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
    let work = Workload::from_args();
    let firing = Firing { mode: FireMode::Automatic, pulls: vec![], early_end: true };
    let cfg = SolveConfig { t_end: 2.0, ..SolveConfig::default() };
    if !std::env::args().any(|a| a == "scalar") {
        lane_walk(&params, &work, &firing, cfg);
        return;
    }
    let models: Vec<Planar> = params
        .chunks(N_PARAMS)
        .map(|row| Planar::new(&Params::from_slice(row).expect("a valid row"), Gravity::Compensated).expect("valid"))
        .collect();
    let (sum, nfev) = work.rows(&params, &firing, cfg).solve_scalar(&models);
    println!("{}: mean theta_end {}, mean nfev {}", work.name, sum / n as f64, nfev as f64 / n as f64);
}

/// The same rows as one cycling batch on one thread (the lane walk).
fn lane_walk(params: &[f64], work: &Workload, firing: &Firing, cfg: SolveConfig) {
    let n = params.len() / N_PARAMS;
    let rows = work.rows(params, firing, cfg);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
    let started = std::time::Instant::now();
    let summaries = rows.solve(&pool);
    let seconds = started.elapsed().as_secs_f64();
    let mean = |f: fn(&Summary) -> f64| summaries.iter().map(f).sum::<f64>() / n as f64;
    let (theta, nfev) = (mean(|s| s.theta_end), mean(|s| s.stats.nfev as f64));
    let (accepted, rejected) = (mean(|s| s.stats.naccepted as f64), mean(|s| s.stats.nrejected as f64));
    println!(
        "{} (lane walk): {seconds:.3} s, mean theta_end {theta}, mean nfev {nfev}, steps {accepted} accepted, {rejected} rejected",
        work.name
    );
}
