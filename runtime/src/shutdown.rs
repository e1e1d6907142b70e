//! A graceful stop on SIGINT (Ctrl-C) or SIGTERM for the long-running parts
//! run as their own processes (`serve`, `monitor`): the signal only sets a
//! flag (an atomic store, async-signal-safe), and the part's own loop sees
//! it, finishes what it holds (the service's counts, the monitor's CSV) and
//! drops its iceoryx2 ports and node cleanly.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_signal(_: libc::c_int) {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Routes SIGINT and SIGTERM of this process to [`requested`].
pub fn install() -> io::Result<()> {
    #[cfg(unix)]
    {
        for signal in [libc::SIGINT, libc::SIGTERM] {
            // SAFETY: the handler only stores to a static atomic, which is
            // async-signal-safe; `signal` installs it for this process.
            let previous =
                unsafe { libc::signal(signal, on_signal as *const () as libc::sighandler_t) };
            if previous == libc::SIG_ERR {
                return Err(io::Error::last_os_error());
            }
        }
        Ok(())
    }
    #[cfg(not(unix))]
    {
        Err(io::ErrorKind::Unsupported.into())
    }
}

/// Whether a stop was asked for since [`install`].
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    /// A SIGTERM raised in the process sets the flag instead of ending it.
    #[test]
    fn a_termination_signal_sets_the_flag() {
        install().unwrap();
        assert!(!requested());
        // SAFETY: raising a signal whose handler was just installed.
        assert_eq!(unsafe { libc::raise(libc::SIGTERM) }, 0);
        assert!(requested());
    }
}
