//! `skyhaul study heights`: the best placement at each common UAV height beside the
//! mixed-height Opt, per access model (SPEC.md 4.1) and phase.
//!
//! For each access model and phase, the table of every mixed-height placement of the
//! scenario is streamed as `skyhaul table --top` streams it; its pass 2 shows the study
//! every row with the table's own reward (eq. 9 under its bounds), and the study keeps the
//! best placement with every UAV at one common height, at each height of `candidates.z_m`,
//! so that these rows compare with each other and with the table's Opt; beside them the
//! Opt, the best placement with every UAV at or below 20 m (the paper's heights) and the
//! best with a UAV higher up. In the tilt phases each common-height sub-grid is evaluated
//! again with the UAV downtilt as a candidate axis, scored under the same bounds.
//!
//! Why the downtilt axis only on the common-height sub-grids, and by default only in the
//! first phase studied: crossing it with every mixed-height placement multiplies a table by
//! (downtilts)^UAVs, 64 for four downtilts and three UAVs (110 million placements of
//! examples/scenarios/heights.toml, some 40 min of CPU time a table), while the common-height
//! sub-grids with the axis, every height together, are (downtilts)^UAVs / heights^(UAVs − 1)
//! of one table (0.79 there); docs/PERFORMANCE.md has the times.
//!
//! Memory: one table at a time as `table --top` holds it, then one sub-grid at a time, a
//! chunk of KPI rows each; the study keeps only the rows it reports. The tables are written
//! into the staging folder the caller gives (`study::heights`, which moves every file into
//! the output folder once all are made).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use crate::backend::cpu::global_candidates;
use crate::backend::{select_for, BackendChoice, Evaluator};
use crate::error::{Error, Result};
use crate::io::Staging;
use crate::link::{backhauls, Backhaul, Scratch};
use crate::mobility::phase_users;
use crate::oracle::check_phase;
use crate::oracle::stream::{best_under, stream_phase_watched, StreamOptions, CHUNK_ROWS};
use crate::phase::Phase;
use crate::placement::Placements;
use crate::reproduce::heights::{access_name, claim, is_low, HeightsCase};
use crate::reproduce::Claim;
use crate::reward::Normalisation;
use crate::scenario::{A2gEnvironment, Scenario, UavAccess};
use crate::table::{Format, Output, TableJson, TableRow};

/// Rows of each mixed-height table's data file: the Opt and the runners-up, for a reader
/// who wants more than the study's rows; the JSON beside it has the bounds every R uses.
pub const TABLE_TOP: usize = 10;

/// The downtilts `--tilt-deg` tries by default [deg]: the set, from the paper's 5°
/// to 60°, where a sector of 65° beamwidth reaches straight down.
pub const DEFAULT_TILTS: [f64; 4] = [5.0, 15.0, 30.0, 60.0];

/// One access model of the study: `propagation.uav_access` and, for `a2g`, its environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Access {
    pub model: UavAccess,
    pub env: A2gEnvironment,
}

impl Access {
    /// "36777" or "a2g-<environment>".
    pub fn name(&self) -> String {
        access_name(self.model, self.env)
    }

    /// `s` with this access model, checked.
    pub fn apply(&self, s: &Scenario) -> Result<Scenario> {
        let mut t = s.clone();
        t.propagation.uav_access = self.model;
        t.propagation.a2g_environment = self.env;
        t.validate()?;
        Ok(t)
    }
}

/// The access models of `--access` (`36777` and `a2g`, comma-separated, each once), `a2g`
/// in environment `env` (`--a2g-environment`).
pub fn parse_access(list: &str, env: &str) -> Result<Vec<Access>> {
    let env: A2gEnvironment = serde_json::from_value(serde_json::Value::String(env.into()))
        .map_err(|_| {
            Error::Invalid(format!(
                "--a2g-environment {env:?}: expected suburban, urban, dense_urban or highrise_urban"
            ))
        })?;
    let mut out: Vec<Access> = Vec::new();
    for name in list.split(',').map(str::trim) {
        let model = match name {
            "36777" => UavAccess::Tr36777,
            "a2g" => UavAccess::A2g,
            other => {
                return Err(Error::Invalid(format!(
                    "--access {other:?}: expected 36777 or a2g (comma-separated)"
                )))
            }
        };
        let a = Access { model, env };
        if out.contains(&a) {
            return Err(Error::Invalid(format!("--access names {name} twice")));
        }
        out.push(a);
    }
    Ok(out)
}

/// The downtilts of `--tilt-deg` [deg]: `none`, or ascending values in [-90, 90]
/// (`candidates.uavN.downtilt_deg`'s range), comma-separated.
pub fn parse_tilts(list: &str) -> Result<Vec<f64>> {
    if list.trim() == "none" {
        return Ok(Vec::new());
    }
    let bad = |why: &str| Error::Invalid(format!("--tilt-deg {list:?}: {why}"));
    let mut out: Vec<f64> = Vec::new();
    for t in list.split(',').map(str::trim) {
        let v: f64 = t
            .parse()
            .map_err(|_| bad(&format!("{t:?} is not a number")))?;
        if !(-90.0..=90.0).contains(&v) {
            return Err(bad(&format!("{t} is outside [-90, 90] deg")));
        }
        if out.last().is_some_and(|l| *l >= v) {
            return Err(bad("the downtilts must ascend"));
        }
        out.push(v);
    }
    Ok(out)
}

/// What `study_heights` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightsOptions {
    /// The scenario as the command line named it (for the record).
    pub scenario: String,
    pub access: Vec<Access>,
    /// Phases studied, ascending.
    pub phases: Vec<usize>,
    /// The downtilt axis [deg]; empty: none.
    pub tilts: Vec<f64>,
    /// The downtilt axis in every phase studied, not only the first.
    pub tilt_all_phases: bool,
    pub backend: BackendChoice,
    pub out: PathBuf,
    /// Bytes a table's pass 1 may keep in memory (`memory::keep_budget`); more spills.
    pub keep_bytes: u64,
}

impl HeightsOptions {
    /// The command line that runs these options.
    pub fn command(&self, s: &Scenario) -> String {
        let access: Vec<&str> = self
            .access
            .iter()
            .map(|a| match a.model {
                UavAccess::Tr36777 => "36777",
                UavAccess::A2g => "a2g",
            })
            .collect();
        let env = access_name(UavAccess::A2g, self.a2g_env());
        let tilts: Vec<String> = self.tilts.iter().map(|t| t.to_string()).collect();
        let phase = match self.phases.as_slice() {
            [p] if s.phases.count > 1 => format!(" --phase {p}"),
            _ => String::new(),
        };
        format!(
            "skyhaul study heights --scenario {} --backend {} --access {} --a2g-environment {} --tilt-deg {}{}{phase} --out {}",
            self.scenario,
            backend_name(self.backend),
            access.join(","),
            env.trim_start_matches("a2g-"),
            if tilts.is_empty() { "none".into() } else { tilts.join(",") },
            if self.tilt_all_phases { " --tilt-all-phases" } else { "" },
            self.out.display()
        )
    }

    fn a2g_env(&self) -> A2gEnvironment {
        self.access.first().map_or(A2gEnvironment::Urban, |a| a.env)
    }

    /// The phases whose common-height sub-grids get the downtilt axis: the first phase
    /// studied, or every one with `tilt_all_phases`; none without downtilts, or with shadow
    /// fading (`tilt_note`).
    pub fn tilt_phases(&self, s: &Scenario) -> Vec<usize> {
        if self.tilts.is_empty() || tilt_note(s).is_some() {
            return Vec::new();
        }
        let n = if self.tilt_all_phases {
            self.phases.len()
        } else {
            1
        };
        self.phases.iter().take(n).copied().collect()
    }
}

fn backend_name(b: BackendChoice) -> &'static str {
    match b {
        BackendChoice::Auto => "auto",
        BackendChoice::Gpu => "gpu",
        BackendChoice::Cpu => "cpu",
    }
}

/// Why the downtilt axis is left out, if it is: shadow-fading draws are keyed by candidate
/// index (DESIGN.md, "Model choices"), so a sub-grid of its own would not draw the table's
/// fading and its rows would not compare with the table's.
pub fn tilt_note(s: &Scenario) -> Option<String> {
    s.propagation.shadow_fading.then(|| {
        "the downtilt axis is left out: with shadow fading a sub-grid's draws are keyed by its own candidates, so its rows would not compare with the table's".to_string()
    })
}

/// The common-height sub-grid of `s` at height `h` [m] with every UAV trying the downtilts
/// `tilts` [deg] at each of its ground points: `s` with `candidates.z_m = [h]` and each
/// `candidates.uavN.downtilt_deg = tilts`, checked.
pub fn tilt_subgrid(s: &Scenario, h: f64, tilts: &[f64]) -> Result<Scenario> {
    let mut t = s.clone();
    t.candidates.z_m = vec![h];
    for g in &mut t.candidates.grids {
        g.downtilt_deg = Some(tilts.to_vec());
    }
    t.validate()?;
    Ok(t)
}

/// Every sub-grid the study evaluates in a tilt phase, one per height (for the memory
/// estimate, and to count placements).
pub fn tilt_subgrids(s: &Scenario, tilts: &[f64]) -> Result<Vec<Scenario>> {
    if tilts.is_empty() {
        return Ok(Vec::new());
    }
    s.candidates
        .z_m
        .iter()
        .map(|&h| tilt_subgrid(s, h, tilts))
        .collect()
}

/// Which placements a row of the study is the best of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowSet {
    /// Every UAV at one height (`height_m`), the scenario's downtilts.
    Common,
    /// Every UAV at one height, the downtilt a candidate axis.
    CommonTilted,
    /// Every placement of the table: its Opt.
    MixedOpt,
    /// Every UAV at or below 20 m (`reproduce::heights::LOW_MAX_M`).
    BestLow,
    /// At least one UAV above 20 m.
    BestHigh,
}

impl RowSet {
    /// The name in `heights.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            RowSet::Common => "common",
            RowSet::CommonTilted => "common_tilt_axis",
            RowSet::MixedOpt => "mixed_opt",
            RowSet::BestLow => "best_low",
            RowSet::BestHigh => "best_high",
        }
    }
}

/// One row of the study: the best placement of a set, in a table (access model, phase).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRow {
    pub access: String,
    pub phase: usize,
    pub set: RowSet,
    /// The common height [m] (Common, CommonTilted).
    pub height_m: Option<f64>,
    /// The placement's index in the table (None for a sub-grid's row: its index is the
    /// sub-grid's). `row.index` is whichever table's index it came from.
    pub index: Option<usize>,
    /// Positions, KPIs and R under the table's bounds.
    pub row: TableRow,
    /// Each UAV's downtilt [deg].
    pub tilts_deg: Vec<f64>,
    /// Each UAV's DL1 and UL1 backhaul SINR [linear] (0: a UAV without users).
    pub bh_sinr: Vec<(f64, f64)>,
}

/// What one table of the study was: its JSON (Opt, bounds, backend, time) and where the
/// study wrote it.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyTable {
    pub access: String,
    pub json: TableJson,
    /// Relative to the output folder.
    pub file: PathBuf,
    /// Seconds of the tilt sub-grids of this phase (0 outside the tilt phases).
    pub tilt_seconds: f64,
    /// Placements of those sub-grids.
    pub tilt_placements: usize,
}

/// The study's result: every row and table, the claim, the files.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightsStudy {
    pub command: String,
    pub scenario_name: String,
    pub scenario_hash: String,
    /// Placements of each mixed-height table.
    pub placements: usize,
    pub heights_m: Vec<f64>,
    pub uavs: usize,
    pub tilts_deg: Vec<f64>,
    pub tilt_phases: Vec<usize>,
    pub tilt_note: Option<String>,
    pub tables: Vec<StudyTable>,
    pub rows: Vec<StudyRow>,
    pub claim: Claim,
    /// Wall time of the whole study [s].
    pub seconds: f64,
    /// Final paths, in the order written.
    pub files: Vec<PathBuf>,
}

/// The folder of access model `access`'s tables, relative to the output folder.
pub fn tables_dir(access: &str) -> PathBuf {
    Path::new("tables").join(access)
}

/// The tables the study writes (data file and JSON of each), relative to its output folder.
pub fn table_files(opts: &HeightsOptions) -> Vec<PathBuf> {
    let top = Output::Top(TABLE_TOP, Format::Csv);
    let mut files = Vec::new();
    for a in &opts.access {
        let dir = tables_dir(&a.name());
        for &p in &opts.phases {
            files.push(dir.join(crate::table::data_name(p, top)));
            files.push(crate::table::json_path(&dir, p));
        }
    }
    files
}

/// Checks the options against `s` before any work: something to study, the phases exist,
/// every variant of the scenario (access model, sub-grid) is valid.
pub fn check(s: &Scenario, opts: &HeightsOptions) -> Result<()> {
    if opts.access.is_empty() || opts.phases.is_empty() {
        return Err(Error::Invalid(
            "no access model or no phase to study".into(),
        ));
    }
    for &p in &opts.phases {
        check_phase(s, p)?;
    }
    for a in &opts.access {
        tilt_subgrids(&a.apply(s)?, &opts.tilts)?;
    }
    Ok(())
}

/// Every table and row of the study of `s` (see the module doc), the tables written into
/// `staging`; the study (without its files) and the staged table files. `check` first.
pub fn compute(
    s: &Scenario,
    opts: &HeightsOptions,
    staging: &Staging,
) -> Result<(HeightsStudy, Vec<PathBuf>)> {
    let t0 = Instant::now();
    let backend = select_for(opts.backend, s)?;
    let bar = Bar::new(s, opts)?;
    let mut study = empty_study(s, opts);
    for a in &opts.access {
        let sa = a.apply(s)?;
        for &p in &opts.phases {
            let b = backend.as_ref();
            let (table, rows) = study_table(&sa, &a.name(), p, b, opts, staging, &bar)?;
            study.tables.push(table);
            study.rows.extend(rows);
        }
    }
    bar.pb.finish_and_clear();
    study.claim = claim(&cases(&study.rows), &s.candidates.z_m);
    study.seconds = t0.elapsed().as_secs_f64();
    let staged = study
        .tables
        .iter()
        .flat_map(|t| table_staged(t, staging))
        .collect();
    Ok((study, staged))
}

/// The study before its first table.
fn empty_study(s: &Scenario, opts: &HeightsOptions) -> HeightsStudy {
    HeightsStudy {
        command: opts.command(s),
        scenario_name: s.name.clone(),
        scenario_hash: s.model_hash(),
        placements: Placements::new(s).len(),
        heights_m: s.candidates.z_m.clone(),
        uavs: s.candidates.uavs(),
        tilts_deg: opts.tilts.clone(),
        tilt_phases: opts.tilt_phases(s),
        tilt_note: (!opts.tilts.is_empty()).then(|| tilt_note(s)).flatten(),
        tables: Vec::new(),
        rows: Vec::new(),
        claim: claim(&[], &s.candidates.z_m),
        seconds: 0.0,
        files: Vec::new(),
    }
}

/// The staged data file and JSON of a study table.
fn table_staged(t: &StudyTable, staging: &Staging) -> Vec<PathBuf> {
    let dir = staging
        .path()
        .join(t.file.parent().unwrap_or(Path::new("")));
    let data = t.json.file.data.as_ref().map(|d| dir.join(&d.file));
    data.into_iter()
        .chain([staging.path().join(&t.file)])
        .collect()
}

/// One progress bar over every placement the study evaluates.
struct Bar {
    pb: indicatif::ProgressBar,
    /// Placements finished before the current pass.
    base: AtomicU64,
}

impl Bar {
    fn new(s: &Scenario, opts: &HeightsOptions) -> Result<Self> {
        let n = Placements::new(s).len() as u64 * opts.phases.len() as u64;
        let tilt: u64 = tilt_subgrids(s, &opts.tilts)?
            .iter()
            .map(|g| Placements::new(g).len() as u64)
            .sum();
        let tilt = tilt * opts.tilt_phases(s).len() as u64;
        let total = (n + tilt) * opts.access.len() as u64;
        Ok(Bar {
            pb: crate::progress::bar(total, "heights"),
            base: AtomicU64::new(0),
        })
    }

    /// Runs `f` with a progress callback for a pass of `n` placements.
    fn pass<T>(&self, n: usize, f: impl FnOnce(&(dyn Fn(usize) + Sync)) -> Result<T>) -> Result<T> {
        let base = self.base.load(Ordering::Relaxed);
        let progress = |d: usize| self.pb.set_position(base + d as u64);
        let r = f(&progress);
        self.base.fetch_add(n as u64, Ordering::Relaxed);
        r
    }
}

/// The best rows of one table's pass 2 that the study keeps: per common height, every UAV
/// at or below 20 m, some UAV above.
struct Watch<'z> {
    heights: &'z [f64],
    common: Vec<Option<TableRow>>,
    low: Option<TableRow>,
    high: Option<TableRow>,
}

impl<'z> Watch<'z> {
    fn new(heights: &'z [f64]) -> Self {
        Watch {
            heights,
            common: vec![None; heights.len()],
            low: None,
            high: None,
        }
    }

    /// Shown each row in index order: keeps the first of highest reward of each set, as a
    /// table keeps its Opt.
    fn see(&mut self, r: &TableRow) {
        if let Some(i) = common_height(r).and_then(|h| self.heights.iter().position(|z| *z == h)) {
            keep(&mut self.common[i], r);
        }
        keep(
            if is_low(r) {
                &mut self.low
            } else {
                &mut self.high
            },
            r,
        );
    }
}

/// The height every UAV of `r` is at, if they share one [m].
fn common_height(r: &TableRow) -> Option<f64> {
    let z = r.pos.first()?[2];
    r.pos.iter().all(|p| p[2] == z).then_some(z)
}

/// `slot` becomes `r` when empty or when `r`'s reward is higher.
fn keep(slot: &mut Option<TableRow>, r: &TableRow) {
    if slot.as_ref().is_none_or(|b| r.reward > b.reward) {
        *slot = Some(r.clone());
    }
}

/// One table of the study (access model `access`, phase `phase` of `s`): streamed into the
/// staging folder, its rows, and in a tilt phase the sub-grids' rows.
fn study_table(
    s: &Scenario,
    access: &str,
    phase: usize,
    backend: &dyn Evaluator,
    opts: &HeightsOptions,
    staging: &Staging,
    bar: &Bar,
) -> Result<(StudyTable, Vec<StudyRow>)> {
    let rel = tables_dir(access);
    let (json, watch) = stream_watched(s, phase, backend, opts, &staging.path().join(&rel), bar)?;
    let mut rows = table_rows(s, access, phase, &watch, &json.meta.opt);
    let t0 = Instant::now();
    let mut tilt_placements = 0;
    if opts.tilt_phases(s).contains(&phase) {
        let (norm, auto) = (
            &json.meta.normalisation,
            opts.backend == BackendChoice::Auto,
        );
        for &h in &s.candidates.z_m {
            let (row, n) = tilted_row(s, access, phase, h, &opts.tilts, norm, backend, auto, bar)?;
            rows.push(row);
            tilt_placements += n;
        }
    }
    let table = StudyTable {
        access: access.to_string(),
        file: crate::table::json_path(&rel, phase),
        json,
        tilt_seconds: t0.elapsed().as_secs_f64(),
        tilt_placements,
    };
    Ok((table, rows))
}

/// Phase `phase`'s table of `s` streamed into `dir` (its top rows and JSON), with the rows
/// of pass 2 shown to a `Watch`.
fn stream_watched<'s>(
    s: &'s Scenario,
    phase: usize,
    backend: &dyn Evaluator,
    opts: &HeightsOptions,
    dir: &Path,
    bar: &Bar,
) -> Result<(TableJson, Watch<'s>)> {
    let auto = opts.backend == BackendChoice::Auto;
    let stream = StreamOptions {
        output: Output::Top(TABLE_TOP, Format::Csv),
        keep_bytes: opts.keep_bytes,
        chunk: CHUNK_ROWS,
    };
    let mut watch = Watch::new(&s.candidates.z_m);
    let json = bar.pass(Placements::new(s).len(), |progress| {
        let see = &mut |r: &TableRow| watch.see(r);
        stream_phase_watched(s, phase, backend, auto, &stream, dir, progress, see)
    })?;
    crate::interrupt::check()?;
    Ok((json, watch))
}

/// The rows `watch` kept of one table and its Opt `opt`, each with its downtilts and
/// backhaul SINRs (from the table's phase, built again: the table's own went with its pass 1).
fn table_rows(
    s: &Scenario,
    access: &str,
    phase: usize,
    watch: &Watch,
    opt: &TableRow,
) -> Vec<StudyRow> {
    let p = Placements::new(s);
    let ph = Phase::new(s, phase, &phase_users(s, phase), false, Some(&p));
    let mut sc = Scratch::default();
    let mut out = Vec::new();
    let mut add = |set: RowSet, height_m: Option<f64>, r: Option<&TableRow>| {
        if let Some(r) = r {
            let mut row = study_row(&ph, &p, access, phase, set, r, &mut sc);
            row.height_m = height_m;
            row.index = Some(r.index);
            out.push(row);
        }
    };
    for (h, r) in s.candidates.z_m.iter().zip(&watch.common) {
        add(RowSet::Common, Some(*h), r.as_ref());
    }
    add(RowSet::MixedOpt, None, Some(opt));
    add(RowSet::BestLow, None, watch.low.as_ref());
    add(RowSet::BestHigh, None, watch.high.as_ref());
    out
}

/// The study row of table row `r` of placements `p` in phase `ph`: its downtilts and its
/// UAVs' backhaul SINRs (`link::backhauls`, on the CPU).
fn study_row(
    ph: &Phase,
    p: &Placements,
    access: &str,
    phase: usize,
    set: RowSet,
    r: &TableRow,
    sc: &mut Scratch,
) -> StudyRow {
    let c = p.decode(r.index);
    let tilts_deg = (0..p.uavs()).map(|m| p.per_uav[m][c[m]].tilt_deg).collect();
    let bh = backhauls(ph, &global_candidates(p, r.index), sc);
    StudyRow {
        access: access.to_string(),
        phase,
        set,
        height_m: None,
        index: None,
        row: r.clone(),
        tilts_deg,
        bh_sinr: bh
            .iter()
            .map(|b: &Backhaul| (b.sinr_dl, b.sinr_ul))
            .collect(),
    }
}

/// The best placement of the common-height sub-grid at `h` [m] with the downtilt axis
/// `tilts`, under the table's bounds `norm`; and the sub-grid's placement count.
#[allow(clippy::too_many_arguments)]
fn tilted_row(
    s: &Scenario,
    access: &str,
    phase: usize,
    h: f64,
    tilts: &[f64],
    norm: &Normalisation,
    backend: &dyn Evaluator,
    auto: bool,
    bar: &Bar,
) -> Result<(StudyRow, usize)> {
    let sub = tilt_subgrid(s, h, tilts)?;
    let p = Placements::new(&sub);
    let ph = Phase::new(&sub, phase, &phase_users(&sub, phase), false, Some(&p));
    let (best, _) = bar.pass(p.len(), |progress| {
        best_under(
            &ph,
            &p,
            backend,
            auto,
            norm,
            &sub.reward,
            CHUNK_ROWS,
            progress,
        )
    })?;
    crate::interrupt::check()?;
    let set = RowSet::CommonTilted;
    let mut row = study_row(&ph, &p, access, phase, set, &best, &mut Scratch::default());
    row.height_m = Some(h);
    Ok((row, p.len()))
}

/// The claim's cases: per table, its Opt and its best placement with a UAV above 20 m.
fn cases(rows: &[StudyRow]) -> Vec<HeightsCase> {
    let of = |r: &StudyRow, set| r.set == set;
    rows.iter()
        .filter(|r| of(r, RowSet::MixedOpt))
        .map(|opt| HeightsCase {
            access: opt.access.clone(),
            phase: opt.phase,
            opt: opt.row.clone(),
            best_high: rows
                .iter()
                .find(|r| of(r, RowSet::BestHigh) && r.access == opt.access && r.phase == opt.phase)
                .map(|r| r.row.clone()),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn access_models_and_downtilts_parse_or_name_the_option() {
        let a = parse_access("36777, a2g", "urban").unwrap();
        assert_eq!(
            a.iter().map(Access::name).collect::<Vec<_>>(),
            ["36777", "a2g-urban"]
        );
        for (list, env, want) in [
            ("36777,foo", "urban", "--access \"foo\""),
            ("a2g", "rural", "--a2g-environment \"rural\""),
            ("a2g,a2g", "urban", "twice"),
        ] {
            let e = parse_access(list, env).unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
        assert_eq!(parse_tilts("5, 15,30").unwrap(), [5.0, 15.0, 30.0]);
        assert!(parse_tilts("none").unwrap().is_empty());
        for bad in ["5,5", "100", "x", "30,5"] {
            assert!(
                parse_tilts(bad)
                    .unwrap_err()
                    .to_string()
                    .contains("--tilt-deg"),
                "{bad}"
            );
        }
    }

    #[test]
    fn a_tilted_subgrid_is_one_height_with_the_downtilt_axis() {
        let s = Scenario::paper();
        let sub = tilt_subgrid(&s, 20.0, &[5.0, 30.0]).unwrap();
        let (full, part) = (Placements::new(&s), Placements::new(&sub));
        // 13, 13, 14 ground points; one height, two downtilts each.
        assert_eq!(part.counts().to_vec(), [26, 26, 28]);
        assert!(part.per_uav.iter().flatten().all(|c| c.pos.z == 20.0));
        // The ground points are the table's, in the table's order.
        let ground = |p: &Placements| -> Vec<(usize, usize)> {
            p.per_uav[0]
                .iter()
                .map(|c| (c.ix, c.iy))
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect()
        };
        assert_eq!(ground(&full), ground(&part));
    }

    #[test]
    fn the_watch_keeps_the_first_best_of_each_set() {
        use crate::layout::PerUav;
        let row = |index, z: [f64; 3], reward| TableRow {
            index,
            pos: PerUav::from_fn(3, |m| [0.0, 0.0, z[m]]),
            kpi: Default::default(),
            reward,
            m: [0.0; 3],
        };
        let z = [10.0, 20.0, 30.0];
        let mut w = Watch::new(&z);
        for r in [
            row(0, [10.0, 10.0, 10.0], 0.3),
            row(1, [10.0, 10.0, 10.0], 0.3),
            row(2, [20.0, 20.0, 20.0], 0.5),
            row(3, [10.0, 20.0, 30.0], 0.9),
            row(4, [30.0, 30.0, 30.0], 0.4),
            row(5, [20.0, 10.0, 20.0], 0.6),
        ] {
            w.see(&r);
        }
        let idx = |r: &Option<TableRow>| r.as_ref().map(|r| r.index);
        assert_eq!(
            w.common.iter().map(idx).collect::<Vec<_>>(),
            [Some(0), Some(2), Some(4)]
        );
        assert_eq!((idx(&w.low), idx(&w.high)), (Some(5), Some(3)));
    }
}
