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

fn main() {
    let n: usize = std::env::args().nth(1).map_or(20_000, |a| a.parse().expect("N"));
    let (burst, cfg) = (Burst::default(), SolveConfig::default());
    for round in 0..3 {
        let rows =
            Rows((0..n).map(|i| ManGun::new(&planar(i, n), Gravity::Compensated).unwrap()).collect(), burst.clone());
        let (mut sums, mut shots) = (vec![Summary::default(); n], vec![0.0; n * 3]);
        let t = std::time::Instant::now();
        let out = LaneOut { summaries: &mut sums, shot_angles: &mut shots, samples: None };
        solve_rows(Run {
            rows: &rows,
            range: 0..n,
            cfg: &cfg,
            t_eval: &[],
            rounds: 3,
            out,
            on_step: |_, _, _: &_| {},
            poll: || true,
        });
        let planar_rate = n as f64 / t.elapsed().as_secs_f64();
        let rows = Rows(
            (0..n)
                .map(|i| {
                    Spatial::new(&SpatialParams { planar: planar(i, n), ..Default::default() }, Gravity::Compensated)
                        .unwrap()
                })
                .collect(),
            burst.clone(),
        );
        let (mut sums, mut shots) = (vec![SpatialSummary::default(); n], vec![0.0; n * 6]);
        let t = std::time::Instant::now();
        let out = LaneOut { summaries: &mut sums, shot_angles: &mut shots, samples: None };
        solve_rows(Run {
            rows: &rows,
            range: 0..n,
            cfg: &cfg,
            t_eval: &[],
            rounds: 3,
            out,
            on_step: |_, _, _: &_| {},
            poll: || true,
        });
        let spatial_rate = n as f64 / t.elapsed().as_secs_f64();
        let steps: u64 = sums.iter().map(|s| s.stats.nsteps).sum();
        println!(
            "round {round}: planar {planar_rate:.0} traj/s, spatial {spatial_rate:.0} traj/s, ratio {:.2} ({:.0} steps per spatial trajectory)",
            spatial_rate / planar_rate,
            steps as f64 / n as f64
        );
    }
}
