//! The fixed inputs of the benches and profiling examples (included with `#[path]`), and
//! the cycling batch on the lane walk that they time.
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

/// The carbine lower's carrier (14.5 oz, 95 mm travel, feed at 80.5 mm, J_c = 3 N s) and
/// its loads along the path (hammer, stripping, cam, friction): the path on which the
/// port drive is priced against the impulse drive (issue 46). The numbers mirror the Python
/// presets (`LOWERS["carbine"]`, `TYPICAL_LOADS`).
#[allow(dead_code)] // the engine bench and profile_cycle take it, the other examples do not
pub fn carbine_path() -> (shoulderfire::models::carrier::Carrier, shoulderfire::models::path_loads::PathLoads) {
    use shoulderfire::models::carrier::Carrier;
    use shoulderfire::models::path_loads::PathLoads;
    let carrier = Carrier { m_c: 14.5 * 0.028349523125, s_max: 0.095, s_feed: 0.0805, j_c: 3.0, ..Carrier::default() };
    let loads = PathLoads {
        f_h: 25.0,
        s_h0: 0.005,
        s_h1: 0.045,
        f_st: 30.0,
        s_lock: 0.02,
        f_cam: 15.0,
        s_u: 0.008,
        f_fr: 5.0,
        m_bolt: 0.0,
    };
    (carrier, loads)
}

/// The typed impulse (N s) that fires Table 1's shooter on [`carbine_path`] at the port
/// drive's rate (771.3 rpm with it against the 20-inch rifle-gas upper's 771.0): round one's
/// drive for the same gun, so that both drives solve the same burst over the same time
/// (found on a 0.01 N s grid with `sf.simulate`; tests/solve/test_port_drive.py holds it,
/// and benches/port_drive_cost.py reads it from here; docs/performance.md, "The port drive").
#[allow(dead_code)] // the engine bench and profile_cycle take it, the other examples do not
pub const J_C_AT_PORT_RATE: f64 = 2.82;

/// What drives a cycling batch's carrier, on which path: the rows a lane walk (or the scalar
/// reference) solves.
#[allow(dead_code)] // the engine bench and profile_cycle take it, the other examples do not
pub struct CyclingRows<'a> {
    pub params: &'a [f64],
    pub carrier: &'a shoulderfire::models::carrier::Carrier,
    pub port: Option<&'a shoulderfire::models::gas_port::PortDrive>,
    pub loads: &'a shoulderfire::models::path_loads::PathLoads,
    pub burst: &'a shoulderfire::Burst,
    pub firing: &'a shoulderfire::models::carrier::Firing,
    pub cfg: shoulderfire::SolveConfig,
}

#[allow(dead_code)]
impl CyclingRows<'_> {
    /// The rows as one cycling batch on `pool` (`run_cycles`, the lane walk every cycling
    /// batch runs), planar: their summaries.
    pub fn solve(&self, pool: &rayon::ThreadPool) -> Vec<shoulderfire::Summary> {
        use shoulderfire::models::planar::N_PLANAR;
        use shoulderfire::observe::cycle::CycleReport;
        use shoulderfire::solve::cycle_batch::{run_cycles, CycleBatch, CycleBatchOut};
        use shoulderfire::{Planar, Summary};
        let n = self.params.len() / N_PARAMS;
        let every = |row: &[f64]| -> Vec<f64> { (0..n).flat_map(|_| row.iter().copied()).collect() };
        let carriers = every(&self.carrier.to_array());
        let ports = self.port.map(|p| every(&p.to_array()));
        let loads = every(&self.loads.to_array());
        let batch = CycleBatch {
            params: self.params,
            carriers: &carriers,
            ports: ports.as_deref(),
            loads: Some(&loads),
            pads: None,
            burst: self.burst,
            burst_rows: None,
            firing: self.firing,
            cfg: self.cfg,
            t_eval: &[],
        };
        let rows = batch.validate::<Planar, N_PLANAR>().expect("valid rows");
        let (mut summaries, mut reports) = (vec![Summary::default(); n], vec![CycleReport::failed(); n]);
        let mut shots = vec![0.0; n * 2 * self.burst.rounds];
        let out =
            CycleBatchOut { summaries: &mut summaries, reports: &mut reports, shot_angles: &mut shots, samples: None };
        let stop = std::sync::atomic::AtomicBool::new(false);
        let done = match self.port {
            Some(_) => pool.install(|| run_cycles::<Planar, N_PLANAR, 7>(&batch, &rows, out, &stop)),
            None => pool.install(|| run_cycles::<Planar, N_PLANAR, 6>(&batch, &rows, out, &stop)),
        };
        assert!(done, "nothing stops the walk");
        summaries
    }

    /// The rows one after another on the scalar reference (`solve_cycle`), planar, each
    /// with its model in `models` (built from `params`, outside what a bench times): the
    /// sum of their theta_end (rad) and of their evaluations.
    pub fn solve_scalar(&self, models: &[shoulderfire::Planar]) -> (f64, u64) {
        use shoulderfire::models::planar::N_PLANAR;
        use shoulderfire::solve::cycle::{solve_cycle, CycleInput, CycleOut};
        use shoulderfire::Planar;
        let mut angles = vec![0.0; 2 * self.burst.rounds];
        let (mut theta_end, mut nfev) = (0.0, 0);
        for model in models {
            let input = CycleInput {
                model,
                carrier: self.carrier,
                port: self.port,
                loads: self.loads,
                pad: None,
                burst: self.burst,
                firing: self.firing,
                cfg: &self.cfg,
            };
            let out = CycleOut { shot_angles: &mut angles, t_eval: &[], samples: None };
            let summary = match self.port {
                Some(_) => solve_cycle::<Planar, N_PLANAR, 7>(&input, out).0,
                None => solve_cycle::<Planar, N_PLANAR, 6>(&input, out).0,
            };
            theta_end += summary.theta_end;
            nfev += summary.stats.nfev;
        }
        (theta_end, nfev)
    }
}
