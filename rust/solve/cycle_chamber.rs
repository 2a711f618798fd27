//! The port drive's gas chamber in a cycling trajectory (`crate::solve::cycle`): its
//! pressure p_k, the vent (past s_vent the chamber decays in closed form and its state is
//! held) and the chamber emptied once that decay is spent.

use nalgebra::SVector;

use crate::models::carrier::Host;
use crate::models::gas_port::{PortDrive, SPENT_TIME_CONSTANTS};
use crate::solve::cycle::{Cycle, Forcing};
use crate::solve::cycle_record::Record;

impl<M: Host<N>, const N: usize, const NF: usize> Cycle<'_, M, N, NF> {
    /// The chamber's pressure p_k (Pa) at `t` (s), state `y`.
    pub(crate) fn chamber_pressure(&self, p: &PortDrive, t: f64, y: &SVector<f64, NF>) -> f64 {
        match self.vented_at {
            Some((t_v, p_v)) => p_v * (-(t - t_v) / p.tau_vent).exp(),
            None => y[N + 2] / self.pk_scale,
        }
    }

    /// The carrier crossed the vent at `t` (s): venting, the chamber's state is held and
    /// its pressure decays in closed form; closing, the state takes the decayed pressure.
    /// An emptied chamber stays empty on either side.
    pub(crate) fn vent_flip(&mut self, t: f64, y: &mut SVector<f64, NF>, rec: &mut Record<'_, M, N, NF>) {
        let Some(p) = self.input.port else { return };
        if self.chamber_empty {
            return;
        }
        match self.vented_at {
            None => self.vented_at = Some((t, y[N + 2] / self.pk_scale)),
            Some(_) => {
                y[N + 2] = self.pk_scale * self.chamber_pressure(p, t, y);
                self.vented_at = None;
            }
        }
        rec.held = self.vented_at.map(|(t_v, p_v)| (t_v, p_v * self.pk_scale, p.tau_vent));
    }

    /// At a segment's start `t` (s): a vented chamber whose decay is spent
    /// ([`SPENT_TIME_CONSTANTS`]), with no port open, is empty whichever side of the vent
    /// the carrier is on (sealed, p_k = 0 and no inflow keep dp_k/dt = 0). It is set to 0
    /// and the vent is no longer watched until the next unlock: crossing it would change
    /// nothing, and the closed form's exponential is no longer evaluated.
    pub(crate) fn empty_spent_chamber(
        &mut self,
        forcing: &Forcing,
        t: f64,
        y: &mut SVector<f64, NF>,
        rec: &mut Record<'_, M, N, NF>,
    ) {
        let (Some(p), Some((t_v, _))) = (self.input.port, self.vented_at) else { return };
        if forcing.ports.is_empty() && t - t_v >= SPENT_TIME_CONSTANTS * p.tau_vent {
            self.vented_at = None;
            y[N + 2] = 0.0;
            rec.held = None;
            self.chamber_empty = true;
        }
    }
}
