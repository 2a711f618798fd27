//! The yardstick: a plain scalar DOPRI5 written from Hairer, Norsett & Wanner's
//! coefficients (dopri5.f), with none of the crate's integrator code: its own stages,
//! error norm, PI step control with libm powf and Hairer's initial step, on the crate's
//! planar physics (its right-hand side and the burst's force), restarted at every pulse
//! edge. Included by `examples/yardstick.rs` and `benches/engine.rs`.
use nalgebra::Vector4;
use shoulderfire::models::dynamics::Dynamics;
use shoulderfire::{Burst, Planar};

// Dormand & Prince (1980), as printed by Hairer (dopri5.f).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

/// One trajectory by the yardstick to `t_end` (s) at tolerances `rtol`, `atol`;
/// returns theta(t_end) (rad).
pub fn yardstick(model: &Planar, burst: &Burst, t_end: f64, rtol: f64, atol: f64) -> f64 {
    let mut y: Vector4<f64> = Dynamics::<4>::initial_state(model);
    let mut facold: f64 = 1e-4;
    for seg in burst.segments(t_end) {
        let piece = seg.coeffs(&burst.device);
        let f = |t: f64, y: &Vector4<f64>| Dynamics::<4>::rhs(model, piece.gas(t).into(), y);
        let (mut t, t1) = (seg.t0, seg.t1);
        let sk = |y0: &Vector4<f64>, y1: &Vector4<f64>| y0.zip_map(y1, |a, b| atol + rtol * a.abs().max(b.abs()));
        let mut k0 = f(t, &y);
        // Hairer's hinit.
        let s0 = sk(&y, &y);
        let (dnf, dny) = (k0.component_div(&s0).norm_squared(), y.component_div(&s0).norm_squared());
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 { 1e-6 } else { (dny / dnf).sqrt() * 0.01 };
        h = h.min(t1 - t);
        let f1 = f(t + h, &(y + k0 * h));
        let der2 = (f1 - k0).component_div(&s0).norm() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 { (h * 1e-3).max(1e-6) } else { (0.01 / der12).powf(0.2) };
        h = (100.0 * h).min(h1).min(t1 - t);
        let mut rejected = false;
        loop {
            let last = t + 1.01 * h >= t1;
            if last {
                h = t1 - t;
            }
            let mut k = [k0; 7];
            for s in 1..7 {
                let mut ys = y;
                for j in 0..s {
                    ys += k[j] * (A[s][j] * h);
                }
                k[s] = f(t + C[s] * h, &ys);
            }
            let mut y1 = y;
            for j in 0..6 {
                y1 += k[j] * (A[6][j] * h);
            }
            let mut e = Vector4::zeros();
            for j in 0..7 {
                e += k[j] * (E[j] * h);
            }
            let err = (e.component_div(&sk(&y, &y1)).norm_squared() / 4.0).sqrt();
            // Hairer's PI controller: fac11 = err^0.2 - 0.04, fac = fac11 / facold^0.04 / 0.9.
            let fac11 = err.powf(0.2 - 0.04 * 0.75);
            if err <= 1.0 {
                let fac = (fac11 / facold.powf(0.04) / 0.9).clamp(0.1, 5.0);
                facold = err.max(1e-4);
                y = y1;
                k0 = k[6];
                t = if last { t1 } else { t + h };
                let h_new = h / fac;
                h = if rejected { h_new.min(h) } else { h_new };
                rejected = false;
                if last {
                    break;
                }
            } else {
                h /= (fac11 / 0.9).min(5.0);
                rejected = true;
            }
        }
    }
    y[1]
}
