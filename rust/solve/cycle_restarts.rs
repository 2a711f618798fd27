//! The first step of a tuned cycling trajectory's segments (`crate::solve::cycle`), learned
//! from the restarts of the same cause in earlier cycles.

use crate::solve::cycle_events::Event;

/// Causes a segment's start is told by: each event kind (a level by its index), and the
/// breakpoints by their order since the last shot.
const CAUSES: usize = 32;
const EVENT_CAUSES: usize = 16;

/// What a tuned trajectory learns of its restarts. A segment starts from the last step
/// not cut to land on a breakpoint; after an unlock, the gas reaching the chamber or the
/// buffer's contact that step is too large for what starts there, and was rejected two or
/// three times every cycle. The cycles repeat, so a restart of the same cause starts from
/// no more than the first step accepted after a rejection there before.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Restarts {
    cause: usize,
    event: Option<usize>,
    since_shot: usize,
    /// Each cause's cap on the first step (s; infinite: none learned).
    first_h: [f64; CAUSES],
}

impl Restarts {
    pub fn new() -> Self {
        Restarts { cause: 0, event: None, since_shot: 0, first_h: [f64::INFINITY; CAUSES] }
    }

    /// `event` applied: the next segment starts from it.
    pub fn event(&mut self, event: Event) {
        let key = match event {
            Event::Unlock => 0,
            Event::Contact => 1,
            Event::Separate => 2,
            Event::Return => 3,
            Event::Turn => 4,
            Event::Pad => 5,
            Event::Level(i) => 6 + i.min(EVENT_CAUSES - 7),
        };
        self.event = Some(key);
    }

    /// A shot was scheduled: its breakpoints are counted from here.
    pub fn shot(&mut self) {
        self.since_shot = 0;
    }

    /// A segment starts: from the event just applied, else from a breakpoint.
    pub fn segment(&mut self) {
        self.cause = match self.event.take() {
            Some(key) => key,
            None => {
                self.since_shot += 1;
                EVENT_CAUSES + (self.since_shot - 1).min(CAUSES - EVENT_CAUSES - 1)
            }
        };
    }

    /// The first step (s) from the last one `h_last` (s).
    pub fn first_step(&self, h_last: f64) -> f64 {
        h_last.min(self.first_h[self.cause])
    }

    /// The segment's first accepted step `h` (s), not cut to its end, from a first step
    /// `h0` (s): smaller, attempts were rejected before it, and it is what the next restart
    /// of this cause starts from. A cap never grows: one that grew by 1.25 when accepted at
    /// once was rejected again in every other cycle (2.4 % more evaluations on the port drive).
    pub fn learn(&mut self, h0: f64, h: f64) {
        if h < h0 {
            self.first_h[self.cause] = h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rejected_first_step_caps_the_next_restart_of_its_cause_only() {
        let mut r = Restarts::new();
        r.event(Event::Unlock);
        r.segment();
        assert_eq!(r.first_step(2e-4), 2e-4, "nothing learned yet");
        // Rejected from 2e-4, accepted at 4e-5: the next unlock starts there.
        r.learn(2e-4, 4e-5);
        r.event(Event::Contact);
        r.segment();
        assert_eq!(r.first_step(2e-4), 2e-4, "another cause learned nothing");
        r.event(Event::Unlock);
        r.segment();
        assert_eq!(r.first_step(2e-4), 4e-5);
        assert_eq!(r.first_step(1e-5), 1e-5, "a smaller last step is kept");
        // Accepted at once: nothing changes; rejected again: the smaller step.
        r.learn(4e-5, 4e-5);
        assert_eq!(r.first_step(2e-4), 4e-5);
        r.learn(4e-5, 3e-5);
        assert_eq!(r.first_step(2e-4), 3e-5);
    }

    #[test]
    fn breakpoints_are_told_by_their_order_after_the_shot_and_levels_by_index() {
        let mut r = Restarts::new();
        r.shot();
        r.segment();
        r.learn(1e-3, 1e-4);
        r.segment();
        assert_eq!(r.first_step(1e-3), 1e-3, "the second breakpoint is another cause");
        r.learn(1e-3, 3e-4);
        // The next shot: its first breakpoint is the first's cause again, then the second's.
        r.shot();
        r.segment();
        assert_eq!(r.first_step(1e-3), 1e-4);
        r.segment();
        assert_eq!(r.first_step(1e-3), 3e-4);
        // An event between breakpoints does not shift their order.
        r.event(Event::Level(2));
        r.segment();
        assert_eq!(r.first_step(1e-3), 1e-3);
        r.learn(1e-3, 2e-4);
        r.event(Event::Level(3));
        r.segment();
        assert_eq!(r.first_step(1e-3), 1e-3, "each level its own cause");
        r.event(Event::Level(2));
        r.segment();
        assert_eq!(r.first_step(1e-3), 2e-4);
        // Many levels or breakpoints share the last cause instead of overflowing.
        r.event(Event::Level(1000));
        r.segment();
        for _ in 0..100 {
            r.segment();
        }
        assert_eq!(r.first_step(1e-3), 1e-3);
    }
}
