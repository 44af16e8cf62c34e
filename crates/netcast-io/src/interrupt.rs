//! SIGINT and SIGTERM: the first sets [`netcast_core::stop::flag`] to the signal
//! number, so every run stops at its next step, the command unwinds, its staging
//! folder is removed, and the program exits with 128 + the signal number (130 or
//! 143). A second signal while the first is handled ends the program at once with
//! its code, unless it is the same signal within [`ECHO`] of the first: GNU
//! `timeout` (and any program that signals a process and then its process group)
//! sends one signal twice at once, and the second skipped the cleanup, leaving the
//! staging folder and the lock. SIGXFSZ is ignored, so that a write past
//! `ulimit -f` fails as an error naming the file (as a full disk does) instead of
//! killing the program.

use std::sync::atomic::{AtomicI32, AtomicU64, AtomicUsize, Ordering};
use std::time::Duration;

/// How soon after the first signal the same signal again is taken for the same
/// request (one sent to the process and then to its group), not for a second one:
/// 100 ms, below a person's quickest double Ctrl-C.
pub const ECHO: Duration = Duration::from_millis(100);

/// When the first signal came, ns on the monotonic clock (0: none yet).
static FIRST_AT_NS: AtomicU64 = AtomicU64::new(0);
/// The first signal's number (0 until it is stored, just after its time).
static FIRST_SIGNAL: AtomicI32 = AtomicI32::new(0);

/// The monotonic clock, ns (clock_gettime is async-signal-safe).
fn now_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec it is given and nothing else.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    (ts.tv_sec as u64).saturating_mul(1_000_000_000).saturating_add(ts.tv_nsec as u64).max(1)
}

/// What a signal does: the first asks the runs to stop (`stop`); the same signal
/// again within [`ECHO`] does nothing; any other ends the program at once.
/// Async-signal-safe: atomics, clock_gettime and _exit alone.
fn on_signal(signal: i32, stop: &AtomicUsize) {
    let now = now_ns();
    match FIRST_AT_NS.compare_exchange(0, now, Ordering::SeqCst, Ordering::SeqCst) {
        Ok(_) => {
            FIRST_SIGNAL.store(signal, Ordering::SeqCst);
            stop.store(signal as usize, Ordering::SeqCst);
        }
        Err(first_at) => {
            let first = FIRST_SIGNAL.load(Ordering::SeqCst);
            let echo = (first == 0 || first == signal) && now.saturating_sub(first_at) < ECHO.as_nanos() as u64;
            if !echo {
                // SAFETY: _exit is async-signal-safe; it ends the process at once.
                unsafe { libc::_exit(128 + signal) }
            }
        }
    }
}

/// Installs the handlers (once per program; later calls add nothing).
pub fn install() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A write past the file-size limit (`ulimit -f`) fails with an error (EFBIG)
        // instead of killing the program, so that it says which file and cleans up.
        // SAFETY: setting a signal's disposition to "ignore" runs no code of ours.
        unsafe {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
        }
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            let stop = netcast_core::stop::flag().clone();
            // SAFETY: on_signal is async-signal-safe (atomics, clock_gettime, _exit).
            let _ = unsafe { signal_hook::low_level::register(signal, move || on_signal(signal, &stop)) };
        }
    });
}

/// An error for the stop asked, if one was.
pub fn check() -> crate::Result<()> {
    match netcast_core::stop::requested() {
        Some(signal) => Err(crate::Error::Interrupted { signal }),
        None => Ok(()),
    }
}

/// The exit code of a program stopped by `signal`: 128 + its number.
pub fn exit_code(signal: i32) -> i32 {
    128 + signal
}
