//! Throughput of the spatial model against the planar one, same engine, same rows
//! (K1 and C2 varied), one thread, AVX2 lanes where available:
//!   cargo run --release --example spatial_throughput 20000
use shoulderfire::excitation::Burst;
use shoulderfire::lanes::{solve_rows, LaneOut, RowSource, Run};
use shoulderfire::spatial::{Spatial, SpatialParams, SpatialSummary, N_SPATIAL};
use shoulderfire::{Gravity, ManGun, Params, SolveConfig, Summary};

struct Rows<M>(Vec<M>, Burst);

impl RowSource<4> for Rows<ManGun> {
    type Model = ManGun;
    fn row(&self, i: usize) -> (ManGun, Burst) {
        (self.0[i], self.1.clone())
    }
}

impl RowSource<N_SPATIAL> for Rows<Spatial> {
    type Model = Spatial;
    fn row(&self, i: usize) -> (Spatial, Burst) {
        (self.0[i], self.1.clone())
    }
}

fn planar(i: usize, n: usize) -> Params {
    let f = 0.5 + i as f64 / n as f64;
    Params { k1: 2000.0 * f, c2: 64.7 * (1.5 - f + 0.5), ..Params::default() }
}

/// Solve every row once; returns (trajectories per second, mean steps per trajectory).
fn rate<const N: usize, R: RowSource<N>>(rows: &R, n: usize, shot_values: usize) -> (f64, f64)
where
    <R::Model as shoulderfire::system::Model<N>>::Summary: Default + Clone + HasSteps,
{
    let cfg = SolveConfig::default();
    let mut sums = vec![Default::default(); n];
    let mut shots = vec![0.0; n * 3 * shot_values];
    let t = std::time::Instant::now();
    let out = LaneOut { summaries: &mut sums, shot_angles: &mut shots, samples: None };
    solve_rows(Run {
        rows,
        range: 0..n,
        cfg: &cfg,
        t_eval: &[],
        rounds: 3,
        out,
        on_step: |_, _, _: &_| {},
        poll: || true,
    });
    let rate = n as f64 / t.elapsed().as_secs_f64();
    (rate, sums.iter().map(HasSteps::steps).sum::<u64>() as f64 / n as f64)
}

trait HasSteps {
    fn steps(&self) -> u64;
}
impl HasSteps for Summary {
    fn steps(&self) -> u64 {
        self.stats.nsteps
    }
}
impl HasSteps for SpatialSummary {
    fn steps(&self) -> u64 {
        self.stats.nsteps
    }
}

fn main() {
    let n: usize = std::env::args().nth(1).map_or(20_000, |a| a.parse().expect("N"));
    let burst = Burst::default();
    let planar_rows =
        Rows((0..n).map(|i| ManGun::new(&planar(i, n), Gravity::Compensated).unwrap()).collect(), burst.clone());
    let spatial_rows = Rows(
        (0..n)
            .map(|i| {
                Spatial::new(&SpatialParams { planar: planar(i, n), ..Default::default() }, Gravity::Compensated)
                    .unwrap()
            })
            .collect(),
        burst,
    );
    for round in 0..3 {
        let (planar_rate, _) = rate(&planar_rows, n, 1);
        let (spatial_rate, steps) = rate(&spatial_rows, n, 2);
        println!(
            "round {round}: planar {planar_rate:.0} traj/s, spatial {spatial_rate:.0} traj/s, ratio {:.2} ({steps:.0} steps per spatial trajectory)",
            spatial_rate / planar_rate
        );
    }
}
