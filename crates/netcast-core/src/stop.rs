//! A request to stop every run in progress (SIGINT, SIGTERM), as one flag that the
//! run loop polls at every step. The core installs no handler: the programs do
//! (netcast-io's `interrupt`), setting [`flag`] to the signal number.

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

/// The conventional name of a signal number (SIGINT, SIGTERM, or `signal N`).
pub fn signal_name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}
