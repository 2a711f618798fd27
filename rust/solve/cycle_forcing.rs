//! What drives a cycling trajectory's shots (`crate::solve::cycle`): each shot's pulse
//! edges, muzzle exit and drive edges as breakpoints, and on each segment the gas piece on
//! the weapon and the drive on the carrier: round one's half-sines, or the port's
//! pressure (the bullet between port and muzzle, then the blowdown) at the tube's end.

use crate::models::burst::Burst;
use crate::models::carrier::Carrier;
use crate::models::gas_port::{PortDrive, PortPhase, SPENT_TIME_CONSTANTS};
use crate::models::pulse::{Piece, PieceCoeffs};
use crate::models::segments::Segment;

/// What drives the motion on one segment: the gas piece, the carrier drives acting, and
/// the shots whose gas the port passes (their start, and where their bullet is).
#[derive(Debug, Clone)]
pub struct Forcing {
    pub gas: PieceCoeffs,
    /// Start times (s) of the carrier drives that act on the segment (impulse drive).
    pub drives: Vec<f64>,
    /// Port drive: the shots whose port is open, with their start (s).
    pub ports: Vec<(f64, PortPhase)>,
}

/// The shots' drives: the burst's pulses, and the carrier's half-sine or port.
#[derive(Debug, Clone, Copy)]
pub struct Drives<'a> {
    pub burst: &'a Burst,
    pub carrier: &'a Carrier,
    pub port: Option<&'a PortDrive>,
}

impl Drives<'_> {
    /// When a shot's drive on the carrier is over, after its start (s): the half-sine's
    /// end, or the port drive's bullet exit at the tube's end plus five blowdown times.
    pub fn drive_end(&self) -> f64 {
        match self.port {
            Some(p) => p.t_tube + p.t_exit() + 5.0 * p.tau_b,
            None => self.carrier.t_port + self.carrier.d_c,
        }
    }

    /// The port drive's edges for a shot started at `t` (s): its port opens, and its bullet
    /// leaves the muzzle, as the tube's end sees them (s). The one formula both the
    /// breakpoints and the forcing use, so that they agree to the bit.
    fn port_edges(p: &PortDrive, t: f64) -> (f64, f64) {
        (t + (p.t_tube + p.t_open()), t + (p.t_tube + p.t_exit()))
    }

    /// The pulse extent of a shot after its start (s): its pulse, muzzle exit and drive.
    pub fn shot_extent(&self) -> f64 {
        let b = self.burst;
        b.duration.max(b.barrel_time).max(self.drive_end())
    }

    /// The breakpoints of a shot started at `t` (s): its start, pulse edges, muzzle exit
    /// and drive edges.
    pub fn edges(&self, t: f64) -> Vec<f64> {
        let (b, c) = (self.burst, self.carrier);
        let mut out = vec![t];
        let mut i = 0;
        while let Some((u0, u1, _)) = b.shot_piece(i, t) {
            out.extend([t + u0, t + u1]);
            i += 1;
        }
        out.push(t + b.barrel_time);
        match self.port {
            Some(p) => {
                let (open, exit) = Self::port_edges(p, t);
                out.extend([open, exit]);
            }
            None => out.extend([t + c.t_port, t + c.t_port + c.d_c]),
        }
        out
    }

    /// The forcing on the segment starting at `a` (s) with the shots started at `shots`
    /// (s): the latest shot's piece there (a new shot cuts the one before), and the drives
    /// acting.
    pub fn forcing(&self, shots: &[f64], a: f64) -> Forcing {
        let (b, c) = (self.burst, self.carrier);
        let k = shots.partition_point(|&t| t <= a);
        let mut gas = Piece::Zero.coeffs();
        if k > 0 {
            let start = shots[k - 1];
            let next = shots.get(k).copied().unwrap_or(f64::INFINITY);
            let mut i = 0;
            while let Some((u0, u1, piece)) = b.shot_piece(i, start) {
                if start + u0 <= a && a < (start + u1).min(next) {
                    let jet = a >= start + b.barrel_time;
                    let seg = Segment { t0: a, t1: a, piece, jet, continues: false, slot: 0 };
                    gas = seg.coeffs(&b.device);
                    break;
                }
                i += 1;
            }
        }
        let (drives, ports) = match self.port {
            None => (shots.iter().map(|t| t + c.t_port).filter(|&t0| t0 <= a && a < t0 + c.d_c).collect(), Vec::new()),
            Some(p) => {
                let open = |&t: &f64| {
                    let (open, exit) = Self::port_edges(p, t);
                    // A spent blowdown (`SPENT_TIME_CONSTANTS`) is dropped.
                    let spent = a > exit + SPENT_TIME_CONSTANTS * p.tau_b;
                    (open <= a && !spent).then_some((t, if a < exit { PortPhase::Bore } else { PortPhase::Blowdown }))
                };
                (Vec::new(), shots.iter().filter_map(open).collect())
            }
        };
        Forcing { gas, drives, ports }
    }

    /// The half-sines acting on the carrier (N) at `t` (s).
    pub fn impulse_force(&self, forcing: &Forcing, t: f64) -> f64 {
        forcing.drives.iter().map(|&t0| self.carrier.drive(t - t0)).sum()
    }

    /// The pressure at the tube's end (Pa) at `t` (s): the port's, t_tube earlier, summed
    /// over the shots whose port is open.
    pub fn tube_pressure(p: &PortDrive, forcing: &Forcing, t: f64) -> f64 {
        forcing.ports.iter().map(|&(t0, ph)| p.port_pressure(ph, t - p.t_tube - t0)).sum()
    }
}
