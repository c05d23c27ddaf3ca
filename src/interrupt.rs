//! Interrupts: SIGINT, SIGTERM and SIGHUP stop a command without leaving anything half-done.
//!
//! The first signal sets a flag. The long loops check it (the CPU backend's chunks, the GPU
//! backend's dispatches, training iterations, figures, and every block a writer writes), so
//! the command returns `Error::Interrupted`; its temporary files and staging folder are
//! dropped, which deletes them, no output is renamed into place after the flag is set, and
//! `main` exits with 128 + the signal number (130 for SIGINT, 143 for SIGTERM). A second
//! signal does not wait for the loops: it deletes the temporaries still listed here and exits
//! at once with the same status.
//!
//! Every temporary path is listed here while it exists (`Live::track`). The list's lock is
//! also what makes a rename atomic against the second signal: a writer renames while holding
//! it, so the second signal's clean-up runs either before the rename (and the rename never
//! happens) or after it.
//!
//! Only the binary installs the handler (`install`); a library caller keeps its own signal
//! handling and never sees `Error::Interrupted`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Mutex, MutexGuard};

use crate::error::{Error, Result};

/// The first signal received, 0 before any.
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// Temporary files and staging folders that exist now.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the handler: a thread that waits for SIGINT, SIGTERM and SIGHUP. Call once, at
/// the start of the binary.
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("skyhaul-signals".into())
        .spawn(move || {
            for sig in signals.forever() {
                let first = SIGNAL
                    .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
                    .is_ok();
                if !first {
                    clean_up_and_exit();
                }
            }
        })?;
    Ok(())
}

/// The second signal: deletes every listed temporary, then exits. The lock stays held, so
/// no writer renames anything in between.
fn clean_up_and_exit() -> ! {
    let live = lock();
    for p in live.iter() {
        // Folders (staging) before the files in them does not matter: a path already gone
        // is not an error here.
        let _ = if p.is_dir() {
            std::fs::remove_dir_all(p)
        } else {
            std::fs::remove_file(p)
        };
    }
    eprintln!(
        "error: interrupted twice ({}): stopped at once; temporary files removed",
        signal_name(SIGNAL.load(Ordering::SeqCst))
    );
    std::process::exit(exit_status().map_or(1, i32::from))
}

/// Whether an interrupt arrived: the loops' cheap check.
pub fn requested() -> bool {
    SIGNAL.load(Ordering::Relaxed) != 0
}

/// `Err(Error::Interrupted)` once an interrupt arrived.
pub fn check() -> Result<()> {
    match SIGNAL.load(Ordering::Relaxed) {
        0 => Ok(()),
        sig => Err(Error::Interrupted {
            signal: signal_name(sig),
        }),
    }
}

/// The exit status of an interrupted run, 128 + the signal number (the shell's convention);
/// None without an interrupt.
pub fn exit_status() -> Option<u8> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        sig => u8::try_from(128 + sig).ok(),
    }
}

fn signal_name(sig: i32) -> String {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    match sig {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        SIGHUP => "SIGHUP".into(),
        s => format!("signal {s}"),
    }
}

fn lock() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The list of temporaries, locked. While a `Live` is held the second signal's clean-up
/// waits; hold it only to create-and-track or to rename, never across a computation, and
/// drop it before any `Tracked` is dropped (which locks the list again).
pub struct Live(MutexGuard<'static, Vec<PathBuf>>);

/// Locks the list of temporaries.
pub fn live() -> Live {
    Live(lock())
}

impl Live {
    /// Lists `path` as a temporary until the returned `Tracked` is dropped.
    pub fn track(&mut self, path: &Path) -> Tracked {
        self.0.push(path.to_path_buf());
        Tracked(path.to_path_buf())
    }
}

/// A listed temporary path; dropping it takes the path off the list (drop it after the file
/// or folder itself is gone or renamed).
#[derive(Debug)]
pub struct Tracked(PathBuf);

impl Drop for Tracked {
    fn drop(&mut self) {
        let mut live = lock();
        if let Some(i) = live.iter().position(|p| *p == self.0) {
            live.swap_remove(i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracked_paths_leave_the_list_when_dropped() {
        let p = PathBuf::from("/nonexistent/skyhaul-interrupt-test");
        let t = live().track(&p);
        assert!(lock().contains(&p));
        drop(t);
        assert!(!lock().contains(&p));
    }

    #[test]
    fn no_interrupt_without_a_signal() {
        // The handler is never installed in the library's tests.
        assert!(!requested());
        assert!(check().is_ok());
        assert_eq!(exit_status(), None);
    }
}
