//! A request to stop every run in progress (SIGINT, SIGTERM), as one flag that the
//! run loop polls at every step. The core installs no handler: the programs do
//! (netcast-io's `interrupt`), setting [`flag`] to the signal number.
//!
//! A caller that runs flights beside others in one process (the Python module,
//! where each thread's call is stopped on its own) gives its runs a [`Token`]: a
//! flag of its own, polled with the process-wide one, so that stopping one call
//! leaves the others, and the next call, untouched.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

static FLAG: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

/// The shared flag: 0 while no stop is asked, else the number of the signal.
pub fn flag() -> &'static Arc<AtomicUsize> {
    FLAG.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// The signal that asked the runs to stop, if one has.
pub fn requested() -> Option<i32> {
    match FLAG.get()?.load(Ordering::Relaxed) {
        0 => None,
        s => Some(s as i32),
    }
}

/// Asks every run in progress to stop, as signal `signal` would.
pub fn request(signal: i32) {
    flag().store(signal.max(1) as usize, Ordering::Relaxed);
}

/// A stop of one caller's runs: its own flag, asked by [`Token::request`], beside
/// the process-wide [`flag`]. A run given a token ([`crate::Simulation::with_stop`],
/// [`crate::batch::fly_with`]) stops when either is set. `Default` is a fresh
/// token that nothing has stopped; clones share the flag.
#[derive(Clone, Debug, Default)]
pub struct Token {
    own: Arc<AtomicUsize>,
    /// Deaf to the process-wide flag ([`Token::deaf`]).
    deaf: bool,
}

impl Token {
    /// A token that only its own [`Token::request`] stops, not the process-wide
    /// flag: for a flight that must finish whatever the signals (the library's
    /// instant template flights, some microseconds, whose summary names the
    /// metrics of a report written after a stop was asked).
    pub fn deaf() -> Token {
        Token { own: Arc::default(), deaf: true }
    }

    /// Asks the runs of this token to stop, as signal `signal` would (the others go on).
    pub fn request(&self, signal: i32) {
        self.own.store(signal.max(1) as usize, Ordering::Relaxed);
    }

    /// The signal that asked the runs of this token to stop: its own request, or
    /// else the process-wide one ([`requested`]) unless the token is deaf to it.
    pub fn requested(&self) -> Option<i32> {
        match self.own.load(Ordering::Relaxed) {
            0 if self.deaf => None,
            0 => requested(),
            s => Some(s as i32),
        }
    }
}

/// The conventional name of a signal number (SIGINT, SIGTERM, or `signal N`).
pub fn signal_name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_stops_its_own_runs_only() {
        let (a, b) = (Token::default(), Token::default());
        let a2 = a.clone();
        a.request(2);
        assert_eq!(a2.requested(), Some(2), "clones share the flag");
        assert_eq!(b.requested(), None, "another token is not stopped");
        assert_eq!(Token::default().requested(), None, "a new token starts clear");
    }

    #[test]
    fn a_stopped_token_interrupts_its_flights_alone_and_batches_too() {
        use crate::batch::{fly_with, Lanes};
        use crate::{Scenario, SimError, Simulation};
        let s = Scenario { duration: 0.02, ..Scenario::default() };
        let t = Token::default();
        t.request(2);
        let alone = Simulation::new(&s).unwrap().with_stop(t.clone()).run();
        assert!(matches!(alone, Err(SimError::Interrupted { signal: 2, time_s }) if time_s == 0.0), "{alone:?}");
        for r in fly_with(&[s.clone(), s.clone(), s.clone()], Lanes::Fixed(2), &|| (), &t) {
            assert!(matches!(r, Err(SimError::Interrupted { signal: 2, .. })), "{r:?}");
        }
        assert!(Simulation::new(&s).unwrap().with_stop(Token::default()).run().is_ok(), "a fresh token runs");
    }
}
