//! A Chebyshev series of fixed degree on an interval: fitted at the Chebyshev points of the
//! first kind (exact for polynomials up to its degree) and summed by Clenshaw's recurrence.
//! Used where a smooth function whose exact value needs an iteration (the bullet's travel
//! along the bore, `crate::models::gas_port`) must be started close to its root.

/// Coefficients of the series (the degree is `TERMS - 1`).
pub const TERMS: usize = 16;

/// c_0 / 2 + sum_k c_k T_k(x) on [lo, hi], x = (2 t - lo - hi) / (hi - lo).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chebyshev {
    lo: f64,
    hi: f64,
    c: [f64; TERMS],
}

impl Chebyshev {
    /// The series through `f` at the TERMS Chebyshev points of [lo, hi] (lo < hi, finite);
    /// `None` for an empty or non-finite interval, or where `f` is not finite at a point.
    pub fn fit(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> Option<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return None;
        }
        let n = TERMS as f64;
        let node = |j: usize| std::f64::consts::PI * (j as f64 + 0.5) / n;
        let mut values = [0.0; TERMS];
        for (j, v) in values.iter_mut().enumerate() {
            *v = f(0.5 * (lo + hi) + 0.5 * (hi - lo) * node(j).cos());
            if !v.is_finite() {
                return None;
            }
        }
        let mut c = [0.0; TERMS];
        for (k, ck) in c.iter_mut().enumerate() {
            *ck = 2.0 / n * values.iter().enumerate().map(|(j, v)| v * (k as f64 * node(j)).cos()).sum::<f64>();
        }
        Some(Chebyshev { lo, hi, c })
    }

    /// Whether `t` lies in the fitted interval.
    #[inline]
    pub fn covers(&self, t: f64) -> bool {
        self.lo <= t && t <= self.hi
    }

    /// The series at `t` (Clenshaw's recurrence).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        let x = (2.0 * t - self.lo - self.hi) / (self.hi - self.lo);
        let (mut b1, mut b2) = (0.0, 0.0);
        for &ck in self.c[1..].iter().rev() {
            (b1, b2) = (2.0 * x * b1 - b2 + ck, b1);
        }
        x * b1 - b2 + 0.5 * self.c[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_polynomial_of_its_degree() {
        // x^15 - 3 x^7 + 2 x on [-2, 5]: the fit is exact up to rounding.
        let f = |t: f64| t.powi(15) * 1e-10 - 3.0 * t.powi(7) * 1e-4 + 2.0 * t;
        let s = Chebyshev::fit(-2.0, 5.0, f).unwrap();
        for i in 0..=70 {
            let t = -2.0 + 0.1 * i as f64;
            assert!((s.at(t) - f(t)).abs() <= 1e-12 * f(5.0).abs(), "t {t}: {} against {}", s.at(t), f(t));
        }
    }

    #[test]
    fn converges_on_a_smooth_function() {
        // exp on [0, 1]: the truncation after degree 15 is about 1/(2^15 16!) = 1.5e-18, so
        // what is left is the rounding of the sums, a few eps.
        let s = Chebyshev::fit(0.0, 1.0, f64::exp).unwrap();
        let worst = (0..=1000).map(|i| i as f64 / 1000.0).map(|t| (s.at(t) - t.exp()).abs()).fold(0.0, f64::max);
        assert!(worst <= 16.0 * f64::EPSILON * 1f64.exp(), "worst error {worst}");
        assert!(s.covers(0.0) && s.covers(1.0) && !s.covers(1.0 + 1e-12) && !s.covers(-1e-300));
    }

    #[test]
    fn refuses_what_cannot_be_fitted() {
        assert!(Chebyshev::fit(1.0, 1.0, f64::exp).is_none());
        assert!(Chebyshev::fit(0.0, f64::INFINITY, f64::exp).is_none());
        assert!(Chebyshev::fit(-1.0, 1.0, f64::ln).is_none());
    }
}
