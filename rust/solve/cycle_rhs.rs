//! A cycling trajectory's right-hand side (`crate::solve::cycle`), written once for one
//! trajectory and for lanes. What depends on a trajectory's own history (its phase, the
//! carrier's travel and speed as the phase has them, the drive on the carrier, the buffer
//! and the loads along the path, the pad, the chamber's rate) is branchy scalar code per
//! trajectory ([`StageInputs`], from `Cycle::stage_inputs`). It feeds one kernel over
//! [`Elementary`] per phase ([`full_rhs`]): the model's own dy/dt and the carrier's
//! mass-matrix system (`crate::models::carrier_system`). Lanes in different phases each
//! take their own phase's result ([`full_rhs_lanes`]), so that every lane's bits are those
//! of its trajectory alone on the scalar path.

use nalgebra::SVector;

use crate::method::fastmath::Elementary;
use crate::method::simd::{Real, F};
use crate::models::carrier::{body_at, Host};
use crate::models::carrier_system::{
    battery_pad_accel, free_accel_of, held_accel_of, BodyAt, CarrierCoeffs, WeaponPoint,
};
use crate::models::dynamics::{Drive, MAX_DOF};

/// Where the carrier is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// In battery (s = s_dot = 0, held by N >= 0): the model's own equations.
    Locked,
    /// Out of battery, off the buffer.
    Free,
    /// On the buffer (F_b = k_b (s - s_max) + c_b s_dot).
    Contact,
    /// Held where it turned by the loads along the path (a malfunction: s_dot = 0).
    Stuck,
}

/// What a stage's right-hand side takes of one cycling trajectory beyond its state.
#[derive(Debug, Clone, Copy)]
pub struct StageInputs {
    pub phase: Phase,
    /// The fields of the carrier moving now (less the bolt before its pick-up).
    pub carrier: CarrierCoeffs,
    pub weapon: WeaponPoint,
    /// The carrier's travel and speed as the phase has them (m, m/s): 0 in battery, the
    /// speed 0 when stuck.
    pub s: f64,
    pub sd: f64,
    /// Free or on the buffer: the drive on the carrier, and the force on s (the buffer's
    /// and the loads along the path against the motion) (N); else 0.
    pub f_c: f64,
    pub f_b: f64,
    /// The pad's generalized force on x beyond the linear shoulder (N; 0 without a pad).
    pub extra: f64,
    /// The chamber's dp_k/dt scaled as its state (m/s); 0 while vented or without one.
    pub chamber: f64,
}

/// [`StageInputs`]' numbers, for one trajectory (`f64`) or lanes (`F<L>`).
#[derive(Debug, Clone, Copy)]
pub struct StageCoeffs<T> {
    pub carrier: CarrierCoeffs<T>,
    pub weapon: WeaponPoint<T>,
    pub s: T,
    pub sd: T,
    pub f_c: T,
    pub f_b: T,
    pub extra: T,
    pub chamber: T,
}

impl StageInputs {
    pub fn coeffs(&self) -> StageCoeffs<f64> {
        let StageInputs { carrier, weapon, s, sd, f_c, f_b, extra, chamber, .. } = *self;
        StageCoeffs { carrier, weapon, s, sd, f_c, f_b, extra, chamber }
    }
}

/// dy/dt of the full state (the model's, then s, s_dot and with a chamber p_k) in `phase`,
/// for a `dof`-coordinate model at full state `y` whose own dy/dt there is `dy`. `body`
/// gives the model as the carrier's equations see it (asked only where needed: out of
/// battery, or in battery with the pad's force).
#[inline(always)]
pub fn full_rhs<T: Elementary, const N: usize, const NF: usize>(
    dof: usize,
    phase: Phase,
    y: &[T; NF],
    dy: &[T; N],
    body: impl Fn() -> BodyAt<T>,
    k: &StageCoeffs<T>,
) -> [T; NF] {
    let zero = T::splat(0.0);
    let mut out = [zero; NF];
    match phase {
        Phase::Locked => {
            out[..N].copy_from_slice(dy);
            // In battery the pad's force adds M^-1 e_x extra (the model's mass matrix).
            if k.extra.any_nonzero() {
                let a = battery_pad_accel(dof, &body().mass, k.extra);
                for i in 0..dof {
                    out[dof + i] = out[dof + i] + a[i];
                }
            }
        }
        Phase::Stuck => {
            let qdd = held_accel_of(dof, &body(), &k.weapon, &k.carrier, k.s, k.extra);
            out[..dof].copy_from_slice(&y[dof..2 * dof]);
            out[dof..2 * dof].copy_from_slice(&qdd[..dof]);
        }
        Phase::Free | Phase::Contact => {
            let (qdd, sdd) = free_accel_of(dof, &body(), &k.weapon, &k.carrier, k.s, k.sd, k.f_c, k.f_b, k.extra);
            out[..dof].copy_from_slice(&y[dof..2 * dof]);
            out[dof..2 * dof].copy_from_slice(&qdd[..dof]);
            out[N] = k.sd;
            out[N + 1] = sdd;
        }
    }
    if NF > N + 2 {
        out[N + 2] = k.chamber;
    }
    out
}

/// [`full_rhs`] on one trajectory: model `m` under `drive` at full state `y`.
pub fn full_rhs_one<M: Host<N>, const N: usize, const NF: usize>(
    m: &M,
    drive: Drive,
    y: &SVector<f64, NF>,
    inputs: &StageInputs,
) -> SVector<f64, NF> {
    let yb = SVector::<f64, N>::from_fn(|i, _| y[i]);
    let dy = m.rhs(drive, &yb);
    let ya: [f64; NF] = std::array::from_fn(|i| y[i]);
    let dya: [f64; N] = std::array::from_fn(|i| dy[i]);
    let out = full_rhs::<f64, N, NF>(M::DOF, inputs.phase, &ya, &dya, || body_at(m, &yb, &dy), &inputs.coeffs());
    SVector::from_fn(|i, _| out[i])
}

/// [`full_rhs`] on L lanes, each its own trajectory: models `models` (their coefficients
/// in lanes `coef`), under `drive`, at full states `y` (a column per lane), each lane in
/// its own phase. A lane's result is its trajectory's [`full_rhs_one`] to the bit.
/// Inlined, so that it runs at the vector width its caller is compiled for
/// (`crate::on_widest_vectors!`).
#[inline(always)]
pub fn full_rhs_lanes<M: Host<N>, const N: usize, const NF: usize, const L: usize>(
    models: &[&M; L],
    coef: &M::Lanes<L>,
    drive: Drive<F<L>>,
    y: &[[f64; L]; NF],
    inputs: &[StageInputs; L],
) -> [[f64; L]; NF] {
    let yb: [[f64; L]; N] = std::array::from_fn(|i| y[i]);
    let dy = M::rhs_lanes(coef, drive, &yb);
    let d = M::DOF;
    let lanes = |f: fn(&StageInputs) -> f64| pack(inputs, f);
    // The body once for all the phases that need it (every lane out of battery, and one in
    // battery under the pad's force): the mass matrix lane by lane (a model's own, as the
    // scalar path has it), the rest from the columns.
    let needs_body = inputs.iter().any(|k| k.phase != Phase::Locked || k.extra != 0.0);
    let body = if needs_body {
        let masses: [[[f64; MAX_DOF]; MAX_DOF]; L] =
            std::array::from_fn(|l| models[l].mass(&SVector::from_fn(|i, _| yb[i][l])));
        BodyAt {
            mass: std::array::from_fn(|i| std::array::from_fn(|j| F(std::array::from_fn(|l| masses[l][i][j])))),
            accel: std::array::from_fn(|j| if j < d { F(dy[d + j]) } else { F([0.0; L]) }),
            x: F(y[0]),
            xd: F(y[d]),
            sc: F(y[1]).sin_cos(),
            thd: F(y[d + 1]),
            psd: if d > 2 { F(y[d + 2]) } else { F([0.0; L]) },
        }
    } else {
        let zero = F([0.0; L]);
        BodyAt {
            mass: [[zero; MAX_DOF]; MAX_DOF],
            accel: [zero; MAX_DOF],
            x: zero,
            xd: zero,
            sc: (zero, zero),
            thd: zero,
            psd: zero,
        }
    };
    let body_of = || body;
    let k = StageCoeffs {
        carrier: CarrierCoeffs {
            m_c: lanes(|k| k.carrier.m_c),
            k_s: lanes(|k| k.carrier.k_s),
            s_pre: lanes(|k| k.carrier.s_pre),
            c_f: lanes(|k| k.carrier.c_f),
        },
        weapon: WeaponPoint {
            ma: lanes(|k| k.weapon.ma),
            delta: lanes(|k| k.weapon.delta),
            e: lanes(|k| k.weapon.e),
            g: lanes(|k| k.weapon.g),
        },
        s: lanes(|k| k.s),
        sd: lanes(|k| k.sd),
        f_c: lanes(|k| k.f_c),
        f_b: lanes(|k| k.f_b),
        extra: lanes(|k| k.extra),
        chamber: lanes(|k| k.chamber),
    };
    let ya: [F<L>; NF] = std::array::from_fn(|i| F(y[i]));
    let dya: [F<L>; N] = std::array::from_fn(|i| F(dy[i]));
    let mut out = [[0.0; L]; NF];
    // Free and Contact share a kernel (the buffer is in f_b): one pass for both.
    let kernel = |p: Phase| if p == Phase::Contact { Phase::Free } else { p };
    for phase in [Phase::Locked, Phase::Free, Phase::Stuck] {
        let mask: [u64; L] = std::array::from_fn(|l| if kernel(inputs[l].phase) == phase { u64::MAX } else { 0 });
        if mask.iter().all(|&m| m == 0) {
            continue;
        }
        let r = full_rhs::<F<L>, N, NF>(d, phase, &ya, &dya, body_of, &k);
        for i in 0..NF {
            out[i] = F::select(mask, r[i], F(out[i])).0;
        }
    }
    out
}

/// One field of L trajectories' stage inputs as lanes.
#[inline(always)]
fn pack<const L: usize>(inputs: &[StageInputs; L], f: impl Fn(&StageInputs) -> f64) -> F<L> {
    F(std::array::from_fn(|l| f(&inputs[l])))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::carrier::Carrier;
    use crate::models::control::Aim;
    use crate::models::device::Gas;
    use crate::models::gravity::Gravity;
    use crate::models::params::Params;
    use crate::models::planar::{Planar, N_PLANAR};
    use crate::models::spatial::{Spatial, SpatialParams, N_SPATIAL};

    /// Eight trajectories of different shooters, states, phases, forces and pads side by
    /// side: each lane's dy/dt is its own scalar one to the bit.
    fn lanes_match<M: Host<N>, const N: usize, const NF: usize, const L: usize>(models: &[M]) {
        let phases = [Phase::Locked, Phase::Free, Phase::Contact, Phase::Stuck];
        let carrier = Carrier::default().coeffs();
        let inputs: [StageInputs; L] = std::array::from_fn(|l| {
            let v = l as f64;
            StageInputs {
                phase: phases[(l * 3 + l / 4) % 4],
                carrier: CarrierCoeffs { m_c: carrier.m_c * (1.0 - 0.05 * v), ..carrier },
                weapon: models[l].weapon(),
                s: if l % 4 == 0 { 0.0 } else { 0.01 * v },
                sd: if l % 4 == 0 || l % 4 == 3 { 0.0 } else { 2.0 - 0.5 * v },
                f_c: 100.0 * v,
                f_b: 30.0 * (v - 3.0),
                extra: if l % 3 == 0 { 0.0 } else { 5.0 - v },
                chamber: 1e-3 * v,
            }
        });
        let y: [[f64; L]; NF] =
            std::array::from_fn(|i| std::array::from_fn(|l| 0.01 * (1.0 + i as f64) * (1.0 + 0.3 * l as f64) - 0.02));
        let mut coef = M::zero_lanes::<L>();
        for (l, m) in models.iter().enumerate().take(L) {
            m.set_lane(&mut coef, l);
        }
        let axial: [f64; L] = std::array::from_fn(|l| 500.0 * l as f64);
        let pitch: [f64; L] = std::array::from_fn(|l| if l % 2 == 0 { -0.0 } else { 0.5 * l as f64 });
        let zero = F([0.0; L]);
        let drive = Drive {
            gas: Gas { axial: F(axial), normal_v: zero, normal_h: zero },
            aim: Aim { pitch: F(pitch), yaw: F([-0.0; L]) },
        };
        let refs: [&M; L] = std::array::from_fn(|l| &models[l]);
        let got = full_rhs_lanes::<M, N, NF, L>(&refs, &coef, drive, &y, &inputs);
        for l in 0..L {
            let d1 = Drive {
                gas: Gas { axial: axial[l], normal_v: 0.0, normal_h: 0.0 },
                aim: Aim { pitch: pitch[l], yaw: -0.0 },
            };
            let yl = SVector::<f64, NF>::from_fn(|i, _| y[i][l]);
            let want = full_rhs_one::<M, N, NF>(&models[l], d1, &yl, &inputs[l]);
            for i in 0..NF {
                assert_eq!(got[i][l].to_bits(), want[i].to_bits(), "lane {l} ({:?}) component {i}", inputs[l].phase);
            }
        }
    }

    #[test]
    fn lanes_in_mixed_phases_equal_their_scalar_solves() {
        let planar: Vec<Planar> = (0..8)
            .map(|l| {
                let p = Params { k1: 2000.0 + 300.0 * l as f64, c2: 0.5 + 0.1 * l as f64, ..Params::default() };
                Planar::new(&p, Gravity::Compensated).unwrap()
            })
            .collect();
        let spatial: Vec<Spatial> = (0..8)
            .map(|l| {
                let sp = SpatialParams::default();
                let p = SpatialParams { e: 0.01 + 0.005 * l as f64, ..sp };
                Spatial::new(&p, Gravity::Compensated).unwrap()
            })
            .collect();
        lanes_match::<Planar, N_PLANAR, { N_PLANAR + 2 }, 4>(&planar);
        lanes_match::<Planar, N_PLANAR, { N_PLANAR + 3 }, 8>(&planar);
        lanes_match::<Spatial, N_SPATIAL, { N_SPATIAL + 2 }, 8>(&spatial);
        lanes_match::<Spatial, N_SPATIAL, { N_SPATIAL + 3 }, 4>(&spatial);
    }
}
