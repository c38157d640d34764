//! Clean shutdown on SIGINT and SIGTERM.
//!
//! The first signal sets a flag every loop of the runtime checks ([`shutdown_requested`]);
//! nodes then finish their current step, drop their DDS entities and exit 0. A second signal
//! exits at once (code 130), for a node stuck in an algorithm.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

static SHUTDOWN: AtomicBool = AtomicBool::new(false);
static INSTALL: Once = Once::new();

extern "C" fn on_signal(_sig: libc::c_int) {
    // Only async-signal-safe calls here: an atomic swap and _exit.
    if SHUTDOWN.swap(true, Ordering::SeqCst) {
        unsafe { libc::_exit(130) };
    }
}

/// Installs the SIGINT/SIGTERM handlers (idempotent).
pub fn install_signal_handlers() {
    INSTALL.call_once(|| unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = on_signal as *const () as libc::sighandler_t;
        libc::sigemptyset(&mut action.sa_mask);
        action.sa_flags = libc::SA_RESTART;
        for sig in [libc::SIGINT, libc::SIGTERM] {
            if libc::sigaction(sig, &action, std::ptr::null_mut()) != 0 {
                tracing::warn!("cannot install handler for signal {sig}");
            }
        }
    });
}

/// True once SIGINT/SIGTERM arrived or [`request_shutdown`] was called.
pub fn shutdown_requested() -> bool {
    SHUTDOWN.load(Ordering::SeqCst)
}

/// Asks every loop of this process to stop, as a signal would.
pub fn request_shutdown() {
    SHUTDOWN.store(true, Ordering::SeqCst);
}

/// Sleeps up to `d`, waking early (returning false) when shutdown is requested.
pub fn sleep_unless_shutdown(d: std::time::Duration) -> bool {
    let end = std::time::Instant::now() + d;
    loop {
        if shutdown_requested() {
            return false;
        }
        let now = std::time::Instant::now();
        if now >= end {
            return true;
        }
        std::thread::sleep((end - now).min(std::time::Duration::from_millis(20)));
    }
}
