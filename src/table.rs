//! The table of one phase: one row of KPIs and rewards per placement (SPEC.md 8), written as
//! `phase{P}.csv` plus `phase{P}.json` (Opt, reference cases, normalisation bounds, scenario
//! hash, backend, timing). Both are written through `io::write_atomic`, so a reader never
//! sees half a table.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::UAVS;
use crate::reward::Normalisation;

/// One placement's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Placement index (SPEC.md 3).
    pub index: usize,
    /// UAV positions (x, y, z) [m].
    pub pos: [[f64; 3]; UAVS],
    pub kpi: PlacementKpis,
    /// Global reward R (eq. 9) [-].
    pub reward: f64,
    /// Local metrics M1..M3 of regions R1..R3 [-].
    pub m: [f64; UAVS],
}

/// KPIs of a case without UAVs (SPEC.md 9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceKpis {
    pub mc: Kpis,
    pub region: [Kpis; UAVS],
    /// [Mbps]
    pub mean_dl_all: f64,
    pub mean_ul_all: f64,
}

/// The reference cases of a phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct References {
    /// All seven macro sites on.
    pub seven_macro: ReferenceKpis,
    /// Centre site off, no UAV.
    pub six_macro: ReferenceKpis,
}

/// What `phase{P}.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableMeta {
    pub skyhaul_version: String,
    pub scenario_name: String,
    /// `Scenario::model_hash` of the scenario that made the table.
    pub scenario_hash: String,
    pub phase: usize,
    pub placements: usize,
    /// The exhaustive-search optimum: the row of highest global reward.
    pub opt: TableRow,
    pub reference: References,
    pub normalisation: Normalisation,
    /// "cpu" or "gpu".
    pub backend: String,
    /// Adapter name for the GPU backend, "rayon (N threads, SIMD level)" for the CPU.
    pub adapter: String,
    /// Wall time of the evaluation of all placements [s].
    pub eval_seconds: f64,
    /// Set when a GPU run fell back to the CPU mid-run, with the reason.
    pub fallback: Option<String>,
}

/// A phase's table.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseTable {
    pub meta: TableMeta,
    /// Rows in index order.
    pub rows: Vec<TableRow>,
}

/// CSV path of phase `p` in `dir`.
pub fn csv_path(dir: &Path, p: usize) -> PathBuf {
    dir.join(format!("phase{p}.csv"))
}

/// JSON path of phase `p` in `dir`.
pub fn json_path(dir: &Path, p: usize) -> PathBuf {
    dir.join(format!("phase{p}.json"))
}

/// The CSV header.
pub fn header() -> Vec<String> {
    let mut h = vec!["index".to_string()];
    for m in 1..=UAVS {
        for a in ["x", "y", "z"] {
            h.push(format!("uav{m}_{a}"));
        }
    }
    h.extend(Kpis::NAMES.iter().map(|s| s.to_string()));
    for r in 1..=UAVS {
        h.extend(Kpis::NAMES.iter().map(|s| format!("r{r}_{s}")));
    }
    for kind in ["bh_dl", "bh_ul", "donor"] {
        h.extend((1..=UAVS).map(|m| format!("{kind}_{m}")));
    }
    h.extend(["mean_dl_all", "mean_ul_all", "reward", "m1", "m2", "m3"].map(String::from));
    h
}

fn record(r: &TableRow) -> Vec<String> {
    // `{}` on f64 prints the shortest string that parses back to the same value.
    let mut v = vec![r.index.to_string()];
    v.extend(r.pos.iter().flatten().map(|x| x.to_string()));
    v.extend(r.kpi.mc.to_array().iter().map(|x| x.to_string()));
    for k in &r.kpi.region {
        v.extend(k.to_array().iter().map(|x| x.to_string()));
    }
    v.extend(r.kpi.bh_dl.iter().map(|x| x.to_string()));
    v.extend(r.kpi.bh_ul.iter().map(|x| x.to_string()));
    v.extend(r.kpi.donor.iter().map(|x| x.to_string()));
    v.extend(
        [r.kpi.mean_dl_all, r.kpi.mean_ul_all, r.reward]
            .iter()
            .map(|x| x.to_string()),
    );
    v.extend(r.m.iter().map(|x| x.to_string()));
    v
}

fn parse_record(rec: &csv::StringRecord) -> std::result::Result<TableRow, String> {
    let f = |i: usize| -> std::result::Result<f64, String> {
        let s = rec.get(i).ok_or_else(|| format!("missing column {i}"))?;
        s.parse::<f64>()
            .map_err(|_| format!("column {} is not a number: {s:?}", header()[i]))
    };
    let kpis = |at: usize| -> std::result::Result<Kpis, String> {
        Ok(Kpis::from_array([
            f(at)?,
            f(at + 1)?,
            f(at + 2)?,
            f(at + 3)?,
            f(at + 4)?,
            f(at + 5)?,
        ]))
    };
    let index = rec
        .get(0)
        .unwrap_or("")
        .parse::<usize>()
        .map_err(|_| "bad index".to_string())?;
    let mut pos = [[0.0; 3]; UAVS];
    for (m, p) in pos.iter_mut().enumerate() {
        for (a, v) in p.iter_mut().enumerate() {
            *v = f(1 + 3 * m + a)?;
        }
    }
    let mc = kpis(10)?;
    let region = [kpis(16)?, kpis(22)?, kpis(28)?];
    let bh_dl = [f(34)?, f(35)?, f(36)?];
    let bh_ul = [f(37)?, f(38)?, f(39)?];
    let donor = [f(40)? as u32, f(41)? as u32, f(42)? as u32];
    let kpi = PlacementKpis {
        mc,
        region,
        bh_dl,
        bh_ul,
        donor,
        mean_dl_all: f(43)?,
        mean_ul_all: f(44)?,
    };
    Ok(TableRow {
        index,
        pos,
        kpi,
        reward: f(45)?,
        m: [f(46)?, f(47)?, f(48)?],
    })
}

impl PhaseTable {
    /// Writes `phase{P}.csv` and `phase{P}.json` into `dir`, each atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let p = self.meta.phase;
        write_atomic(&csv_path(dir, p), |w| {
            let mut c = csv::Writer::from_writer(w);
            c.write_record(header())?;
            for r in &self.rows {
                c.write_record(record(r))?;
            }
            c.flush()
        })?;
        write_atomic(&json_path(dir, p), |w| {
            serde_json::to_writer_pretty(&mut *w, &self.meta)?;
            writeln!(w)
        })
    }

    /// Reads phase `p` from `dir`. With `expected_hash`, refuses a table made from another
    /// scenario.
    pub fn read(dir: &Path, p: usize, expected_hash: Option<&str>) -> Result<Self> {
        let jp = json_path(dir, p);
        let text = std::fs::read_to_string(&jp)
            .map_err(|e| Error::io(format!("reading {}", jp.display()), e))?;
        let meta: TableMeta =
            serde_json::from_str(&text).map_err(|e| Error::table(&jp, e.to_string()))?;
        if let Some(h) = expected_hash {
            if meta.scenario_hash != h {
                return Err(Error::table(
                    &jp,
                    format!(
                        "made from a different scenario (hash {} here, {} expected); rebuild it with `skyhaul table`",
                        short(&meta.scenario_hash),
                        short(h)
                    ),
                ));
            }
        }
        let cp = csv_path(dir, p);
        let mut rd = csv::Reader::from_path(&cp).map_err(|e| Error::table(&cp, e.to_string()))?;
        let hdr = rd.headers().map_err(|e| Error::table(&cp, e.to_string()))?;
        if hdr.iter().collect::<Vec<_>>() != header() {
            return Err(Error::table(&cp, "unexpected columns"));
        }
        let mut rows = Vec::with_capacity(meta.placements);
        for (i, rec) in rd.records().enumerate() {
            let rec = rec.map_err(|e| Error::table(&cp, e.to_string()))?;
            let row =
                parse_record(&rec).map_err(|e| Error::table(&cp, format!("row {}: {e}", i + 1)))?;
            if row.index != i {
                return Err(Error::table(
                    &cp,
                    format!("row {} has index {}", i + 1, row.index),
                ));
            }
            rows.push(row);
        }
        if rows.len() != meta.placements {
            return Err(Error::table(
                &cp,
                format!("{} rows, {} expected", rows.len(), meta.placements),
            ));
        }
        Ok(PhaseTable { meta, rows })
    }
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_has_the_promised_columns() {
        let h = header();
        assert_eq!(h.len(), 49);
        assert_eq!(h[10], "drop_dl");
        assert_eq!(h[16], "r1_drop_dl");
        assert_eq!(h[34], "bh_dl_1");
        assert_eq!(h[40], "donor_1");
        assert_eq!(h[45], "reward");
    }
}
