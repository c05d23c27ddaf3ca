//! The `skyhaul` binary: parse arguments, run, print the error chain once.

use std::process::ExitCode;

fn main() -> ExitCode {
    match skyhaul::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
