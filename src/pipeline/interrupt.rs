//! Ctrl-C and SIGTERM: a long job stops at its next check instead of dying
//! mid-write, so that no partial output file is left behind.
//!
//! [`install`] replaces the default action of SIGINT and SIGTERM with a
//! handler that only sets a flag (an async-signal-safe store); the stages
//! poll [`requested`] between units of work and return
//! [`Interrupted`]. A second signal while the first is being honoured ends
//! the process at once (exit status 130), as a user pressing Ctrl-C twice
//! expects. Writers already go through a temporary file and a rename, so a
//! file is either whole or absent.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The error of a job stopped by a signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("interrupted by a signal before the output was written; nothing was written")]
pub struct Interrupted;

/// The exit status of a process stopped by SIGINT (128 + 2).
pub const EXIT_STATUS: u8 = 130;

extern "C" fn on_signal(_: libc::c_int) {
    if REQUESTED.swap(true, Ordering::SeqCst) {
        // SAFETY: `_exit` is async-signal-safe.
        unsafe { libc::_exit(EXIT_STATUS as libc::c_int) };
    }
}

/// Routes SIGINT and SIGTERM to the flag. Called once by the command line.
pub fn install() {
    #[cfg(unix)]
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: the handler only touches an atomic and calls `_exit`;
        // `sigaction` is given a zeroed, then filled, struct.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(sig, &action, std::ptr::null_mut());
        }
    }
}

/// Whether a signal asked the job to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Interrupted)` once a signal asked the job to stop.
pub fn check() -> Result<(), Interrupted> {
    if requested() {
        Err(Interrupted)
    } else {
        Ok(())
    }
}
