//! `skyhaul reproduce` (issue 5): every table of a scenario, every training method over the
//! seeds, the paper's figures with the CSV behind each, and `report.md`, which checks each
//! claim of the paper's evaluation (sec. V) against the measured numbers.
//!
//! Layout of the output folder (every file written atomically):
//! - `tables/phase{P}.csv|json` — the phase tables (large; not committed);
//! - `train/` — what `agents::train` writes: `<method>-curves.csv` (per seed and iteration,
//!   large), `<method>-summary.csv`, `train-report.json`;
//! - `figures/<name>.svg|png|csv` — the figures (see `FIGURES`);
//! - `final-placements.csv` — every method's placement at the end of every phase, per seed;
//! - `summary.json` — the `ReproduceSummary`; `report.md` — the written comparison.
//!
//! Fig. 9 and the claims on it use phase 0 (the training phase, after its last iteration):
//! the RL case is DecRL-AE&VAS's final placement of each seed, its KPIs averaged over the
//! seeds, with a 95 % Student-t interval.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::agents::{train, Method, TrainReport};
use crate::backend::{select, BackendChoice, Evaluator};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::kpi::Kpis;
use crate::layout::{ground_points, site_positions, UAVS};
use crate::mobility::phase_users;
use crate::oracle::build_tables;
use crate::placement::Placements;
use crate::plots::{
    self, BackhaulPoint, BackhaulRange, Bar, BarGrid, CurveSeries, GroupedBars, MapData,
    RewardCurves, UserKind,
};
use crate::scenario::Scenario;
use crate::stats::{finite_range, interval};
use crate::table::PhaseTable;

/// The figures, by file stem under `figures/`, with what each shows.
pub const FIGURES: [(&str, &str); 6] = [
    ("map", "scenario map: sites and sectors, failed site, MC area and regions, users, UAV candidates, phase-0 Opt and its donor links"),
    ("fig5-backhaul", "paper Fig. 5: range of the three UAVs' mean DL backhaul rate per candidate ground point (phase 0)"),
    ("fig7-training", "paper Fig. 7: reward vs iteration in the training phase, mean and 95 % band over seeds, Opt"),
    ("fig6-validation", "paper Fig. 6: reward vs iteration over the validation phases"),
    ("fig8-validation-average", "paper Fig. 8: average reward per validation phase per method, Opt"),
    ("fig9-kpis", "paper Fig. 9: DL and UL MC-user KPIs of 7 macro, 6 macro, 6 macro + 3 UAV DecRL-AE&VAS and Opt (phase 0)"),
];

/// Paper-method names as the paper writes them.
fn display_name(m: Method) -> &'static str {
    match m {
        Method::DecrlAeVas => "DecRL-AE&VAS",
        Method::Crl => "baseline CRL",
        Method::Irl => "baseline IRL",
        Method::DecrlRetrained => "retrained DecRL",
        Method::HillClimb => "hill climbing (not in paper)",
        Method::Annealing => "simulated annealing (not in paper)",
    }
}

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
        format!(
            "skyhaul reproduce --scenario {} --seeds {} --backend {b} --out {}",
            self.scenario,
            self.seeds,
            self.out.display()
        )
    }
}

/// Wall time of one stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageTime {
    pub stage: String,
    /// [s]
    pub seconds: f64,
}

/// One measured number with its 95 % interval (lo = hi = value when there is none).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    pub name: String,
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
    /// Unit as printed ("iterations", "%", "Mbps", "pp", "-").
    pub unit: String,
}

/// Whether a claim holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Holds,
    Partly,
    DoesNotHold,
    /// The run cannot decide it (e.g. a method was not trained).
    NotMeasured,
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Holds => "yes",
            Verdict::Partly => "partly",
            Verdict::DoesNotHold => "no",
            Verdict::NotMeasured => "not measured",
        })
    }
}

/// One claim of the paper's evaluation, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short stable id ("convergence", "validation-gap", …).
    pub id: String,
    /// The paper's statement, quoted or closely paraphrased.
    pub paper: String,
    /// How we measure it and the rule for the verdict.
    pub method: String,
    pub verdict: Verdict,
    /// One line of the measured result for the report's overview table.
    pub headline: String,
    pub numbers: Vec<Measured>,
}

/// What a reproduction did and wrote; also written as `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReproduceSummary {
    pub command: String,
    pub git_commit: String,
    pub scenario_name: String,
    pub scenario_hash: String,
    pub placements: usize,
    pub phases: usize,
    pub seeds: usize,
    /// Iterations of each phase.
    pub iterations: Vec<usize>,
    /// Backend and adapter that built the tables ("cpu", "rayon (2 threads, AVX-512)").
    pub backend: String,
    pub adapter: String,
    /// GPU failures that were finished on the CPU, per phase.
    pub fallbacks: Vec<String>,
    pub stages: Vec<StageTime>,
    pub claims: Vec<Claim>,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}

impl fmt::Display for ReproduceSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "scenario {} ({} placements, {} phases, hash {}), {} seeds",
            self.scenario_name,
            self.placements,
            self.phases,
            short_hash(&self.scenario_hash),
            self.seeds
        )?;
        writeln!(f, "tables on {} ({})", self.backend, self.adapter)?;
        for s in &self.stages {
            writeln!(f, "  {:<8} {:>7.2} s", s.stage, s.seconds)?;
        }
        for c in &self.claims {
            writeln!(f, "claim {:<16} {}", c.id, c.verdict)?;
        }
        writeln!(f, "wrote {} files:", self.files.len())?;
        for p in &self.files {
            writeln!(f, "  {}", p.display())?;
        }
        Ok(())
    }
}

fn short_hash(h: &str) -> &str {
    &h[..h.len().min(12)]
}

/// Formats a measured number as the report prints it: 4 significant digits, "n/a" for NaN.
pub fn fmt_number(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".into();
    }
    if x.fract() == 0.0 && x.abs() < 1e7 {
        // Counts (seeds, iterations) and exact zeros read better without decimals.
        return format!("{x:.0}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 8) as usize;
    format!("{x:.digits$}")
}

/// Runs the whole reproduction (tables, training, figures, report) into `opts.out`.
pub fn reproduce(opts: &ReproduceOptions) -> Result<ReproduceSummary> {
    let scenario = Scenario::resolve(&opts.scenario)?;
    if opts.seeds == 0 {
        return Err(Error::Invalid("--seeds must be at least 1".into()));
    }
    if !opts.methods.contains(&Method::DecrlAeVas) {
        return Err(Error::Invalid(
            "reproduce needs decrl-ae-vas among the methods".into(),
        ));
    }
    // Asked before anything is written: a rerun over a committed reference run rewrites
    // tracked files, which would otherwise read as uncommitted changes of the code.
    let commit = git_commit();
    let mut files = Vec::new();
    let mut stages = Vec::new();
    let t = Instant::now();
    let tables = tables_stage(&scenario, opts, &mut files)?;
    stages.push(StageTime {
        stage: "tables".into(),
        seconds: t.elapsed().as_secs_f64(),
    });

    let t = Instant::now();
    let report = train_stage(&scenario, &tables, opts, &mut files)?;
    let traces = read_traces(
        &opts.out.join("train"),
        &opts.methods,
        opts.seeds,
        tables.len(),
    )?;
    write_final_placements(&opts.out.join("final-placements.csv"), &traces, &mut files)?;
    stages.push(StageTime {
        stage: "train".into(),
        seconds: t.elapsed().as_secs_f64(),
    });

    let t = Instant::now();
    let rl = rl_kpis(&tables[0], &traces)?;
    figures_stage(
        &scenario,
        &tables,
        &report,
        &rl,
        &opts.out.join("figures"),
        &mut files,
    )?;
    stages.push(StageTime {
        stage: "figures".into(),
        seconds: t.elapsed().as_secs_f64(),
    });

    let t = Instant::now();
    let claims = claims(&tables, &report, &traces, &rl);
    let m0 = &tables[0].meta;
    let mut summary = ReproduceSummary {
        command: opts.command(),
        git_commit: commit,
        scenario_name: scenario.name.clone(),
        scenario_hash: m0.scenario_hash.clone(),
        placements: m0.placements,
        phases: tables.len(),
        seeds: opts.seeds,
        iterations: report.iterations.clone(),
        backend: m0.backend.clone(),
        adapter: m0.adapter.clone(),
        fallbacks: tables
            .iter()
            .filter_map(|t| {
                t.meta
                    .fallback
                    .as_ref()
                    .map(|f| format!("phase {}: {f}", t.meta.phase))
            })
            .collect(),
        stages,
        claims,
        files,
    };
    let summary_path = opts.out.join("summary.json");
    let report_path = opts.out.join("report.md");
    summary.files.push(summary_path.clone());
    summary.files.push(report_path.clone());
    // The report stage is timed up to the moment it is written; the time it takes to write
    // two small files is not in it.
    summary.stages.push(StageTime {
        stage: "report".into(),
        seconds: t.elapsed().as_secs_f64(),
    });
    write_atomic(&summary_path, |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        writeln!(w)
    })?;
    let text = report_markdown(&summary, &tables, &report);
    write_atomic(&report_path, |w| w.write_all(text.as_bytes()))?;
    Ok(summary)
}

// ---------------------------------------------------------------------------------------------
// Stages

fn tables_stage(
    s: &Scenario,
    opts: &ReproduceOptions,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<PhaseTable>> {
    let backend: Box<dyn Evaluator> = select(opts.backend)?;
    let dir = opts.out.join("tables");
    let phases: Vec<usize> = (0..s.phases.count).collect();
    let auto = opts.backend == BackendChoice::Auto;
    let tables = build_tables(s, &phases, backend.as_ref(), auto)?;
    for t in &tables {
        t.write(&dir)?;
        files.push(crate::table::csv_path(&dir, t.meta.phase));
        files.push(crate::table::json_path(&dir, t.meta.phase));
    }
    Ok(tables)
}

fn train_stage(
    s: &Scenario,
    tables: &[PhaseTable],
    opts: &ReproduceOptions,
    files: &mut Vec<PathBuf>,
) -> Result<TrainReport> {
    let dir = opts.out.join("train");
    // `train` reports no progress; a ticking spinner at least shows the stage is alive.
    let pb = crate::progress::bar(1, "train");
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    let report = train(s, tables, &opts.methods, opts.seeds, &dir)?;
    pb.finish_and_clear();
    for m in &opts.methods {
        files.push(dir.join(format!("{}-curves.csv", m.name())));
        files.push(dir.join(format!("{}-summary.csv", m.name())));
    }
    files.push(dir.join("train-report.json"));
    Ok(report)
}

/// Per-seed traces of one method, read back from its curves file.
#[derive(Debug, Clone)]
struct Traces {
    method: Method,
    /// `reward[seed][phase]`: R per iteration.
    reward: Vec<Vec<Vec<f64>>>,
    /// `last[seed][phase]`: placement index after the phase's last iteration.
    last: Vec<Vec<usize>>,
}

impl Traces {
    /// Per-seed mean of R over `phases` (all their iterations pooled).
    fn seed_averages(&self, phases: std::ops::Range<usize>) -> Vec<f64> {
        self.reward
            .iter()
            .map(|per_phase| {
                let v: Vec<f64> = per_phase[phases.clone()]
                    .iter()
                    .flatten()
                    .copied()
                    .collect();
                v.iter().sum::<f64>() / v.len().max(1) as f64
            })
            .collect()
    }
}

fn read_traces(dir: &Path, methods: &[Method], seeds: usize, phases: usize) -> Result<Vec<Traces>> {
    methods
        .iter()
        .map(|m| {
            read_trace(
                &dir.join(format!("{}-curves.csv", m.name())),
                *m,
                seeds,
                phases,
            )
        })
        .collect()
}

fn read_trace(path: &Path, method: Method, seeds: usize, phases: usize) -> Result<Traces> {
    let bad = |e: String| Error::table(path, e);
    let mut rd = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let hdr = rd.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| {
        hdr.iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(format!("no column `{name}`")))
    };
    let (cs, cp, ci, cr, cx) = (
        col("seed")?,
        col("phase")?,
        col("iteration")?,
        col("reward")?,
        col("placement")?,
    );
    let mut t = Traces {
        method,
        reward: vec![vec![Vec::new(); phases]; seeds],
        last: vec![vec![0; phases]; seeds],
    };
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |c: usize| -> Result<f64> {
            rec.get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| bad(format!("row {}: column {c} is not a number", line + 1)))
        };
        let (seed, phase, it, idx) = (
            num(cs)? as usize,
            num(cp)? as usize,
            num(ci)? as usize,
            num(cx)? as usize,
        );
        if seed >= seeds || phase >= phases {
            return Err(bad(format!(
                "row {}: seed {seed} / phase {phase} out of range",
                line + 1
            )));
        }
        let v = &mut t.reward[seed][phase];
        if it != v.len() {
            return Err(bad(format!(
                "row {}: iteration {it} out of order",
                line + 1
            )));
        }
        v.push(num(cr)?);
        t.last[seed][phase] = idx;
    }
    Ok(t)
}

fn csv_rows(
    path: &Path,
    header: &[&str],
    rows: Vec<Vec<String>>,
    files: &mut Vec<PathBuf>,
) -> Result<()> {
    crate::io::write_csv(path, header, rows)?;
    files.push(path.to_path_buf());
    Ok(())
}

fn write_final_placements(path: &Path, traces: &[Traces], files: &mut Vec<PathBuf>) -> Result<()> {
    let mut rows = Vec::new();
    for t in traces {
        for (seed, per_phase) in t.last.iter().enumerate() {
            for (phase, idx) in per_phase.iter().enumerate() {
                let r = t.reward[seed][phase].last().copied().unwrap_or(f64::NAN);
                rows.push(vec![
                    t.method.name().to_string(),
                    seed.to_string(),
                    phase.to_string(),
                    idx.to_string(),
                    r.to_string(),
                ]);
            }
        }
    }
    csv_rows(
        path,
        &["method", "seed", "phase", "placement", "reward"],
        rows,
        files,
    )
}

// ---------------------------------------------------------------------------------------------
// The RL case of Fig. 9

/// DecRL-AE&VAS at the end of phase 0: per-seed MC KPIs of its final placements.
#[derive(Debug, Clone)]
struct RlKpis {
    per_seed: Vec<Kpis>,
}

impl RlKpis {
    /// Mean and 95 % interval of KPI `k` (index into `Kpis::NAMES`) over seeds.
    fn stat(&self, k: usize) -> Bar {
        let v: Vec<f64> = self.per_seed.iter().map(|x| x.to_array()[k]).collect();
        let (lo, hi) = interval(&v);
        Bar {
            value: v.iter().sum::<f64>() / v.len().max(1) as f64,
            lo,
            hi,
        }
    }
}

fn rl_kpis(t0: &PhaseTable, traces: &[Traces]) -> Result<RlKpis> {
    let tr = traces
        .iter()
        .find(|t| t.method == Method::DecrlAeVas)
        .ok_or_else(|| Error::Invalid("no DecRL-AE&VAS run".into()))?;
    let per_seed = tr
        .last
        .iter()
        .map(|p| {
            t0.rows.get(p[0]).map(|r| r.kpi.mc).ok_or_else(|| {
                Error::Invalid(format!("placement {} is not in the phase-0 table", p[0]))
            })
        })
        .collect::<Result<_>>()?;
    Ok(RlKpis { per_seed })
}

// ---------------------------------------------------------------------------------------------
// Figures

fn figures_stage(
    s: &Scenario,
    tables: &[PhaseTable],
    report: &TrainReport,
    rl: &RlKpis,
    dir: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<()> {
    let pb = crate::progress::bar(FIGURES.len() as u64, "figures");
    let done = |stem: &str, fs: Vec<PathBuf>, files: &mut Vec<PathBuf>| {
        files.extend(fs);
        files.push(dir.join(format!("{stem}.csv")));
        pb.inc(1);
    };
    let map = map_data(s, &tables[0]);
    write_map_csv(&dir.join("map.csv"), &map)?;
    done("map", plots::render(&map, &dir.join("map"))?, files);
    let bh = backhaul_range(s, &tables[0]);
    write_backhaul_csv(&dir.join("fig5-backhaul.csv"), &bh)?;
    done(
        "fig5-backhaul",
        plots::render(&bh, &dir.join("fig5-backhaul"))?,
        files,
    );
    let training = curves(
        report,
        0..1,
        "Reward in the training phase (phase 0)",
        "iteration",
    );
    write_curves_csv(&dir.join("fig7-training.csv"), report, 0..1)?;
    done(
        "fig7-training",
        plots::render(&training, &dir.join("fig7-training"))?,
        files,
    );
    let validation = curves(
        report,
        1..tables.len(),
        "Reward in the validation phases",
        "iteration (validation phases back to back)",
    );
    write_curves_csv(&dir.join("fig6-validation.csv"), report, 1..tables.len())?;
    done(
        "fig6-validation",
        plots::render(&validation, &dir.join("fig6-validation"))?,
        files,
    );
    let avg = validation_average(report);
    write_average_csv(&dir.join("fig8-validation-average.csv"), report)?;
    done(
        "fig8-validation-average",
        plots::render(&avg, &dir.join("fig8-validation-average"))?,
        files,
    );
    let (grid, cases) = kpi_figure(&tables[0], rl);
    write_kpi_csv(
        &dir.join("fig9-kpis.csv"),
        &cases,
        &tables[0],
        rl.per_seed.len(),
    )?;
    done(
        "fig9-kpis",
        plots::render(&grid, &dir.join("fig9-kpis"))?,
        files,
    );
    pb.finish_and_clear();
    Ok(())
}

fn map_data(s: &Scenario, t0: &PhaseTable) -> MapData {
    let sites = site_positions(s);
    let users = phase_users(s, 0)
        .iter()
        .map(|u| {
            let kind = match u.team {
                Some(t) => UserKind::Team(t),
                None if u.is_mc() => UserKind::Mc,
                None => UserKind::Normal,
            };
            (u.pos.x, u.pos.y, kind)
        })
        .collect();
    let opt = &t0.meta.opt;
    let donors = std::array::from_fn(|m| {
        let id = opt.kpi.donor[m];
        let site = sites
            .get(id as usize / crate::layout::SECTORS)
            .copied()
            .unwrap_or_default();
        (id, site.x, site.y)
    });
    MapData {
        sites: sites[1..].iter().map(|p| [p.x, p.y]).collect(),
        failed_site: [sites[0].x, sites[0].y],
        azimuths_deg: s.layout.sector_azimuths_deg.to_vec(),
        isd_m: s.layout.isd_m,
        mc_radius_m: s.mc_area.radius_m,
        users,
        candidates: std::array::from_fn(|m| {
            ground_points(s, m).iter().map(|g| [g.2.x, g.2.y]).collect()
        }),
        opt: opt.pos,
        donors,
        title: format!(
            "Scenario {}: phase 0, Opt placement #{} (reward {:.4})",
            s.name, opt.index, opt.reward
        ),
    }
}

fn write_map_csv(path: &Path, map: &MapData) -> Result<()> {
    let mut rows = Vec::new();
    let e = String::new;
    let row = |layer: &str, id: String, x: f64, y: f64, z: String, rest: [String; 4]| {
        let mut r = vec![layer.to_string(), id, x.to_string(), y.to_string(), z];
        r.extend(rest);
        r
    };
    let s = site_positions_from(map);
    for (site, p) in s.iter().enumerate() {
        let layer = if site == 0 { "failed_site" } else { "site" };
        rows.push(row(
            layer,
            site.to_string(),
            p[0],
            p[1],
            e(),
            [e(), e(), e(), e()],
        ));
    }
    // Sectors of the surviving sites, with their global cell ids (site·3 + sector).
    for (site, p) in s.iter().enumerate().skip(1) {
        for (k, a) in map.azimuths_deg.iter().enumerate() {
            let id = site * crate::layout::SECTORS + k;
            rows.push(row(
                "sector",
                id.to_string(),
                p[0],
                p[1],
                e(),
                [a.to_string(), e(), e(), e()],
            ));
        }
    }
    for (i, u) in map.users.iter().enumerate() {
        let (kind, team) = match u.2 {
            UserKind::Normal => ("user", e()),
            UserKind::Mc => ("mc_user", e()),
            UserKind::Team(t) => ("team_member", t.to_string()),
        };
        rows.push(row(
            kind,
            i.to_string(),
            u.0,
            u.1,
            e(),
            [e(), team, e(), e()],
        ));
    }
    for (m, c) in map.candidates.iter().enumerate() {
        for p in c {
            rows.push(row(
                "candidate",
                (m + 1).to_string(),
                p[0],
                p[1],
                e(),
                [e(), e(), e(), e()],
            ));
        }
    }
    for m in 0..UAVS {
        let [x, y, z] = map.opt[m];
        let (id, dx, dy) = map.donors[m];
        rows.push(row(
            "opt_uav",
            (m + 1).to_string(),
            x,
            y,
            z.to_string(),
            [e(), e(), id.to_string(), format!("{dx} {dy}")],
        ));
    }
    csv_rows(
        path,
        &[
            "layer",
            "id",
            "x",
            "y",
            "z",
            "azimuth_deg",
            "team",
            "donor_cell",
            "donor_site_xy",
        ],
        rows,
        &mut Vec::new(),
    )
}

/// All seven site positions of the map, the failed one first (its index is 0 as in `layout`).
fn site_positions_from(map: &MapData) -> Vec<[f64; 2]> {
    std::iter::once(map.failed_site)
        .chain(map.sites.iter().copied())
        .collect()
}

/// Mean DL backhaul rate of the three UAVs [Mbps] — the quantity of Fig. 5.
fn mean_bh(r: &crate::table::TableRow) -> f64 {
    r.kpi.bh_dl.iter().sum::<f64>() / UAVS as f64
}

fn backhaul_range(s: &Scenario, t0: &PhaseTable) -> BackhaulRange {
    let p = Placements::new(s);
    // (uav, ix, iy) → (x, y, count, min, max) over every placement with that ground point.
    type Range = (f64, f64, usize, f64, f64);
    let mut acc: BTreeMap<(usize, usize, usize), Range> = BTreeMap::new();
    for r in &t0.rows {
        let v = mean_bh(r);
        for (m, c) in p.decode(r.index).iter().enumerate() {
            let cand = &p.per_uav[m][*c];
            let e = acc.entry((m, cand.ix, cand.iy)).or_insert((
                cand.pos.x,
                cand.pos.y,
                0,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ));
            e.2 += 1;
            e.3 = e.3.min(v);
            e.4 = e.4.max(v);
        }
    }
    let points = acc
        .iter()
        .map(|((m, _, _), e)| BackhaulPoint {
            uav: *m,
            x: e.0,
            y: e.1,
            min_mbps: e.3,
            max_mbps: e.4,
        })
        .collect();
    let by = |cmp: fn(f64, f64) -> bool| {
        t0.rows.iter().fold(
            &t0.rows[0],
            |b, r| if cmp(mean_bh(r), mean_bh(b)) { r } else { b },
        )
    };
    let (lo, hi) = (by(|a, b| a < b), by(|a, b| a > b));
    let ground = |r: &crate::table::TableRow| std::array::from_fn(|m| [r.pos[m][0], r.pos[m][1]]);
    BackhaulRange {
        points,
        lowest: ground(lo),
        highest: ground(hi),
        lowest_mbps: mean_bh(lo),
        highest_mbps: mean_bh(hi),
        mc_radius_m: s.mc_area.radius_m,
        title: "Impact of UAV positions on the mean DL backhaul rate of the 3 UAVs (phase 0)"
            .into(),
    }
}

fn write_backhaul_csv(path: &Path, bh: &BackhaulRange) -> Result<()> {
    let mut rows: Vec<Vec<String>> = bh
        .points
        .iter()
        .map(|p| {
            vec![
                "candidate".into(),
                (p.uav + 1).to_string(),
                p.x.to_string(),
                p.y.to_string(),
                p.min_mbps.to_string(),
                p.max_mbps.to_string(),
            ]
        })
        .collect();
    for (kind, g, v) in [
        ("lowest", bh.lowest, bh.lowest_mbps),
        ("highest", bh.highest, bh.highest_mbps),
    ] {
        for (m, q) in g.iter().enumerate() {
            rows.push(vec![
                kind.into(),
                (m + 1).to_string(),
                q[0].to_string(),
                q[1].to_string(),
                v.to_string(),
                v.to_string(),
            ]);
        }
    }
    csv_rows(
        path,
        &["kind", "uav", "x", "y", "min_mbps", "max_mbps"],
        rows,
        &mut Vec::new(),
    )
}

/// Curves of `phases` laid back to back along x (iteration 1 = first of the first phase).
fn curves(
    report: &TrainReport,
    phases: std::ops::Range<usize>,
    title: &str,
    x_label: &str,
) -> RewardCurves {
    let offsets: Vec<usize> = phases
        .clone()
        .map(|p| report.iterations[phases.start..p].iter().sum())
        .collect();
    let series = report
        .methods
        .iter()
        .map(|m| {
            let mut s = CurveSeries {
                name: method_label(&m.method),
                x: Vec::new(),
                mean: Vec::new(),
                lo: Vec::new(),
                hi: Vec::new(),
            };
            for (k, p) in phases.clone().enumerate() {
                let c = &m.curves[p];
                s.x.extend((0..c.mean.len()).map(|i| (offsets[k] + i + 1) as f64));
                s.mean.extend(&c.mean);
                s.lo.extend(&c.lo);
                s.hi.extend(&c.hi);
            }
            s
        })
        .collect();
    let opt = phases
        .clone()
        .enumerate()
        .map(|(k, p)| {
            (
                offsets[k] as f64 + 1.0,
                (offsets[k] + report.iterations[p]) as f64,
                report.opt_reward[p],
            )
        })
        .collect();
    let phase_starts = if phases.len() > 1 {
        phases
            .clone()
            .enumerate()
            .map(|(k, p)| (offsets[k] as f64 + 1.0, format!("phase {p}")))
            .collect()
    } else {
        Vec::new()
    };
    RewardCurves {
        title: title.into(),
        x_label: x_label.into(),
        series,
        opt,
        phase_starts,
    }
}

fn method_label(name: &str) -> String {
    name.parse::<Method>()
        .map(|m| display_name(m).to_string())
        .unwrap_or_else(|_| name.to_string())
}

fn write_curves_csv(
    path: &Path,
    report: &TrainReport,
    phases: std::ops::Range<usize>,
) -> Result<()> {
    let mut rows = Vec::new();
    for m in &report.methods {
        let mut x = 0;
        for p in phases.clone() {
            let c = &m.curves[p];
            for i in 0..c.mean.len() {
                x += 1;
                rows.push(vec![
                    m.method.clone(),
                    p.to_string(),
                    i.to_string(),
                    x.to_string(),
                    reward6(c.mean[i]),
                    reward6(c.lo[i]),
                    reward6(c.hi[i]),
                    report.opt_reward[p].to_string(),
                ]);
            }
        }
    }
    csv_rows(
        path,
        &[
            "method",
            "phase",
            "iteration",
            "x",
            "mean",
            "lo",
            "hi",
            "opt_reward",
        ],
        rows,
        &mut Vec::new(),
    )
}

/// A reward in [0, 1] with 6 decimals: the curves files would double in size at full
/// precision without a visible difference; `train/train-report.json` keeps every digit.
fn reward6(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.6}")
    } else {
        String::new()
    }
}

fn validation_average(report: &TrainReport) -> GroupedBars {
    let phases: Vec<usize> = (1..report.opt_reward.len()).collect();
    GroupedBars {
        title: "Average reward in each validation phase (mean over seeds, 95 % interval)".into(),
        y_label: "average reward R".into(),
        groups: phases.iter().map(|p| format!("phase {p}")).collect(),
        series: report
            .methods
            .iter()
            .map(|m| {
                (
                    method_label(&m.method),
                    phases
                        .iter()
                        .map(|&p| Bar {
                            value: m.phases[p].average_mean,
                            lo: m.phases[p].average_lo,
                            hi: m.phases[p].average_hi,
                        })
                        .collect(),
                )
            })
            .collect(),
        reference: Some((
            "Opt".into(),
            phases.iter().map(|&p| report.opt_reward[p]).collect(),
        )),
        zoom: false,
        values: false,
    }
}

fn write_average_csv(path: &Path, report: &TrainReport) -> Result<()> {
    let mut rows = Vec::new();
    for p in 1..report.opt_reward.len() {
        for m in &report.methods {
            let s = &m.phases[p];
            rows.push(vec![
                p.to_string(),
                m.method.clone(),
                s.average_mean.to_string(),
                s.average_lo.to_string(),
                s.average_hi.to_string(),
                s.opt_reward.to_string(),
                (1.0 - s.average_mean / s.opt_reward).to_string(),
            ]);
        }
    }
    csv_rows(
        path,
        &[
            "phase",
            "method",
            "average_mean",
            "average_lo",
            "average_hi",
            "opt_reward",
            "gap_to_opt",
        ],
        rows,
        &mut Vec::new(),
    )
}

/// The four cases of Fig. 9 as (csv name, label, per-KPI bars in `Kpis::NAMES` order).
type KpiCase = (&'static str, &'static str, [Bar; 6]);

fn kpi_cases(t0: &PhaseTable, rl: &RlKpis) -> Vec<KpiCase> {
    let exact = |k: &Kpis| k.to_array().map(Bar::exact);
    let r = &t0.meta.reference;
    vec![
        ("seven_macro", "7 macro", exact(&r.seven_macro.mc)),
        ("six_macro", "6 macro, no UAV", exact(&r.six_macro.mc)),
        (
            "six_macro_3uav_decrl_ae_vas",
            "6 macro + 3 UAV DecRL-AE&VAS",
            std::array::from_fn(|k| rl.stat(k)),
        ),
        (
            "six_macro_3uav_opt",
            "6 macro + 3 UAV Opt",
            exact(&t0.meta.opt.kpi.mc),
        ),
    ]
}

fn kpi_figure(t0: &PhaseTable, rl: &RlKpis) -> (BarGrid, Vec<KpiCase>) {
    let cases = kpi_cases(t0, rl);
    // (KPI index in Kpis::NAMES, title, unit scale); drop rates are shown in %.
    let panels = [
        (2, "DL 5 % throughput", "Mbps", 1.0),
        (4, "DL 50 % throughput", "Mbps", 1.0),
        (0, "DL drop rate", "%", 100.0),
        (3, "UL 5 % throughput", "Mbps", 1.0),
        (5, "UL 50 % throughput", "Mbps", 1.0),
        (1, "UL drop rate", "%", 100.0),
    ];
    let panels = panels
        .iter()
        .map(|(k, title, unit, scale)| GroupedBars {
            title: (*title).into(),
            y_label: (*unit).into(),
            groups: vec![String::new()],
            series: cases
                .iter()
                .map(|c| {
                    (
                        c.1.to_string(),
                        vec![Bar {
                            value: c.2[*k].value * scale,
                            lo: c.2[*k].lo * scale,
                            hi: c.2[*k].hi * scale,
                        }],
                    )
                })
                .collect(),
            reference: None,
            zoom: false,
            values: true,
        })
        .collect();
    let grid = BarGrid { title: format!("MC-user KPIs, phase 0 (DecRL-AE&VAS: mean of {} seeds' final placements, 95 % interval)", rl.per_seed.len()), rows: 2, cols: 3, panels };
    (grid, cases)
}

fn write_kpi_csv(path: &Path, cases: &[KpiCase], t0: &PhaseTable, seeds: usize) -> Result<()> {
    let mut header = vec!["case".to_string()];
    for n in Kpis::NAMES {
        header.extend([n.to_string(), format!("{n}_lo"), format!("{n}_hi")]);
    }
    header.extend(["seeds".to_string(), "placement".to_string()]);
    let rows = cases
        .iter()
        .map(|(name, _, bars)| {
            let mut r = vec![name.to_string()];
            for b in bars {
                r.extend([b.value.to_string(), b.lo.to_string(), b.hi.to_string()]);
            }
            let (n, idx) = match *name {
                "six_macro_3uav_decrl_ae_vas" => (seeds.to_string(), String::new()),
                "six_macro_3uav_opt" => ("1".to_string(), t0.meta.opt.index.to_string()),
                _ => ("1".to_string(), String::new()),
            };
            r.extend([n, idx]);
            r
        })
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    csv_rows(path, &h, rows, &mut Vec::new())
}

// ---------------------------------------------------------------------------------------------
// Claims

fn stat(name: impl Into<String>, v: &[f64], unit: &str) -> Measured {
    let (lo, hi) = interval(v);
    let value = if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    };
    Measured {
        name: name.into(),
        value,
        lo,
        hi,
        unit: unit.into(),
    }
}

fn exact(name: impl Into<String>, v: f64, unit: &str) -> Measured {
    Measured {
        name: name.into(),
        value: v,
        lo: v,
        hi: v,
        unit: unit.into(),
    }
}

fn claims(
    tables: &[PhaseTable],
    report: &TrainReport,
    traces: &[Traces],
    rl: &RlKpis,
) -> Vec<Claim> {
    let t0 = &tables[0];
    vec![
        convergence(report, traces),
        validation_gap(report),
        ranking(traces, tables.len()),
        uav_gain(t0, rl),
        seven_macro_gap(t0, rl),
        rl_vs_opt(t0, rl),
    ]
}

fn trace(traces: &[Traces], m: Method) -> Option<&Traces> {
    traces.iter().find(|t| t.method == m)
}

/// First iteration (1-based) at which a seed's R reaches 95 % of Opt in phase 0, per seed.
fn reach_95(t: &Traces, opt: f64) -> Vec<Option<usize>> {
    t.reward
        .iter()
        .map(|ph| ph[0].iter().position(|r| *r >= 0.95 * opt).map(|i| i + 1))
        .collect()
}

fn convergence(report: &TrainReport, traces: &[Traces]) -> Claim {
    let opt = report.opt_reward[0];
    let mut numbers = Vec::new();
    let mut verdict = Verdict::NotMeasured;
    let mut headline = "DecRL-AE&VAS not trained".to_string();
    for m in [Method::DecrlAeVas, Method::Crl, Method::Irl] {
        let Some(t) = trace(traces, m) else { continue };
        let reach = reach_95(t, opt);
        let hit: Vec<f64> = reach.iter().flatten().map(|i| *i as f64).collect();
        let never = reach.iter().filter(|r| r.is_none()).count();
        let it = stat(
            format!(
                "{}: iterations to 95 % of Opt (seeds that reached it)",
                m.name()
            ),
            &hit,
            "iterations",
        );
        if m == Method::DecrlAeVas {
            verdict = if never == 0 && it.hi < 400.0 {
                Verdict::Holds
            } else if never < reach.len() && it.value < 400.0 {
                Verdict::Partly
            } else {
                Verdict::DoesNotHold
            };
            headline = format!(
                "{} iterations {} ({} of {} seeds reached 95 % of Opt)",
                fmt_number(it.value),
                interval_text(&it),
                reach.len() - never,
                reach.len()
            );
        }
        numbers.push(it);
        numbers.push(exact(
            format!("{}: seeds that never reached 95 % of Opt", m.name()),
            never as f64,
            "seeds",
        ));
    }
    let finals: Vec<f64> = trace(traces, Method::DecrlAeVas)
        .map(|t| {
            t.reward
                .iter()
                .map(|ph| ph[0].last().copied().unwrap_or(f64::NAN) / opt)
                .collect()
        })
        .unwrap_or_default();
    numbers.push(stat(
        "decrl-ae-vas: final reward / Opt, phase 0",
        &finals.iter().map(|x| x * 100.0).collect::<Vec<_>>(),
        "%",
    ));
    Claim {
        id: "convergence".into(),
        paper: "DecRL-AE&VAS converges and reaches a high reward value before 400 training iterations (Fig. 7); IRL does not converge within 1500.".into(),
        method: format!(
            "Phase 0 ({} iterations). Convergence = the first iteration whose global reward R reaches 95 % of Opt ({}); mean over the seeds that reached it, 95 % Student-t interval. \
             Holds if every seed reached it and the interval ends below 400; partly if some seeds did and the mean is below 400.",
            report.iterations[0],
            fmt_number(opt)
        ),
        verdict,
        headline,
        numbers,
    }
}

fn validation_gap(report: &TrainReport) -> Claim {
    let mut numbers = Vec::new();
    let mut verdict = Verdict::NotMeasured;
    let mut gaps = Vec::new();
    if let Some(m) = report
        .methods
        .iter()
        .find(|m| m.method == Method::DecrlAeVas.name())
    {
        let mut within = 0;
        let phases: Vec<_> = m.phases.iter().skip(1).collect();
        for s in &phases {
            let gap = |r: f64| 100.0 * (1.0 - r / s.opt_reward);
            numbers.push(Measured {
                name: format!("phase {}: gap of the average reward to Opt", s.phase),
                value: gap(s.average_mean),
                lo: gap(s.average_hi),
                hi: gap(s.average_lo),
                unit: "%".into(),
            });
            numbers.push(Measured {
                name: format!("phase {}: gap of the final reward to Opt", s.phase),
                value: gap(s.final_mean),
                lo: gap(s.final_hi),
                hi: gap(s.final_lo),
                unit: "%".into(),
            });
            if gap(s.average_mean) <= 6.0 {
                within += 1;
            }
            gaps.push(gap(s.average_mean));
        }
        verdict = match within {
            _ if phases.is_empty() => Verdict::NotMeasured,
            w if w == phases.len() => Verdict::Holds,
            0 => Verdict::DoesNotHold,
            _ => Verdict::Partly,
        };
    }
    Claim {
        id: "validation-gap".into(),
        paper: "DecRL-AE&VAS gives a reward only about 5 % to 6 % less than the global best solution in each validation phase (Fig. 8).".into(),
        method: "Per validation phase: 1 − (DecRL-AE&VAS reward) / (Opt reward), for the reward averaged over the phase's iterations (Fig. 8) and at its last iteration; mean over seeds with 95 % interval. \
                 Holds if the average-reward gap is at most 6 % in every validation phase, partly if in some."
            .into(),
        verdict,
        headline: match finite_range(gaps.iter().copied()) {
            Some((lo, hi)) => format!(
                "average-reward gap to Opt {} % to {} % over the {} validation phases",
                fmt_number(lo),
                fmt_number(hi),
                gaps.len()
            ),
            None => "no validation phase".into(),
        },
        numbers,
    }
}

/// The paper's methods in decreasing order of `avg`, e.g. "crl > decrl-ae-vas > irl".
fn order(avg: &BTreeMap<&str, f64>) -> String {
    let paper = [
        Method::DecrlAeVas,
        Method::Crl,
        Method::Irl,
        Method::DecrlRetrained,
    ];
    let mut v: Vec<(&str, f64)> = avg
        .iter()
        .filter(|(m, _)| paper.iter().any(|p| p.name() == **m))
        .map(|(m, a)| (*m, *a))
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    let names: Vec<&str> = v.iter().map(|x| x.0).collect();
    if names.is_empty() {
        "n/a".into()
    } else {
        names.join(" > ")
    }
}

fn ranking(traces: &[Traces], phases: usize) -> Claim {
    let mut numbers = Vec::new();
    let mut train_avg = BTreeMap::new();
    let mut val_avg = BTreeMap::new();
    for t in traces {
        let a = t.seed_averages(0..1);
        let m = stat(
            format!("{}: average reward, training phase", t.method.name()),
            &a,
            "-",
        );
        train_avg.insert(t.method.name(), m.value);
        numbers.push(m);
        if phases > 1 {
            let v = t.seed_averages(1..phases);
            let m = stat(
                format!("{}: average reward, validation phases", t.method.name()),
                &v,
                "-",
            );
            val_avg.insert(t.method.name(), m.value);
            numbers.push(m);
        }
    }
    let g = |map: &BTreeMap<&str, f64>, m: Method| map.get(m.name()).copied();
    let training_order = match (
        g(&train_avg, Method::DecrlAeVas),
        g(&train_avg, Method::Crl),
        g(&train_avg, Method::Irl),
    ) {
        (Some(d), Some(c), Some(i)) => Some(d > c && c > i),
        _ => None,
    };
    let validation_best = match (
        g(&val_avg, Method::DecrlAeVas),
        g(&val_avg, Method::Crl),
        g(&val_avg, Method::DecrlRetrained),
    ) {
        (Some(d), Some(c), Some(r)) => Some(d > c && d > r),
        _ => None,
    };
    let verdict = match (training_order, validation_best) {
        (Some(true), Some(true)) => Verdict::Holds,
        (Some(false), Some(false)) => Verdict::DoesNotHold,
        (None, _) | (_, None) => Verdict::NotMeasured,
        _ => Verdict::Partly,
    };
    Claim {
        id: "ranking".into(),
        paper: "Training phase: DecRL-AE&VAS above baseline CRL above baseline IRL (IRL performs poorly throughout). Validation phases: DecRL-AE&VAS best, above retrained DecRL and baseline CRL (Figs. 6-8).".into(),
        method: "Reward averaged over all iterations of the training phase, and over all iterations of the validation phases, per seed; mean over seeds with 95 % interval. \
                 Holds if both orders hold, partly if one does. Hill climbing and annealing are beyond the paper and do not enter the verdict."
            .into(),
        verdict,
        headline: format!(
            "training: {}; validation: {}",
            order(&train_avg),
            order(&val_avg)
        ),
        numbers,
    }
}

/// Relative change of each MC KPI from `base` to `x`, signed so that positive is better
/// (throughput up, drop down) [%]; NaN where the base is 0.
fn improvement(base: &Kpis, x: &Kpis) -> [f64; 6] {
    let (b, v) = (base.to_array(), x.to_array());
    std::array::from_fn(|k| {
        let better = if k < 2 { b[k] - v[k] } else { v[k] - b[k] };
        if b[k] == 0.0 {
            f64::NAN
        } else {
            100.0 * better / b[k]
        }
    })
}

fn kpi_label(k: usize) -> &'static str {
    [
        "DL drop rate",
        "UL drop rate",
        "DL 5 % throughput",
        "UL 5 % throughput",
        "DL 50 % throughput",
        "UL 50 % throughput",
    ][k]
}

fn uav_gain(t0: &PhaseTable, rl: &RlKpis) -> Claim {
    let six = &t0.meta.reference.six_macro.mc;
    let per_seed: Vec<[f64; 6]> = rl.per_seed.iter().map(|k| improvement(six, k)).collect();
    let mut numbers = Vec::new();
    let mut improved = 0;
    let mut means = Vec::new();
    for k in 0..6 {
        let v: Vec<f64> = per_seed
            .iter()
            .map(|a| a[k])
            .filter(|x| x.is_finite())
            .collect();
        let m = stat(
            format!("{}: improvement over 6 macro", kpi_label(k)),
            &v,
            "%",
        );
        if m.value > 0.0 {
            improved += 1;
        }
        if m.value.is_finite() {
            means.push(m.value);
        }
        numbers.push(m);
    }
    // The paper's "system performance" gain read as the mean of the six relative gains, per seed.
    let overall: Vec<f64> = per_seed
        .iter()
        .map(|a| {
            a.iter().filter(|x| x.is_finite()).sum::<f64>()
                / a.iter().filter(|x| x.is_finite()).count().max(1) as f64
        })
        .collect();
    let o = stat("mean of the six relative improvements", &overall, "%");
    let about_80 = (60.0..=100.0).contains(&o.value);
    let verdict = if means.is_empty() {
        Verdict::NotMeasured
    } else if improved == 6 && about_80 {
        Verdict::Holds
    } else if improved == 6 || about_80 {
        Verdict::Partly
    } else {
        Verdict::DoesNotHold
    };
    let headline = format!(
        "mean improvement {} % {}; {} of 6 KPIs improve",
        fmt_number(o.value),
        interval_text(&o),
        improved
    );
    numbers.push(o);
    Claim {
        id: "uav-gain".into(),
        paper: "Compared with 6 macro-BSs without UAV-BS, deploying 3 UAV-BSs with RL improves about 80 % system performance (5 %, 50 % throughput and drop rate) for MC users in both DL and UL (Fig. 9).".into(),
        method: "Phase 0, MC users, DecRL-AE&VAS's final placement per seed vs the 6-macro case: relative change of each KPI, signed so that positive is better (drop rates: relative reduction), \
                 mean over seeds with 95 % interval (n/a where the 6-macro value is 0). Holds if all six KPIs improve and their mean improvement is 80 % ± 20 pp; partly if only one of the two."
            .into(),
        verdict,
        headline,
        numbers,
    }
}

/// Difference of each MC KPI of `x` from `base`, signed so that positive is better:
/// throughputs in Mbps, drop rates in percentage points. Unlike `improvement` it stays
/// meaningful when the base is (near) 0, as the 7-macro drop rates are.
fn difference(base: &Kpis, x: &Kpis) -> [f64; 6] {
    let (b, v) = (base.to_array(), x.to_array());
    std::array::from_fn(|k| {
        if k < 2 {
            100.0 * (b[k] - v[k])
        } else {
            v[k] - b[k]
        }
    })
}

fn seven_macro_gap(t0: &PhaseTable, rl: &RlKpis) -> Claim {
    let seven = &t0.meta.reference.seven_macro.mc;
    let per_seed: Vec<[f64; 6]> = rl.per_seed.iter().map(|k| difference(seven, k)).collect();
    let mut numbers = Vec::new();
    let mut matches = 0;
    for k in 0..6 {
        let v: Vec<f64> = per_seed.iter().map(|a| a[k]).collect();
        let unit = if k < 2 { "pp" } else { "Mbps" };
        let m = stat(
            format!(
                "{}: DecRL-AE&VAS vs 7 macro (positive = better)",
                kpi_label(k)
            ),
            &v,
            unit,
        );
        // The paper: worse than 7 macros on every KPI except the UL 5 % throughput (k = 3).
        let expected_better = k == 3;
        if m.value.is_finite() && (m.value > 0.0) == expected_better {
            matches += 1;
        }
        numbers.push(m);
    }
    let verdict = match matches {
        6 => Verdict::Holds,
        0 => Verdict::DoesNotHold,
        _ => Verdict::Partly,
    };
    Claim {
        id: "seven-macro-gap".into(),
        paper: "3 UAV-BSs cannot give MC users the performance of the 7 macro-BSs before the disaster; the only exception is the UL 5 % throughput, which is better with 3 UAV-BSs (Fig. 9).".into(),
        method: "Phase 0, MC users, DecRL-AE&VAS's final placement per seed vs the 7-macro case: difference of each KPI (throughputs in Mbps, drop rates in percentage points), signed so that positive = better than 7 macro. \
                 Holds if the UL 5 % throughput is better and the five other KPIs are worse; partly if some of the six match."
            .into(),
        verdict,
        headline: format!(
            "{matches} of 6 KPIs as the paper says; UL 5 % throughput {} Mbps vs 7 macro",
            fmt_number(numbers[3].value)
        ),
        numbers,
    }
}

fn rl_vs_opt(t0: &PhaseTable, rl: &RlKpis) -> Claim {
    let opt = t0.meta.opt.kpi.mc.to_array();
    let mut numbers = Vec::new();
    let mut ok = 0;
    for (k, &o) in opt.iter().enumerate() {
        // Throughput gap in Mbps (Opt − RL); drop gap in percentage points (RL − Opt).
        let v: Vec<f64> = rl
            .per_seed
            .iter()
            .map(|x| x.to_array()[k])
            .map(|x| if k < 2 { 100.0 * (x - o) } else { o - x })
            .collect();
        let (unit, limit, what) = if k < 2 {
            ("pp", 3.0, "DecRL-AE&VAS minus Opt")
        } else {
            ("Mbps", 10.0, "Opt minus DecRL-AE&VAS")
        };
        let m = stat(format!("{}: {what}", kpi_label(k)), &v, unit);
        if m.value <= limit {
            ok += 1;
        }
        numbers.push(m);
    }
    // Relative throughput gaps, after the six absolute ones so that the headline's slices hold.
    for (k, &o) in opt.iter().enumerate().skip(2) {
        let v: Vec<f64> = rl
            .per_seed
            .iter()
            .map(|x| 100.0 * (o - x.to_array()[k]) / o)
            .filter(|x| x.is_finite())
            .collect();
        numbers.push(stat(
            format!("{}: (Opt minus DecRL-AE&VAS) / Opt", kpi_label(k)),
            &v,
            "%",
        ));
    }
    let verdict = match ok {
        6 => Verdict::Holds,
        0 => Verdict::DoesNotHold,
        _ => Verdict::Partly,
    };
    Claim {
        id: "rl-vs-opt".into(),
        paper: "DecRL-AE&VAS gives a throughput of about 10 Mbps and a drop rate only about 2 % to 3 % less than the global best solution (\"6 Macro-BSs with 3 UAV-BSs Opt\", Fig. 9).".into(),
        method: "Phase 0, MC users: Opt's KPI minus DecRL-AE&VAS's (final placement per seed) for the four throughputs [Mbps], and DecRL-AE&VAS's drop rate minus Opt's [percentage points]; \
                 mean over seeds with 95 % interval. Holds if every throughput gap is at most 10 Mbps and every drop gap at most 3 pp; partly if some are. \
                 The text of the paper does not give its absolute throughputs; where ours are far below 10 Mbps the absolute rule is weak, so the relative gaps are listed too (not in the verdict)."
            .into(),
        verdict,
        headline: format!(
            "throughput gaps up to {} Mbps, drop-rate gaps up to {} pp",
            fmt_number(worst(&numbers[2..6])),
            fmt_number(worst(&numbers[..2]))
        ),
        numbers,
    }
}

/// The largest mean among `numbers` (NaN if none is finite).
fn worst(numbers: &[Measured]) -> f64 {
    numbers
        .iter()
        .map(|m| m.value)
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::max)
}

// ---------------------------------------------------------------------------------------------
// Report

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

/// "[lo, hi]" of a measured number, "—" when it has no interval (one seed, exact values).
pub fn interval_text(m: &Measured) -> String {
    if m.lo == m.hi || !(m.lo.is_finite() && m.hi.is_finite()) {
        "—".to_string()
    } else {
        format!("[{}, {}]", fmt_number(m.lo), fmt_number(m.hi))
    }
}

/// The markdown line of a measured number; the integration test looks for exactly this.
pub fn number_line(m: &Measured) -> String {
    format!(
        "| {} | {} | {} | {} |",
        m.name,
        fmt_number(m.value),
        interval_text(m),
        m.unit
    )
}

/// The overview-table line of a claim; the integration test looks for exactly this.
pub fn claim_line(c: &Claim) -> String {
    format!("| [{0}](#{0}) | {1} | {2} |", c.id, c.headline, c.verdict)
}

fn report_markdown(s: &ReproduceSummary, tables: &[PhaseTable], report: &TrainReport) -> String {
    let mut o = String::new();
    let mut line = |t: &str| {
        o.push_str(t);
        o.push('\n');
    };
    line("# skyhaul reproduction of \"5G Network on Wings\", section V");
    line("");
    line(&format!(
        "Made by `{}` at commit `{}`.",
        s.command, s.git_commit
    ));
    line("");
    line("## Claims");
    line("");
    line("| claim | measured (95 % interval) | holds? |");
    line("|---|---|---|");
    for c in &s.claims {
        line(&claim_line(c));
    }
    for c in &s.claims {
        line("");
        line(&format!("### {}", c.id));
        line("");
        line(&format!("**Paper:** {}", c.paper));
        line("");
        line(&format!("**Measured:** {}", c.method));
        line("");
        line(&format!("**Holds:** {}", c.verdict));
        line("");
        line("| quantity | value | 95 % interval | unit |");
        line("|---|---|---|---|");
        for m in &c.numbers {
            line(&number_line(m));
        }
    }
    line("");
    line("## Opt and reference cases per phase");
    line("");
    line("| phase | Opt placement | Opt reward | DecRL-AE&VAS average reward | 6 macro DL drop | 7 macro DL drop | Opt DL drop |");
    line("|---|---|---|---|---|---|---|");
    let decrl = report
        .methods
        .iter()
        .find(|m| m.method == Method::DecrlAeVas.name());
    for t in tables {
        let m = &t.meta;
        let avg = decrl
            .map(|d| fmt_number(d.phases[m.phase].average_mean))
            .unwrap_or_default();
        line(&format!(
            "| {} | #{} | {} | {} | {} | {} | {} |",
            m.phase,
            m.opt.index,
            fmt_number(m.opt.reward),
            avg,
            fmt_number(m.reference.six_macro.mc.drop_dl),
            fmt_number(m.reference.seven_macro.mc.drop_dl),
            fmt_number(m.opt.kpi.mc.drop_dl)
        ));
    }
    line("");
    line("## Figures");
    line("");
    for (stem, what) in FIGURES {
        line(&format!(
            "- `figures/{stem}.svg` / `.png` / `.csv` — {what}"
        ));
        line(&format!("  ![{stem}](figures/{stem}.png)"));
    }
    line("");
    line("## This run");
    line("");
    line(&format!(
        "- scenario `{}`, hash `{}`",
        s.scenario_name, s.scenario_hash
    ));
    line(&format!(
        "- {} placements, {} phases, iterations per phase {:?}, {} seeds per method",
        s.placements, s.phases, s.iterations, s.seeds
    ));
    line(&format!(
        "- tables on backend `{}` ({})",
        s.backend, s.adapter
    ));
    for f in &s.fallbacks {
        line(&format!("- fallback: {f}"));
    }
    line(&format!("- command: `{}`", s.command));
    line(&format!("- git commit: `{}`", s.git_commit));
    line("");
    line("| stage | wall time [s] |");
    line("|---|---|");
    for st in &s.stages {
        line(&format!("| {} | {:.2} |", st.stage, st.seconds));
    }
    line(&format!(
        "| total | {:.2} |",
        s.stages.iter().map(|x| x.seconds).sum::<f64>()
    ));
    line("");
    line("Intervals are 95 % Student-t intervals of the mean over seeds. Every number above is also in `summary.json`; the per-phase summaries are in `train/<method>-summary.csv`.");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_with_four_significant_digits() {
        assert_eq!(fmt_number(0.85631), "0.8563");
        assert_eq!(fmt_number(123.456), "123.5");
        assert_eq!(fmt_number(-5.0), "-5");
        assert_eq!(fmt_number(-5.25), "-5.250");
        assert_eq!(fmt_number(0.0), "0");
        assert_eq!(fmt_number(f64::NAN), "n/a");
    }

    #[test]
    fn improvement_is_positive_when_better() {
        let base = Kpis::from_array([0.5, 0.4, 1.0, 2.0, 10.0, 0.0]);
        let x = Kpis::from_array([0.25, 0.4, 1.5, 1.0, 20.0, 3.0]);
        let v = improvement(&base, &x);
        assert_eq!(v[0], 50.0);
        assert_eq!(v[1], 0.0);
        assert_eq!(v[2], 50.0);
        assert_eq!(v[3], -50.0);
        assert_eq!(v[4], 100.0);
        assert!(v[5].is_nan());
    }

    #[test]
    fn command_names_every_option() {
        let o = ReproduceOptions::default();
        assert_eq!(
            o.command(),
            "skyhaul reproduce --scenario paper --seeds 10 --backend auto --out results"
        );
    }
}
