//! A burst cut into segments on which F is smooth, so that the integrator stops exactly
//! at every pulse start, end, kink, table knot and muzzle exit. The cursor asks the burst
//! for each shot's time and pieces (`Burst::shot_time`, `Burst::shot_piece`), so a
//! schedule of shots that depends on the state (the operating group) replaces those two
//! calls, lane by lane, and nothing here.

use crate::error::CoreError;
use crate::models::burst::Burst;
use crate::models::device::Device;
use crate::models::pulse::{Piece, PieceCoeffs};

/// A time interval [t0, t1] (s) on which F(t) is the smooth `piece`; `jet` if it lies
/// after its shot's muzzle exit (the gas jet a device acts on); `continues` if it carries
/// on the previous segment's piece, split at muzzle exit only because a device's forces
/// start there: the integrator then keeps its step size instead of estimating a new one.
/// `slot` says which part of its shot it is (0: the force-free gap before a shot, or the
/// tail; i + 1: the shot's piece i), so that a burst's like segments can be told apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub t0: f64,
    pub t1: f64,
    pub piece: Piece,
    pub jet: bool,
    pub continues: bool,
    pub slot: usize,
}

impl Segment {
    /// The coefficients of the segment's gas forces under `device`.
    pub fn coeffs(&self, device: &Device) -> PieceCoeffs<f64> {
        let (axial, normal_v, normal_h) = device.multipliers(self.jet);
        PieceCoeffs { axial, normal_v, normal_h, ..self.piece.coeffs() }
    }
}

impl Burst {
    /// The contiguous smooth segments covering [0, t_end] (s), generated lazily:
    /// memory does not grow with the number of rounds.
    pub fn segments(&self, t_end: f64) -> Segments<'_> {
        Segments { burst: self, t_end, cursor: SegmentCursor::default() }
    }

    /// Fill `out` with the segments covering [0, t_end] (s), reusing its allocation.
    pub fn segments_into(&self, t_end: f64, out: &mut Vec<Segment>) {
        out.clear();
        out.extend(self.segments(t_end));
    }

    /// An upper bound on the number of segments in [0, t_end].
    fn segment_count_bound(&self, t_end: f64) -> usize {
        let shots =
            ((t_end / self.period()).max(0.0).min(usize::MAX as f64) as usize).saturating_add(1).min(self.rounds);
        shots.saturating_mul(self.pieces_per_shot() + 2).saturating_add(1)
    }

    /// Every breakpoint in [0, t_end]: pulse starts, ends, kinks and table knots (s).
    pub fn breakpoints(&self, t_end: f64) -> Result<Vec<f64>, CoreError> {
        let mut bp = crate::error::try_vec_with_capacity("breakpoints", self.segment_count_bound(t_end))?;
        let mut last = None;
        for s in self.segments(t_end) {
            bp.push(s.t0);
            last = Some(s.t1);
        }
        bp.extend(last);
        Ok(bp)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    StartShot,
    Piece(usize),
    Tail,
    Done,
}

/// Where a walk over a burst's segments stands (see [`Burst::segments`]): shot by
/// shot, the zero-force gap before each pulse, the pulse's pieces, and the tail to
/// t_end. It holds no reference to the burst, so a lane can own both side by side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentCursor {
    k: usize,
    phase: Phase,
    /// End of the previous shot's last piece (s).
    cursor: f64,
    /// End of the current shot's latest piece (s).
    last_end: f64,
    /// The jet half of a piece split at muzzle exit, returned next.
    pending: Option<Segment>,
}

impl Default for SegmentCursor {
    fn default() -> Self {
        SegmentCursor { k: 0, phase: Phase::StartShot, cursor: 0.0, last_end: 0.0, pending: None }
    }
}

fn clip(a: f64, b: f64, t_end: f64, piece: Piece, jet: bool, slot: usize) -> Option<Segment> {
    let b = b.min(t_end);
    (b > a).then_some(Segment { t0: a, t1: b, piece, jet, continues: false, slot })
}

impl SegmentCursor {
    /// The next segment of `burst` in [0, t_end], or None after the last.
    pub fn next(&mut self, burst: &Burst, t_end: f64) -> Option<Segment> {
        if let Some(s) = self.pending.take() {
            return Some(s);
        }
        loop {
            match self.phase {
                Phase::StartShot => {
                    let start = burst.shot_time(self.k);
                    if self.k >= burst.rounds || start >= t_end {
                        self.phase = Phase::Tail;
                        continue;
                    }
                    self.phase = Phase::Piece(0);
                    self.last_end = start;
                    if start > self.cursor {
                        if let Some(s) = clip(self.cursor, start, t_end, Piece::Zero, false, 0) {
                            return Some(s);
                        }
                    }
                }
                Phase::Piece(i) => {
                    let start = burst.shot_time(self.k);
                    let Some((u0, u1, piece)) = burst.shot_piece(i, start) else {
                        self.cursor = self.last_end;
                        self.k += 1;
                        self.phase = Phase::StartShot;
                        continue;
                    };
                    self.phase = Phase::Piece(i + 1);
                    // A pulse as long as the period ends exactly where the next shot
                    // starts, whatever the rounding of start + u1.
                    let next_start = burst.next_shot_start(self.k);
                    let end = (start + u1).min(next_start);
                    self.last_end = end;
                    if start + u0 < t_end {
                        // With a device, muzzle exit splits the piece that spans it: the
                        // device acts from there on (its forces start there).
                        let exit = start + burst.barrel_time;
                        if !burst.device.is_bare() && start + u0 < exit && exit < end {
                            let first = clip(start + u0, exit, t_end, piece, false, i + 1);
                            self.pending = if exit < t_end { clip(exit, end, t_end, piece, true, i + 1) } else { None };
                            if let Some(jet) = self.pending.as_mut() {
                                jet.continues = true;
                            }
                            if first.is_some() {
                                return first;
                            }
                            if let Some(s) = self.pending.take() {
                                return Some(s);
                            }
                            continue;
                        }
                        if let Some(s) = clip(start + u0, end, t_end, piece, u0 >= burst.barrel_time, i + 1) {
                            return Some(s);
                        }
                    }
                }
                Phase::Tail => {
                    self.phase = Phase::Done;
                    if self.cursor < t_end {
                        if let Some(s) = clip(self.cursor, t_end, t_end, Piece::Zero, false, 0) {
                            return Some(s);
                        }
                    }
                }
                Phase::Done => return None,
            }
        }
    }
}

/// Iterator over a burst's segments in [0, t_end].
#[derive(Debug, Clone)]
pub struct Segments<'a> {
    burst: &'a Burst,
    t_end: f64,
    cursor: SegmentCursor,
}

impl Iterator for Segments<'_> {
    type Item = Segment;

    fn next(&mut self) -> Option<Segment> {
        self.cursor.next(self.burst, self.t_end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::CoreError;
    use crate::models::pulse::{PulseShape, Table};
    use std::sync::Arc;

    fn integral(burst: &Burst, t_end: f64) -> f64 {
        // Composite Gauss-Legendre (3 points) per smooth segment: exact for the linear
        // pieces, and converged far below 1e-9 for the sine and exponential ones.
        let mut segs = Vec::new();
        burst.segments_into(t_end, &mut segs);
        let nodes = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
        let weights = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
        let mut total = 0.0;
        for s in &segs {
            let n = 200;
            let h = (s.t1 - s.t0) / n as f64;
            for i in 0..n {
                let mid = s.t0 + (i as f64 + 0.5) * h;
                for (x, w) in nodes.iter().zip(weights) {
                    total += w * 0.5 * h * s.piece.force(mid + 0.5 * h * x);
                }
            }
        }
        total
    }

    /// Every shape, the tabulated one from `t` and `f`.
    fn all_shapes(t: &[f64], f: &[f64]) -> [PulseShape; 5] {
        let (table, _, _) = Table::new(t, f).unwrap();
        [
            PulseShape::Rectangular,
            PulseShape::HalfSine,
            PulseShape::Triangular,
            PulseShape::BoreExp,
            PulseShape::Tabulated(Arc::new(table)),
        ]
    }

    #[test]
    fn every_shape_delivers_its_impulse_per_shot() {
        for shape in all_shapes(&[0.0, 1e-3, 2e-3, 5e-3], &[0.0, 10.0, 4.0, 0.0]) {
            let burst = Burst { shape: shape.clone(), rounds: 4, impulse: 7.5, ..Burst::default() };
            let total = integral(&burst, 1.0);
            assert!((total - 4.0 * 7.5).abs() < 1e-9, "{shape:?}: {total}");
        }
    }

    #[test]
    fn segments_are_contiguous_and_cover_t_end() {
        let burst = Burst { shape: PulseShape::Triangular, ..Burst::default() };
        let mut segs = Vec::new();
        burst.segments_into(0.25, &mut segs);
        assert_eq!(segs[0].t0, 0.0);
        assert_eq!(segs.last().unwrap().t1, 0.25);
        for w in segs.windows(2) {
            assert_eq!(w[0].t1, w[1].t0);
        }
        let bp = burst.breakpoints(0.25).unwrap();
        let expect = [0.0, 1.5e-3, 3e-3, 0.1, 0.1015, 0.103, 0.2, 0.2015, 0.203, 0.25];
        assert_eq!(bp.len(), expect.len());
        for (a, b) in bp.iter().zip(expect) {
            assert!((a - b).abs() < 1e-15, "{bp:?}");
        }
    }

    #[test]
    fn bore_exp_is_continuous_at_the_kink() {
        let burst = Burst { shape: PulseShape::BoreExp, ..Burst::default() };
        let mut segs = Vec::new();
        burst.segments_into(0.3, &mut segs);
        let left = segs[0].piece.force(segs[0].t1);
        let right = segs[1].piece.force(segs[1].t0);
        assert!((left - right).abs() < 1e-9 * left);
    }

    #[test]
    fn force_at_equals_a_search_over_all_segments() {
        // The O(log) lookup against the definition: the last segment containing t.
        for shape in all_shapes(&[1e-4, 1e-3, 2e-3, 5e-3], &[0.0, 10.0, 4.0, 0.0]) {
            let burst = Burst { shape: shape.clone(), rounds: 4, duration: 6e-3, ..Burst::default() };
            let t_end = 0.35;
            let mut segs = Vec::new();
            burst.segments_into(t_end, &mut segs);
            let mut times: Vec<f64> = burst.breakpoints(t_end).unwrap();
            times.extend((0..2000).map(|i| -0.01 + 0.37 * i as f64 / 1999.0));
            for t in times {
                let brute = segs.iter().rev().find(|s| s.t0 <= t && t <= s.t1).map_or(0.0, |s| s.piece.force(t));
                assert_eq!(burst.force_at(t, t_end), brute, "{shape:?} at t = {t}");
            }
        }
    }

    #[test]
    fn breakpoints_of_an_impossible_burst_are_an_error_not_an_abort() {
        let burst =
            Burst { rounds: 1_000_000_000_000, rate_rpm: 6e5, duration: 5e-5, barrel_time: 1e-5, ..Burst::default() };
        assert!(matches!(burst.breakpoints(2e8), Err(CoreError::TooLarge(_))));
    }
}
