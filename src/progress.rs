//! Progress reporting for long stages (tables, training, figures): an indicatif bar on
//! stderr, drawn only when both stderr and stdout are terminals, so that logs and pipes
//! stay clean. The library reports progress through it; the command line never has to.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar of `len` steps labelled `what` on stderr, hidden unless stderr and stdout
/// are terminals.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    if !(std::io::stderr().is_terminal() && std::io::stdout().is_terminal()) {
        return ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    }
    let pb = ProgressBar::new(len);
    let style = ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {elapsed}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    pb.set_style(style);
    pb.set_prefix(what.to_string());
    pb
}
