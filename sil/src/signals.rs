//! Ending `sil run`, `sil monte-carlo` and `sil replay` gracefully on SIGINT (Ctrl-C),
//! SIGTERM (`timeout`, Slurm, Kubernetes, `kill`) and SIGHUP (the terminal closed).
//!
//! [`StopSignals::install`] registers, for each of the three signals, two actions
//! (`signal-hook`, async-signal-safe): the first signal sets a shared stop flag, which the
//! work polls between steps ([`crate::run::RunOptions::stop`]: the flight ends after the
//! current tick and the log is finished with the summary so far); a second signal of any
//! of the three, [`REPEAT_WINDOW_NS`] or more after the first, ends the process at once
//! (`_exit`) with that signal's status, 128 + its number. The first signal is remembered, so that the caller can name it and exit with
//! its status: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP, the codes a shell reports
//! for a process killed by them.
//!
//! The handlers stay for the life of the process: unregistering a `signal-hook` action
//! leaves the signal ignored, not back at its default.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;

use signal_hook::consts::signal::{SIGHUP, SIGINT, SIGTERM};

/// One of the signals that end the work gracefully.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopSignal {
    /// SIGINT: Ctrl-C on the terminal.
    Interrupt,
    /// SIGTERM: `kill`, `timeout`, Slurm's and Kubernetes' end of a job.
    Terminate,
    /// SIGHUP: the terminal was closed (or the session's leader ended).
    HangUp,
}

impl StopSignal {
    /// Every signal handled, in registration order.
    pub const ALL: [StopSignal; 3] = [StopSignal::Interrupt, StopSignal::Terminate, StopSignal::HangUp];

    /// The signal's number on this platform.
    #[must_use]
    pub fn number(self) -> i32 {
        match self {
            StopSignal::Interrupt => SIGINT,
            StopSignal::Terminate => SIGTERM,
            StopSignal::HangUp => SIGHUP,
        }
    }

    /// The signal with this number, if it is one of the three.
    #[must_use]
    pub fn from_number(signo: i32) -> Option<StopSignal> {
        Self::ALL.into_iter().find(|s| s.number() == signo)
    }

    /// Its name, e.g. `SIGTERM`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            StopSignal::Interrupt => "SIGINT",
            StopSignal::Terminate => "SIGTERM",
            StopSignal::HangUp => "SIGHUP",
        }
    }

    /// The exit status of a process ended by it: 128 + its number (130, 143, 129).
    #[must_use]
    pub fn exit_code(self) -> u8 {
        // 128 + 1, 2 or 15: always fits.
        u8::try_from(128 + self.number()).unwrap_or(u8::MAX)
    }

    /// What happened, for a message that goes on with " at t = …": `interrupted by SIGINT
    /// (Ctrl-C)`, `terminated by SIGTERM`, `hung up by SIGHUP`.
    #[must_use]
    pub fn ended_by(self) -> &'static str {
        match self {
            StopSignal::Interrupt => "interrupted by SIGINT (Ctrl-C)",
            StopSignal::Terminate => "terminated by SIGTERM",
            StopSignal::HangUp => "hung up by SIGHUP",
        }
    }
}

impl std::fmt::Display for StopSignal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The installed handlers of SIGINT, SIGTERM and SIGHUP: the stop flag they set and the
/// first signal that arrived (see the module documentation).
///
/// ```no_run
/// let signals = sil::signals::StopSignals::install()?;
/// let stop = signals.flag(); // RunOptions { stop: Some(stop), .. }
/// // ... fly; then, if the run says it was interrupted:
/// if let Some(sig) = signals.received() {
///     eprintln!("{} at t = …", sig.ended_by());
///     std::process::exit(i32::from(sig.exit_code()));
/// }
/// # Ok::<(), String>(())
/// ```
#[derive(Debug, Clone)]
pub struct StopSignals {
    stop: Arc<AtomicBool>,
    /// The number of the first signal (0: none yet).
    which: Arc<AtomicUsize>,
    /// \[ns\] When the first signal came (`CLOCK_MONOTONIC`).
    first_ns: Arc<AtomicU64>,
}

/// \[ns\] A signal within this time of the first one is the same request, not a second
/// one: `timeout` signals its child and then the child's process group, so a `sil run`
/// under it gets SIGTERM twice within microseconds, and would otherwise exit at once
/// without finishing its log. A person pressing Ctrl-C again takes longer.
pub const REPEAT_WINDOW_NS: u64 = 1_000_000_000;

/// A signal at `now_ns` after a first one at `first_ns` is a second request (exit at
/// once), not the first one repeated.
#[must_use]
pub fn is_second_request(first_ns: u64, now_ns: u64) -> bool {
    now_ns.saturating_sub(first_ns) >= REPEAT_WINDOW_NS
}

/// \[ns\] The monotonic clock (async-signal-safe).
fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec we own; CLOCK_MONOTONIC always exists.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    (ts.tv_sec as u64)
        .saturating_mul(1_000_000_000)
        .saturating_add(ts.tv_nsec as u64)
}

impl StopSignals {
    /// Register the handlers. Call it once per process (each call adds handlers of its
    /// own; a second signal exits through whichever set fires first).
    pub fn install() -> Result<StopSignals, String> {
        let signals = StopSignals {
            stop: Arc::new(AtomicBool::new(false)),
            which: Arc::new(AtomicUsize::new(0)),
            first_ns: Arc::new(AtomicU64::new(0)),
        };
        for sig in StopSignal::ALL {
            let n = sig.number();
            let fail = |e: std::io::Error| {
                format!(
                    "cannot install the handler of {sig}: {e}\n  = help: sil ends a run gracefully on SIGINT, SIGTERM and SIGHUP; without the handler it cannot run (is the signal blocked by the caller?)"
                )
            };
            let (stop, which, first_ns) = (signals.stop.clone(), signals.which.clone(), signals.first_ns.clone());
            let code = i32::from(sig.exit_code());
            let action = move || {
                let now = monotonic_ns();
                if stop.load(Ordering::SeqCst) {
                    // A second signal: exit at once, unless it is the first one again.
                    if is_second_request(first_ns.load(Ordering::SeqCst), now) {
                        signal_hook::low_level::exit(code);
                    }
                    return;
                }
                which.store(n.unsigned_abs() as usize, Ordering::SeqCst);
                first_ns.store(now, Ordering::SeqCst);
                stop.store(true, Ordering::SeqCst);
            };
            // SAFETY: the action only touches atomics, reads the monotonic clock
            // (clock_gettime is async-signal-safe) and calls `_exit`: all allowed in a
            // signal handler. It allocates nothing and takes no lock.
            unsafe { signal_hook::low_level::register(n, action) }.map_err(fail)?;
        }
        Ok(signals)
    }

    /// The stop flag, set by the first signal: hand it to
    /// [`crate::run::RunOptions::stop`] (or a campaign, or a replay).
    #[must_use]
    pub fn flag(&self) -> Arc<AtomicBool> {
        self.stop.clone()
    }

    /// The first signal that arrived, if any.
    #[must_use]
    pub fn received(&self) -> Option<StopSignal> {
        if !self.stop.load(Ordering::SeqCst) {
            return None;
        }
        let n = self.which.load(Ordering::SeqCst);
        i32::try_from(n).ok().and_then(StopSignal::from_number)
    }

    /// The exit status for the signal that arrived (128 + its number), if one did.
    #[must_use]
    pub fn exit_code(&self) -> Option<u8> {
        self.received().map(StopSignal::exit_code)
    }
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn a_signal_within_the_window_of_the_first_is_the_same_request() {
        let first = 5_000_000_000;
        assert!(!is_second_request(first, first));
        assert!(!is_second_request(first, first + 20_000));
        assert!(!is_second_request(first, first + REPEAT_WINDOW_NS - 1));
        assert!(is_second_request(first, first + REPEAT_WINDOW_NS));
        assert!(is_second_request(first, first + 3 * REPEAT_WINDOW_NS));
        // A clock read before the first (another thread's handler) is no second request.
        assert!(!is_second_request(first, first - 1));
    }

    #[test]
    fn exit_codes_are_128_plus_the_signal_number() {
        assert_eq!(StopSignal::Interrupt.exit_code(), 130);
        assert_eq!(StopSignal::Terminate.exit_code(), 143);
        assert_eq!(StopSignal::HangUp.exit_code(), 129);
        for s in StopSignal::ALL {
            assert_eq!(StopSignal::from_number(s.number()), Some(s));
            assert!(s.ended_by().contains(s.name()), "{}", s.ended_by());
        }
        assert_eq!(StopSignal::from_number(9), None);
        assert_eq!(StopSignal::Terminate.to_string(), "SIGTERM");
    }

    // The only test of this binary that raises a signal: a second one would exit it.
    #[test]
    fn the_first_signal_sets_the_flag_and_is_remembered() {
        let signals = StopSignals::install().unwrap();
        assert_eq!(signals.received(), None);
        assert_eq!(signals.exit_code(), None);
        assert!(!signals.flag().load(Ordering::SeqCst));
        // raise() runs the handler before it returns (a thread-directed signal).
        signal_hook::low_level::raise(SIGHUP).unwrap();
        assert!(signals.flag().load(Ordering::SeqCst));
        assert_eq!(signals.received(), Some(StopSignal::HangUp));
        assert_eq!(signals.exit_code(), Some(129));
    }
}
