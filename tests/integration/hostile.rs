//! Hostile inputs through the real binary, one test per class: output paths that are not
//! skyhaul's to replace (devices, a FIFO, a socket, symlinks, a folder where a file goes and
//! a file where a folder goes), `links` input outside its ranges, bad GPU environment knobs,
//! and interrupts. A refused run exits with status 1, names what it refused and the valid
//! range, leaves the folder exactly as it was, and stops within a few seconds and a few
//! hundred MB. The memory bound is enforced, not sampled: the child runs under an
//! RLIMIT_DATA cap, so a run that tried to hold more would abort on a failed allocation
//! instead of exiting with status 1. (`wait4`'s `ru_maxrss` cannot serve: a child spawned
//! from this large test process inherits the parent's high-water mark across exec.)

use std::collections::BTreeMap;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use sha2::{Digest, Sha256};

use crate::util::{command, ok, skyhaul, slow_reduced, write, REDUCED, SMALL};

/// A refused run stops within this wall time [s]…
const REFUSED_MAX_SECONDS: f64 = 5.0;
/// …and runs with at most this much data memory (heap, stacks) [MiB].
const REFUSED_MAX_DATA_MIB: u64 = 300;

/// One run of the binary, measured.
struct Run {
    /// The exit status, None when a signal ended the process.
    code: Option<i32>,
    stdout: String,
    stderr: String,
    seconds: f64,
    /// The largest VmHWM seen while polling /proc (a lower bound of the peak) [KiB].
    peak_seen_kib: u64,
    /// Seconds from the first signal sent to the process's end.
    after_signal: Option<f64>,
}

/// When `measured` sends a signal, counted from the previous signal (the first: from the
/// start).
#[derive(Debug, Clone, Copy)]
enum At {
    /// This many seconds later.
    Seconds(f64),
    /// Once a file of this name is in one of skyhaul's staging folders under the run's
    /// folder: the run has written it and goes on with the next.
    Staged(&'static str),
    /// Once this path exists under the run's folder.
    Exists(&'static str),
}

/// Runs skyhaul with `args` in `dir` and `env` (None: removed), with its data memory capped
/// at `data_mib` (RLIMIT_DATA), sending `signals` (when, signal) in order while it runs. A
/// run past 120 s is killed and fails the test.
// The child is reaped by `waitpid` in the polling loop, not `Child::wait`, which would then
// find no child (or, once the pid is reused, another one).
#[allow(clippy::zombie_processes)]
fn measured(
    args: &[&str],
    dir: &Path,
    env: &[(&str, Option<&str>)],
    signals: &[(At, i32)],
    data_mib: Option<u64>,
) -> Run {
    let mut cmd = command(args, dir);
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    for (k, v) in env {
        match v {
            Some(v) => cmd.env(k, v),
            None => cmd.env_remove(k),
        };
    }
    if let Some(mib) = data_mib {
        cap_data(&mut cmd, mib);
    }
    let t0 = Instant::now();
    let mut child = cmd.spawn().expect("run skyhaul");
    let pid = child.id() as libc::pid_t;
    let out = collect(Box::new(child.stdout.take().unwrap()));
    let err = collect(Box::new(child.stderr.take().unwrap()));
    let mut pending = signals.to_vec();
    let (mut last, mut first_signal) = (t0, None);
    let mut peak_seen_kib = 0;
    let status = loop {
        peak_seen_kib = peak_seen_kib.max(vm_hwm_kib(pid));
        let mut status = 0;
        // SAFETY: `pid` is our child, not yet reaped; the pointer is to a live local.
        let r = unsafe { libc::waitpid(pid, &mut status, libc::WNOHANG) };
        if r == pid {
            break status;
        }
        assert_eq!(r, 0, "waitpid: {}", std::io::Error::last_os_error());
        if let Some(&(at, sig)) = pending.first() {
            let due = match at {
                At::Seconds(s) => last.elapsed().as_secs_f64() >= s,
                At::Staged(name) => staged(dir, name),
                At::Exists(path) => dir.join(path).exists(),
            };
            if due {
                // SAFETY: a plain kill(2) of our own child.
                unsafe { libc::kill(pid, sig) };
                last = Instant::now();
                first_signal.get_or_insert(last);
                pending.remove(0);
            }
        }
        if t0.elapsed().as_secs_f64() > 120.0 {
            // SAFETY: as above.
            unsafe { libc::kill(pid, libc::SIGKILL) };
            panic!("skyhaul {args:?} ran past 120 s");
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let seconds = t0.elapsed().as_secs_f64();
    Run {
        code: libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status)),
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
        seconds,
        peak_seen_kib,
        after_signal: first_signal.map(|s| s.elapsed().as_secs_f64()),
    }
}

/// Caps the data memory (RLIMIT_DATA) of the process `cmd` starts at `mib` MiB.
fn cap_data(cmd: &mut std::process::Command, mib: u64) {
    let cap = libc::rlimit {
        rlim_cur: mib << 20,
        rlim_max: mib << 20,
    };
    // SAFETY: setrlimit is async-signal-safe, as a pre-exec hook must be.
    unsafe {
        use std::os::unix::process::CommandExt;
        cmd.pre_exec(move || {
            if libc::setrlimit(libc::RLIMIT_DATA, &cap) == 0 {
                Ok(())
            } else {
                Err(std::io::Error::last_os_error())
            }
        });
    }
}

/// A thread reading `r` to its end; joined, the text.
fn collect(mut r: Box<dyn Read + Send>) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut s = String::new();
        let _ = r.read_to_string(&mut s);
        s
    })
}

/// Whether a file `name` is in a skyhaul staging folder (a `.skyhaul-` name), at any depth,
/// under `dir`.
fn staged(dir: &Path, name: &str) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    entries.flatten().any(|e| {
        let p = e.path();
        let is_dir = std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir());
        let staging = e.file_name().to_string_lossy().starts_with(".skyhaul-");
        is_dir && ((staging && holds(&p, name)) || staged(&p, name))
    })
}

/// Whether a file `name` is anywhere under `dir`.
fn holds(dir: &Path, name: &str) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    entries.flatten().any(|e| {
        let p = e.path();
        e.file_name() == name
            || (std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir()) && holds(&p, name))
    })
}

/// VmHWM of a running process [KiB]; 0 once it has exited.
fn vm_hwm_kib(pid: libc::pid_t) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// A run that may be refused: capped at `REFUSED_MAX_DATA_MIB`.
fn run(args: &[&str], dir: &Path) -> Run {
    measured(args, dir, &[], &[], Some(REFUSED_MAX_DATA_MIB))
}

/// Asserts a refusal: status 1, `needles` in the message, quick and small.
fn refused(r: &Run, needles: &[&str]) {
    assert_eq!(r.code, Some(1), "not refused:\n{}\n{}", r.stdout, r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "message lacks {n:?}:\n{}", r.stderr);
    }
    assert!(
        r.seconds < REFUSED_MAX_SECONDS,
        "a refusal took {:.1} s:\n{}",
        r.seconds,
        r.stderr
    );
    assert!(
        r.peak_seen_kib < REFUSED_MAX_DATA_MIB << 10,
        "a refusal held {} KiB",
        r.peak_seen_kib
    );
}

/// Everything under `dir` (not following symlinks): relative path → kind and content hash.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, String> {
    let mut m = BTreeMap::new();
    snap(dir, dir, &mut m);
    m
}

fn snap(root: &Path, dir: &Path, m: &mut BTreeMap<PathBuf, String>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let t = std::fs::symlink_metadata(&p).unwrap().file_type();
        let what = if t.is_symlink() {
            format!("symlink to {}", std::fs::read_link(&p).unwrap().display())
        } else if t.is_dir() {
            snap(root, &p, m);
            "folder".into()
        } else if t.is_file() {
            format!("file {:x}", Sha256::digest(std::fs::read(&p).unwrap()))
        } else if t.is_fifo() {
            "fifo".into()
        } else if t.is_socket() {
            "socket".into()
        } else {
            "other".into()
        };
        m.insert(p.strip_prefix(root).unwrap().to_path_buf(), what);
    }
}

/// Paths under `dir` whose name marks a skyhaul temporary (file or staging folder).
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    snapshot(dir)
        .into_keys()
        .filter(|p| {
            p.components()
                .any(|c| c.as_os_str().to_string_lossy().starts_with(".skyhaul-"))
        })
        .collect()
}

fn mkfifo(p: &Path) {
    let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
}

const LINKS: &str = "bs_x,bs_y,bs_h,ut_x,ut_y,ut_h\n0,0,32,200,100,1.5\n";

#[test]
fn links_out_never_replaces_a_device_fifo_socket_folder_or_what_a_symlink_points_to() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::write(d.join("in.csv"), LINKS).unwrap();
    mkfifo(&d.join("fifo"));
    let _socket = std::os::unix::net::UnixListener::bind(d.join("socket")).unwrap();
    std::fs::create_dir(d.join("folder")).unwrap();
    std::fs::write(d.join("file"), "mine").unwrap();
    std::os::unix::fs::symlink("/dev/null", d.join("to-null")).unwrap();
    std::os::unix::fs::symlink("folder", d.join("to-folder")).unwrap();
    std::os::unix::fs::symlink("nowhere", d.join("to-nothing")).unwrap();
    let before = snapshot(d);
    let full = std::fs::metadata("/dev/full").unwrap();
    for (out, problem) in [
        ("/dev/null", "is a character device, not a regular file"),
        ("/dev/full", "is a character device, not a regular file"),
        ("fifo", "is a FIFO (named pipe), not a regular file"),
        ("socket", "is a socket, not a regular file"),
        ("folder", "is a folder, not a regular file"),
        ("to-null", "is a symlink to a character device (/dev/null)"),
        ("to-folder", "is a symlink to a folder"),
        ("to-nothing", "is a symlink to nothing"),
        (
            "file/x.csv",
            "cannot be made: file is a regular file, not a folder",
        ),
    ] {
        let r = run(&["links", "--input", "in.csv", "--out", out], d);
        refused(&r, &[&format!("--out {out}: "), problem]);
        assert!(r.stderr.contains("a new file or replaces a regular file") || out == "file/x.csv");
        assert_eq!(snapshot(d), before, "--out {out} changed the folder");
    }
    // The device node is the same node, not a file put in its place.
    let after = std::fs::metadata("/dev/full").unwrap();
    assert!(after.file_type().is_char_device());
    assert_eq!((after.ino(), after.rdev()), (full.ino(), full.rdev()));
}

#[test]
fn a_symlink_to_a_file_is_written_through_and_stays_a_symlink() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::write(d.join("in.csv"), LINKS).unwrap();
    std::fs::create_dir(d.join("real")).unwrap();
    std::fs::write(d.join("real/losses.csv"), "old").unwrap();
    std::os::unix::fs::symlink("real/losses.csv", d.join("link.csv")).unwrap();
    let r = run(&["links", "--input", "in.csv", "--out", "link.csv"], d);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(
        std::fs::read_link(d.join("link.csv")).unwrap(),
        Path::new("real/losses.csv")
    );
    let got = std::fs::read_to_string(d.join("real/losses.csv")).unwrap();
    assert!(
        got.starts_with("bs_x,bs_y,bs_h,ut_x,ut_y,ut_h,d2d,"),
        "{got}"
    );
    // The same rows as a run into a plain file.
    let r = run(&["links", "--input", "in.csv", "--out", "plain.csv"], d);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(std::fs::read_to_string(d.join("plain.csv")).unwrap(), got);
    assert!(temporaries(d).is_empty());
}

#[test]
fn a_file_where_a_folder_goes_is_refused_before_any_work() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    std::fs::write(d.join("file"), "mine").unwrap();
    // A table folder whose phase-0 CSV is a FIFO, a results folder whose tables/ is a file.
    std::fs::create_dir(d.join("tables")).unwrap();
    mkfifo(&d.join("tables/phase0.csv"));
    std::fs::create_dir(d.join("results")).unwrap();
    std::fs::write(d.join("results/tables"), "mine").unwrap();
    let before = snapshot(d);
    let not_folder = "file: is a regular file, not a folder";
    let cases: [(&[&str], &[&str]); 6] = [
        (
            &["table", "--backend", "cpu", "--out", "file"],
            &["--out", not_folder],
        ),
        (
            &[
                "train",
                "--scenario",
                "small.toml",
                "--tables",
                "none",
                "--out",
                "file",
            ],
            &["--out", not_folder],
        ),
        (
            &[
                "reproduce",
                "--backend",
                "cpu",
                "--seeds",
                "1",
                "--out",
                "file",
            ],
            &["--out", not_folder],
        ),
        (
            &["scenario", "export", "--dir", "file"],
            &["--dir", not_folder],
        ),
        (
            &[
                "table",
                "--all-phases",
                "--backend",
                "cpu",
                "--out",
                "tables",
            ],
            &["--out tables/phase0.csv: is a FIFO (named pipe), not a regular file"],
        ),
        (
            &[
                "reproduce",
                "--backend",
                "cpu",
                "--seeds",
                "1",
                "--out",
                "results",
            ],
            &["cannot be made: results/tables is a regular file, not a folder"],
        ),
    ];
    for (args, needles) in cases {
        let r = run(args, d);
        refused(&r, needles);
        assert_eq!(snapshot(d), before, "{args:?} changed the folder");
    }
}

#[test]
fn a_symlink_to_a_folder_is_used_as_that_folder() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    std::fs::create_dir(d.join("real")).unwrap();
    std::fs::write(d.join("real/notes.txt"), "mine").unwrap();
    std::os::unix::fs::symlink("real", d.join("out")).unwrap();
    let r = run(
        &[
            "table",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--out",
            "out",
        ],
        d,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(std::fs::symlink_metadata(d.join("out"))
        .unwrap()
        .file_type()
        .is_symlink());
    let mut names: Vec<String> = std::fs::read_dir(d.join("real"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["notes.txt", "phase0.csv", "phase0.json"]);
    assert!(temporaries(d).is_empty());
}

#[test]
fn links_input_outside_its_ranges_is_refused_with_the_range() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let head = "bs_x,bs_y,bs_h,ut_x,ut_y,ut_h";
    let sector = "bs_x,bs_y,bs_h,ut_x,ut_y,ut_h,az_deg,downtilt_deg";
    let cases: [(String, &[&str]); 12] = [
        (
            format!("{head}\n0,0,0,200,100,1.5\n"),
            &["line 2", "`bs_h` = 0 is out of range", "(0, 10000] m"],
        ),
        (
            format!("{head}\n0,0,32,200,100,-1.5\n"),
            &["`ut_h` = -1.5 is out of range", "(0, 10000] m"],
        ),
        (
            format!("{head}\n0,0,1e5,200,100,1.5\n"),
            &["`bs_h` = 1e5 is out of range"],
        ),
        (
            format!("{head}\n0,0,32,200,100,1.5\n0,NaN,32,1,1,1.5\n"),
            &[
                "line 3",
                "`bs_y` = NaN is not finite",
                "[-1000000, 1000000] m",
            ],
        ),
        (
            format!("{head}\ninf,0,32,200,100,1.5\n"),
            &["`bs_x` = inf is not finite"],
        ),
        (
            format!("{head}\n1e300,0,32,-1e300,100,1.5\n"),
            &["`bs_x` = 1e300 is out of range", "[-1000000, 1000000] m"],
        ),
        (
            format!("{head}\n0,0,32,x,100,1.5\n"),
            &["`ut_x` is not a number: \"x\""],
        ),
        (
            format!("{sector}\n0,0,32,200,100,1.5,400,10\n"),
            &["`az_deg` = 400 is out of range", "[-360, 360] deg"],
        ),
        (
            format!("{sector}\n0,0,32,200,100,1.5,30,-91\n"),
            &["`downtilt_deg` = -91 is out of range", "[-90, 90] deg"],
        ),
        (
            format!("{head},bs_h\n0,0,32,200,100,1.5,32\n"),
            &["column `bs_h` appears twice"],
        ),
        (
            format!("{head},id\n0,0,32,200,100,1.5,7\n"),
            &[
                "unknown column `id`",
                "the columns are bs_x,bs_y,bs_h,ut_x,ut_y,ut_h",
            ],
        ),
        (
            format!("{head},az_deg\n0,0,32,200,100,1.5,30\n"),
            &["az_deg and downtilt_deg go together"],
        ),
    ];
    std::fs::write(d.join("losses.csv"), "earlier").unwrap();
    for (input, needles) in cases {
        std::fs::write(d.join("in.csv"), &input).unwrap();
        let before = snapshot(d);
        for out in ["new.csv", "losses.csv"] {
            let r = run(&["links", "--input", "in.csv", "--out", out], d);
            refused(&r, needles);
            assert!(r.stderr.contains("in.csv: links input: "), "{}", r.stderr);
            assert_eq!(snapshot(d), before, "{input:?} changed the folder");
        }
    }
    // Every accepted row gives finite numbers only, at the edges of the ranges too.
    std::fs::write(
        d.join("in.csv"),
        format!("{sector}\n1e6,-1e6,1e4,-1e6,1e6,1e-9,360,90\n0,0,1e-9,0,0,1e-9,-360,-90\n"),
    )
    .unwrap();
    let r = run(&["links", "--input", "in.csv", "--out", "edge.csv"], d);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let mut rd = csv::Reader::from_path(d.join("edge.csv")).unwrap();
    for rec in rd.records() {
        for v in rec.unwrap().iter() {
            assert!(v.parse::<f64>().unwrap().is_finite(), "{v}");
        }
    }
}

#[test]
fn links_input_that_cannot_be_a_file_of_rows_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::create_dir(d.join("folder")).unwrap();
    // 1 MB without a line break: refused at the line cap, not buffered whole.
    std::fs::write(d.join("one-line.csv"), "9".repeat(1 << 20)).unwrap();
    let before = snapshot(d);
    for (input, needles) in [
        (
            "/dev/zero",
            &[
                "--input /dev/zero: is a character device",
                "a regular file or a pipe",
            ][..],
        ),
        ("folder", &["--input folder: is a folder"][..]),
        ("missing.csv", &["--input missing.csv: "][..]),
        (
            "one-line.csv",
            &[
                "one-line.csv: links input: ",
                "a line is longer than 65536 bytes",
            ][..],
        ),
    ] {
        let r = run(&["links", "--input", input, "--out", "out.csv"], d);
        refused(&r, needles);
        assert_eq!(snapshot(d), before, "--input {input} changed the folder");
    }
    // A pipe is a file of rows.
    mkfifo(&d.join("pipe"));
    let pipe = d.join("pipe");
    let writer = std::thread::spawn(move || std::fs::write(pipe, LINKS).unwrap());
    let r = run(&["links", "--input", "pipe", "--out", "out.csv"], d);
    // Had the run not opened the pipe, the writer would wait for a reader: give it one that
    // does not wait for a writer in turn.
    let reader = {
        use std::os::unix::fs::OpenOptionsExt;
        std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(d.join("pipe"))
            .unwrap()
    };
    writer.join().unwrap();
    drop(reader);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("(1 links)"), "{}", r.stdout);
}

#[test]
fn links_streams_its_rows_in_bounded_memory() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    // 200 000 rows: held in memory they would take some 180 MB; streamed, the run fits in
    // a 48 MiB data cap (a run needing more aborts on a failed allocation).
    let rows = 200_000;
    let mut input = String::from("bs_x,bs_y,bs_h,ut_x,ut_y,ut_h,az_deg,downtilt_deg\n");
    for i in 0..rows {
        let x = (i % 1000) as f64 - 500.0;
        input.push_str(&format!("0,0,32,{x},{},1.5,30,10\n", (i / 1000) as f64));
    }
    std::fs::write(d.join("in.csv"), input).unwrap();
    let r = measured(
        &["links", "--input", "in.csv", "--out", "out.csv"],
        d,
        &[],
        &[],
        Some(48),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stdout.contains(&format!("({rows} links)")),
        "{}",
        r.stdout
    );
    let lines = std::fs::read_to_string(d.join("out.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(lines, rows + 1);
    assert!(
        r.peak_seen_kib < 48 << 10,
        "links held {} KiB",
        r.peak_seen_kib
    );
}

#[test]
fn bad_gpu_environment_knobs_are_refused_by_name() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let before = snapshot(d);
    let placements = "SKYHAUL_GPU_MAX_PLACEMENTS";
    let backends = "SKYHAUL_WGPU_BACKENDS";
    let cases: [(&[&str], &str, &str, &[&str]); 5] = [
        (
            &["table", "--out", "t"],
            placements,
            "abc",
            &["a whole number", "at least 1"],
        ),
        (
            &["table", "--backend", "gpu", "--out", "t"],
            placements,
            "0",
            &["at least 1"],
        ),
        (
            &["info"],
            backends,
            "metal",
            &["unknown backend \"metal\"", "vulkan", "gl", "all"],
        ),
        (
            &["bench", "--backend", "gpu"],
            backends,
            "vulkan|dx12",
            &["unknown backend \"dx12\""],
        ),
        (
            &["reproduce", "--seeds", "1", "--out", "r"],
            placements,
            "-3",
            &["at least 1"],
        ),
    ];
    for (args, var, value, needles) in cases {
        let r = measured(
            args,
            d,
            &[(var, Some(value))],
            &[],
            Some(REFUSED_MAX_DATA_MIB),
        );
        let named = format!("environment variable {var}={value:?}: ");
        refused(&r, &[named.as_str()]);
        refused(&r, needles);
        assert_eq!(snapshot(d), before, "{args:?} changed the folder");
    }
    // With the CPU backend the GPU's knobs play no part.
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    let r = measured(
        &[
            "table",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--out",
            "t",
        ],
        d,
        &[(placements, Some("abc"))],
        &[],
        None,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

#[test]
fn gpu_probes_print_no_xdg_runtime_dir_noise() {
    let t = tempfile::tempdir().unwrap();
    let tmp = t.path().join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let tmp_s = tmp.to_str().unwrap();
    let env = [("XDG_RUNTIME_DIR", None), ("TMPDIR", Some(tmp_s))];
    for _ in 0..2 {
        let r = measured(&["info"], t.path(), &env, &[], None);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(!r.stderr.contains("XDG_RUNTIME_DIR"), "{}", r.stderr);
        assert!(r.stdout.contains("auto would use: "), "{}", r.stdout);
    }
    // One private folder for the user, kept and reused: no run leaves one of its own.
    let made: Vec<_> = std::fs::read_dir(&tmp)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(made.len(), 1, "{made:?}");
    let uid = unsafe { libc::geteuid() };
    assert_eq!(
        made[0].file_name().unwrap().to_string_lossy(),
        format!("skyhaul-runtime-{uid}")
    );
    let m = std::fs::symlink_metadata(&made[0]).unwrap();
    assert!(m.is_dir());
    assert_eq!(m.mode() & 0o777, 0o700);
}

/// The paper's scenario with ten times its users: each phase's table takes seconds here and
/// tenths of a second on a machine many times faster, so that every signal below lands
/// while the six phases are evaluated, wherever the tests run.
const SLOW_TABLE: &str = "[users]\ncount = 5000\n";

#[test]
fn sigint_during_table_leaves_the_folder_as_it_was() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    write(d, "slow.toml", SLOW_TABLE);
    std::fs::create_dir(d.join("tables")).unwrap();
    write(d, "tables/notes.txt", "mine");
    write(d, "tables/phase1.csv", "an older table");
    let before = snapshot(d);
    let args = [
        "table",
        "--scenario",
        "slow.toml",
        "--all-phases",
        "--backend",
        "cpu",
        "--out",
        "tables",
    ];
    // Interrupted while evaluating phase 0, or once phase 0 is staged (the wait for it is
    // this test's cost: once); once with a second signal that does not wait for the loops.
    let phase0 = At::Staged("phase0.json");
    for signals in [
        vec![(At::Seconds(0.3), libc::SIGINT)],
        vec![(phase0, libc::SIGINT)],
        vec![(At::Seconds(0.3), libc::SIGTERM)],
        vec![
            (At::Seconds(0.3), libc::SIGINT),
            (At::Seconds(0.02), libc::SIGINT),
        ],
    ] {
        let r = measured(&args, d, &[], &signals, None);
        let want = 128 + signals[0].1;
        assert_eq!(
            r.code,
            Some(want),
            "{signals:?}: not interrupted (a run that ends before its signal needs a slower \
             fixture):\n{}",
            r.stderr
        );
        assert!(r.stderr.contains("interrupted"), "{}", r.stderr);
        assert!(
            temporaries(d).is_empty(),
            "{:?} left {:?}",
            signals,
            temporaries(d)
        );
        assert_eq!(snapshot(d), before, "{signals:?} changed the folder");
        // The loops noticed: the process did not run on to the end of its work
        // (a bound against a hang, not a speed figure).
        let waited = r.after_signal.unwrap();
        assert!(waited < 4.0, "{signals:?}: {waited:.1} s to stop");
    }
}

#[test]
fn an_interrupted_reproduce_rerun_leaves_the_previous_run_whole() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    write(d, "reduced.toml", REDUCED);
    write(d, "slow.toml", &slow_reduced());
    std::fs::create_dir(d.join("results")).unwrap();
    std::fs::write(d.join("results/README.md"), "# hand-written\n").unwrap();
    ok(&skyhaul(
        &[
            "reproduce",
            "--scenario",
            "reduced.toml",
            "--seeds",
            "2",
            "--backend",
            "cpu",
            "--out",
            "results",
        ],
        d,
    ));
    // Every promised file, the summary lists exactly them, and the README is kept.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("results/summary.json")).unwrap()).unwrap();
    let listed: Vec<PathBuf> = summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| PathBuf::from(f.as_str().unwrap()))
        .collect();
    let scenario = skyhaul::Scenario::from_file(&d.join("reduced.toml")).unwrap();
    let opts = skyhaul::reproduce::ReproduceOptions {
        seeds: 2,
        ..Default::default()
    };
    let mut promised: Vec<PathBuf> = skyhaul::reproduce::promised_files(&scenario, &opts)
        .iter()
        .map(|f| Path::new("results").join(f))
        .collect();
    let mut sorted = listed.clone();
    sorted.sort();
    promised.sort();
    assert_eq!(sorted, promised);
    let before = snapshot(d);
    assert_eq!(
        before[Path::new("results/README.md")],
        snapshot_of_text("# hand-written\n")
    );

    // A rerun with three seeds, interrupted while it trains: the folder keeps the two-seed run
    // whole (train-report.json, summary.json and report.md agree), and nothing is left over.
    let rerun = [
        "reproduce",
        "--scenario",
        "slow.toml",
        "--seeds",
        "3",
        "--backend",
        "cpu",
        "--out",
        "results",
    ];
    // Signalled once the last table is staged: training has begun, and takes seconds.
    let trained = At::Staged("phase2.json");
    for signals in [
        vec![(trained, libc::SIGINT)],
        vec![(trained, libc::SIGINT), (At::Seconds(0.02), libc::SIGINT)],
    ] {
        let r = measured(&rerun, d, &[], &signals, None);
        assert_eq!(r.code, Some(130), "{signals:?}:\n{}", r.stderr);
        assert_eq!(snapshot(d), before, "{signals:?} changed the folder");
        assert!(temporaries(d).is_empty());
        let waited = r.after_signal.unwrap();
        assert!(waited < 4.0, "{signals:?}: {waited:.1} s to stop");
    }
}

fn snapshot_of_text(text: &str) -> String {
    format!("file {:x}", Sha256::digest(text.as_bytes()))
}

#[test]
fn a_fifo_where_a_regular_file_is_read_is_refused_at_once_by_name() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    write(d, "small.toml", SMALL);
    let shard = [
        "table",
        "--scenario",
        "small.toml",
        "--backend",
        "cpu",
        "--shard",
        "0/1",
        "--out",
        "sh",
    ];
    ok(&skyhaul(&shard, d));
    ok(&skyhaul(
        &[
            "table",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--out",
            "tables",
        ],
        d,
    ));
    // The shard's rows, a table's CSV and a scenario, each swapped for a FIFO no one writes:
    // opening one for reading would wait for a writer forever.
    let rows = std::fs::read_dir(d.join("sh"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "kpis"))
        .expect("a shard rows file");
    std::fs::remove_file(&rows).unwrap();
    mkfifo(&rows);
    std::fs::remove_file(d.join("tables/phase0.csv")).unwrap();
    mkfifo(&d.join("tables/phase0.csv"));
    mkfifo(&d.join("fifo.toml"));
    let before = snapshot(d);
    let rows_name = rows.file_name().unwrap().to_string_lossy().into_owned();
    let cases: [(&[&str], String); 3] = [
        (
            &["merge", "sh", "--out", "merged"],
            format!("shard rows sh/{rows_name}: is a FIFO"),
        ),
        (
            &["scenario", "check", "fifo.toml"],
            "scenario fifo.toml: is a FIFO".into(),
        ),
        (
            &[
                "train",
                "--scenario",
                "small.toml",
                "--tables",
                "tables",
                "--seeds",
                "1",
                "--out",
                "r",
            ],
            "table tables/phase0.csv: is a FIFO".into(),
        ),
    ];
    for (args, needle) in cases {
        let r = run(args, d);
        refused(&r, &[&needle, "only a regular file is read"]);
        assert_eq!(snapshot(d), before, "{args:?} changed the folder");
    }
}

/// SMALL's two shards in `d/sh`, with the paths of shard 0's JSON.
fn small_shards(d: &Path) -> PathBuf {
    write(d, "small.toml", SMALL);
    for i in 0..2 {
        let spec = format!("{i}/2");
        let args = [
            "table",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--shard",
            &spec,
            "--out",
            "sh",
        ];
        ok(&skyhaul(&args, d));
    }
    d.join("sh/phase0-shard0-of-2.json")
}

/// Shard JSON `p` with `edit` applied to its value.
fn edit_json(p: &Path, edit: impl Fn(&mut serde_json::Value)) {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(p, serde_json::to_string(&v).unwrap()).unwrap();
}

#[test]
fn merge_top_estimates_with_the_rows_there_are() {
    let t = tempfile::tempdir().unwrap();
    small_shards(t.path());
    // 10¹² best rows of a 512-row table are its 512 rows: no memory refusal.
    let printed = ok(&skyhaul(
        &["merge", "sh", "--top", "1000000000000", "--out", "m"],
        t.path(),
    ));
    assert!(printed.contains("wrote m/phase0"), "{printed}");
    let rows = std::fs::read_to_string(t.path().join("m/phase0-top.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 512);
}

#[test]
fn merge_refuses_shards_of_another_version_or_with_tampered_bounds_naming_the_shard() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let json = small_shards(d);
    let original = std::fs::read_to_string(&json).unwrap();
    edit_json(&json, |v| v["skyhaul_version"] = "0.0.1".into());
    let r = run(&["merge", "sh", "--out", "m"], d);
    let ours = env!("CARGO_PKG_VERSION");
    refused(
        &r,
        &[
            "sh/phase0-shard0-of-2.json",
            "written by skyhaul 0.0.1",
            ours,
        ],
    );
    assert!(!d.join("m").exists());
    std::fs::write(&json, &original).unwrap();
    // A bound moved: the rows file's hash still matches, the JSON's claim does not.
    edit_json(&json, |v| {
        let x = v["bounds"]["min"][2].as_f64().unwrap();
        v["bounds"]["min"][2] = (x * 0.5).into();
    });
    let r = run(&["merge", "sh", "--out", "m"], d);
    refused(
        &r,
        &["sh/phase0-shard0-of-2.json", "column bounds it records"],
    );
    assert!(!d.join("m").exists());
}

#[test]
fn an_interrupted_shard_run_leaves_no_folder_it_created() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    // The paper's six phases: seconds of work, interrupted as soon as the folder is made
    // (before phase 0's shard is whole: a whole shard would stay, a run can resume from it).
    let args = [
        "table",
        "--all-phases",
        "--backend",
        "cpu",
        "--shard",
        "0/1",
        "--out",
        "new",
    ];
    let r = measured(&args, d, &[], &[(At::Exists("new"), libc::SIGINT)], None);
    let code = Some(128 + libc::SIGINT);
    assert_eq!(r.code, code, "not interrupted:\n{}\n{}", r.stdout, r.stderr);
    assert!(!d.join("new").exists(), "the run left new/ behind");
    assert!(temporaries(d).is_empty(), "{:?}", temporaries(d));
}
