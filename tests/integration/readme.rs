//! Every command of README.md, run as printed through the real binary.
//!
//! The README's convention, which this test parses:
//! - A fenced block whose info string starts with `console` is a shell session. Each line
//!   that starts with `$ ` is a command; the lines after it, up to the next `$ ` line or the
//!   closing fence, are what it prints (stdout and stderr together, as a terminal shows them).
//! - The commands of all blocks run in README order, each through `sh -c` (with `2>&1`), in
//!   one fresh temporary folder, with the folder of the binary under test first on PATH, so
//!   that `skyhaul` is that binary and files written by one command are there for the next.
//! - Every command must exit 0. An example of an error ends in `|| echo "exit status $?"`,
//!   so the status it documents is part of the output compared.
//! - The rest of the info string says how the output is compared:
//!   - `console`: line by line, exactly (trailing spaces ignored);
//!   - `console timings`: word by word, where a word of the README that holds a digit
//!     matches any word (timings, thread counts, the SIMD build; the words without digits,
//!     e.g. the claims' verdicts, must match);
//!   - `console machine`: not compared (adapters and drivers differ between machines); only
//!     the exit status counts.
//!
//!   In the first two, a line `...` stands for any number of lines.
//! - Other blocks (the two set-up commands in a `sh` block) are not run: they install
//!   packages.

use std::path::Path;
use std::process::Command;

use crate::util::{skyhaul, stdout, BIN};

/// How a block's output is compared.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Exact,
    Timings,
    Machine,
}

/// One `$` line of the README and what the README says it prints.
#[derive(Debug)]
struct Example {
    line: usize,
    command: String,
    expected: Vec<String>,
    mode: Mode,
}

fn mode_of(info: &str, line: usize) -> Option<Mode> {
    let mut words = info.split_whitespace();
    if words.next() != Some("console") {
        return None;
    }
    Some(match words.next() {
        None => Mode::Exact,
        Some("timings") => Mode::Timings,
        Some("machine") => Mode::Machine,
        Some(other) => panic!("README.md:{line}: unknown console block kind {other:?}"),
    })
}

/// Every example of the README's console blocks, in order.
fn examples(readme: &str) -> Vec<Example> {
    let mut out: Vec<Example> = Vec::new();
    // Outside any block: None. Inside one: its mode (None for a block that is no session)
    // and how many examples came before it.
    let mut block: Option<(Option<Mode>, usize)> = None;
    for (i, text) in readme.lines().enumerate() {
        let line = i + 1;
        if let Some(info) = text.strip_prefix("```") {
            block = match block {
                None => Some((mode_of(info, line), out.len())),
                Some(_) => None,
            };
            continue;
        }
        let Some((Some(mode), before)) = block else {
            continue;
        };
        if let Some(command) = text.strip_prefix("$ ") {
            out.push(Example {
                line,
                command: command.to_string(),
                expected: Vec::new(),
                mode,
            });
        } else {
            assert!(
                out.len() > before,
                "README.md:{line}: output before any `$` line"
            );
            out.last_mut()
                .unwrap()
                .expected
                .push(text.trim_end().to_string());
        }
    }
    assert!(block.is_none(), "README.md: a code block is not closed");
    out
}

/// Whether `got` is `expected`, where a `...` line of `expected` matches any lines.
fn lines_match(expected: &[String], got: &[&str], same: &dyn Fn(&str, &str) -> bool) -> bool {
    match expected.split_first() {
        None => got.is_empty(),
        Some((e, rest)) if e == "..." => {
            (0..=got.len()).any(|k| lines_match(rest, &got[k..], same))
        }
        Some((e, rest)) => !got.is_empty() && same(e, got[0]) && lines_match(rest, &got[1..], same),
    }
}

fn same_exact(e: &str, g: &str) -> bool {
    e == g.trim_end()
}

fn same_but_numbers(e: &str, g: &str) -> bool {
    let (e, g): (Vec<&str>, Vec<&str>) = (
        e.split_whitespace().collect(),
        g.split_whitespace().collect(),
    );
    e.len() == g.len()
        && e.iter()
            .zip(&g)
            .all(|(a, b)| a == b || a.chars().any(|c| c.is_ascii_digit()))
}

fn trimmed(mut v: Vec<&str>) -> Vec<&str> {
    while v.last().is_some_and(|l| l.trim().is_empty()) {
        v.pop();
    }
    v
}

/// Runs `ex` in `dir` with `bin_dir` first on PATH; panics with both outputs on a mismatch.
fn run(ex: &Example, dir: &Path, path: &str) {
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("exec 2>&1\n{}", ex.command))
        .current_dir(dir)
        .env("PATH", path)
        .output()
        .expect("run sh");
    let got = String::from_utf8_lossy(&out.stdout);
    let shown = || {
        format!(
            "README.md:{}: `{}`\n--- README shows:\n{}\n--- it printed:\n{got}",
            ex.line,
            ex.command,
            ex.expected.join("\n")
        )
    };
    assert!(
        out.status.success(),
        "exit status {}: {}",
        out.status,
        shown()
    );
    let got_lines = trimmed(got.lines().collect());
    let expected = {
        let mut e = ex.expected.clone();
        while e.last().is_some_and(|l| l.is_empty()) {
            e.pop();
        }
        e
    };
    let ok = match ex.mode {
        Mode::Exact => lines_match(&expected, &got_lines, &same_exact),
        Mode::Timings => lines_match(&expected, &got_lines, &same_but_numbers),
        Mode::Machine => true,
    };
    assert!(ok, "output differs: {}", shown());
}

/// The subcommands `skyhaul <args> --help` lists (without `help`).
fn subcommands(args: &[&str]) -> Vec<String> {
    let help = stdout(&skyhaul(&[args, &["--help"]].concat(), Path::new(".")));
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn every_readme_command_runs_as_printed() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("read README.md");
    let examples = examples(&readme);

    // Every subcommand has an example, so that a new one cannot go undocumented.
    let mut wanted: Vec<String> = Vec::new();
    for c in subcommands(&[]) {
        let sub = subcommands(&[&c]);
        if sub.is_empty() {
            wanted.push(c);
        } else {
            wanted.extend(sub.iter().map(|s| format!("{c} {s}")));
        }
    }
    // The parse of `--help` found the nested ones too (else the check below would be empty).
    assert!(
        wanted.iter().any(|w| w == "scenario check") && wanted.len() > 5,
        "subcommands from --help: {wanted:?}"
    );
    for w in &wanted {
        let prefix = format!("skyhaul {w}");
        assert!(
            examples.iter().any(|e| e.command.starts_with(&prefix)),
            "README.md has no example of `{prefix}`"
        );
    }

    // The two set-up commands stay as they are, and CI runs the second, which runs the Rust
    // tests and then the Python suite.
    for setup in [
        "bash scripts/setup.sh && cargo run --release --locked -- reproduce",
        "bash scripts/test.sh",
    ] {
        assert!(
            readme.lines().any(|l| l == setup),
            "README.md lacks `{setup}`"
        );
    }
    let root = env!("CARGO_MANIFEST_DIR");
    let ci = std::fs::read_to_string(format!("{root}/.ci/run")).unwrap();
    assert!(ci.lines().any(|l| l.trim() == "bash scripts/test.sh"));
    let test_sh = std::fs::read_to_string(format!("{root}/scripts/test.sh")).unwrap();
    for step in [
        "bash scripts/setup.sh",
        "cargo test --release --locked",
        ".venv/bin/python -m pytest -q python/tests",
    ] {
        assert!(
            test_sh.lines().any(|l| l.trim() == step),
            "scripts/test.sh lacks `{step}`"
        );
    }

    let dir = tempfile::tempdir().unwrap();
    let bin = Path::new(BIN).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for ex in &examples {
        run(ex, dir.path(), &path);
    }
}

#[test]
fn the_output_comparison_can_fail() {
    let ex = |e: &[&str]| e.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    // Exact: one changed digit fails; `...` takes any lines, none included.
    assert!(lines_match(&ex(&["a 1", "b"]), &["a 1", "b"], &same_exact));
    assert!(!lines_match(&ex(&["a 1", "b"]), &["a 2", "b"], &same_exact));
    assert!(lines_match(
        &ex(&["a", "...", "z"]),
        &["a", "z"],
        &same_exact
    ));
    assert!(lines_match(
        &ex(&["a", "...", "z"]),
        &["a", "m", "n", "z"],
        &same_exact
    ));
    assert!(!lines_match(
        &ex(&["a", "...", "z"]),
        &["a", "m", "y"],
        &same_exact
    ));
    // Timings: words with digits are free, the others are not, nor is the word count.
    let t = ex(&["tables 4.64 s on (2 threads, AVX2)", "claim ranking no"]);
    assert!(lines_match(
        &t,
        &["tables 0.5 s on (16 threads, AVX-512)", "claim ranking no"],
        &same_but_numbers
    ));
    assert!(!lines_match(
        &t,
        &["tables 0.5 s on (16 threads, AVX-512)", "claim ranking yes"],
        &same_but_numbers
    ));
    assert!(!lines_match(
        &t,
        &["tables 0.5 ms on (16 threads, AVX-512)", "claim ranking no"],
        &same_but_numbers
    ));
}
