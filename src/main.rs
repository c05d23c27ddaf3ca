//! The `skyhaul` binary: parse arguments, run, print the error chain once. Exit status: 0
//! success, 1 refused input or a failed run, 2 bad arguments (clap), 128 + the signal
//! number after an interrupt (130 for SIGINT, 143 for SIGTERM; see `skyhaul::interrupt`).

use std::process::ExitCode;

fn main() -> ExitCode {
    match skyhaul::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            let interrupted = e.chain().any(|c| {
                c.downcast_ref::<skyhaul::Error>()
                    .is_some_and(|e| e.is_interrupted())
            });
            match skyhaul::interrupt::exit_status() {
                Some(status) if interrupted => ExitCode::from(status),
                _ => ExitCode::FAILURE,
            }
        }
    }
}
