//! The levels of s a cycling trajectory watches (`crate::solve::cycle`): the edges of the
//! loads' windows, the bolt's pick-up and the chamber's vent, and on which side of each the
//! carrier is. The side is discrete state, flipped where the solve locates a crossing, so
//! the right-hand side is smooth inside every step. A level that cannot change the loads on
//! the current stroke is not watched; its side is read again from s at the next turn.

use crate::models::gas_port::PortDrive;
use crate::models::path_loads::{Direction, PathLoads, MAX_LEVELS};

/// The most levels: the loads' window edges and the vent.
pub const N_LEVELS: usize = MAX_LEVELS + 1;

/// The watched levels of s and the carrier's side of each.
#[derive(Debug, Clone)]
pub struct Levels {
    /// The levels (m), the first `n` used.
    pub at: [f64; N_LEVELS],
    pub n: usize,
    /// Whether the carrier is at or above each (s >= level).
    pub above: [bool; N_LEVELS],
    /// The vent's index (port drive).
    pub vent: Option<usize>,
    /// Whether the vent's level is also a load's (then watched for the loads too).
    vent_shared: bool,
    /// Which levels can change the loads on the rearward ([0]) and forward ([1]) stroke.
    relevant: [[bool; N_LEVELS]; 2],
}

impl Levels {
    /// The levels of `loads` (the stripping window's top at `s_feed`, m) and of `port`'s vent.
    pub fn new(loads: &PathLoads, s_feed: f64, port: Option<&PortDrive>) -> Self {
        let (mut at, mut n) = ([0.0; N_LEVELS], 0);
        let (found, k) = loads.levels(s_feed);
        at[..k].copy_from_slice(&found[..k]);
        n += k;
        let vent_shared = port.is_some_and(|p| at[..n].contains(&p.s_vent));
        let vent = port.map(|p| {
            at[..n].iter().position(|&l| l == p.s_vent).unwrap_or_else(|| {
                at[n] = p.s_vent;
                n += 1;
                n - 1
            })
        });
        let mut relevant = [[false; N_LEVELS]; 2];
        let l = loads;
        for (i, &v) in at[..n].iter().enumerate() {
            let both = vent == Some(i) || (l.pickup() && v == l.s_u);
            relevant[0][i] = both || (l.f_h > 0.0 && (v == l.s_h0 || v == l.s_h1));
            relevant[1][i] = both || (l.f_st > 0.0 && (v == l.s_lock || v == s_feed)) || (l.f_cam > 0.0 && v == l.s_u);
        }
        Levels { at, n, above: [false; N_LEVELS], vent, vent_shared, relevant }
    }

    /// Whether level `i` is watched on a stroke in `dir`; an empty chamber's vent is not,
    /// unless a load's window shares its level (`empty_chamber`: the chamber emptied,
    /// `crate::solve::cycle_chamber`).
    pub fn watched(&self, i: usize, dir: Direction, empty_chamber: bool) -> bool {
        let idle_vent = empty_chamber && self.vent == Some(i) && !self.vent_shared;
        self.relevant[usize::from(dir == Direction::Forward)][i] && !idle_vent
    }

    /// Whether the carrier is on the upper side of `level` (m); levels at or below 0
    /// always (the carrier never goes forward of battery).
    pub fn is_above(&self, level: f64) -> bool {
        level <= 0.0 || self.at[..self.n].iter().position(|&l| l == level).is_some_and(|i| self.above[i])
    }

    /// In battery: below every level.
    pub fn reset(&mut self) {
        self.above = [false; N_LEVELS];
    }

    /// At a turn, at travel `s` (m): the sides of the levels not watched on the stroke that
    /// ended, crossed silently, from s (exact there); the vent is always watched.
    pub fn reread(&mut self, s: f64) {
        for i in 0..self.n {
            if self.vent != Some(i) {
                self.above[i] = s >= self.at[i];
            }
        }
    }
}
