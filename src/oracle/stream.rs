//! A table made in bounded memory (SPEC.md 8; eq. 9's min-max needs every placement's KPIs
//! before the first reward, so two passes):
//!
//! 1. Pass 1 evaluates the placements `CHUNK_ROWS` at a time in index order, folds each chunk
//!    into the running column bounds and hands it to the KPI store: memory when every row
//!    fits the budget, else a spill file of compact rows in the output folder.
//! 2. Pass 2 reads the store back row by row, computes reward and local metrics under the
//!    final bounds, and writes the data file as it goes (`table::sink`), tracking Opt.
//!
//! Peak memory: the phase's gains, one chunk of KPIs, the writer's buffers (and with
//! `--top K`, K rows), plus the store when it is kept in memory. A shard (`shard_phase`) is
//! pass 1 over its slice, its rows written to the shard's file instead of a store.
//! `stream_phase_watched` shows pass 2's rows to its caller as they go by; `best_under` is
//! pass 1 alone, each chunk scored under another table's bounds and dropped (the best of
//! placements that table does not hold).

use std::ops::Range;
use std::path::Path;
use std::time::Instant;

use super::{check_phase, references, table_meta, with_fallback, Evaluated};
use crate::backend::Evaluator;
use crate::error::{Error, Result};
use crate::kpi::PlacementKpis;
use crate::mobility::phase_users;
use crate::phase::Phase;
use crate::placement::Placements;
use crate::reward::Normalisation;
use crate::scenario::RewardWeights;
use crate::scenario::Scenario;
use crate::table::kpis::{encode, record_len, ColumnBounds, KpiStore};
use crate::table::shard::{shard_name, slice, ShardMeta, SHARD_KIND};
use crate::table::sink::{write_hashed, write_rows, HistogramSpec, Output};
use crate::table::{peak_rss_bytes, row_of, write_meta, FileMeta, Positions, TableJson, TableRow};

/// Placements per evaluation chunk: 2¹⁸ rows of KPIs are 71 MB, and a chunk is hundreds of
/// the CPU backend's rayon tasks, so the threads finish a chunk nearly together.
pub const CHUNK_ROWS: usize = 1 << 18;

/// How `stream_phase` writes a table.
#[derive(Debug, Clone, Copy)]
pub struct StreamOptions {
    /// The data file: every row or the top K, CSV or Parquet.
    pub output: Output,
    /// Bytes pass 1 may keep in memory for the KPI rows; a table needing more spills.
    pub keep_bytes: u64,
    /// Placements per evaluation chunk (`CHUNK_ROWS`).
    pub chunk: usize,
}

/// The backend that ran pass 1, and how.
fn evaluated(b: &dyn Evaluator, t0: Instant, fallback: Option<String>) -> Evaluated {
    Evaluated {
        backend: b.name().to_string(),
        adapter: b.adapter(),
        fallback,
        eval_seconds: t0.elapsed().as_secs_f64(),
    }
}

/// Pass 1 over `range` through `backend`: chunks of `chunk` placements in index order, each
/// handed to `take`; `progress(done)` counts the range's placements done.
fn pass1(
    backend: &dyn Evaluator,
    ph: &Phase,
    p: &Placements,
    range: Range<usize>,
    chunk: usize,
    progress: &(dyn Fn(usize) + Sync),
    take: &mut dyn FnMut(Vec<PlacementKpis>) -> Result<()>,
) -> Result<()> {
    let mut ev = backend.prepare(ph, p)?;
    let mut first = range.start;
    while first < range.end {
        let end = first.saturating_add(chunk.max(1)).min(range.end);
        let base = first - range.start;
        let k = ev.evaluate_range(first..end, &|d| progress(base + d))?;
        take(k)?;
        first = end;
    }
    Ok(())
}

/// The table of phase `phase`, streamed into `dir` as `opts` asks: data file, then
/// `phase{P}.json`. Returns the JSON written.
pub fn stream_phase(
    s: &Scenario,
    phase: usize,
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
    opts: &StreamOptions,
    dir: &Path,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<TableJson> {
    let mut ignore = |_: &TableRow| {};
    stream_phase_watched(
        s,
        phase,
        backend,
        fallback_to_cpu,
        opts,
        dir,
        progress,
        &mut ignore,
    )
}

/// `stream_phase`, with `watch` shown every row of pass 2 in index order, reward and local
/// metrics under the table's final bounds: what a caller needs to find the best row of a
/// subset of the placements (a height, a region of the grid) with the table's own
/// normalisation, without holding the rows or making the table again.
#[allow(clippy::too_many_arguments)]
pub fn stream_phase_watched(
    s: &Scenario,
    phase: usize,
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
    opts: &StreamOptions,
    dir: &Path,
    progress: &(dyn Fn(usize) + Sync),
    watch: &mut dyn FnMut(&TableRow),
) -> Result<TableJson> {
    check_phase(s, phase)?;
    let placements = Placements::new(s);
    let n = placements.len();
    let users = phase_users(s, phase);
    let t0 = Instant::now();
    let ph = Phase::try_new(s, phase, &users, false, Some(&placements))?;
    let mut attempt = |b: &dyn Evaluator| -> Result<(KpiStore, ColumnBounds)> {
        let mut store = KpiStore::new(n, placements.uavs(), opts.keep_bytes, dir)?;
        let mut bounds = ColumnBounds::new(placements.uavs());
        pass1(b, &ph, &placements, 0..n, opts.chunk, progress, &mut |k| {
            bounds.update(&k);
            store.push(k)
        })?;
        Ok((store, bounds))
    };
    let ((store, bounds), ran, fallback) = with_fallback(backend, fallback_to_cpu, &mut attempt)?;
    let ev = evaluated(ran, t0, fallback);
    let kpi_store = store.kind();
    let (pos, norm) = (Positions::of(&placements), bounds.normalisation());
    let mut index = 0;
    let mut kpis = store.into_rows()?;
    let mut rows = std::iter::from_fn(|| {
        let r = kpis
            .next()?
            .map(|k| row_of(index, k, &pos, &norm, &s.reward));
        if let Ok(r) = &r {
            watch(r);
        }
        index += 1;
        Some(r)
    });
    let hist = HistogramSpec {
        bounds: &bounds,
        weights: &s.reward,
    };
    let uavs = placements.uavs();
    let w = write_rows(dir, phase, opts.output, Some(hist), uavs, &mut rows)?;
    let reference = references(s, phase, &users);
    let mut file = FileMeta::new(uavs, &s.reward, kpi_store);
    file.data = Some(w.data);
    file.histograms = w.histograms;
    file.peak_rss_bytes = peak_rss_bytes();
    let spread = super::traffic_spread(s, &ph, &placements, w.opt.index, &norm);
    let mut meta = table_meta(s, phase, n, w.opt, reference, norm, ev);
    meta.traffic_spread = spread;
    let json = TableJson { meta, file };
    write_meta(dir, &json)?;
    Ok(json)
}

/// The best placement of `p` in the prepared phase `ph` under another table's bounds `norm`
/// (eq. 9 with weights `w`): pass 1 over every placement through `backend`, each chunk of
/// `chunk` placements scored as it comes and dropped, so memory holds one chunk. The first
/// row of highest reward (index order, as a table's Opt), and how it was evaluated; a GPU
/// failure under `auto` (`fallback_to_cpu`) finishes on the CPU. Its reward may exceed the
/// range [0, ω1 + ω2 + ω3] of `norm`'s own table: these placements were not in it.
#[allow(clippy::too_many_arguments)]
pub fn best_under(
    ph: &Phase,
    p: &Placements,
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
    norm: &Normalisation,
    w: &RewardWeights,
    chunk: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(TableRow, Evaluated)> {
    let t0 = Instant::now();
    let pos = Positions::of(p);
    let mut attempt = |b: &dyn Evaluator| -> Result<Option<TableRow>> {
        let mut best: Option<TableRow> = None;
        let mut index = 0;
        pass1(b, ph, p, 0..p.len(), chunk, progress, &mut |k| {
            for k in k {
                let r = row_of(index, k, &pos, norm, w);
                if best.as_ref().is_none_or(|b| r.reward > b.reward) {
                    best = Some(r);
                }
                index += 1;
            }
            Ok(())
        })?;
        Ok(best)
    };
    let (best, ran, fallback) = with_fallback(backend, fallback_to_cpu, &mut attempt)?;
    let best = best.ok_or_else(|| Error::Invalid("a phase without placements".into()))?;
    Ok((best, evaluated(ran, t0, fallback)))
}

/// The tables of `phases` in order, streamed into `dir`, with one progress bar over all their
/// placements; `done(meta)` is called after each phase is written.
pub fn stream_tables(
    s: &Scenario,
    phases: &[usize],
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
    opts: &StreamOptions,
    dir: &Path,
    done: &mut dyn FnMut(&TableJson),
) -> Result<()> {
    for &p in phases {
        check_phase(s, p)?;
    }
    let n = Placements::new(s).len() as u64;
    let pb = crate::progress::bar(n * phases.len() as u64, "tables");
    for (i, &p) in phases.iter().enumerate() {
        let base = i as u64 * n;
        let progress = |d: usize| pb.set_position(base + d as u64);
        let meta = stream_phase(s, p, backend, fallback_to_cpu, opts, dir, &progress)?;
        pb.suspend(|| done(&meta));
    }
    pb.finish_and_clear();
    Ok(())
}

/// Shard `shard` of `shards` of phase `phase` into `dir`: pass 1 over its slice, the compact
/// rows written to `phase{P}-shard{i}-of-{N}.kpis` as they come, then its JSON. Returns the
/// JSON written.
#[allow(clippy::too_many_arguments)]
pub fn shard_phase(
    s: &Scenario,
    phase: usize,
    (shard, shards): (usize, usize),
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
    chunk: usize,
    dir: &Path,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<ShardMeta> {
    check_phase(s, phase)?;
    let placements = Placements::new(s);
    let n = placements.len();
    let range = slice(shard, shards, n);
    let users = phase_users(s, phase);
    let t0 = Instant::now();
    let ph = Phase::try_new(s, phase, &users, false, Some(&placements))?;
    let name = shard_name(phase, shard, shards);
    let rows_path = dir.join(format!("{name}.kpis"));
    let mut attempt = |b: &dyn Evaluator| -> Result<(ColumnBounds, String)> {
        let (bounds, sha) = write_hashed(&rows_path, |w| {
            let mut bounds = ColumnBounds::new(placements.uavs());
            let mut buf = Vec::new();
            let r = range.clone();
            pass1(b, &ph, &placements, r, chunk, progress, &mut |k| {
                bounds.update(&k);
                for part in k.chunks(4096) {
                    buf.clear();
                    part.iter().for_each(|k| encode(k, &mut buf));
                    w.write_all(&buf)
                        .map_err(|e| Error::io(format!("writing {}", rows_path.display()), e))?;
                }
                Ok(())
            })?;
            Ok(bounds)
        })?;
        Ok((bounds, sha))
    };
    let ((bounds, sha256), ran, fallback) = with_fallback(backend, fallback_to_cpu, &mut attempt)?;
    let ev = evaluated(ran, t0, fallback);
    let meta = ShardMeta {
        kind: SHARD_KIND.into(),
        skyhaul_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario_name: s.name.clone(),
        scenario_hash: s.model_hash(),
        phase,
        placements: n,
        shard,
        shards,
        start: range.start,
        end: range.end,
        uavs: placements.uavs(),
        record_bytes: record_len(placements.uavs()),
        bounds,
        positions: Positions::of(&placements),
        reward_weights: s.reward.clone(),
        reference: references(s, phase, &users),
        backend: ev.backend,
        adapter: ev.adapter,
        eval_seconds: ev.eval_seconds,
        fallback: ev.fallback,
        file: format!("{name}.kpis"),
        sha256,
        scenario: (s.traffic.is_dynamic() && s.traffic.seeds > 1).then(|| s.to_toml()),
    };
    crate::io::write_atomic(&dir.join(format!("{name}.json")), |w| {
        serde_json::to_writer_pretty(&mut *w, &meta)?;
        writeln!(w)
    })?;
    Ok(meta)
}

/// The spread of a merged table's Opt (`merge`'s `SpreadFn`): the shards' scenario `toml`,
/// checked against their model hash `hash`, rebuilds phase `phase`, whose Opt `opt` is
/// simulated under each arrival sequence and scored with the merged bounds `norm`.
pub fn merged_spread(
    toml: &str,
    hash: &str,
    phase: usize,
    opt: usize,
    norm: &crate::reward::Normalisation,
) -> Result<Option<crate::table::TrafficSpread>> {
    let s = Scenario::from_toml(toml)?;
    if s.model_hash() != hash {
        return Err(Error::Invalid(format!(
            "the shards' scenario text does not give their model hash {hash}"
        )));
    }
    check_phase(&s, phase)?;
    let placements = Placements::new(&s);
    let ph = Phase::try_new(&s, phase, &phase_users(&s, phase), false, Some(&placements))?;
    Ok(super::traffic_spread(&s, &ph, &placements, opt, norm))
}
