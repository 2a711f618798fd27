//! The scalar integrator's work and error on the default rows (K1..C2 uniform in +-50 %),
//! for both pairs at four tolerances: the largest |theta(t_end)| error against DOP853
//! at rtol 1e-13, evaluations, attempted steps and rejections per trajectory. A quick
//! work-precision check for changes to the step control or the segment restarts (the
//! lane engine does the same arithmetic, so its numbers are these):
//!   cargo run --release --example scalar_work_precision
use shoulderfire::method::rk::{Method, Options};
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::solve::simulate::solve_scalar;
use shoulderfire::{Burst, Gravity, Params, Planar, SolveConfig};
#[path = "common/rows.rs"]
mod rows;
fn main() {
    let params = rows::random_params(2000);
    let burst = Burst::default();
    let solve = |rtol: f64, method| {
        let opts = Options { rtol, atol: rtol * 1e-3, method, ..Options::default() };
        let cfg = SolveConfig { opts, ..SolveConfig::default() };
        params
            .chunks(N_PARAMS)
            .map(|r| {
                let m = Planar::new(&Params::from_slice(r).unwrap(), Gravity::Compensated).unwrap();
                solve_scalar(&m, &burst, &cfg)
            })
            .collect::<Vec<_>>()
    };
    let reference = solve(1e-13, Method::Dop853);
    for method in [Method::Dopri5, Method::Dop853] {
        for rtol in [1e-3, 1e-6, 1e-8, 1e-10] {
            let t = std::time::Instant::now();
            let out = solve(rtol, method);
            let dt = t.elapsed().as_secs_f64() / 2000.0 * 1e6;
            let err = out.iter().zip(&reference).map(|(a, b)| (a.1[1] - b.1[1]).abs()).fold(0.0, f64::max);
            let nfev = out.iter().map(|o| o.2.nfev as f64).sum::<f64>() / 2000.0;
            let rej = out.iter().map(|o| o.2.nrejected as f64).sum::<f64>() / 2000.0;
            let steps = out.iter().map(|o| o.2.nsteps as f64).sum::<f64>() / 2000.0;
            println!(
                "{method:?} rtol {rtol:e}: err {err:.2e} nfev {nfev:.1} steps {steps:.1} rejected {rej:.2} {dt:.1} us"
            );
        }
    }
}
