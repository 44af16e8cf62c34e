//! SIGINT and SIGTERM: the first sets [`netcast_core::stop::flag`] to the signal
//! number, so every run stops at its next step, the command unwinds, its staging
//! folder is removed, and the program exits with 128 + the signal number (130 or
//! 143). A second signal while the first is handled ends the program at once with
//! that code. SIGXFSZ is ignored, so that a write past `ulimit -f` fails as an
//! error naming the file (as a full disk does) instead of killing the program.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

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
        let again = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            // Order matters: the shutdown checks the flag before this signal sets it.
            let _ = signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, again.clone());
            let _ = signal_hook::flag::register(signal, again.clone());
            let _ = signal_hook::flag::register_usize(signal, netcast_core::stop::flag().clone(), signal as usize);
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
