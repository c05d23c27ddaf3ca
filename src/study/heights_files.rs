//! What `skyhaul study heights` writes and prints: `heights.csv` (every row of the study),
//! `heights.svg` and `heights.png` (R, backhaul SINR and the MC users' median throughputs of
//! the best placement against the common height), `heights.md` (the claim, a table per
//! access model and phase, the run) and `heights.json` (the claim and the run's facts), each
//! through `io::write_atomic`.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::heights::{HeightsStudy, RowSet, StudyRow, StudyTable};
use crate::error::Result;
use crate::io::{write_atomic, write_csv};
use crate::plots::heights::{HeightLine, HeightPanel, HeightsFigure};
use crate::reproduce::{claim_line, claim_markdown, fmt_number, Claim};

/// The study's own files in its output folder (the tables go below `tables/`).
pub const FILES: [&str; 5] = [
    "heights.csv",
    "heights.svg",
    "heights.png",
    "heights.md",
    "heights.json",
];

/// Where the path-loss model steps (SPEC.md 4.1: UMa up to 22.5 m, UMa-AV above) [m].
const STEP_M: f64 = crate::scenario::model_keys::UMA_MAX_UT_HEIGHT_M;

/// Writes every file of `FILES` into `dir`; returns their paths.
pub fn write(study: &HeightsStudy, dir: &Path) -> Result<Vec<PathBuf>> {
    let csv = dir.join(FILES[0]);
    write_csv(
        &csv,
        &header_refs(&header(study.uavs)),
        records(&study.rows),
    )?;
    let mut files = vec![csv];
    files.extend(crate::plots::render(&figure(study), &dir.join("heights"))?);
    let md = dir.join(FILES[3]);
    write_atomic(&md, |w| w.write_all(markdown(study).as_bytes()))?;
    let json = dir.join(FILES[4]);
    write_atomic(&json, |w| {
        serde_json::to_writer_pretty(&mut *w, &summary_json(study))?;
        writeln!(w)
    })?;
    files.extend([md, json]);
    Ok(files)
}

fn header_refs(h: &[String]) -> Vec<&str> {
    h.iter().map(String::as_str).collect()
}

/// The columns of `heights.csv` for `uavs` UAVs: what the row is, its R, each UAV's
/// position and downtilt, the MC users' KPIs, each UAV's backhaul rates, SINRs and donor,
/// the all-user means.
pub fn header(uavs: usize) -> Vec<String> {
    let mut h: Vec<String> = ["access", "phase", "set", "height_m", "index", "reward"]
        .map(String::from)
        .to_vec();
    for m in 1..=uavs {
        h.extend(["x", "y", "z", "tilt_deg"].map(|a| format!("uav{m}_{a}")));
    }
    h.extend(crate::kpi::Kpis::NAMES.map(String::from));
    for kind in ["bh_dl", "bh_ul", "bh_sinr_dl_db", "bh_sinr_ul_db", "donor"] {
        h.extend((1..=uavs).map(|m| format!("{kind}_{m}")));
    }
    h.extend(["mean_dl_all", "mean_ul_all"].map(String::from));
    h
}

/// A SINR in dB, empty for a UAV without users (SINR 0).
fn sinr_db(x: f64) -> String {
    if x > 0.0 {
        (10.0 * x.log10()).to_string()
    } else {
        String::new()
    }
}

/// The CSV fields of every row, in `header` order (`{}` on f64: the shortest text that
/// reads back to the same value, as the tables write).
fn records(rows: &[StudyRow]) -> Vec<Vec<String>> {
    rows.iter()
        .map(|s| {
            let (r, k) = (&s.row, &s.row.kpi);
            let opt = |v: Option<String>| v.unwrap_or_default();
            let mut v = vec![
                s.access.clone(),
                s.phase.to_string(),
                s.set.name().to_string(),
                opt(s.height_m.map(|h| h.to_string())),
                opt(s.index.map(|i| i.to_string())),
                r.reward.to_string(),
            ];
            for (p, t) in r.pos.iter().zip(&s.tilts_deg) {
                v.extend([p[0], p[1], p[2], *t].map(|x| x.to_string()));
            }
            v.extend(k.mc.to_array().map(|x| x.to_string()));
            v.extend(k.bh_dl.iter().chain(k.bh_ul.iter()).map(|x| x.to_string()));
            v.extend(s.bh_sinr.iter().map(|b| sinr_db(b.0)));
            v.extend(s.bh_sinr.iter().map(|b| sinr_db(b.1)));
            v.extend(k.donor.iter().map(|d| d.to_string()));
            v.extend([k.mean_dl_all, k.mean_ul_all].map(|x| x.to_string()));
            v
        })
        .collect()
}

/// The access models of the study, in the order studied.
fn accesses(study: &HeightsStudy) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for t in &study.tables {
        if !v.contains(&t.access) {
            v.push(t.access.clone());
        }
    }
    v
}

/// Mean backhaul DL SINR of a row's UAVs with users [dB]; NaN when none has any.
fn mean_sinr_db(r: &StudyRow) -> f64 {
    let served: Vec<f64> = r.bh_sinr.iter().map(|b| b.0).filter(|x| *x > 0.0).collect();
    10.0 * crate::stats::mean(&served).log10()
}

/// The quantities the figure shows per row of panels: title, y label, value of a row.
type Quantity = (&'static str, &'static str, fn(&StudyRow) -> f64);

const QUANTITIES: [Quantity; 4] = [
    ("R", "R (eq. 9, the table's bounds)", |r| r.row.reward),
    (
        "backhaul DL SINR",
        "mean over UAVs with users [dB]",
        mean_sinr_db,
    ),
    ("MC users' DL 50 % throughput", "[Mbps]", |r| {
        r.row.kpi.mc.dl_p50
    }),
    ("MC users' UL 50 % throughput", "[Mbps]", |r| {
        r.row.kpi.mc.ul_p50
    }),
];

/// The lines of one panel: per phase, the common-height rows of `set` of access `access`.
fn lines(study: &HeightsStudy, access: &str, q: &Quantity) -> Vec<HeightLine> {
    let mut out = Vec::new();
    for (set, dashed) in [(RowSet::Common, false), (RowSet::CommonTilted, true)] {
        for (i, t) in study
            .tables
            .iter()
            .filter(|t| t.access == access)
            .enumerate()
        {
            let phase = t.json.meta.phase;
            let points: Vec<(f64, f64)> = study
                .rows
                .iter()
                .filter(|r| r.access == access && r.phase == phase && r.set == set)
                .filter_map(|r| r.height_m.map(|h| (h, (q.2)(r))))
                .collect();
            if !points.is_empty() {
                let name = format!("phase {phase}");
                out.push(HeightLine {
                    name,
                    colour: i,
                    dashed,
                    points,
                });
            }
        }
    }
    out
}

/// The figure: a column per access model, a row per quantity.
pub fn figure(study: &HeightsStudy) -> HeightsFigure {
    let acc = accesses(study);
    let mut panels = Vec::new();
    for q in &QUANTITIES {
        for a in &acc {
            panels.push(HeightPanel {
                title: format!("{}, access {a}", q.0),
                y_label: q.1.to_string(),
                lines: lines(study, a, q),
            });
        }
    }
    let mut legend: Vec<(String, usize)> = study
        .tables
        .iter()
        .filter(|t| acc.first() == Some(&t.access))
        .enumerate()
        .map(|(i, t)| (format!("phase {}", t.json.meta.phase), i))
        .collect();
    if !study.tilt_phases.is_empty() {
        let tilts: Vec<String> = study.tilts_deg.iter().map(|t| fmt_number(*t)).collect();
        legend.push((
            format!("dashed: downtilt axis {{{}}}°", tilts.join(", ")),
            7,
        ));
    }
    HeightsFigure {
        title: format!(
            "{}: the best placement with every UAV at one height",
            study.scenario_name
        ),
        rows: QUANTITIES.len(),
        cols: acc.len(),
        panels,
        marks: vec![(STEP_M, "22.5 m: UMa-AV above".into())],
        legend,
        labelled: study.heights_m.clone(),
    }
}

/// "a / b / c" of per-UAV values.
fn per_uav(v: impl Iterator<Item = String>) -> String {
    v.collect::<Vec<_>>().join(" / ")
}

/// The markdown line of one row.
fn row_line(r: &StudyRow) -> String {
    let k = &r.row.kpi;
    let sinr = |x: f64| {
        if x > 0.0 {
            fmt_number(10.0 * x.log10())
        } else {
            "–".into()
        }
    };
    let pair = |a: f64, b: f64| format!("{} / {}", fmt_number(a), fmt_number(b));
    let cells = [
        r.set.name().to_string(),
        r.height_m.map_or("–".into(), fmt_number),
        per_uav(r.row.pos.iter().map(|p| fmt_number(p[2]))),
        per_uav(r.tilts_deg.iter().map(|t| fmt_number(*t))),
        fmt_number(r.row.reward),
        pair(100.0 * k.mc.drop_dl, 100.0 * k.mc.drop_ul),
        pair(k.mc.dl_p5, k.mc.ul_p5),
        pair(k.mc.dl_p50, k.mc.ul_p50),
        per_uav(k.bh_dl.iter().map(|x| fmt_number(*x))),
        per_uav(k.bh_ul.iter().map(|x| fmt_number(*x))),
        per_uav(r.bh_sinr.iter().map(|b| sinr(b.0))),
        per_uav(r.bh_sinr.iter().map(|b| sinr(b.1))),
    ];
    format!("| {} |", cells.join(" | "))
}

/// The table of one access model's phase.
fn phase_table(o: &mut String, study: &HeightsStudy, t: &StudyTable) {
    let m = &t.json.meta;
    let line = |o: &mut String, s: &str| {
        o.push_str(s);
        o.push('\n');
    };
    line(o, &format!("### {}, phase {}", t.access, m.phase));
    line(o, "");
    line(o, "| set | common height [m] | UAV heights [m] | downtilts [°] | R | DL / UL drop [%] | DL / UL 5 % [Mbps] | DL / UL 50 % [Mbps] | backhaul DL [Mbps] | backhaul UL [Mbps] | backhaul DL SINR [dB] | backhaul UL SINR [dB] |");
    line(o, &format!("|{}", "---|".repeat(12)));
    let order = [
        RowSet::Common,
        RowSet::CommonTilted,
        RowSet::MixedOpt,
        RowSet::BestLow,
        RowSet::BestHigh,
    ];
    for set in order {
        let rows = study
            .rows
            .iter()
            .filter(|r| r.access == t.access && r.phase == m.phase);
        for r in rows.filter(|r| r.set == set) {
            line(o, &row_line(r));
        }
    }
    line(o, "");
}

/// `heights.md`: the claim, a table per access model and phase, the run.
pub fn markdown(study: &HeightsStudy) -> String {
    let heights: Vec<String> = study.heights_m.iter().map(|z| fmt_number(*z)).collect();
    let mut o = format!(
        "# Heights study: {}\n\nMade by `{}`.\n\nScenario `{}`, hash `{}`: {} placements per table (heights {} m, each UAV at any of them), one table per access model and phase.\n\n",
        study.scenario_name,
        study.command,
        study.scenario_name,
        &study.scenario_hash[..12.min(study.scenario_hash.len())],
        study.placements,
        heights.join(", ")
    );
    o.push_str(READING);
    o.push_str(&tilt_text(study));
    o.push_str("## Claim\n\n| claim | measured | holds? |\n|---|---|---|\n");
    o.push_str(&claim_line(&study.claim, ""));
    o.push_str("\n\n");
    o.push_str(&claim_markdown(&study.claim, ""));
    o.push_str("\n## Per access model and phase\n\n");
    for t in &study.tables {
        phase_table(&mut o, study, t);
    }
    o.push_str("![heights](heights.png)\n\n");
    o.push_str(&run_text(study));
    o
}

/// How to read the tables of `heights.md`.
const READING: &str = "Each row is the best placement (highest R, the first on ties) of a set of one table: `common` every UAV at that height with the scenario's downtilts, `common_tilt_axis` every UAV at that height with the downtilt a candidate axis of each UAV, `mixed_opt` the table's Opt, `best_low` every UAV at or below 20 m, `best_high` some UAV above 20 m. \
Every R is eq. 9 under the bounds of the row's own table, the mixed-height table of its phase and access model (`tables/<access>/phase<P>.json`), so that the rows of a table compare; a `common_tilt_axis` row may exceed that table's range of R, its placements not being in the table. \
Drop rates and the 5 % / 50 % throughputs are the MC users' (end to end: a UAV user's rate is the lower of its access and its share of the backhaul); backhaul rates and SINRs are each UAV's DL1 / UL1 link to its donor, the SINRs from the CPU reference, \"–\" for a UAV without users.\n\n";

/// Which tables got the downtilt axis, or why none did.
fn tilt_text(study: &HeightsStudy) -> String {
    if let Some(n) = &study.tilt_note {
        return format!("Downtilt axis: {n}.\n\n");
    }
    if study.tilt_phases.is_empty() {
        return "Downtilt axis: not asked for (`--tilt-deg none`).\n\n".into();
    }
    let tilts: Vec<String> = study.tilts_deg.iter().map(|t| fmt_number(*t)).collect();
    format!(
        "Downtilt axis: {{{}}}° for every UAV on the common-height sub-grids of phase(s) {:?}, every access model (module doc of `src/study/heights.rs` and docs/PERFORMANCE.md: why not on the mixed-height tables).\n\n",
        tilts.join(", "),
        study.tilt_phases
    )
}

/// The run: every table's backend and times.
fn run_text(study: &HeightsStudy) -> String {
    let mut o = String::from("## This run\n\n| access | phase | placements | table [s] | backend | downtilt sub-grids: placements | [s] |\n|---|---|---|---|---|---|---|\n");
    for t in &study.tables {
        let m = &t.json.meta;
        o.push_str(&format!(
            "| {} | {} | {} | {:.2} | {} ({}){} | {} | {:.2} |\n",
            t.access,
            m.phase,
            m.placements,
            m.eval_seconds,
            m.backend,
            m.adapter,
            m.fallback
                .as_ref()
                .map_or(String::new(), |f| format!("; {f}")),
            t.tilt_placements,
            t.tilt_seconds
        ));
    }
    o.push_str(&format!("\nTotal: {:.1} s.\n", study.seconds));
    o
}

/// One table of `heights.json`.
#[derive(Debug, Serialize)]
struct TableEntry<'a> {
    access: &'a str,
    phase: usize,
    json: &'a Path,
    placements: usize,
    backend: &'a str,
    adapter: &'a str,
    fallback: Option<&'a str>,
    eval_seconds: f64,
    opt_index: usize,
    opt_reward: f64,
    tilt_placements: usize,
    tilt_seconds: f64,
}

/// `heights.json`: the run's facts and the claim (the rows are `heights.csv`).
#[derive(Debug, Serialize)]
struct SummaryJson<'a> {
    command: &'a str,
    scenario_name: &'a str,
    scenario_hash: &'a str,
    placements: usize,
    heights_m: &'a [f64],
    tilts_deg: &'a [f64],
    tilt_phases: &'a [usize],
    tilt_note: Option<&'a str>,
    seconds: f64,
    tables: Vec<TableEntry<'a>>,
    claim: &'a Claim,
}

fn summary_json(s: &HeightsStudy) -> SummaryJson<'_> {
    let tables = s
        .tables
        .iter()
        .map(|t| TableEntry {
            access: &t.access,
            phase: t.json.meta.phase,
            json: &t.file,
            placements: t.json.meta.placements,
            backend: &t.json.meta.backend,
            adapter: &t.json.meta.adapter,
            fallback: t.json.meta.fallback.as_deref(),
            eval_seconds: t.json.meta.eval_seconds,
            opt_index: t.json.meta.opt.index,
            opt_reward: t.json.meta.opt.reward,
            tilt_placements: t.tilt_placements,
            tilt_seconds: t.tilt_seconds,
        })
        .collect();
    SummaryJson {
        command: &s.command,
        scenario_name: &s.scenario_name,
        scenario_hash: &s.scenario_hash,
        placements: s.placements,
        heights_m: &s.heights_m,
        tilts_deg: &s.tilts_deg,
        tilt_phases: &s.tilt_phases,
        tilt_note: s.tilt_note.as_deref(),
        seconds: s.seconds,
        tables,
        claim: &s.claim,
    }
}

/// "a, b, c" heights of a row's UAVs [m].
fn heights_of(r: &StudyRow) -> String {
    r.row
        .pos
        .iter()
        .map(|p| fmt_number(p[2]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The rows of one table as printed: per set, R and the UAVs' heights.
fn table_summary(f: &mut fmt::Formatter<'_>, s: &HeightsStudy, t: &StudyTable) -> fmt::Result {
    let m = &t.json.meta;
    writeln!(
        f,
        "  {} phase {}: {} placements in {:.2} s on {} ({}); Opt #{} R {} with the UAVs at {} m",
        t.access,
        m.phase,
        m.placements,
        m.eval_seconds,
        m.backend,
        m.adapter,
        m.opt.index,
        fmt_number(m.opt.reward),
        m.opt
            .pos
            .iter()
            .map(|p| fmt_number(p[2]))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    let rows: Vec<&StudyRow> = s
        .rows
        .iter()
        .filter(|r| r.access == t.access && r.phase == m.phase)
        .collect();
    for (set, what) in [
        (RowSet::Common, "common height"),
        (RowSet::CommonTilted, "common height with the downtilt axis"),
    ] {
        let cells: Vec<String> = rows
            .iter()
            .filter(|r| r.set == set)
            .map(|r| {
                format!(
                    "{} m {}",
                    fmt_number(r.height_m.unwrap_or(f64::NAN)),
                    fmt_number(r.row.reward)
                )
            })
            .collect();
        if !cells.is_empty() {
            writeln!(f, "    R by {what}: {}", cells.join(" | "))?;
        }
    }
    if let Some(h) = rows.iter().find(|r| r.set == RowSet::BestHigh) {
        writeln!(
            f,
            "    best with a UAV above 20 m: #{} R {} with the UAVs at {} m",
            h.row.index,
            fmt_number(h.row.reward),
            heights_of(h)
        )?;
    }
    Ok(())
}

/// What `skyhaul study heights` prints.
impl fmt::Display for HeightsStudy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "heights study of {}: {} placements per table, heights {:?} m, {} tables in {:.1} s",
            self.scenario_name,
            self.placements,
            self.heights_m,
            self.tables.len(),
            self.seconds
        )?;
        if let Some(n) = &self.tilt_note {
            writeln!(f, "  note: {n}")?;
        }
        for t in &self.tables {
            table_summary(f, self, t)?;
        }
        writeln!(
            f,
            "claim {}: {} — {}",
            self.claim.id, self.claim.verdict, self.claim.headline
        )?;
        writeln!(f, "wrote {} files:", self.files.len())?;
        for p in &self.files {
            writeln!(f, "  {}", p.display())?;
        }
        Ok(())
    }
}
