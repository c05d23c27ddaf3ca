//! The machine's own limits: under an address-space limit (`ulimit -v`, RLIMIT_AS) a table
//! too large for it is refused before any work, naming the limit, and an allocation the
//! machine refuses despite `--memory-limit` ends in exit 1 with its size, never an abort.

use std::path::Path;
use std::process::{Command, Output};

use crate::util::{stderr, write, BIN};

/// One UAV on a 200 × 200 grid over the paper's area: 69 168 candidates × 500 users, about
/// 2.8 GiB of gains.
fn fine_grid() -> String {
    let axis: Vec<String> = (0..200)
        .map(|i| format!("{:.3}", -600.0 + i as f64 * 1200.0 / 199.0))
        .collect();
    let axis = axis.join(", ");
    format!("[candidates]\nuavs = 1\n[candidates.uav1]\nx_m = [{axis}]\ny_m = [{axis}]\n")
}

/// `skyhaul args…` in `dir` under `ulimit -v kib`.
fn under_ulimit(kib: u64, args: &str, dir: &Path) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg(format!("ulimit -v {kib} && exec {BIN} {args}"))
        .current_dir(dir)
        .output()
        .expect("run bash")
}

#[test]
fn an_address_space_limit_refuses_or_fails_cleanly_never_aborts() {
    let t = tempfile::tempdir().unwrap();
    write(t.path(), "fine.toml", &fine_grid());
    let table = "table --scenario fine.toml --backend cpu --out out";
    // The default limit is RLIMIT_AS less what the process holds: refused before any work.
    let out = under_ulimit(1 << 20, table, t.path());
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("RLIMIT_AS") && err.contains("users.count"),
        "{err}"
    );
    assert!(!t.path().join("out").exists());
    // With a limit raised past the machine's, the first large reservation fails: exit 1
    // with its size (69 168 × 3 sectors × 500 users × 8 B = 791.565 MiB), no output, no
    // abort (exit 134).
    let raised = format!("--memory-limit 100G {table}");
    let out = under_ulimit(1 << 20, &raised, t.path());
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot allocate 791.565 MiB for the phase's UAV gains"),
        "{err}"
    );
    assert!(!t.path().join("out").exists());
}
