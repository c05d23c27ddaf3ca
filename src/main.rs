//! The `skyhaul` binary: parse arguments, run, print the error chain once. Exit status: 0
//! success, 1 refused input or a failed run, 2 bad arguments (clap), 128 + the signal
//! number after an interrupt (130 for SIGINT, 143 for SIGTERM; see `skyhaul::interrupt`).

use std::process::ExitCode;

fn main() -> ExitCode {
    match skyhaul::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // After an interrupt every stage stops at its next check, and a write in
            // progress fails: whatever error surfaced, the cause is the signal.
            if let (Some(status), Err(stop)) = (
                skyhaul::interrupt::exit_status(),
                skyhaul::interrupt::check(),
            ) {
                eprintln!("error: {stop}");
                return ExitCode::from(status);
            }
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
