//! What the test modules share, so that no test module imports another: the one way to run
//! the binary (`command`, and `skyhaul` with `ok` and the text helpers on top), the scenario
//! fixtures several modules use, tables and runs built once per process where several tests
//! only read them, and `edited`, the fixture edit that fails when it does not apply.
//!
//! The GPU test binary (tests/gpu/) includes this file too.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use skyhaul::phase::gains::LinkConsts;
use skyhaul::traffic::Network;
use skyhaul::Scenario;

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_skyhaul");

/// `skyhaul args…` in `dir` with standard input closed: the one way every test starts the
/// binary (the caller adds pipes, environment, limits).
pub fn command<S: AsRef<OsStr>>(args: &[S], dir: &Path) -> Command {
    let mut cmd = Command::new(BIN);
    cmd.args(args).current_dir(dir).stdin(Stdio::null());
    cmd
}

/// Runs `skyhaul args…` in `dir` to its end, its output collected.
pub fn skyhaul<S: AsRef<OsStr>>(args: &[S], dir: &Path) -> Output {
    command(args, dir).output().expect("run skyhaul")
}

pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts that the run succeeded (showing both outputs if not); its stdout.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed ({}):\n{}\n{}",
        out.status,
        stdout(out),
        stderr(out)
    );
    stdout(out)
}

/// Writes `text` to `dir/name`; the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    p
}

/// The bytes of `path`, panicking with the path.
pub fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `text` with its one occurrence of `from` replaced by `to`. Panics, naming the edit, when
/// `from` occurs other than once: a fixture edit that silently did nothing would leave a
/// test checking the unedited fixture.
pub fn edited(text: &str, from: &str, to: &str) -> String {
    let n = text.matches(from).count();
    assert_eq!(
        n, 1,
        "fixture edit {from:?} → {to:?}: {from:?} occurs {n} times in the fixture, not once"
    );
    text.replacen(from, to, 1)
}

/// Every file under `dir` with its size, sorted: what a refused command must leave as it was.
pub fn listing(dir: &Path) -> Vec<(String, u64)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let meta = e.metadata().unwrap();
            if meta.is_dir() {
                stack.push(e.path());
            }
            let name = e.path().strip_prefix(dir).unwrap().display().to_string();
            out.push((name, if meta.is_dir() { 0 } else { meta.len() }));
        }
    }
    out.sort();
    out
}

/// Runs the binary in `dir`, killed after `limit` (then the test fails).
pub fn run_within(args: &[&str], dir: &Path, limit: Duration) -> Output {
    let mut child = command(args, dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run skyhaul");
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("skyhaul {args:?} still ran after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// A generous bound for a refused input: validation takes milliseconds.
pub const LIMIT: Duration = Duration::from_secs(60);

/// `toml` as bad.toml is refused by `scenario check` and `table --phase 1` with exit status
/// 1, a message holding the file, `field` and every one of `expected`, and no file changed
/// (an output folder that already holds a file keeps exactly it).
pub fn scenario_refused(toml: &str, field: &str, expected: &[&str]) {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("bad.toml"), toml).unwrap();
    std::fs::create_dir(t.path().join("out")).unwrap();
    std::fs::write(t.path().join("out/keep.txt"), "ours").unwrap();
    let before = listing(t.path());
    for args in [
        vec!["scenario", "check", "bad.toml"],
        vec![
            "table",
            "--scenario",
            "bad.toml",
            "--phase",
            "1",
            "--backend",
            "cpu",
            "--out",
            "out",
        ],
    ] {
        let out = run_within(&args, t.path(), LIMIT);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{toml:?} {args:?}: {err}");
        assert!(out.stdout.is_empty(), "{toml:?}: printed to stdout");
        for want in [&["bad.toml", &format!("`{field}`")][..], expected].concat() {
            assert!(err.contains(want), "{toml:?}: no {want:?} in: {err}");
        }
        assert_eq!(listing(t.path()), before, "{toml:?}: files changed");
    }
}

/// Every method `skyhaul train` knows, as the CLI and the files spell them (written out, not
/// read from the library, so a renamed method fails the tests).
pub const METHODS: [&str; 6] = [
    "decrl-ae-vas",
    "crl",
    "irl",
    "decrl-retrained",
    "hill-climb",
    "annealing",
];

/// A small scenario (fast): 120 users, a 2×2 grid per UAV at two heights (512 placements),
/// two phases.
pub const SMALL: &str = r#"
name = "small"
seed = 11
[users]
count = 120
[teams]
count = 2
size = 10
[phases]
count = 2
[candidates]
uav1 = { x_m = [257.0, 428.0], y_m = [-342.0, -171.0] }
uav2 = { x_m = [-428.0, -257.0], y_m = [-342.0, -171.0] }
uav3 = { x_m = [-85.0, 85.0], y_m = [171.0, 342.0] }
"#;

/// `reproduce`'s reduced scenario: 8 × 8 × 12 = 768 placements, 120 users, 3 phases,
/// 80 + 40 + 40 iterations.
pub const REDUCED: &str = r#"
name = "reduced"
[users]
count = 120
[teams]
count = 2
size = 10
[phases]
count = 3
[candidates]
z_m = [10.0, 20.0]
[candidates.uav1]
x_m = [257.0, 428.0]
y_m = [-342.0, -171.0]
[candidates.uav2]
x_m = [-428.0, -257.0]
y_m = [-342.0, -171.0]
[candidates.uav3]
x_m = [-257.0, 85.0, 257.0]
y_m = [171.0, 342.0]
[agents]
train_iterations = 80
validation_iterations = 40
replay_capacity = 200
"#;

/// `REDUCED` with 5000 training iterations: its tables are `REDUCED`'s, and its training
/// takes seconds, long enough to be interrupted while it trains.
pub fn slow_reduced() -> String {
    edited(REDUCED, "train_iterations = 80", "train_iterations = 5000")
}

/// Four UAVs, one per quadrant of the MC area, two or three candidates each (a few of them
/// close enough that three or four UAVs compete for the same users), 80 users.
pub const FOUR: &str = "[users]\ncount = 80\n[teams]\ncount = 2\nsize = 10\n\
    [candidates]\nuavs = 4\nz_m = [10.0, 20.0]\n\
    uav1 = { x_m = [171.0, 257.0], y_m = [-171.0] }\n\
    uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
    uav3 = { x_m = [-171.0], y_m = [171.0] }\n\
    uav4 = { x_m = [85.0, 171.0], y_m = [171.0] }\n";

/// `FOUR` with UAV2 and UAV4 trying three downtilts at every point and height.
pub const TILTED: &str = "[users]\ncount = 80\n[teams]\ncount = 2\nsize = 10\n\
    [candidates]\nuavs = 4\nz_m = [10.0, 20.0]\n\
    uav1 = { x_m = [171.0, 257.0], y_m = [-171.0] }\n\
    uav2 = { x_m = [-257.0], y_m = [-171.0], downtilt_deg = [0.0, 5.0, 20.0] }\n\
    uav3 = { x_m = [-171.0], y_m = [171.0] }\n\
    uav4 = { x_m = [85.0, 171.0], y_m = [171.0], downtilt_deg = [-10.0, 40.0] }\n";

/// Three UAVs, UAV3 on points no grid holds (and one the separation rule removes: 100 m
/// from the site at (−375, 649.5)).
pub const SCATTERED: &str = "[users]\ncount = 80\n[teams]\ncount = 2\nsize = 10\n\
    [phases]\ncount = 2\n[candidates]\nz_m = [10.0, 20.0]\n\
    uav1 = { x_m = [257.0], y_m = [-171.0] }\n\
    uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
    uav3 = { points_m = [[0.0, 300.0], [120.0, 250.0], [-60.0, 190.0], [-375.0, 549.5]] }\n";

/// Two macro cells A (0) and B (1), user 0 on A, user 1 on B: gain 3 to its own cell and 2
/// to the other, 1 mW everywhere (transmit power, UL power, noise), W = 1 MHz. Alone, a
/// user's SINR is 3/1 = 3 in DL and UL (log2(1 + 3) = 2 bit/s/Hz); with the other cell on air
/// (DL) or the other user sending (UL), 3/(2 + 1) = 1 (1 bit/s/Hz). A slot of 0.5 ms carries
/// W·T·share·log2(1 + SINR) = 500·share·se bits: 1000 bits alone, 500 with interference;
/// each cell has one user, so every share is 1.
pub fn two_cells() -> Network {
    let mut consts = LinkConsts::new(&Scenario::paper());
    consts.noise_mw = 1.0;
    consts.bandwidth_hz = 1e6;
    Network {
        consts,
        n_macro: 2,
        p_tx_mw: vec![1.0, 1.0],
        // [cell][u]
        gain: vec![3.0, 2.0, 2.0, 3.0],
        cell: vec![0, 1],
        p_ul_mw: vec![1.0, 1.0],
        dropped: [vec![false; 2], vec![false; 2]],
        uavs: Vec::new(),
    }
}

/// A folder made once per process and only read by the tests that share it.
pub struct Built {
    /// Kept for the process's life: the folder goes when the process ends.
    _dir: tempfile::TempDir,
    pub path: PathBuf,
    /// What the command that made it printed.
    pub stdout: String,
}

/// `files` (name, text) written into a fresh folder, then `skyhaul args…` run there, once
/// per process; the folder.
fn build_once(
    cell: &'static OnceLock<Built>,
    files: &[(&str, &str)],
    args: &[&str],
) -> &'static Built {
    cell.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in files {
            write(dir.path(), name, text);
        }
        let stdout = ok(&skyhaul(args, dir.path()));
        Built {
            path: dir.path().to_path_buf(),
            _dir: dir,
            stdout,
        }
    })
}

/// `reproduce` of `REDUCED` (file `reduced.toml`) for `REDUCED_SEEDS` seeds on the CPU into
/// `out`, run once per process. `out` is relative, so the run's summary lists its files
/// relative to `path`, and a copy of the folder is a run of its own.
pub fn reduced_run() -> &'static Built {
    static CELL: OnceLock<Built> = OnceLock::new();
    let seeds = REDUCED_SEEDS.to_string();
    build_once(
        &CELL,
        &[("reduced.toml", REDUCED)],
        &[
            "reproduce",
            "--scenario",
            "reduced.toml",
            "--seeds",
            &seeds,
            "--backend",
            "cpu",
            "--out",
            "out",
        ],
    )
}

/// The seeds of `reduced_run`.
pub const REDUCED_SEEDS: usize = 2;

/// A copy of everything under `from` in `to` (made).
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}
