//! The table of one phase: one row of KPIs and rewards per placement (SPEC.md 8). A table
//! is a data file — every row as `phase{P}.csv` or `phase{P}.parquet`, or the K best rows as
//! `phase{P}-top.csv|parquet` — and `phase{P}.json`: Opt, reference cases, normalisation
//! bounds, reward weights, scenario hash, the data file's name, rows and SHA-256, backend,
//! timing. Every file is written through `io::write_atomic`, and every reader checks the data
//! file against its JSON (`verify`).
//!
//! - `columns`: the columns as functions of the number of UAVs, a row's CSV text, the CSV
//!   reader;
//! - `kpis`: pass 1's compact KPI rows, running column bounds and the KPI store (memory or a
//!   spill file);
//! - `sink`: pass 2, rows → CSV, Parquet or top-K with histograms, hashed as written;
//! - `parquet_file`: the Parquet schema, writer and reader;
//! - `verify`: the checks on read;
//! - `shard`: slices of the index space as shard files, and their merge.

pub mod columns;
pub mod kpis;
pub mod parquet_file;
pub mod shard;
pub mod sink;
pub mod verify;

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::{PerUav, MAX_UAVS, REGIONS};
use crate::placement::Placements;
use crate::reward::{rewards, Normalisation};
use crate::scenario::RewardWeights;
pub use columns::header_for;
pub use sink::{Histogram, Output};

/// One placement's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Placement index (SPEC.md 3).
    pub index: usize,
    /// UAV positions (x, y, z) [m].
    pub pos: PerUav<[f64; 3]>,
    pub kpi: PlacementKpis,
    /// Global reward R (eq. 9) [-].
    pub reward: f64,
    /// Local metrics M1..M3 of regions R1..R3 [-].
    pub m: [f64; REGIONS],
}

/// KPIs of a case without UAVs (SPEC.md 9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceKpis {
    pub mc: Kpis,
    pub region: [Kpis; REGIONS],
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

/// The format of a data file (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    Csv,
    Parquet,
}

impl Format {
    /// The file extension.
    pub fn ext(&self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
        }
    }
}

/// The data file a table's JSON describes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DataFile {
    /// Name in the JSON's folder.
    pub file: String,
    pub format: Format,
    /// Rows in the file: every placement, or K.
    pub rows: usize,
    /// Set when the file holds only the K best rows (`--top K`).
    pub top_k: Option<usize>,
    /// SHA-256 of the file (hex), checked by every reader.
    pub sha256: String,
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
    /// The exhaustive-search optimum: the row of highest global reward (the first on ties).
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
    /// Why the table has little or nothing to optimise (`degenerate::degeneracy` of the
    /// bounds and the weights), one sentence each; absent when it has something.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub degenerate: Vec<String>,
    /// With several arrival sequences (`traffic.seeds` > 1): the Opt under each alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic_spread: Option<TrafficSpread>,
}

/// How the Opt of a table with N > 1 arrival sequences fares under each one alone
/// (docs/TRAFFIC.md §T9): the spread of its reward is the share of arrival luck in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrafficSpread {
    /// The arrival streams, in sequence order.
    pub arrival_streams: Vec<u64>,
    /// The Opt's global reward under each sequence alone, with the table's normalisation
    /// (simulated on the CPU, f64). Their mean is the Opt's reward: eq. 9 is affine in the
    /// KPIs for fixed bounds.
    pub opt_reward: Vec<f64>,
    /// Mean and sample standard deviation of `opt_reward`.
    pub opt_reward_mean: f64,
    pub opt_reward_sd: f64,
    /// The Opt's MC-user KPIs under each sequence.
    pub opt_mc: Vec<Kpis>,
}

impl TrafficSpread {
    /// The spread of the Opt's per-sequence KPIs `runs` (streams from `first_stream` on)
    /// under the table's normalisation `norm` and weights `w`.
    pub fn of(
        first_stream: u64,
        runs: &[PlacementKpis],
        norm: &Normalisation,
        w: &RewardWeights,
    ) -> Self {
        let opt_reward: Vec<f64> = runs.iter().map(|k| rewards(k, norm, w).0).collect();
        let mean = crate::stats::mean(&opt_reward);
        let n = opt_reward.len();
        let var =
            opt_reward.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64;
        TrafficSpread {
            arrival_streams: (first_stream..).take(n).collect(),
            opt_reward_mean: mean,
            opt_reward_sd: var.sqrt(),
            opt_reward,
            opt_mc: runs.iter().map(|k| k.mc).collect(),
        }
    }
}

/// What `phase{P}.json` adds to `TableMeta`: the data file and how the table was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileMeta {
    /// UAVs per placement, which sets the columns (`columns::header_for`).
    #[serde(default)]
    pub uavs: usize,
    /// The weights of eq. 9 the rewards were computed with.
    #[serde(default)]
    pub reward_weights: RewardWeights,
    /// The data file (absent from the JSON of an older skyhaul: refused on read).
    #[serde(default)]
    pub data: Option<DataFile>,
    /// With `--top K`: histograms of every f64 column over all placements (`sink::BINS`
    /// bins each).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub histograms: Option<Vec<Histogram>>,
    /// How pass 1 held the KPI rows: "memory", "spill" (a temporary file), or "shards"
    /// (`skyhaul merge` of `shards` shards).
    #[serde(default)]
    pub kpi_store: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shards: Option<usize>,
    /// Peak resident memory of the process when the table was written (Linux `VmHWM`)
    /// [bytes].
    #[serde(default)]
    pub peak_rss_bytes: Option<u64>,
}

impl FileMeta {
    /// For a table of `uavs` UAVs, scenario weights `w`, whose rows pass 1 held in
    /// `kpi_store`.
    pub fn new(uavs: usize, w: &RewardWeights, kpi_store: &str) -> Self {
        FileMeta {
            uavs,
            reward_weights: w.clone(),
            data: None,
            histograms: None,
            kpi_store: kpi_store.into(),
            shards: None,
            peak_rss_bytes: None,
        }
    }

    /// The data file, or an error naming the JSON when it records none.
    pub fn data(&self, json: &Path) -> Result<&DataFile> {
        self.data.as_ref().ok_or_else(|| {
            Error::table(
                json,
                "records no data file and no checksum (written by an older skyhaul?); rebuild it with `skyhaul table`",
            )
        })
    }
}

/// All of `phase{P}.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableJson {
    #[serde(flatten)]
    pub meta: TableMeta,
    #[serde(flatten)]
    pub file: FileMeta,
}

/// A phase's table.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseTable {
    pub meta: TableMeta,
    /// Rows in index order.
    pub rows: Vec<TableRow>,
}

/// CSV path of phase `p` in `dir` (every row).
pub fn csv_path(dir: &Path, p: usize) -> PathBuf {
    dir.join(data_name(p, Output::Full(Format::Csv)))
}

/// JSON path of phase `p` in `dir`.
pub fn json_path(dir: &Path, p: usize) -> PathBuf {
    dir.join(format!("phase{p}.json"))
}

/// Name of phase `p`'s data file for `out`: `phase{P}.csv|parquet`, or
/// `phase{P}-top.csv|parquet` for the K best rows.
pub fn data_name(p: usize, out: Output) -> String {
    match out {
        Output::Full(f) => format!("phase{p}.{}", f.ext()),
        Output::Top(_, f) => format!("phase{p}-top.{}", f.ext()),
    }
}

/// Every UAV's candidate positions, which a placement index decodes into (SPEC.md 3: UAV1
/// slowest, the last UAV fastest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Positions {
    pub per_uav: Vec<Vec<[f64; 3]>>,
}

impl Positions {
    pub fn of(p: &Placements) -> Self {
        Positions {
            per_uav: p
                .per_uav
                .iter()
                .map(|c| c.iter().map(|c| c.pos.to_array()).collect())
                .collect(),
        }
    }

    /// Number of placements.
    pub fn len(&self) -> usize {
        self.per_uav.iter().map(Vec::len).product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The UAV positions of placement `index`.
    pub fn at(&self, index: usize) -> PerUav<[f64; 3]> {
        let mut out = PerUav::filled(self.per_uav.len(), [0.0; 3]);
        let mut i = index;
        for m in (0..self.per_uav.len()).rev() {
            let n = self.per_uav[m].len();
            out[m] = self.per_uav[m][i % n];
            i /= n;
        }
        out
    }
}

/// The table row of placement `index` with KPIs `kpi`: positions, reward and local metrics
/// (eq. 9 under `norm`).
pub fn row_of(
    index: usize,
    kpi: PlacementKpis,
    pos: &Positions,
    norm: &Normalisation,
    w: &RewardWeights,
) -> TableRow {
    let (reward, m) = rewards(&kpi, norm, w);
    TableRow {
        index,
        pos: pos.at(index),
        kpi,
        reward,
        m,
    }
}

/// Writes `json` as `phase{P}.json` into `dir`.
pub fn write_meta(dir: &Path, json: &TableJson) -> Result<()> {
    write_atomic(&json_path(dir, json.meta.phase), |w| {
        serde_json::to_writer_pretty(&mut *w, json)?;
        writeln!(w)
    })
}

/// SHA-256 (hex) of a file, read in blocks.
pub fn file_sha256(path: &Path) -> Result<String> {
    let what = || format!("reading {}", path.display());
    let mut f = crate::io::open_regular(path, "table")?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(|e| Error::io(what(), e))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(sink::hex(&h.finalize()))
}

impl PhaseTable {
    /// UAVs per placement.
    pub fn uavs(&self) -> usize {
        self.meta.opt.pos.len()
    }

    /// Writes the CSV of every row and `phase{P}.json` into `dir`, each atomically; returns
    /// the JSON written (with its data file).
    pub fn write(&self, dir: &Path, w: &RewardWeights) -> Result<TableJson> {
        let mut rows = self.rows.iter().cloned().map(Ok);
        let done = sink::write_rows(
            dir,
            self.meta.phase,
            Output::Full(Format::Csv),
            None,
            self.uavs(),
            &mut rows,
        )?;
        let mut file = FileMeta::new(self.uavs(), w, "memory");
        file.data = Some(done.data);
        file.peak_rss_bytes = peak_rss_bytes();
        let json = TableJson {
            meta: self.meta.clone(),
            file,
        };
        write_meta(dir, &json)?;
        Ok(json)
    }

    /// Reads phase `p` from `dir`, every row, checked (`verify`); with `expected_hash`,
    /// refuses a table made from another scenario. A top-K table is refused: its readers
    /// need every placement.
    pub fn read(dir: &Path, p: usize, expected_hash: Option<&str>) -> Result<Self> {
        let (t, file) = Self::read_any(dir, p, expected_hash)?;
        if let Some(k) = file.data.as_ref().and_then(|d| d.top_k) {
            return Err(Error::table(
                &json_path(dir, p),
                format!(
                    "holds the {k} best of {} placements only (`skyhaul table --top`); this needs every placement: rebuild it without --top",
                    t.meta.placements
                ),
            ));
        }
        Ok(t)
    }

    /// Reads phase `p` from `dir` as its data file holds it (every row, or the K best),
    /// checked: the data file's SHA-256 against the JSON, then every value, reward, the Opt
    /// row and the bounds (`verify::check_table`).
    pub fn read_any(dir: &Path, p: usize, expected_hash: Option<&str>) -> Result<(Self, FileMeta)> {
        let jp = json_path(dir, p);
        let text = crate::io::read_regular_to_string(&jp, "table JSON")?;
        let TableJson { meta, file } =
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
        if !(1..=MAX_UAVS).contains(&file.uavs) || meta.phase != p {
            return Err(Error::table(
                &jp,
                format!(
                    "holds phase {} of {} UAVs, expected phase {p} of 1 to {MAX_UAVS}",
                    meta.phase, file.uavs
                ),
            ));
        }
        let data = file.data(&jp)?.clone();
        let dp = dir.join(&data.file);
        if data.file.contains(['/', '\\']) {
            return Err(Error::table(
                &jp,
                format!("data file {:?} is not a plain name", data.file),
            ));
        }
        let sha = file_sha256(&dp)?;
        if sha != data.sha256 {
            return Err(Error::table(
                &dp,
                format!(
                    "SHA-256 {} does not match the {} that {} records: the file was changed, or belongs to another table; rebuild it with `skyhaul table`",
                    short(&sha),
                    short(&data.sha256),
                    jp.display()
                ),
            ));
        }
        let rows = match data.format {
            Format::Csv => {
                let f = std::io::BufReader::new(crate::io::open_regular(&dp, "table")?);
                let mut rd = csv::Reader::from_reader(f);
                columns::read_rows(&mut rd)
            }
            Format::Parquet => parquet_file::read_rows(crate::io::open_regular(&dp, "table")?),
        }
        .map_err(|e| Error::table(&dp, e))?;
        verify::check_table(&meta, &file, &data, &rows).map_err(|e| Error::table(&dp, e))?;
        Ok((PhaseTable { meta, rows }, file))
    }
}

/// Peak resident memory of this process so far (`VmHWM` of /proc/self/status) [bytes];
/// None where the kernel does not tell.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}
