//! `skyhaul reproduce`: every table of a scenario, every training method over the seeds,
//! the paper's figures with the CSV behind each, and `report.md`, which checks each claim of
//! the paper's evaluation (sec. V) against the measured numbers.
//!
//! The stages, each in its own file: tables (`oracle`), training (`agents::train`), figures
//! (`figures`, a table of figure jobs over a shared `context::Context`), claims (`claims`,
//! and `heights`, the claim `skyhaul study heights` shares), report (`report`, over the
//! types of `summary`).
//!
//! Layout of the output folder (every file written atomically, all moved in together at the
//! end of the run; see `reproduce`):
//! - `tables/phase{P}.csv|json` — the phase tables (large; not committed);
//! - `train/` — what `agents::write_training` writes: `<method>-curves.csv` (per seed and
//!   iteration, large), `<method>-summary.csv`, `train-report.json`;
//! - `figures/<stem>.svg|png|csv` — the figures (see `FIGURES`);
//! - `final-placements.csv` — every method's placement at the end of every phase, per seed;
//! - `tuned/{train,figures,final-placements.csv}` — the same for the `tuned` agent preset
//!   (SPEC.md 10), when the scenario's own `[agents]` are another preset;
//! - `summary.json` — the `ReproduceSummary`; `report.md` — the written comparison.
//!
//! Fig. 9 and the claims on it use phase 0 (the training phase, after its last iteration):
//! the RL case is DecRL-AE&VAS's final placement of each seed, its KPIs averaged over the
//! seeds, with a 95 % Student-t interval.

mod claims;
mod context;
mod figures;
pub mod heights;
mod report;
mod summary;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use figures::{map_at, FigureJob, FIGURES};
pub use report::{claim_line, claim_markdown, fmt_number, interval_text, number_line};
pub use summary::{Claim, Measured, PresetClaims, ReproduceSummary, StageTime, Verdict};

use crate::agents::{train, write_training, Method, Training};
use crate::backend::{select_for, BackendChoice, Evaluator};
use crate::error::{Error, Result};
use crate::io::{check_output_dir, write_atomic, write_csv, Staging};
use crate::oracle::build_tables;
use crate::scenario::agents::{AgentSettings, Preset};
use crate::scenario::{Scenario, Traffic, TrafficModel};
use crate::table::PhaseTable;
use context::Context;

/// What `reproduce` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReproduceOptions {
    /// `paper` or a scenario TOML file.
    pub scenario: String,
    /// Seeds per method (0..seeds).
    pub seeds: usize,
    pub backend: BackendChoice,
    /// Output folder.
    pub out: PathBuf,
    /// Methods to train; the figures and claims need DecRL-AE&VAS among them.
    pub methods: Vec<Method>,
    /// Train the `tuned` preset too (into `tuned/`), unless the scenario's `[agents]`
    /// already are that preset.
    pub tuned: bool,
    /// The traffic model of the tables (`--traffic`); None: the scenario's own. With
    /// `dynamic`, the report compares every claim with its full-buffer verdict.
    pub traffic: Option<TrafficModel>,
}

impl Default for ReproduceOptions {
    /// The CLI defaults: `paper`, 10 seeds, `auto`, `results/`, every method.
    fn default() -> Self {
        ReproduceOptions {
            scenario: "paper".into(),
            seeds: 10,
            backend: BackendChoice::Auto,
            out: PathBuf::from("results"),
            methods: Method::all().to_vec(),
            tuned: true,
            traffic: None,
        }
    }
}

impl ReproduceOptions {
    /// The command line that runs these options.
    pub fn command(&self) -> String {
        let b = match self.backend {
            BackendChoice::Auto => "auto",
            BackendChoice::Gpu => "gpu",
            BackendChoice::Cpu => "cpu",
        };
        let traffic = match self.traffic {
            Some(TrafficModel::Dynamic) => " --traffic dynamic",
            Some(TrafficModel::FullBuffer) => " --traffic full_buffer",
            None => "",
        };
        format!(
            "skyhaul reproduce --scenario {} --seeds {} --backend {b} --out {}{}{traffic}",
            self.scenario,
            self.seeds,
            self.out.display(),
            if self.tuned { "" } else { " --no-tuned" }
        )
    }

    /// The scenario `opts.scenario` names, with `--traffic` applied: a model other than the
    /// scenario's takes that model's default section, so that `--traffic dynamic` on `paper`
    /// is docs/TRAFFIC.md's defaults and `--traffic full_buffer` is SPEC.md's model.
    pub fn resolve_scenario(&self) -> Result<Scenario> {
        let mut s = Scenario::resolve(&self.scenario)?;
        if let Some(m) = self.traffic.filter(|m| *m != s.traffic.model) {
            s.traffic = Traffic {
                model: m,
                ..Traffic::default()
            };
            s.validate()?;
        }
        Ok(s)
    }
}

/// Runs the whole reproduction (tables, training, figures, claims, report) into `opts.out`,
/// all or nothing: every output is checked before the work, the files are built in a
/// staging folder next to `opts.out` (`io::Staging`) and moved in only once all are made,
/// `summary.json` and `report.md` last. A failed or interrupted run leaves `opts.out` as it
/// was; files in it that a run does not write (a hand-written README) are never touched.
pub fn reproduce(opts: &ReproduceOptions) -> Result<ReproduceSummary> {
    let scenario = opts.resolve_scenario()?;
    if opts.seeds == 0 {
        return Err(Error::Invalid("--seeds must be at least 1".into()));
    }
    if !opts.methods.contains(&Method::DecrlAeVas) {
        return Err(Error::Invalid(
            "reproduce needs decrl-ae-vas among the methods".into(),
        ));
    }
    crate::agents::env::check_scenario(&scenario)?;
    if opts.backend != BackendChoice::Cpu {
        crate::backend::gpu::check_env()?;
    }
    check_output_dir(&opts.out, "--out", &promised_files(&scenario, opts))?;
    // Asked before anything is written: a rerun over a committed reference run rewrites
    // tracked files, which would otherwise read as uncommitted changes of the code.
    let commit = git_commit();
    let staging = Staging::new(&opts.out, "--out")?;
    let root = staging.path();
    let mut files = Vec::new();
    let mut stages = Vec::new();

    let t = Instant::now();
    let tables = tables_stage(&scenario, opts, root, &mut files)?;
    stages.push(stage_time("tables", t));

    let (training, claims) =
        preset_stages(&scenario, &tables, opts, root, &mut files, &mut stages)?;
    let tuned_scenario = tuned_of(&scenario, opts);
    let tuned = match &tuned_scenario {
        Some(s) => {
            let dir = root.join(TUNED_DIR);
            Some((
                preset_stages(s, &tables, opts, &dir, &mut files, &mut stages)?,
                s,
            ))
        }
        None => None,
    };

    let full_buffer = if scenario.traffic.is_dynamic() {
        let t = Instant::now();
        let claims = full_buffer_claims(&scenario, opts)?;
        stages.push(stage_time("full buffer", t));
        Some(claims)
    } else {
        None
    };

    let t = Instant::now();
    let summary_path = root.join("summary.json");
    let report_path = root.join("report.md");
    files.push(summary_path.clone());
    files.push(report_path.clone());
    let mut summary = ReproduceSummary {
        command: opts.command(),
        git_commit: commit,
        scenario_name: scenario.name.clone(),
        scenario_hash: tables[0].meta.scenario_hash.clone(),
        placements: tables[0].meta.placements,
        phases: tables.len(),
        seeds: opts.seeds,
        iterations: training.report.iterations.clone(),
        backend: tables[0].meta.backend.clone(),
        adapter: tables[0].meta.adapter.clone(),
        fallbacks: fallbacks(&tables),
        degenerate: degenerate(&tables, &scenario.reward),
        stages,
        agents_preset: scenario.agents.preset.name().into(),
        claims,
        tuned: tuned.as_ref().map(|((_, claims), s)| PresetClaims {
            preset: s.agents.preset.name().into(),
            folder: TUNED_DIR.into(),
            claims: claims.clone(),
        }),
        full_buffer_claims: full_buffer,
        // Where the files will be once moved in.
        files: files.iter().map(|f| staging.final_path(f)).collect(),
    };
    // The report stage is timed up to the moment it is written; the time it takes to write
    // two small files is not in it.
    summary.stages.push(stage_time("report", t));
    write_atomic(&summary_path, |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        writeln!(w)
    })?;
    let tuned_report = tuned.as_ref().map(|((t, _), _)| &t.report);
    let text = report::report_markdown(&summary, &tables, &training.report, tuned_report);
    write_atomic(&report_path, |w| w.write_all(text.as_bytes()))?;
    staging.commit(&files)?;
    Ok(summary)
}

/// The claims of the scenario's own preset with full-buffer traffic (SPEC.md 6-8) in place
/// of the dynamic model: tables and training in memory, nothing written. The report sets
/// them beside the dynamic model's, claim by claim.
fn full_buffer_claims(s: &Scenario, opts: &ReproduceOptions) -> Result<Vec<Claim>> {
    let fb = Scenario {
        traffic: Traffic::default(),
        ..s.clone()
    };
    let backend: Box<dyn Evaluator> = select_for(opts.backend, &fb)?;
    let phases: Vec<usize> = (0..fb.phases.count).collect();
    let auto = opts.backend == BackendChoice::Auto;
    let tables = build_tables(&fb, &phases, backend.as_ref(), auto)?;
    let training = train(&fb, &tables, &opts.methods, opts.seeds)?;
    crate::interrupt::check()?;
    let ctx = Context::new(&fb, &tables, &training)?;
    Ok(claims::claims(&ctx))
}

/// The folder of the `tuned` preset's training, figures and final placements.
pub const TUNED_DIR: &str = "tuned";

/// The scenario with the `tuned` preset's learning settings on the scenario's own schedule
/// (iterations per phase), if `opts` asks for it and the scenario's `[agents]` are another
/// preset.
fn tuned_of(s: &Scenario, opts: &ReproduceOptions) -> Option<Scenario> {
    if !opts.tuned || s.agents.preset == Preset::Tuned {
        return None;
    }
    let mut t = s.clone();
    t.agents = AgentSettings {
        train_iterations: s.agents.train_iterations,
        validation_iterations: s.agents.validation_iterations,
        ..AgentSettings::tuned()
    };
    Some(t)
}

/// Training, figures and claims of one agent preset into `root` (`train/`, `figures/`,
/// `final-placements.csv`).
fn preset_stages(
    s: &Scenario,
    tables: &[PhaseTable],
    opts: &ReproduceOptions,
    root: &Path,
    files: &mut Vec<PathBuf>,
    stages: &mut Vec<StageTime>,
) -> Result<(Training, Vec<Claim>)> {
    let name = |stage: &str| match s.agents.preset {
        Preset::Paper => stage.to_string(),
        p => format!("{stage} ({})", p.name()),
    };
    let t = Instant::now();
    let training = train_stage(s, tables, opts, root, files)?;
    stages.push(stage_time(&name("train"), t));
    let t = Instant::now();
    let ctx = Context::new(s, tables, &training)?;
    files.extend(figures::write_figures(&ctx, &root.join("figures"))?);
    stages.push(stage_time(&name("figures"), t));
    let claims = claims::claims(&ctx);
    drop(ctx);
    Ok((training, claims))
}

/// What one preset's stages write, relative to its folder.
fn preset_files(opts: &ReproduceOptions) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = training_files(&opts.methods)
        .iter()
        .map(|f| Path::new("train").join(f))
        .collect();
    files.push("final-placements.csv".into());
    for job in &FIGURES {
        for ext in ["svg", "png", "csv"] {
            files.push(Path::new("figures").join(format!("{}.{ext}", job.stem)));
        }
    }
    files
}

/// Every file `reproduce` writes, relative to its output folder (checked before the work).
pub fn promised_files(s: &Scenario, opts: &ReproduceOptions) -> Vec<PathBuf> {
    let tables = Path::new("tables");
    let mut files: Vec<PathBuf> = (0..s.phases.count)
        .flat_map(|p| {
            [
                crate::table::csv_path(tables, p),
                crate::table::json_path(tables, p),
            ]
        })
        .collect();
    files.extend(preset_files(opts));
    if tuned_of(s, opts).is_some() {
        files.extend(
            preset_files(opts)
                .iter()
                .map(|f| Path::new(TUNED_DIR).join(f)),
        );
    }
    files.push("summary.json".into());
    files.push("report.md".into());
    files
}

/// The files `agents::write_training` writes for `methods`, relative to its folder.
pub fn training_files(methods: &[Method]) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = methods
        .iter()
        .flat_map(|m| {
            [
                PathBuf::from(format!("{}-curves.csv", m.name())),
                PathBuf::from(format!("{}-summary.csv", m.name())),
            ]
        })
        .collect();
    files.push("train-report.json".into());
    files
}

fn stage_time(stage: &str, started: Instant) -> StageTime {
    StageTime {
        stage: stage.into(),
        seconds: started.elapsed().as_secs_f64(),
    }
}

/// Every phase table, built and written into `tables/`.
fn tables_stage(
    s: &Scenario,
    opts: &ReproduceOptions,
    root: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<PhaseTable>> {
    let backend: Box<dyn Evaluator> = select_for(opts.backend, s)?;
    let dir = root.join("tables");
    let phases: Vec<usize> = (0..s.phases.count).collect();
    let auto = opts.backend == BackendChoice::Auto;
    let tables = build_tables(s, &phases, backend.as_ref(), auto)?;
    crate::interrupt::check()?;
    for t in &tables {
        t.write(&dir, &s.reward)?;
        files.push(crate::table::csv_path(&dir, t.meta.phase));
        files.push(crate::table::json_path(&dir, t.meta.phase));
    }
    Ok(tables)
}

/// Every method over every seed, written into `train/`, and `final-placements.csv`.
fn train_stage(
    s: &Scenario,
    tables: &[PhaseTable],
    opts: &ReproduceOptions,
    root: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Training> {
    // `train` reports no progress; a ticking spinner at least shows the stage is alive.
    let pb = crate::progress::bar(1, "train");
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    let training = train(s, tables, &opts.methods, opts.seeds)?;
    pb.finish_and_clear();
    crate::interrupt::check()?;
    files.extend(write_training(&root.join("train"), &training)?);
    let path = root.join("final-placements.csv");
    write_final_placements(&path, &training)?;
    files.push(path);
    Ok(training)
}

/// Every method's placement and its reward after the last iteration of every phase, per
/// seed.
fn write_final_placements(path: &Path, training: &Training) -> Result<()> {
    let mut rows = Vec::new();
    for runs in &training.runs {
        for s in &runs.seeds {
            for phase in 0..training.report.iterations.len() {
                let Some(last) = s.last(phase) else { continue };
                rows.push(vec![
                    runs.method.name().to_string(),
                    s.seed.to_string(),
                    phase.to_string(),
                    last.record.obs.index.to_string(),
                    last.record.obs.reward.to_string(),
                ]);
            }
        }
    }
    write_csv(
        path,
        &["method", "seed", "phase", "placement", "reward"],
        rows,
    )
}

/// GPU failures finished on the CPU, one line per phase that had one.
fn fallbacks(tables: &[PhaseTable]) -> Vec<String> {
    tables
        .iter()
        .filter_map(|t| {
            t.meta
                .fallback
                .as_ref()
                .map(|f| format!("phase {}: {f}", t.meta.phase))
        })
        .collect()
}

/// Every phase's degeneracy reasons, one line each.
fn degenerate(tables: &[PhaseTable], w: &crate::scenario::RewardWeights) -> Vec<String> {
    tables
        .iter()
        .flat_map(|t| crate::degenerate::warnings(t.meta.phase, &t.meta.normalisation, w))
        .collect()
}

/// The commit of the working directory, marked when it has uncommitted changes.
fn git_commit() -> String {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            // A read-only query: never take the index lock other git users may hold.
            .env("GIT_OPTIONAL_LOCKS", "0")
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "--short", "HEAD"]) {
        Some(c) if !c.is_empty() => match run(&["status", "--porcelain", "--untracked-files=no"]) {
            Some(s) if !s.is_empty() => format!("{c} (with uncommitted changes)"),
            _ => c,
        },
        _ => "unknown".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_names_every_option() {
        let o = ReproduceOptions::default();
        assert_eq!(
            o.command(),
            "skyhaul reproduce --scenario paper --seeds 10 --backend auto --out results"
        );
        let d = ReproduceOptions {
            traffic: Some(TrafficModel::Dynamic),
            ..o
        };
        assert!(d.command().ends_with(" --traffic dynamic"));
    }

    #[test]
    fn the_traffic_option_takes_the_models_default_section() {
        let o = ReproduceOptions {
            traffic: Some(TrafficModel::Dynamic),
            ..ReproduceOptions::default()
        };
        let s = o.resolve_scenario().unwrap();
        let want = Traffic {
            model: TrafficModel::Dynamic,
            ..Traffic::default()
        };
        assert_eq!(s.traffic, want);
        // Everything else is the paper's.
        assert_eq!(
            Scenario {
                traffic: Traffic::default(),
                ..s
            },
            Scenario::paper()
        );
        let same = ReproduceOptions {
            traffic: Some(TrafficModel::FullBuffer),
            ..ReproduceOptions::default()
        };
        assert_eq!(same.resolve_scenario().unwrap(), Scenario::paper());
    }
}
