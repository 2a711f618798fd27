//! The fixed inputs of the benches and profiling examples (included with `#[path]`).
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::Params;

/// `n` parameter rows with K1, K2, C1, C2 uniform in +-50 % of Table 1 (a fixed LCG, so
/// every run measures the same inputs).
pub fn random_params(n: usize) -> Vec<f64> {
    let base = Params::default().to_array();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(n * N_PARAMS);
    for _ in 0..n {
        let mut row = base;
        for col in [4, 5, 6, 7] {
            row[col] *= 0.5 + next();
        }
        out.extend_from_slice(&row);
    }
    out
}

/// The median of timings (the middle one; the upper middle for an even count).
#[allow(dead_code)] // the profiling examples include these inputs but time nothing
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
