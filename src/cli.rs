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
use crate::memory::{self, Limit};
use crate::oracle::check_phase;
use crate::oracle::stream::{shard_phase, stream_tables, StreamOptions, CHUNK_ROWS};
use crate::scenario::Scenario;
use crate::table::shard::parse_shard;
use crate::table::{Format, Output, PhaseTable, TableJson};

/// UAV base-station placement over a disaster area: exhaustive IAB network evaluation and
/// learning agents ("5G Network on Wings").
#[derive(Debug, Parser)]
#[command(name = "skyhaul", version, about)]
pub struct Cli {
    /// Refuse, before any work, a command estimated to hold more memory than this: bytes, or
    /// a size such as 512M, 8G (powers of 1024). Default: the smallest of half the machine's
    /// memory, the address-space limit (ulimit -v) and the cgroup's memory limit, less what the
    /// process already holds.
    #[arg(long, global = true, value_name = "SIZE", value_parser = parse_memory_limit)]
    pub memory_limit: Option<String>,
    #[command(subcommand)]
    pub command: Command,
}

fn parse_memory_limit(s: &str) -> std::result::Result<String, String> {
    crate::memory::parse_bytes(s)
        .map(|_| s.to_string())
        .map_err(|e| e.to_string())
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Show, check or export scenarios.
    #[command(subcommand)]
    Scenario(ScenarioCmd),
    /// Path loss, LOS probability and antenna gain of arbitrary links (CSV in, CSV out).
    Links(LinksArgs),
    /// Evaluate every placement of one or all phases and write the tables (or shards).
    Table(TableArgs),
    /// Combine the shards of `table --shard` into the tables a single run writes.
    Merge(MergeArgs),
    /// List the GPU adapters wgpu finds and which backend `auto` would use.
    Info,
    /// Time the table of a phase per backend and print placements per second.
    Bench(BenchArgs),
    /// Train agents against cached tables.
    Train(TrainArgs),
    /// Build every table, train every method and write figures and a report.
    Reproduce(ReproduceArgs),
    /// Studies that take several tables of a scenario to answer.
    #[command(subcommand)]
    Study(StudyCmd),
}

#[derive(Debug, Subcommand)]
pub enum StudyCmd {
    /// The best placement at each common UAV height beside the mixed-height Opt, per access
    /// model and phase, and the paper's claim that the UAVs stay low.
    Heights(HeightsArgs),
}

#[derive(Debug, Args)]
pub struct HeightsArgs {
    /// `paper` or a TOML file.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// auto, gpu or cpu.
    #[arg(long, default_value = "auto")]
    pub backend: String,
    /// The UAV access models to study, comma-separated: 36777, a2g (SPEC.md 4.1).
    #[arg(long, default_value = "36777,a2g")]
    pub access: String,
    /// The environment of the a2g model: suburban, urban, dense_urban or highrise_urban.
    #[arg(long, default_value = "urban")]
    pub a2g_environment: String,
    /// One phase instead of every phase of the scenario.
    #[arg(long)]
    pub phase: Option<usize>,
    /// The downtilts every UAV tries on the common-height sub-grids [deg], comma-separated,
    /// or `none`.
    #[arg(long, default_value = "5,15,30,60")]
    pub tilt_deg: String,
    /// The downtilt axis in every phase studied, not only the first.
    #[arg(long)]
    pub tilt_all_phases: bool,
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
    /// Scenario giving carrier, antenna and UAV access model settings.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Input CSV: bs_x,bs_y,bs_h,ut_x,ut_y,ut_h[,az_deg,downtilt_deg][,uav_end]; uav_end is
    /// bs (the bs_* end is a UAV serving the ut_* end), ut (the ut_* end is a UAV on its
    /// backhaul) or empty (a ground link).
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
    /// csv, parquet, or auto: CSV up to 2 000 000 rows, Parquet above.
    #[arg(long, default_value = "auto")]
    pub format: String,
    /// Write only the K best rows by reward, with histograms of every column in the JSON.
    #[arg(long, value_name = "K")]
    pub top: Option<usize>,
    /// Evaluate slice i of N (0 ≤ i < N) of the placements and write it as a shard for
    /// `skyhaul merge`.
    #[arg(long, value_name = "i/N", conflicts_with_all = ["top", "format"])]
    pub shard: Option<String>,
    /// With dynamic traffic: simulate N arrival sequences per phase and write their mean
    /// (the scenario's `traffic.seeds`).
    #[arg(long, value_name = "N")]
    pub traffic_seeds: Option<u64>,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard JSONs (`phase{P}-shard{i}-of-{N}.json`) or folders holding them.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// csv, parquet, or auto: CSV up to 2 000 000 rows, Parquet above.
    #[arg(long, default_value = "auto")]
    pub format: String,
    /// Write only the K best rows by reward, with histograms of every column in the JSON.
    #[arg(long, value_name = "K")]
    pub top: Option<usize>,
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
    let limit = memory::limit(cli.memory_limit.as_deref())?;
    match cli.command {
        Command::Scenario(c) => scenario_cmd(c, &limit),
        Command::Links(a) => links_cmd(a),
        Command::Table(a) => table_cmd(a, &limit),
        Command::Merge(a) => merge_cmd(a, &limit),
        Command::Info => info_cmd(),
        Command::Bench(a) => bench_cmd(a, &limit),
        Command::Train(a) => train_cmd(a, &limit),
        Command::Reproduce(a) => reproduce_cmd(a, &limit),
        Command::Study(StudyCmd::Heights(a)) => heights_cmd(a, &limit),
    }
}

/// A scenario from `paper` or a file, with context on failure.
pub fn load_scenario(spec: &str) -> Result<Scenario> {
    Scenario::resolve(spec).with_context(|| format!("cannot use scenario {spec:?}"))
}

fn scenario_cmd(c: ScenarioCmd, limit: &Limit) -> Result<()> {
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
            memory::export(&s).check(limit)?;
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
/// The files `table` writes for `phases` in `output`, relative to `--out`.
fn table_files(phases: &[usize], output: Output) -> Vec<PathBuf> {
    let none = std::path::Path::new("");
    phases
        .iter()
        .flat_map(|&p| {
            [
                PathBuf::from(crate::table::data_name(p, output)),
                crate::table::json_path(none, p),
            ]
        })
        .collect()
}

/// The files `table --shard i/N` writes for `phases`, relative to `--out`.
fn shard_files(phases: &[usize], (i, n): (usize, usize)) -> Vec<PathBuf> {
    phases
        .iter()
        .flat_map(|&p| {
            let name = crate::table::shard::shard_name(p, i, n);
            [format!("{name}.kpis"), format!("{name}.json")].map(PathBuf::from)
        })
        .collect()
}

fn parse_format(f: &str) -> Result<Option<Format>> {
    match f {
        "auto" => Ok(None),
        "csv" => Ok(Some(Format::Csv)),
        "parquet" => Ok(Some(Format::Parquet)),
        f => bail!("unknown --format {f:?}: expected csv, parquet or auto"),
    }
}

/// The data file `--format` and `--top` ask for, for a table of `rows` rows.
fn output_of(format: &str, top: Option<usize>, rows: usize) -> Result<Output> {
    if top == Some(0) {
        bail!("--top must be at least 1");
    }
    Ok(Output::choose(parse_format(format)?, top, rows))
}

/// `s` with `traffic.seeds` set to `--traffic-seeds`, if given, and checked again.
fn with_traffic_seeds(mut s: Scenario, seeds: Option<u64>) -> Result<Scenario> {
    let Some(n) = seeds else {
        return Ok(s);
    };
    if !s.traffic.is_dynamic() {
        bail!("--traffic-seeds {n}: the scenario has full-buffer traffic, which draws no arrivals; it needs [traffic] model = \"dynamic\"");
    }
    s.traffic.seeds = n;
    s.validate().context("--traffic-seeds")?;
    Ok(s)
}

fn table_cmd(a: TableArgs, limit: &Limit) -> Result<()> {
    let s = with_traffic_seeds(load_scenario(&a.scenario)?, a.traffic_seeds)?;
    let choice = parse_backend(&a.backend)?;
    let phases: Vec<usize> = match (a.phase, a.all_phases) {
        (Some(p), _) => vec![p],
        (None, true) => (0..s.phases.count).collect(),
        (None, false) => vec![0],
    };
    for &p in &phases {
        check_phase(&s, p)?;
    }
    let chunk = CHUNK_ROWS;
    if let Some(spec) = &a.shard {
        let shard = parse_shard(spec)?;
        memory::table(&s, Output::Full(Format::Csv), chunk, false).check(limit)?;
        check_output_dir(&a.out, "--out", &shard_files(&phases, shard))?;
        return shard_cmd(&s, &phases, shard, choice, &a.out);
    }
    let n = crate::placement::Placements::new(&s).len();
    let output = output_of(&a.format, a.top, n)?;
    memory::table(&s, output, chunk, false).check(limit)?;
    let files = table_files(&phases, output);
    check_output_dir(&a.out, "--out", &files)?;
    let staging = Staging::new(&a.out, "--out")?;
    let opts = StreamOptions {
        output,
        keep_bytes: memory::keep_budget(&s, output, chunk, limit),
        chunk,
    };
    let backend = backend::select_for(choice, &s)?;
    let auto = choice == BackendChoice::Auto;
    let mut written = Vec::new();
    stream_tables(
        &s,
        &phases,
        backend.as_ref(),
        auto,
        &opts,
        staging.path(),
        &mut |m| written.push(m.clone()),
    )?;
    let staged: Vec<PathBuf> = files.iter().map(|f| staging.path().join(f)).collect();
    staging.commit(&staged)?;
    for m in &written {
        print_table(m, &a.out);
        warn_degenerate(&m.meta, &m.file.reward_weights);
    }
    Ok(())
}

/// The lines `table` and `merge` print for a table written into `dir`.
fn print_table(t: &TableJson, dir: &std::path::Path) {
    let m = &t.meta;
    let o = &m.opt;
    let pos: Vec<String> = o.pos.iter().map(|p| format!("({})", fmt_pos(*p))).collect();
    say!(
        "phase {}: {} placements in {:.3} s on {} ({}); Opt #{} reward {:.4} at {}",
        m.phase,
        m.placements,
        m.eval_seconds,
        m.backend,
        m.adapter,
        o.index,
        o.reward,
        pos.join(", ")
    );
    if let Some(f) = &m.fallback {
        say!("  note: {f}");
    }
    let data = t
        .file
        .data
        .as_ref()
        .map_or(String::new(), |d| d.file.clone());
    say!(
        "  wrote {} and {}",
        dir.join(data).display(),
        crate::table::json_path(dir, m.phase).display()
    );
}

/// Prints `degenerate::warnings` of a table to stderr.
fn warn_degenerate(m: &crate::table::TableMeta, weights: &crate::scenario::RewardWeights) {
    for w in crate::degenerate::warnings(m.phase, &m.normalisation, weights) {
        eprintln!("warning: {w}");
    }
}

fn shard_cmd(
    s: &Scenario,
    phases: &[usize],
    shard: (usize, usize),
    choice: BackendChoice,
    out: &std::path::Path,
) -> Result<()> {
    // A run that fails or is interrupted leaves no folder it created empty behind.
    let existed = out.exists();
    let r = shard_phases(s, phases, shard, choice, out);
    if r.is_err() && !existed && std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_none()) {
        let _ = std::fs::remove_dir(out);
    }
    r
}

fn shard_phases(
    s: &Scenario,
    phases: &[usize],
    shard: (usize, usize),
    choice: BackendChoice,
    out: &std::path::Path,
) -> Result<()> {
    let backend = backend::select_for(choice, s)?;
    let auto = choice == BackendChoice::Auto;
    let n = crate::placement::Placements::new(s).len();
    let slice = crate::table::shard::slice(shard.0, shard.1, n);
    let pb = crate::progress::bar((slice.len() * phases.len()) as u64, "shard");
    for (i, &p) in phases.iter().enumerate() {
        let base = (i * slice.len()) as u64;
        let progress = |d: usize| pb.set_position(base + d as u64);
        let m = shard_phase(
            s,
            p,
            shard,
            backend.as_ref(),
            auto,
            CHUNK_ROWS,
            out,
            &progress,
        )?;
        pb.suspend(|| {
            say!(
                "phase {} shard {}/{}: placements {}..{} of {} in {:.3} s on {} ({})",
                m.phase,
                m.shard,
                m.shards,
                m.start,
                m.end,
                m.placements,
                m.eval_seconds,
                m.backend,
                m.adapter
            );
            if let Some(f) = &m.fallback {
                say!("  note: {f}");
            }
            let name = crate::table::shard::shard_name(m.phase, m.shard, m.shards);
            say!(
                "  wrote {} and {}",
                out.join(&m.file).display(),
                out.join(format!("{name}.json")).display()
            );
        });
    }
    pb.finish_and_clear();
    Ok(())
}

fn merge_cmd(a: MergeArgs, limit: &Limit) -> Result<()> {
    let format = a.format.clone();
    output_of(&format, a.top, 1)?;
    // The K best of a phase's rows hold min(K, rows) of them, as `table --top` counts.
    let out_of = |rows: usize| -> crate::error::Result<Output> {
        let out = output_of(&format, a.top, rows).expect("checked above");
        if let Some(k) = a.top {
            let part = memory::table_output(Output::Top(k.min(rows), Format::Csv));
            let e = memory::Estimate {
                command: "merge".into(),
                parts: vec![part],
            };
            e.check(limit)?;
        }
        Ok(out)
    };
    let spread = &crate::oracle::stream::merged_spread;
    let metas = crate::table::shard::merge(&a.shards, &a.out, out_of, spread)?;
    for m in &metas {
        print_table(m, &a.out);
        warn_degenerate(&m.meta, &m.file.reward_weights);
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

fn bench_cmd(a: BenchArgs, limit: &Limit) -> Result<()> {
    let s = load_scenario(&a.scenario)?;
    check_phase(&s, a.phase)?;
    memory::bench(&s).check(limit)?;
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
    let g = crate::phase::Phase::try_new(&s, a.phase, &users, false, Some(&p))?;
    say!(
        "scenario {} phase {}: {} placements, {} users; 1 warm-up + {} runs",
        s.name,
        a.phase,
        p.len(),
        users.len(),
        a.runs
    );
    for c in choices {
        // `all` skips a backend this machine lacks (no GPU adapter), with the reason.
        let e = match backend::select_for(c, &s) {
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
    /// Start the learning settings from this preset (paper or tuned) instead of the
    /// scenario's `[agents]` section.
    #[arg(long)]
    pub preset: Option<String>,
    /// Set one `[agents]` key, e.g. `--set gamma=0.5 --set reward=difference` (repeatable;
    /// `skyhaul scenario show` lists the keys).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// A `--preset` value.
pub fn parse_preset(name: &str) -> Result<crate::scenario::agents::Preset> {
    use crate::scenario::agents::Preset;
    Preset::ALL
        .iter()
        .find(|(n, _)| *n == name)
        .map(|p| p.1)
        .ok_or_else(|| anyhow::anyhow!("--preset {name:?}: expected paper or tuned"))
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
    /// Train only the scenario's own `[agents]` preset, not also `tuned` (into `tuned/`).
    #[arg(long)]
    pub no_tuned: bool,
    /// Traffic of the tables: full_buffer or dynamic (docs/TRAFFIC.md); default the
    /// scenario's. With dynamic, the report says which claims change.
    #[arg(long, value_name = "MODEL")]
    pub traffic: Option<String>,
}

fn train_cmd(a: TrainArgs, limit: &Limit) -> Result<()> {
    use crate::agents::{train, write_training, Method};
    let mut s = load_scenario(&a.scenario)?;
    let preset = a.preset.as_deref().map(parse_preset).transpose()?;
    s.agents = crate::scenario::agents::with_overrides(&s.agents, preset, &a.set)?;
    let methods = Method::parse_list(&a.method)?;
    memory::train(&s, methods.len(), a.seeds).check(limit)?;
    check_output_dir(&a.out, "--out", &crate::reproduce::training_files(&methods))?;
    let hash = s.model_hash();
    let tables = (0..s.phases.count)
        .map(|p| PhaseTable::read(&a.tables, p, Some(&hash)))
        .collect::<crate::Result<Vec<_>>>()
        .with_context(|| format!("cannot use the tables in {}", a.tables.display()))?;
    for t in &tables {
        warn_degenerate(&t.meta, &s.reward);
    }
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
                "  {:<16} phase {}: final {:.4} [{:.4}, {:.4}] = {:.1} % of Opt {:.4} (best held {:.1} %, eq.-10 ceiling {:.1} %); average {:.4}; 95 % of Opt after {} ({} of {} seeds never); {} seeds end within 6 % of Opt, {} start where climbing leads there",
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
                p.seeds,
                p.near_opt_seeds,
                p.climb_seeds
            );
        }
    }
    say!("wrote curves and summaries to {}", a.out.display());
    Ok(())
}

fn reproduce_cmd(a: ReproduceArgs, limit: &Limit) -> Result<()> {
    use crate::scenario::TrafficModel;
    let traffic = match a.traffic.as_deref() {
        None => None,
        Some("full_buffer") => Some(TrafficModel::FullBuffer),
        Some("dynamic") => Some(TrafficModel::Dynamic),
        Some(t) => bail!("unknown --traffic {t:?}: expected full_buffer or dynamic"),
    };
    let opts = crate::reproduce::ReproduceOptions {
        scenario: a.scenario,
        seeds: a.seeds,
        backend: parse_backend(&a.backend)?,
        out: a.out,
        tuned: !a.no_tuned,
        traffic,
        ..Default::default()
    };
    let s = opts.resolve_scenario()?;
    let methods = crate::agents::Method::all().len();
    let presets = if a.no_tuned { 1 } else { 2 };
    memory::reproduce(&s, methods * presets, a.seeds).check(limit)?;
    let summary = crate::reproduce::reproduce(&opts)?;
    say!("{}", summary.to_string().trim_end());
    Ok(())
}

fn heights_cmd(a: HeightsArgs, limit: &Limit) -> Result<()> {
    use crate::study::heights::{self as h, HeightsOptions};
    let s = load_scenario(&a.scenario)?;
    let phases: Vec<usize> = match a.phase {
        Some(p) => vec![p],
        None => (0..s.phases.count).collect(),
    };
    let tilts = h::parse_tilts(&a.tilt_deg)?;
    let mut opts = HeightsOptions {
        scenario: a.scenario,
        access: h::parse_access(&a.access, &a.a2g_environment)?,
        phases,
        tilts,
        tilt_all_phases: a.tilt_all_phases,
        backend: parse_backend(&a.backend)?,
        out: a.out,
        keep_bytes: 0,
    };
    crate::study::check_heights(&s, &opts)?;
    let output = Output::Top(h::TABLE_TOP, Format::Csv);
    let subs = h::tilt_subgrids(&s, &opts.tilts)?;
    memory::study_heights(&s, output, CHUNK_ROWS, &subs).check(limit)?;
    opts.keep_bytes = memory::keep_budget(&s, output, CHUNK_ROWS, limit);
    let study = crate::study::heights(&s, &opts)?;
    say!("{}", study.to_string().trim_end());
    Ok(())
}
