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

/// The 20-inch rifle-gas upper on M193 (Le Duc from MODEL.md's check values: 990 m/s, 380 MPa,
/// 1.0 ms), its port at 12.25 in, a 15-inch tube and the chamber's fitted constants, with
/// a burst of `rounds` whose barrel time and muzzle velocity are the port drive's. The
/// numbers mirror the Python presets (`GasPort()`).
#[allow(dead_code)] // the engine bench and the lane walk's test take it, the examples do not
pub fn rifle_gas_port(rounds: usize) -> (shoulderfire::models::gas_port::PortDrive, shoulderfire::Burst) {
    use shoulderfire::models::gas_port::{le_duc, PortDrive};
    let inch = 0.0254;
    let (m_b, area) = (55.0 * 6.479891e-5, std::f64::consts::PI * 5.70e-3f64.powi(2) / 4.0);
    let case = 44.7e-3;
    let (a, b, u0) = le_duc(m_b, area, 990.0, 20.0 * inch - case, 380e6, 1.0e-3).expect("M193's numbers");
    let port = PortDrive::from_slice(&[
        a,
        b,
        u0,
        m_b,
        area,
        20.0 * inch - case,
        12.25 * inch - case,
        15.0 * inch / 1000.0,
        20.0 * inch / 1000.0,
        1e-6,
        std::f64::consts::PI * (0.5 * inch).powi(2) / 4.0,
        4.888e-4,
        1.25,
        5e-3,
        0.3e-3,
        7e-3,
    ])
    .expect("a valid port row");
    let burst = shoulderfire::Burst {
        rounds,
        barrel_time: port.t_exit(),
        muzzle_velocity: port.velocity(port.l_t),
        ..shoulderfire::Burst::default()
    };
    (port, burst)
}
