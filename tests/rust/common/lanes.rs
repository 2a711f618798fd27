//! The lane engine on a list of models, for the integration tests (included with `#[path]`).
use shoulderfire::models::burst::Burst;
use shoulderfire::models::dynamics::Dynamics;
use shoulderfire::solve::lanes::{run_engine, LaneOut, RowSource, Run};
use shoulderfire::{SolveConfig, Summary};

/// Rows of any model for the lane engine, all firing one burst.
struct Rows<M>(Vec<M>, Burst);

impl<M: Dynamics<N>, const N: usize> RowSource<N> for Rows<M> {
    type Model = M;
    fn row(&self, i: usize) -> (M, Burst) {
        (self.0[i], self.1.clone())
    }
}

/// Solve `models` with L lanes: their summaries and shot values (rows x rounds x values).
pub fn solve_lanes<M: Dynamics<N>, const L: usize, const N: usize>(
    models: &[M],
    burst: &Burst,
    cfg: &SolveConfig,
) -> (Vec<Summary>, Vec<f64>) {
    let n = models.len();
    let w = shoulderfire::observe::shots::shot_values(M::DOF);
    let mut sums = vec![Summary::default(); n];
    let mut shots = vec![0.0; n * burst.rounds * w];
    let rows = Rows(models.to_vec(), burst.clone());
    let out = LaneOut { summaries: &mut sums, shot_angles: &mut shots, samples: None };
    let run = Run {
        rows: &rows,
        range: 0..n,
        cfg,
        t_eval: &[],
        rounds: burst.rounds,
        out,
        on_step: |_, _, _: &_| {},
        poll: || true,
    };
    assert!(run_engine::<L, N, _, _, _>(run));
    (sums, shots)
}
