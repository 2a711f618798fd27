//! The carrier's full system M a = f over the model's coordinates and s (s last), written
//! once over [`Elementary`]: it runs on one value (`f64`, the scalar path) and on lanes
//! (`F<L>`, L trajectories) with the same operations in the same order, so each lane's
//! result is the scalar one to the bit (the lane engine's rule, `crate::method::simd`).
//! The loops run to a size fixed at compile time (the model's DOF), so they unroll.
//!
//! The model carries all of M_A at p(x, delta); moving m_c of it to p(x - s, delta) adds
//! m_c (J_c^T J_c - J_w^T J_w) to M and the matching velocity and gravity terms to f, with
//! J the Jacobian of each point (`crate::models::carrier` builds the inputs from a model).

use crate::method::fastmath::Elementary;
use crate::models::dynamics::MAX_DOF;

/// The full coordinates: the model's DOF and s.
pub(crate) const MAX_FULL: usize = MAX_DOF + 1;

/// The weapon point's geometry and gravity: M_A (kg), delta (m), the bore's lateral
/// offset e (m; 0 planar) and the g the model uses (m/s^2; 0 with gravity off).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeaponPoint<T = f64> {
    pub ma: T,
    pub delta: T,
    pub e: T,
    pub g: T,
}

/// What the carrier's equations of motion take of its fields: m_c (kg), k_s (N/m),
/// s_pre (m) and c_f (N s/m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarrierCoeffs<T = f64> {
    pub m_c: T,
    pub k_s: T,
    pub s_pre: T,
    pub c_f: T,
}

/// The model at one state, as the carrier's equations see it: its mass matrix M(q)
/// (DOF x DOF), its own accelerations q_ddot (its generalized forces are M q_ddot), x (m),
/// x_dot (m/s), the pitch's (sin, cos), theta_dot and psi_dot (rad/s; 0 planar).
#[derive(Debug, Clone, Copy)]
pub struct BodyAt<T = f64> {
    pub mass: [[T; MAX_DOF]; MAX_DOF],
    pub accel: [T; MAX_DOF],
    pub x: T,
    pub xd: T,
    pub sc: (T, T),
    pub thd: T,
    pub psd: T,
}

/// A point at p(u, delta) in the torso's frame (MODEL.md's p before the yaw Rz(psi), so
/// that dot products are those of the inertial frame): its Jacobian's columns for x,
/// theta, psi (d/ds is -d/dx where u = x - s), its height's gradient, and its
/// acceleration at q_ddot = 0 (centrifugal and Coriolis).
pub(crate) struct PointKinematics<T> {
    pub jac: [[T; 3]; MAX_DOF],
    pub height: [T; MAX_DOF],
    pub conv: [T; 3],
}

/// The kinematics of the point at p(u, delta) with u_dot (m/s), for pitch (sin, cos),
/// pitch rate `thd` and yaw rate `psd` (rad/s), on a bore offset `e` (m).
#[inline(always)]
pub(crate) fn point<T: Elementary>(u: T, ud: T, delta: T, e: T, (s, c): (T, T), thd: T, psd: T) -> PointKinematics<T> {
    let zero = T::splat(0.0);
    let (wx, wz) = (u * c - delta * s, u * s + delta * c);
    let jx = [c, zero, s];
    let jth = [-wz, zero, wx];
    let jps = [e, wx, zero];
    // w_dot (no y part), then r_ddot - J q_ddot = w_ddot(velocity part) + 2 psi_dot e_z x w_dot
    // + psi_dot^2 e_z x (e_z x w), with w_y = -e.
    let wdx = ud * c + thd * jth[0];
    let conv = [
        T::splat(-2.0) * ud * thd * s - (thd * thd + psd * psd) * wx,
        T::splat(2.0) * psd * wdx + psd * psd * e,
        T::splat(2.0) * ud * thd * c - thd * thd * wz,
    ];
    PointKinematics { jac: [jx, jth, jps], height: [s, wx, zero], conv }
}

#[inline(always)]
pub(crate) fn dot<T: Elementary>(a: &[T; 3], b: &[T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The carrier's system at one state: M (n x n, n = DOF + 1, s last) and f; or, with n
/// set to DOF, the body's coordinates alone (the carrier held, or an impact's momenta).
#[derive(Debug, Clone, Copy)]
pub struct FullSystem<T = f64> {
    pub n: usize,
    pub m: [[T; MAX_FULL]; MAX_FULL],
    pub f: [T; MAX_FULL],
}

impl<T: Elementary> FullSystem<T> {
    /// M and f of a `dof`-coordinate model at `body`, with its weapon point `w` and the
    /// carrier `c` at (s, s_dot) (m, m/s), the drive on the carrier `f_c` (N) and the
    /// force on s `f_b` (N: the buffer's, the loads along the path).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn of(
        dof: usize,
        body: &BodyAt<T>,
        w: &WeaponPoint<T>,
        c: &CarrierCoeffs<T>,
        s_c: T,
        sd_c: T,
        f_c: T,
        f_b: T,
    ) -> Self {
        match dof {
            1 => Self::of_dof::<1>(body, w, c, s_c, sd_c, f_c, f_b),
            2 => Self::of_dof::<2>(body, w, c, s_c, sd_c, f_c, f_b),
            _ => Self::of_dof::<MAX_DOF>(body, w, c, s_c, sd_c, f_c, f_b),
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn of_dof<const D: usize>(
        body: &BodyAt<T>,
        w: &WeaponPoint<T>,
        c: &CarrierCoeffs<T>,
        s_c: T,
        sd_c: T,
        f_c: T,
        f_b: T,
    ) -> Self {
        let zero = T::splat(0.0);
        let (x, xd, sc, thd, psd) = (body.x, body.xd, body.sc, body.thd, body.psd);
        let wpt = point(x, xd, w.delta, w.e, sc, thd, psd);
        let cpt = point(x - s_c, xd - sd_c, w.delta, w.e, sc, thd, psd);
        let mut out = FullSystem { n: D + 1, m: [[zero; MAX_FULL]; MAX_FULL], f: [zero; MAX_FULL] };
        let js = [-cpt.jac[0][0], -cpt.jac[0][1], -cpt.jac[0][2]];
        let mb = &body.mass;
        for i in 0..D {
            // The model's generalized forces are its M times its accelerations.
            let mut fi = zero;
            for j in 0..D {
                fi = fi + mb[i][j] * body.accel[j];
                out.m[i][j] = mb[i][j] + c.m_c * (dot(&cpt.jac[i], &cpt.jac[j]) - dot(&wpt.jac[i], &wpt.jac[j]));
            }
            out.m[i][D] = c.m_c * dot(&cpt.jac[i], &js);
            out.m[D][i] = out.m[i][D];
            out.f[i] = fi
                - c.m_c * (dot(&cpt.jac[i], &cpt.conv) - dot(&wpt.jac[i], &wpt.conv))
                - c.m_c * w.g * (cpt.height[i] - wpt.height[i]);
        }
        out.m[D][D] = c.m_c;
        // Q_s: drive, buffer, spring, friction; then the carrier's velocity terms and weight.
        out.f[D] =
            f_c - f_b - c.k_s * (s_c + c.s_pre) - c.c_f * sd_c - c.m_c * dot(&js, &cpt.conv) + c.m_c * w.g * sc.0;
        out
    }

    /// The d x d system of the body's coordinates alone (the carrier's row and column left
    /// out): entry (i, j) of its matrix from `m`, its right-hand side `f`.
    pub fn body(d: usize, m: impl Fn(usize, usize) -> T, f: impl Fn(usize) -> T) -> Self {
        let zero = T::splat(0.0);
        let mut out = FullSystem { n: d, m: [[zero; MAX_FULL]; MAX_FULL], f: [zero; MAX_FULL] };
        for i in 0..d {
            for j in 0..d {
                out.m[i][j] = m(i, j);
            }
            out.f[i] = f(i);
        }
        out
    }

    /// Solve M a = f by Cholesky (M is symmetric positive definite: the checks on m_c and
    /// the model's parameters keep it so; n <= 4, no pivoting needed).
    #[inline(always)]
    pub fn solve(&self) -> [T; MAX_FULL] {
        match self.n {
            1 => self.solve_n::<1>(),
            2 => self.solve_n::<2>(),
            3 => self.solve_n::<3>(),
            _ => self.solve_n::<MAX_FULL>(),
        }
    }

    #[inline(always)]
    fn solve_n<const NN: usize>(&self) -> [T; MAX_FULL] {
        let zero = T::splat(0.0);
        let mut l = [[zero; MAX_FULL]; MAX_FULL];
        for j in 0..NN {
            let mut diag = self.m[j][j];
            for k in 0..j {
                diag = diag - l[j][k] * l[j][k];
            }
            let ljj = diag.sqrt();
            l[j][j] = ljj;
            for i in j + 1..NN {
                let mut v = self.m[i][j];
                for k in 0..j {
                    v = v - l[i][k] * l[j][k];
                }
                l[i][j] = v / ljj;
            }
        }
        // L z = f, then L^T a = z.
        let mut z = [zero; MAX_FULL];
        for i in 0..NN {
            let mut v = self.f[i];
            for k in 0..i {
                v = v - l[i][k] * z[k];
            }
            z[i] = v / l[i][i];
        }
        let mut a = [zero; MAX_FULL];
        for i in (0..NN).rev() {
            let mut v = z[i];
            for k in i + 1..NN {
                v = v - l[k][i] * a[k];
            }
            a[i] = v / l[i][i];
        }
        a
    }
}

/// The accelerations with the carrier free, (the model's q_ddot, s_ddot), of a
/// `dof`-coordinate model: [`FullSystem::of`] with a generalized force `extra_x` (N) on x
/// (the shoulder pad's correction; lanes whose `extra_x` are all 0 add nothing).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn free_accel_of<T: Elementary>(
    dof: usize,
    body: &BodyAt<T>,
    w: &WeaponPoint<T>,
    c: &CarrierCoeffs<T>,
    s: T,
    sd: T,
    f_c: T,
    f_b: T,
    extra_x: T,
) -> ([T; MAX_DOF], T) {
    let mut sys = FullSystem::of(dof, body, w, c, s, sd, f_c, f_b);
    if extra_x.any_nonzero() {
        sys.f[0] = sys.f[0] + extra_x;
    }
    let a = sys.solve();
    let mut q = [T::splat(0.0); MAX_DOF];
    q[..dof].copy_from_slice(&a[..dof]);
    (q, a[dof])
}

/// In battery, the accelerations a generalized force `extra_x` (N) on x adds: M^-1 e_x
/// extra_x, with the model's mass matrix `mass` of `dof` coordinates (the pad's correction).
#[inline(always)]
pub fn battery_pad_accel<T: Elementary>(dof: usize, mass: &[[T; MAX_DOF]; MAX_DOF], extra_x: T) -> [T; MAX_FULL] {
    let zero = T::splat(0.0);
    FullSystem::body(dof, |i, j| mass[i][j], |i| if i == 0 { extra_x } else { zero }).solve()
}

/// The model's accelerations with the carrier held at travel `s` (m) (s_dot = 0: stuck by
/// static friction), with a generalized force `extra_x` (N) on x: the hold takes the
/// forces along s, so only the body's rows are solved.
#[inline(always)]
pub fn held_accel_of<T: Elementary>(
    dof: usize,
    body: &BodyAt<T>,
    w: &WeaponPoint<T>,
    c: &CarrierCoeffs<T>,
    s: T,
    extra_x: T,
) -> [T; MAX_DOF] {
    let zero = T::splat(0.0);
    let mut sys = FullSystem::of(dof, body, w, c, s, zero, zero, zero);
    sys.n = dof;
    sys.f[0] = sys.f[0] + extra_x;
    let a = sys.solve();
    let mut q = [zero; MAX_DOF];
    q[..dof].copy_from_slice(&a[..dof]);
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::simd::F;
    use nalgebra::{DMatrix, DVector};

    /// A body, weapon and carrier of `dof` coordinates from a seed (deterministic, varied).
    fn case(dof: usize, seed: u64) -> (BodyAt, WeaponPoint, CarrierCoeffs, [f64; 5]) {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let th = 0.3 * (next() - 0.5);
        let sc = (th.sin(), th.cos());
        // An SPD body mass: diagonal-dominant with small couplings.
        let mut mass = [[0.0; MAX_DOF]; MAX_DOF];
        for i in 0..dof {
            mass[i][i] = 3.0 + 2.0 * next();
            for j in 0..i {
                let v = 0.3 * (next() - 0.5);
                mass[i][j] = v;
                mass[j][i] = v;
            }
        }
        let accel = std::array::from_fn(|i| if i < dof { 100.0 * (next() - 0.5) } else { 0.0 });
        let body = BodyAt {
            mass,
            accel,
            x: 0.4 + 0.1 * next(),
            xd: next() - 0.5,
            sc,
            thd: 2.0 * (next() - 0.5),
            psd: if dof == 3 { next() - 0.5 } else { 0.0 },
        };
        let w = WeaponPoint { ma: 4.0, delta: 0.05 * next(), e: if dof == 3 { 0.02 } else { 0.0 }, g: 9.81 };
        let c = CarrierCoeffs { m_c: 0.3 + 0.2 * next(), k_s: 400.0, s_pre: 0.1, c_f: 3.0 };
        let rest = [0.08 * next(), 5.0 * (next() - 0.5), 1000.0 * next(), 200.0 * next(), 10.0 * (next() - 0.5)];
        (body, w, c, rest)
    }

    #[test]
    fn cholesky_solves_the_system() {
        // Against nalgebra's LU on the same matrix: M a = f to 1e-12 relative.
        for dof in 1..=MAX_DOF {
            for seed in 0..20 {
                let (body, w, c, [s, sd, f_c, f_b, _]) = case(dof, seed);
                let sys = FullSystem::of(dof, &body, &w, &c, s, sd, f_c, f_b);
                let n = dof + 1;
                let m = DMatrix::from_fn(n, n, |i, j| sys.m[i][j]);
                let f = DVector::from_fn(n, |i, _| sys.f[i]);
                let want = m.clone().lu().solve(&f).expect("non-singular");
                let got = sys.solve();
                for i in 0..n {
                    assert!((got[i] - want[i]).abs() <= 1e-12 * want.amax(), "dof {dof} seed {seed} {i}");
                }
                assert!((m.transpose() - &m).amax() == 0.0, "M is symmetric");
            }
        }
    }

    /// Lanes of different states give each lane's scalar result to the bit (free and held).
    fn lanes_match<const L: usize>(dof: usize) {
        let cases: Vec<_> = (0..L as u64).map(|k| case(dof, 100 + k)).collect();
        let lane = |f: &dyn Fn(usize) -> f64| F::<L>(std::array::from_fn(f));
        let body = BodyAt {
            mass: std::array::from_fn(|i| std::array::from_fn(|j| lane(&|l| cases[l].0.mass[i][j]))),
            accel: std::array::from_fn(|i| lane(&|l| cases[l].0.accel[i])),
            x: lane(&|l| cases[l].0.x),
            xd: lane(&|l| cases[l].0.xd),
            sc: (lane(&|l| cases[l].0.sc.0), lane(&|l| cases[l].0.sc.1)),
            thd: lane(&|l| cases[l].0.thd),
            psd: lane(&|l| cases[l].0.psd),
        };
        let w = WeaponPoint {
            ma: lane(&|l| cases[l].1.ma),
            delta: lane(&|l| cases[l].1.delta),
            e: lane(&|l| cases[l].1.e),
            g: lane(&|l| cases[l].1.g),
        };
        let c = CarrierCoeffs {
            m_c: lane(&|l| cases[l].2.m_c),
            k_s: lane(&|l| cases[l].2.k_s),
            s_pre: lane(&|l| cases[l].2.s_pre),
            c_f: lane(&|l| cases[l].2.c_f),
        };
        let r = |k: usize| lane(&|l| cases[l].3[k]);
        // Half the lanes without the pad's force: the others' must not change them.
        let extra = lane(&|l| if l % 2 == 0 { 0.0 } else { cases[l].3[4] });
        let (q, sdd) = free_accel_of(dof, &body, &w, &c, r(0), r(1), r(2), r(3), extra);
        let held = held_accel_of(dof, &body, &w, &c, r(0), extra);
        for (l, (b, w1, c1, rest)) in cases.iter().enumerate() {
            let e = extra.0[l];
            let (q1, sdd1) = free_accel_of(dof, b, w1, c1, rest[0], rest[1], rest[2], rest[3], e);
            let held1 = held_accel_of(dof, b, w1, c1, rest[0], e);
            assert_eq!(sdd.0[l].to_bits(), sdd1.to_bits(), "dof {dof} lane {l}");
            for i in 0..dof {
                assert_eq!(q[i].0[l].to_bits(), q1[i].to_bits(), "dof {dof} lane {l} q{i}");
                assert_eq!(held[i].0[l].to_bits(), held1[i].to_bits(), "dof {dof} lane {l} held q{i}");
            }
        }
    }

    #[test]
    fn lanes_equal_scalar_to_the_bit() {
        for dof in [2, 3] {
            lanes_match::<4>(dof);
            lanes_match::<8>(dof);
        }
    }
}
