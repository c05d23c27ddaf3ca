//! Shards: `table --shard i/N` evaluates slice i of N of a phase's index space and writes its
//! compact KPI rows (`kpis`) as `phase{P}-shard{i}-of-{N}.kpis` with
//! `phase{P}-shard{i}-of-{N}.json` (`ShardMeta`: scenario hash, phase, slice, the slice's
//! column bounds, what pass 2 needs — candidate positions, reward weights, reference cases —
//! and the rows file's SHA-256). The rewards need the bounds of every placement, so a shard
//! holds KPIs only; `merge` folds the shards' bounds in slice order and runs pass 2 over their
//! rows, giving exactly the table a single run gives.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::kpis::{record_len, ColumnBounds, RecordReader};
use super::sink::{hex, write_rows, HistogramSpec, Output};
use super::{
    row_of, write_meta, FileMeta, Positions, References, TableJson, TableMeta, TrafficSpread,
};
use crate::error::{Error, Result};
use crate::kpi::PlacementKpis;
use crate::layout::MAX_UAVS;
use crate::reward::Normalisation;
use crate::scenario::RewardWeights;

/// What a shard file records; `kind` is always `SHARD_KIND`.
pub const SHARD_KIND: &str = "skyhaul table shard";

/// Slice i of N of `n` placements: [⌊i·n/N⌋, ⌊(i + 1)·n/N⌋), consecutive indices so that
/// each shard's `Sweep` runs as in a single run, and the shards' rows concatenate in order.
pub fn slice(i: usize, shards: usize, n: usize) -> std::ops::Range<usize> {
    let at = |i: usize| ((i as u128 * n as u128) / shards as u128) as usize;
    at(i)..at(i + 1)
}

/// Parses `--shard i/N` (0 ≤ i < N).
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::Invalid(format!(
            "--shard {s:?}: expected i/N with 0 ≤ i < N, e.g. 0/4 (the first of four shards)"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Base name of shard i of N of phase p.
pub fn shard_name(phase: usize, i: usize, shards: usize) -> String {
    format!("phase{phase}-shard{i}-of-{shards}")
}

/// A shard's JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardMeta {
    pub kind: String,
    pub skyhaul_version: String,
    pub scenario_name: String,
    pub scenario_hash: String,
    pub phase: usize,
    /// Placements of the whole phase.
    pub placements: usize,
    /// This is shard `shard` of `shards`, placements `start..end`.
    pub shard: usize,
    pub shards: usize,
    pub start: usize,
    pub end: usize,
    pub uavs: usize,
    /// Bytes per row of the rows file (`kpis::record_len`).
    pub record_bytes: usize,
    /// Column bounds of this slice's rows.
    pub bounds: ColumnBounds,
    pub positions: Positions,
    pub reward_weights: RewardWeights,
    pub reference: References,
    pub backend: String,
    pub adapter: String,
    pub eval_seconds: f64,
    pub fallback: Option<String>,
    /// The rows file, in the JSON's folder, and its SHA-256.
    pub file: String,
    pub sha256: String,
    /// With several arrival sequences (`traffic.seeds` > 1), the scenario's TOML, from which
    /// `merge` simulates the merged table's Opt under each sequence (`TrafficSpread`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
}

/// What `merge` calls for a phase whose shards carry their scenario (several arrival
/// sequences): the scenario's TOML and model hash, the phase, the merged Opt's index and the
/// merged bounds give the Opt's spread (`oracle::stream::merged_spread`).
pub type SpreadFn<'a> =
    &'a dyn Fn(&str, &str, usize, usize, &Normalisation) -> Result<Option<TrafficSpread>>;

/// A shard read from disk: its JSON and where it lies.
#[derive(Debug, Clone)]
struct Shard {
    meta: ShardMeta,
    json: PathBuf,
}

impl Shard {
    fn rows_path(&self) -> PathBuf {
        self.json.with_file_name(&self.meta.file)
    }
}

/// The shard JSONs among `paths`: files as given, and every `*-shard*-of-*.json` of a
/// folder.
fn shard_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let rd = std::fs::read_dir(p)
                .map_err(|e| Error::io(format!("reading {}", p.display()), e))?;
            let mut found: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
                    name.contains("-shard") && name.ends_with(".json")
                })
                .collect();
            found.sort();
            out.extend(found);
        } else {
            out.push(p.clone());
        }
    }
    if out.is_empty() {
        return Err(Error::Invalid("merge: no shard given".into()));
    }
    Ok(out)
}

fn read_shard(json: &Path) -> Result<Shard> {
    let text = crate::io::read_regular_to_string(json, "shard JSON")?;
    let meta: ShardMeta = serde_json::from_str(&text)
        .map_err(|e| Error::table(json, format!("not a skyhaul table shard: {e}")))?;
    if meta.kind != SHARD_KIND {
        return Err(Error::table(json, "not a skyhaul table shard"));
    }
    let bad = |p: String| Err(Error::table(json, p));
    // Another version may evaluate differently: its rows are not this version's table.
    let ours = env!("CARGO_PKG_VERSION");
    if meta.skyhaul_version != ours {
        return bad(format!(
            "written by skyhaul {}, this is {ours}: recompute the shard with this version",
            meta.skyhaul_version
        ));
    }
    let uavs = meta.uavs;
    let known = (1..=MAX_UAVS).contains(&uavs) && meta.positions.per_uav.len() == uavs;
    if !known || meta.record_bytes != record_len(uavs) || !meta.bounds.well_formed(uavs) {
        return bad(format!(
            "rows of {uavs} UAVs, {} bytes each; this skyhaul reads 1 to {MAX_UAVS} UAVs, {} bytes each for {uavs}",
            meta.record_bytes,
            record_len(uavs.min(MAX_UAVS))
        ));
    }
    if meta.shards == 0 || meta.shard >= meta.shards {
        return bad(format!(
            "shard {}/{} is not a shard i/N with i < N",
            meta.shard, meta.shards
        ));
    }
    let want = slice(meta.shard, meta.shards, meta.placements);
    if (meta.start..meta.end) != want || meta.positions.len() != meta.placements {
        return bad(format!(
            "placements {}..{}, expected {}..{} for shard {}/{} of {} placements",
            meta.start, meta.end, want.start, want.end, meta.shard, meta.shards, meta.placements
        ));
    }
    if meta.file.contains(['/', '\\']) {
        return bad(format!("rows file {:?} is not a plain name", meta.file));
    }
    Ok(Shard {
        meta,
        json: json.to_path_buf(),
    })
}

/// Shard `i` of `n` of phase `phase` in `dir`, checked as `merge` checks it: its JSON reads
/// as a shard of that phase, slice and scenario (`scenario_hash`), and its rows file has the
/// length and the SHA-256 the JSON records. A resumed run (the Python driver) keeps a shard
/// that passes and recomputes one that does not; the JSON is written after its rows file, so
/// a shard cut off while being written never passes.
pub fn check_shard(
    dir: &Path,
    phase: usize,
    (i, n): (usize, usize),
    scenario_hash: &str,
) -> Result<ShardMeta> {
    let json = dir.join(format!("{}.json", shard_name(phase, i, n)));
    let s = read_shard(&json)?;
    let m = &s.meta;
    if m.scenario_hash != scenario_hash {
        return Err(Error::table(
            &json,
            format!(
                "a shard of another scenario (hash {}, expected {})",
                &m.scenario_hash[..m.scenario_hash.len().min(12)],
                &scenario_hash[..scenario_hash.len().min(12)]
            ),
        ));
    }
    if (m.phase, m.shard, m.shards) != (phase, i, n) {
        return Err(Error::table(
            &json,
            format!(
                "shard {}/{} of phase {}, expected {i}/{n} of phase {phase}",
                m.shard, m.shards, m.phase
            ),
        ));
    }
    let path = s.rows_path();
    let what = || format!("reading {}", path.display());
    let f = crate::io::open_regular(&path, "shard rows")?;
    let rows = m.end - m.start;
    let len = f.metadata().map_err(|e| Error::io(what(), e))?.len();
    let record = m.record_bytes;
    if len != (rows * record) as u64 {
        return Err(Error::table(
            &path,
            format!("{len} bytes, expected {rows} rows of {record} bytes"),
        ));
    }
    let mut r = HashingReader {
        r: BufReader::with_capacity(1 << 20, f),
        hash: Sha256::new(),
    };
    std::io::copy(&mut r, &mut std::io::sink()).map_err(|e| Error::io(what(), e))?;
    let sha = hex(&r.hash.finalize());
    if sha != m.sha256 {
        return Err(Error::table(
            &path,
            format!(
                "SHA-256 {} does not match the {} that {} records",
                &sha[..12],
                &m.sha256[..m.sha256.len().min(12)],
                json.display()
            ),
        ));
    }
    Ok(s.meta)
}

/// The shards of each phase, checked to form whole phases of one scenario: one hash, every
/// shard i of N present once per phase, each of the same N and placement count.
fn group(shards: Vec<Shard>) -> Result<BTreeMap<usize, Vec<Shard>>> {
    let first = shards[0].clone();
    let mut by_phase: BTreeMap<usize, Vec<Shard>> = BTreeMap::new();
    for s in shards {
        if s.meta.scenario_hash != first.meta.scenario_hash {
            return Err(Error::table(
                &s.json,
                format!(
                    "a shard of another scenario (hash {}, while {} has {}): every shard of a merge must come from one scenario",
                    &s.meta.scenario_hash[..s.meta.scenario_hash.len().min(12)],
                    first.json.display(),
                    &first.meta.scenario_hash[..first.meta.scenario_hash.len().min(12)]
                ),
            ));
        }
        by_phase.entry(s.meta.phase).or_default().push(s);
    }
    for (phase, list) in by_phase.iter_mut() {
        let n = list[0].meta.shards;
        if let Some(o) = list
            .iter()
            .find(|s| s.meta.shards != n || s.meta.placements != list[0].meta.placements)
        {
            return Err(Error::table(
                &o.json,
                format!(
                    "shard {}/{} of {} placements, while {} is a shard of {n} over {} placements (phase {phase})",
                    o.meta.shard,
                    o.meta.shards,
                    o.meta.placements,
                    list[0].json.display(),
                    list[0].meta.placements
                ),
            ));
        }
        list.sort_by_key(|s| s.meta.shard);
        for w in list.windows(2) {
            if w[0].meta.shard == w[1].meta.shard {
                return Err(Error::table(
                    &w[1].json,
                    format!(
                        "shard {}/{n} of phase {phase} given twice (also {})",
                        w[1].meta.shard,
                        w[0].json.display()
                    ),
                ));
            }
        }
        let have: Vec<usize> = list.iter().map(|s| s.meta.shard).collect();
        if let Some(gone) = (0..n).find(|i| !have.contains(i)) {
            return Err(Error::Invalid(format!(
                "merge: shard {gone}/{n} of phase {phase} is missing (have {})",
                have.iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    Ok(by_phase)
}

/// `r` with a SHA-256 of every byte read through it.
struct HashingReader<R: Read> {
    r: R,
    hash: Sha256,
}

impl<R: Read> Read for HashingReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.r.read(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
}

/// The rows of a phase's shards in index order, each shard's file checked against its
/// SHA-256 once read, every row's values checked, and the bounds of the rows checked against
/// those the shards record once the last row is in: an error ends the iteration, and the
/// data file being written is dropped.
struct ShardRows<'a> {
    shards: &'a [Shard],
    at: usize,
    reader: Option<RecordReader<HashingReader<BufReader<File>>>>,
    bounds: ColumnBounds,
    recorded: ColumnBounds,
    /// The bounds of the rows of the shard being read, against those its JSON records.
    shard_bounds: ColumnBounds,
    index: usize,
    failed: bool,
}

impl ShardRows<'_> {
    fn open(&mut self) -> Result<()> {
        let s = &self.shards[self.at];
        let path = s.rows_path();
        let what = || format!("reading {}", path.display());
        let f = crate::io::open_regular(&path, "shard rows")?;
        let rows = s.meta.end - s.meta.start;
        let len = f.metadata().map_err(|e| Error::io(what(), e))?.len();
        let record = s.meta.record_bytes;
        if len != (rows * record) as u64 {
            return Err(Error::table(
                &path,
                format!("{len} bytes, expected {rows} rows of {record} bytes"),
            ));
        }
        let r = HashingReader {
            r: BufReader::with_capacity(1 << 20, f),
            hash: Sha256::new(),
        };
        self.reader = Some(RecordReader::new(r, rows, s.meta.uavs));
        self.shard_bounds = ColumnBounds::new(s.meta.uavs);
        Ok(())
    }

    fn finish_shard(&mut self) -> Result<()> {
        let s = &self.shards[self.at];
        let r = self.reader.take().expect("open").into_inner();
        let sha = hex(&r.hash.finalize());
        if sha != s.meta.sha256 {
            return Err(Error::table(
                &s.rows_path(),
                format!(
                    "SHA-256 {} does not match the {} that {} records: the file was changed or belongs to another shard",
                    &sha[..12],
                    &s.meta.sha256[..s.meta.sha256.len().min(12)],
                    s.json.display()
                ),
            ));
        }
        if self.shard_bounds != s.meta.bounds {
            return Err(Error::table(
                &s.json,
                "the column bounds it records are not those of its rows file: the JSON was changed",
            ));
        }
        self.at += 1;
        if self.at == self.shards.len() && self.bounds != self.recorded {
            return Err(Error::Invalid(format!(
                "merge: the column bounds the shards of phase {} record are not those of their rows",
                s.meta.phase
            )));
        }
        Ok(())
    }

    fn step(&mut self) -> Option<Result<PlacementKpis>> {
        loop {
            if self.at == self.shards.len() {
                return None;
            }
            if self.reader.is_none() {
                if let Err(e) = self.open() {
                    return Some(Err(e));
                }
            }
            match self.reader.as_mut().expect("open").next() {
                Some(Ok(k)) => {
                    let s = &self.shards[self.at];
                    if let Err(e) = super::verify::check_kpis(&k) {
                        let p = s.rows_path();
                        return Some(Err(Error::table(
                            &p,
                            format!("placement {}: {e}", self.index),
                        )));
                    }
                    self.bounds.update(std::slice::from_ref(&k));
                    self.shard_bounds.update(std::slice::from_ref(&k));
                    self.index += 1;
                    return Some(Ok(k));
                }
                Some(Err(e)) => {
                    let p = self.shards[self.at].rows_path();
                    return Some(Err(Error::io(format!("reading {}", p.display()), e)));
                }
                None => {
                    if let Err(e) = self.finish_shard() {
                        return Some(Err(e));
                    }
                }
            }
        }
    }
}

impl Iterator for ShardRows<'_> {
    type Item = Result<PlacementKpis>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let r = self.step();
        self.failed = matches!(r, Some(Err(_)));
        r
    }
}

/// Merges the shards among `paths` (shard JSONs, or folders holding them) into one table per
/// phase in `out`, as `table` would have written it with `output` (`None`: `--format auto`
/// for the table's size); returns the JSONs written. Refuses shards of different scenarios,
/// a missing or a repeated shard, and shards whose files do not match their JSON.
pub fn merge(
    paths: &[PathBuf],
    out: &Path,
    output: impl Fn(usize) -> Result<Output>,
    spread: SpreadFn,
) -> Result<Vec<TableJson>> {
    let shards = shard_files(paths)?
        .iter()
        .map(|p| read_shard(p))
        .collect::<Result<Vec<_>>>()?;
    let by_phase = group(shards)?;
    // Every phase's output (and its memory) is checked before any is written.
    let outputs = by_phase
        .iter()
        .map(|(_, list)| output(list[0].meta.placements))
        .collect::<Result<Vec<_>>>()?;
    // A merge refused half-way (a shard's file not matching its JSON) leaves no folder it
    // created behind.
    let existed = out.exists();
    let mut written = Vec::new();
    for ((phase, list), output) in by_phase.iter().zip(outputs) {
        match merge_phase(*phase, list, out, output, spread) {
            Ok(j) => written.push(j),
            Err(e) => {
                if !existed && written.is_empty() {
                    let _ = std::fs::remove_dir(out);
                }
                return Err(e);
            }
        }
    }
    Ok(written)
}

fn merge_phase(
    phase: usize,
    list: &[Shard],
    out: &Path,
    output: Output,
    spread: SpreadFn,
) -> Result<TableJson> {
    let m0 = &list[0].meta;
    let mut bounds = ColumnBounds::new(m0.uavs);
    for s in list {
        bounds.merge(&s.meta.bounds);
    }
    let norm = bounds.normalisation();
    let mut kpis = ShardRows {
        shards: list,
        at: 0,
        reader: None,
        bounds: ColumnBounds::new(m0.uavs),
        recorded: bounds.clone(),
        shard_bounds: ColumnBounds::new(m0.uavs),
        index: 0,
        failed: false,
    };
    let (pos, w) = (&m0.positions, &m0.reward_weights);
    let mut index = 0;
    let mut rows = std::iter::from_fn(|| {
        let k = kpis.next()?;
        let r = k.map(|k| row_of(index, k, pos, &norm, w));
        index += 1;
        Some(r)
    });
    let hist = HistogramSpec {
        bounds: &bounds,
        weights: w,
    };
    let done = write_rows(out, phase, output, Some(hist), m0.uavs, &mut rows)?;
    let join = |f: &dyn Fn(&ShardMeta) -> &str| {
        let mut v: Vec<&str> = list.iter().map(|s| f(&s.meta)).collect();
        v.dedup();
        v.join("; ")
    };
    let fallbacks: Vec<String> = list
        .iter()
        .filter_map(|s| {
            s.meta
                .fallback
                .as_ref()
                .map(|f| format!("shard {}: {f}", s.meta.shard))
        })
        .collect();
    let degenerate = crate::degenerate::notes(&norm, w);
    let traffic_spread = match &m0.scenario {
        Some(toml) => spread(toml, &m0.scenario_hash, phase, done.opt.index, &norm)?,
        None => None,
    };
    let meta = TableMeta {
        skyhaul_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario_name: m0.scenario_name.clone(),
        scenario_hash: m0.scenario_hash.clone(),
        phase,
        placements: m0.placements,
        opt: done.opt,
        reference: m0.reference.clone(),
        normalisation: norm,
        backend: join(&|m| &m.backend),
        adapter: join(&|m| &m.adapter),
        eval_seconds: list.iter().map(|s| s.meta.eval_seconds).sum(),
        fallback: (!fallbacks.is_empty()).then(|| fallbacks.join("; ")),
        degenerate,
        traffic_spread,
    };
    let mut file = FileMeta::new(m0.uavs, w, "shards");
    file.data = Some(done.data);
    file.histograms = done.histograms;
    file.shards = Some(list.len());
    file.peak_rss_bytes = super::peak_rss_bytes();
    let json = TableJson { meta, file };
    write_meta(out, &json)?;
    Ok(json)
}
