//! SIGINT and SIGTERM. A job either stops at once, removing the directories it made for
//! outputs it never wrote ([`Mode::Exit`]: `solve`, `validate`), or finishes what it has and
//! writes it ([`Mode::Finish`]: `branch`, which checks [`received`] between points). Either way
//! the exit code is `128 + signal` (130, 143). A first signal lets a write of outputs in
//! progress finish ([`writing`]), but ends a wait for another run's lock on the directory
//! ([`spindle::output::files::cancel_waits`]); a second signal stops any job at once, even in
//! the middle of a write, which leaves what a kill leaves (the README's output guarantee).

use spindle::output::Prepared;
use std::sync::Mutex;
use std::sync::atomic::{AtomicI32, Ordering};

/// How a job answers a signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Remove what the job prepared, and exit.
    Exit,
    /// Let the job see the signal and finish; exit on a second one.
    Finish,
}

/// The signal received (0 for none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// Whether the job answers with [`Mode::Exit`].
static EXITS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The directories to remove if the job is stopped before it writes into them. Held for the
/// whole of a write, so that a signal waits for the write to end.
static PENDING: Mutex<Option<Prepared>> = Mutex::new(None);

/// Starts listening for SIGINT and SIGTERM, with `prepared` to undo if the job is stopped.
pub fn install(mode: Mode, prepared: Prepared) {
    *pending() = Some(prepared);
    EXITS.store(mode == Mode::Exit, Ordering::SeqCst);
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
            return; // no handler: a signal ends the process as it would without one
        };
        std::thread::spawn(move || {
            for signal in signals.forever() {
                let first = RECEIVED
                    .compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst)
                    .is_ok();
                spindle::output::files::cancel_waits();
                if !first {
                    std::process::exit(128 + signal);
                }
                if mode == Mode::Exit {
                    stop(signal);
                }
            }
        });
    }
    #[cfg(not(unix))]
    let _ = mode;
}

/// Waits for any write in progress, removes what is pending, and exits.
fn stop(signal: i32) -> ! {
    if let Some(prepared) = pending().take() {
        prepared.undo();
    }
    std::process::exit(128 + signal)
}

fn pending() -> std::sync::MutexGuard<'static, Option<Prepared>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// The signal received so far, if any.
pub fn received() -> Option<i32> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The exit code for a job stopped by [`received`]: `128 + signal`.
pub fn exit_code() -> Option<u8> {
    received().and_then(|s| u8::try_from(128 + s).ok())
}

/// Runs `write` (the job's outputs) with signals held off; once it has succeeded, nothing is
/// removed any more. On failure, the prepared directories are removed (if empty) at once.
///
/// A job that exits on a signal ([`Mode::Exit`]) and received one meanwhile exits here, with
/// `128 + signal`, whether the write went through or was cut short waiting for a lock.
pub fn writing<T, E>(write: impl FnOnce() -> Result<T, E>) -> Result<T, E> {
    let mut guard = pending();
    let result = write();
    if let Some(prepared) = guard.take()
        && result.is_err()
    {
        prepared.undo();
    }
    drop(guard);
    if let Some(signal) = received()
        && EXITS.load(Ordering::SeqCst)
    {
        std::process::exit(128 + signal);
    }
    result
}

/// Removes the prepared directories now (the job writes nothing).
pub fn nothing_to_write() {
    if let Some(prepared) = pending().take() {
        prepared.undo();
    }
}
