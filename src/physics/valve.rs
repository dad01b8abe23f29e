//! On-off solenoid valve with pure opening and closing delays (thesis Sec 2.4, VALVE listing,
//! Appendix 2; delays measured in Sec 3.4).
//!
//! The valve's flow area is either zero (closed) or its full effective area (open). A change of
//! the *command* starts a delay — the opening delay when the new command is "open", the closing
//! delay when it is "closed" — after which the valve takes the commanded state. As in the VALVE
//! listing, a command change restarts the delay counter: a command held for less than its delay
//! never takes effect, and a command that returns to the valve's present state cancels the
//! pending change.
//!
//! The transition happens at the exact instant `command time + delay`, reported by
//! [`Valve::next_event`], so an integrator can step to it: switching instants do not depend on the
//! integration step (the listing counts whole steps, so its instants are rounded up to the step).

/// Pure delays of an on-off valve, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveTiming {
    /// Delay from an "open" command to the valve opening, s (thesis Sec 3.4: 22 ms measured).
    pub open_delay: f64,
    /// Delay from a "close" command to the valve closing, s (thesis Sec 3.4: 60 ms measured).
    pub close_delay: f64,
}

impl Default for ValveTiming {
    /// The delays measured in the thesis's step tests (Sec 3.4, Figs 3.4.1–3.4.2).
    fn default() -> Self {
        ValveTiming {
            open_delay: 0.022,
            close_delay: 0.060,
        }
    }
}

/// One on-off valve: commanded state, actual state and the pending transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Valve {
    timing: ValveTiming,
    commanded: bool,
    open: bool,
    pending: Option<f64>,
}

impl Valve {
    /// A closed valve, commanded closed.
    pub fn new(timing: ValveTiming) -> Valve {
        Valve {
            timing,
            commanded: false,
            open: false,
            pending: None,
        }
    }

    /// Command the valve open (`true`) or closed at time `t`, s.
    pub fn command(&mut self, t: f64, open: bool) {
        if open == self.commanded {
            return;
        }
        self.commanded = open;
        if open == self.open {
            self.pending = None;
        } else {
            let delay = if open {
                self.timing.open_delay
            } else {
                self.timing.close_delay
            };
            self.pending = Some(t + delay);
        }
    }

    /// Time of the pending transition, if any.
    pub fn next_event(&self) -> Option<f64> {
        self.pending
    }

    /// Apply the pending transition if its time has come (`t ≥ event − tol`).
    pub fn update(&mut self, t: f64, tol: f64) {
        if let Some(te) = self.pending {
            if t >= te - tol {
                self.open = self.commanded;
                self.pending = None;
            }
        }
    }

    /// Whether the valve is open now.
    pub fn is_open(&self) -> bool {
        self.open
    }

    /// The last command.
    pub fn commanded(&self) -> bool {
        self.commanded
    }

    /// The valve's delays.
    pub fn timing(&self) -> ValveTiming {
        self.timing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opens_after_the_opening_delay() {
        let mut v = Valve::new(ValveTiming::default());
        v.command(1.0, true);
        assert_eq!(v.next_event(), Some(1.022));
        v.update(1.021, 1e-12);
        assert!(!v.is_open());
        v.update(1.022, 1e-12);
        assert!(v.is_open());
    }

    #[test]
    fn a_command_shorter_than_the_delay_has_no_effect() {
        let mut v = Valve::new(ValveTiming::default());
        v.command(0.0, true);
        v.command(0.010, false); // back before 22 ms
        assert_eq!(v.next_event(), None);
        v.update(1.0, 1e-12);
        assert!(!v.is_open());
    }
}
