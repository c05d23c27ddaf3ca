//! Command-line interface: clap arguments → validated options → calls into the library.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};

use crate::backend::{self, BackendChoice};
use crate::io::{check_output_dir, check_output_file, Staging};

/// `println!` that stops quietly when stdout is closed (`skyhaul … | head`) instead of
/// panicking on the broken pipe.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
use crate::oracle::{build_tables, check_phase};
use crate::scenario::Scenario;
use crate::table::PhaseTable;

/// UAV base-station placement over a disaster area: exhaustive IAB network evaluation and
/// learning agents ("5G Network on Wings").
#[derive(Debug, Parser)]
#[command(name = "skyhaul", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Show, check or export scenarios.
    #[command(subcommand)]
    Scenario(ScenarioCmd),
    /// Path loss, LOS probability and antenna gain of arbitrary links (CSV in, CSV out).
    Links(LinksArgs),
    /// Evaluate every placement of one or all phases and write the tables.
    Table(TableArgs),
    /// List the GPU adapters wgpu finds and which backend `auto` would use.
    Info,
    /// Time the table of a phase per backend and print placements per second.
    Bench(BenchArgs),
    /// Train agents against cached tables.
    Train(TrainArgs),
    /// Build every table, train every method and write figures and a report.
    Reproduce(ReproduceArgs),
}

#[derive(Debug, Subcommand)]
pub enum ScenarioCmd {
    /// Print the resolved scenario as TOML.
    Show {
        /// `paper` or a TOML file.
        #[arg(long, default_value = "paper")]
        scenario: String,
    },
    /// Validate a scenario file.
    Check {
        /// The TOML file.
        file: PathBuf,
    },
    /// Write users.csv, cells.csv and candidates.csv of one phase.
    Export {
        #[arg(long, default_value = "paper")]
        scenario: String,
        #[arg(long, default_value_t = 0)]
        phase: usize,
        #[arg(long)]
        dir: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct LinksArgs {
    /// Path-loss profile: paper or 38901.
    #[arg(long, default_value = "paper")]
    pub profile: String,
    /// Scenario giving carrier and antenna settings.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Input CSV: bs_x,bs_y,bs_h,ut_x,ut_y,ut_h[,az_deg,downtilt_deg].
    #[arg(long)]
    pub input: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct TableArgs {
    /// `paper` or a TOML file.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// One phase.
    #[arg(long, conflicts_with = "all_phases")]
    pub phase: Option<usize>,
    /// Every phase of the scenario.
    #[arg(long)]
    pub all_phases: bool,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// auto, gpu or cpu.
    #[arg(long, default_value = "auto")]
    pub backend: String,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// gpu, cpu or all.
    #[arg(long, default_value = "all")]
    pub backend: String,
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    #[arg(long, default_value_t = 0)]
    pub phase: usize,
    /// Timed runs per backend (after one warm-up).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
}

/// Parses the command line and runs it. Sets `XDG_RUNTIME_DIR` when unset (before any
/// thread starts; see `gpu::private_runtime_dir`) and installs the interrupt handler
/// (`interrupt`).
pub fn run() -> Result<()> {
    let cli = Cli::parse();
    crate::backend::gpu::private_runtime_dir();
    crate::interrupt::install().context("cannot install the SIGINT/SIGTERM handler")?;
    match cli.command {
        Command::Scenario(c) => scenario_cmd(c),
        Command::Links(a) => links_cmd(a),
        Command::Table(a) => table_cmd(a),
        Command::Info => info_cmd(),
        Command::Bench(a) => bench_cmd(a),
        Command::Train(a) => train_cmd(a),
        Command::Reproduce(a) => reproduce_cmd(a),
    }
}

/// A scenario from `paper` or a file, with context on failure.
pub fn load_scenario(spec: &str) -> Result<Scenario> {
    Scenario::resolve(spec).with_context(|| format!("cannot use scenario {spec:?}"))
}

fn scenario_cmd(c: ScenarioCmd) -> Result<()> {
    match c {
        ScenarioCmd::Show { scenario } => {
            say!("{}", load_scenario(&scenario)?.to_toml().trim_end());
        }
        ScenarioCmd::Check { file } => {
            let s = Scenario::from_file(&file)?;
            let n = crate::placement::Placements::new(&s).len();
            say!(
                "{}: ok ({} placements, {} phases, hash {})",
                file.display(),
                n,
                s.phases.count,
                &s.model_hash()[..12]
            );
        }
        ScenarioCmd::Export {
            scenario,
            phase,
            dir,
        } => {
            let s = load_scenario(&scenario)?;
            check_phase(&s, phase)?;
            let files = crate::export::export(&s, phase, &dir)?;
            for f in files {
                say!("wrote {}", f.display());
            }
        }
    }
    Ok(())
}

fn links_cmd(a: LinksArgs) -> Result<()> {
    check_output_file(&a.out, "--out")?;
    let mut s = load_scenario(&a.scenario)?;
    s.propagation.profile = match a.profile.as_str() {
        "paper" => crate::scenario::Profile::Paper,
        "38901" => crate::scenario::Profile::Tr38901,
        p => bail!("unknown --profile {p:?}: expected paper or 38901"),
    };
    let n = crate::export::links(&s, &a.input, &a.out)?;
    say!("wrote {} ({n} links)", a.out.display());
    Ok(())
}

/// The `--backend` choice; with `auto` or `gpu`, the GPU's environment knobs are checked
/// too, since `auto` would otherwise fall back to the CPU without a word.
fn parse_backend(s: &str) -> Result<BackendChoice> {
    let choice = s.parse::<BackendChoice>()?;
    if choice != BackendChoice::Cpu {
        crate::backend::gpu::check_env()?;
    }
    Ok(choice)
}

/// The table files of `phases`, relative to the output folder.
fn table_files(phases: &[usize]) -> Vec<PathBuf> {
    let none = std::path::Path::new("");
    phases
        .iter()
        .flat_map(|&p| {
            [
                crate::table::csv_path(none, p),
                crate::table::json_path(none, p),
            ]
        })
        .collect()
}

fn table_cmd(a: TableArgs) -> Result<()> {
    let s = load_scenario(&a.scenario)?;
    let choice = parse_backend(&a.backend)?;
    let phases: Vec<usize> = match (a.phase, a.all_phases) {
        (Some(p), _) => vec![p],
        (None, true) => (0..s.phases.count).collect(),
        (None, false) => vec![0],
    };
    for &p in &phases {
        check_phase(&s, p)?;
    }
    check_output_dir(&a.out, "--out", &table_files(&phases))?;
    let staging = Staging::new(&a.out, "--out")?;
    let backend = backend::select(choice)?;
    let tables = build_tables(&s, &phases, backend.as_ref(), choice == BackendChoice::Auto)?;
    crate::interrupt::check()?;
    for t in &tables {
        t.write(staging.path())?;
    }
    let staged: Vec<PathBuf> = table_files(&phases)
        .iter()
        .map(|f| staging.path().join(f))
        .collect();
    staging.commit(&staged)?;
    for t in &tables {
        let m = &t.meta;
        let o = &m.opt;
        say!(
            "phase {}: {} placements in {:.3} s on {} ({}); Opt #{} reward {:.4} at ({}), ({}), ({})",
            m.phase,
            m.placements,
            m.eval_seconds,
            m.backend,
            m.adapter,
            o.index,
            o.reward,
            fmt_pos(o.pos[0]),
            fmt_pos(o.pos[1]),
            fmt_pos(o.pos[2])
        );
        if let Some(f) = &m.fallback {
            say!("  note: {f}");
        }
        say!(
            "  wrote {} and {}",
            crate::table::csv_path(&a.out, m.phase).display(),
            crate::table::json_path(&a.out, m.phase).display()
        );
    }
    Ok(())
}

fn fmt_pos(p: [f64; 3]) -> String {
    format!("{}, {}, {}", p[0], p[1], p[2])
}

fn info_cmd() -> Result<()> {
    crate::backend::gpu::check_env()?;
    let adapters = crate::backend::gpu::adapters_report();
    if adapters.is_empty() {
        say!("no GPU adapter found (install a Vulkan or GL driver; see scripts/setup.sh)");
    }
    for a in &adapters {
        say!("{a}");
    }
    say!(
        "cpu: rayon with {} threads, evaluator running its {} build",
        rayon::current_num_threads(),
        crate::simd::Simd::detect().name()
    );
    say!("auto would use: {}", crate::backend::gpu::auto_would_use());
    Ok(())
}

fn bench_cmd(a: BenchArgs) -> Result<()> {
    let s = load_scenario(&a.scenario)?;
    check_phase(&s, a.phase)?;
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let choices: Vec<BackendChoice> = match a.backend.as_str() {
        "all" => vec![BackendChoice::Cpu, BackendChoice::Gpu],
        "cpu" => vec![BackendChoice::Cpu],
        "gpu" => vec![BackendChoice::Gpu],
        b => bail!("unknown --backend {b:?}: expected gpu, cpu or all"),
    };
    if a.backend != "cpu" {
        crate::backend::gpu::check_env()?;
    }
    let p = crate::placement::Placements::new(&s);
    let users = crate::mobility::phase_users(&s, a.phase);
    let g = crate::phase::Phase::new(&s, a.phase, &users, false, Some(&p));
    say!(
        "scenario {} phase {}: {} placements, {} users; 1 warm-up + {} runs",
        s.name,
        a.phase,
        p.len(),
        users.len(),
        a.runs
    );
    for c in choices {
        let e = match backend::select(c) {
            Ok(e) => e,
            Err(err) if a.backend == "all" => {
                say!("{c:?}: skipped ({err})");
                continue;
            }
            Err(err) => return Err(err.into()),
        };
        e.evaluate_all(&g, &p, &|_| {})?;
        let mut times = Vec::new();
        for _ in 0..a.runs {
            let t0 = Instant::now();
            e.evaluate_all(&g, &p, &|_| {})?;
            times.push(t0.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let med = times[times.len() / 2];
        say!(
            "{:>4}: median {:8.2} ms  (min {:.2}, max {:.2})  {:>12.0} placements/s  [{}]",
            e.name(),
            med * 1e3,
            times[0] * 1e3,
            times[times.len() - 1] * 1e3,
            p.len() as f64 / med,
            e.adapter()
        );
    }
    Ok(())
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Folder with the phase tables (`skyhaul table --all-phases`).
    #[arg(long)]
    pub tables: PathBuf,
    /// decrl-ae-vas, crl, irl, decrl-retrained, hill-climb, annealing or all.
    #[arg(long, default_value = "all")]
    pub method: String,
    /// Number of seeds.
    #[arg(long, default_value_t = 10)]
    pub seeds: usize,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    #[arg(long, default_value_t = 10)]
    pub seeds: usize,
    /// auto, gpu or cpu.
    #[arg(long, default_value = "auto")]
    pub backend: String,
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
}

fn train_cmd(a: TrainArgs) -> Result<()> {
    use crate::agents::train::{train, write_training, Method};
    let s = load_scenario(&a.scenario)?;
    let methods = Method::parse_list(&a.method)?;
    check_output_dir(&a.out, "--out", &crate::reproduce::training_files(&methods))?;
    let hash = s.model_hash();
    let tables = (0..s.phases.count)
        .map(|p| PhaseTable::read(&a.tables, p, Some(&hash)))
        .collect::<crate::Result<Vec<_>>>()
        .with_context(|| format!("cannot use the tables in {}", a.tables.display()))?;
    let staging = Staging::new(&a.out, "--out")?;
    let training = train(&s, &tables, &methods, a.seeds)?;
    let staged = write_training(staging.path(), &training)?;
    staging.commit(&staged)?;
    let report = &training.report;
    say!(
        "trained {} method(s) × {} seeds in {:.2} s",
        report.methods.len(),
        report.seeds,
        report.wall_seconds
    );
    for m in &report.methods {
        for p in &m.phases {
            say!(
                "  {:<16} phase {}: final {:.4} [{:.4}, {:.4}] = {:.1} % of Opt {:.4} (best held {:.1} %, eq.-10 ceiling {:.1} %); average {:.4}; 95 % of Opt after {} ({} of {} seeds never)",
                m.method,
                p.phase,
                p.final_mean,
                p.final_lo,
                p.final_hi,
                100.0 * p.final_ratio,
                p.opt_reward,
                100.0 * p.best_final_ratio,
                100.0 * p.ceiling_ratio,
                p.average_mean,
                if p.iterations_to_95_mean.is_nan() { "-".to_string() } else { format!("{:.0} it.", p.iterations_to_95_mean) },
                p.never_reached_95,
                p.seeds
            );
        }
    }
    say!("wrote curves and summaries to {}", a.out.display());
    Ok(())
}

fn reproduce_cmd(a: ReproduceArgs) -> Result<()> {
    let opts = crate::reproduce::ReproduceOptions {
        scenario: a.scenario,
        seeds: a.seeds,
        backend: parse_backend(&a.backend)?,
        out: a.out,
        ..Default::default()
    };
    let summary = crate::reproduce::reproduce(&opts)?;
    say!("{}", summary.to_string().trim_end());
    Ok(())
}
