//! A caller's stop signal for long computations: the solvers check it in their loops and give up
//! with [`Stopped`], so a shell can stop work whose answer nobody waits for any more (a request
//! past its deadline, a client gone). The core keeps no clock: what "stop" means is the caller's.

/// Asked between steps of a long computation; `true` means give up now.
pub trait Stop {
    /// Whether the computation should stop.
    fn should_stop(&self) -> bool;

    /// `Err(Stopped)` once [`Stop::should_stop`] says so: the check a solver loop makes.
    fn check(&self) -> Result<(), Stopped> {
        if self.should_stop() {
            Err(Stopped)
        } else {
            Ok(())
        }
    }
}

/// Never stops: what the plain entry points (`reach`, `bearing_envelope`, …) run with.
#[derive(Debug, Clone, Copy, Default)]
pub struct NeverStop;

impl Stop for NeverStop {
    fn should_stop(&self) -> bool {
        false
    }
}

/// A closure is a stop signal (e.g. `|| clock_now >= deadline` in a shell).
impl<F: Fn() -> bool> Stop for F {
    fn should_stop(&self) -> bool {
        self()
    }
}

/// The computation was stopped by its caller before it finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the computation was stopped before it finished (its deadline passed)")]
pub struct Stopped;

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn never_stop_never_stops_and_a_closure_stops_when_it_says() {
        assert_eq!(NeverStop.check(), Ok(()));
        let calls = Cell::new(0);
        let after_two = || {
            calls.set(calls.get() + 1);
            calls.get() > 2
        };
        assert_eq!(after_two.check(), Ok(()));
        assert_eq!(after_two.check(), Ok(()));
        assert_eq!(after_two.check(), Err(Stopped));
    }
}
