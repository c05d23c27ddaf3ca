//! The exhaustive oracle (SPEC.md 8-9): users of a phase → gains → every placement through a
//! backend → rewards → the phase table with its Opt row and the reference cases.
//!
//! Two ways to a table, with the same rows: `build_tables` holds every row in memory (what
//! `reproduce` and the learners use), `stream` makes it range by range in bounded memory and
//! writes it as it goes (what `skyhaul table` uses, also for shards).

pub mod stream;

use std::ops::Range;
use std::time::Instant;

use crate::backend::{cpu::CpuEvaluator, Evaluator};
use crate::error::{Error, Result};
use crate::kpi::PlacementKpis;
use crate::layout::PerUav;
use crate::link::Scratch;
use crate::mobility::{phase_users, User};
use crate::phase::Phase;
use crate::placement::Placements;
use crate::reward::{rewards, Normalisation};
use crate::scenario::Scenario;
use crate::table::{PhaseTable, ReferenceKpis, References, TableMeta, TableRow, TrafficSpread};

/// How a phase was evaluated: backend, adapter, any fallback, time [s].
#[derive(Debug, Clone)]
pub struct Evaluated {
    pub backend: String,
    pub adapter: String,
    pub fallback: Option<String>,
    pub eval_seconds: f64,
}

/// The JSON of phase `phase`'s table, before its data file is written.
pub fn table_meta(
    s: &Scenario,
    phase: usize,
    placements: usize,
    opt: TableRow,
    reference: References,
    normalisation: Normalisation,
    ev: Evaluated,
) -> TableMeta {
    let degenerate = crate::degenerate::notes(&normalisation, &s.reward);
    TableMeta {
        skyhaul_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario_name: s.name.clone(),
        scenario_hash: s.model_hash(),
        phase,
        placements,
        opt,
        reference,
        normalisation,
        backend: ev.backend,
        adapter: ev.adapter,
        eval_seconds: ev.eval_seconds,
        fallback: ev.fallback,
        degenerate,
        traffic_spread: None,
    }
}

/// With several arrival sequences (`traffic.seeds` > 1), the Opt placement `opt` simulated
/// under each alone on the CPU and scored with the table's `norm` (docs/TRAFFIC.md §T9);
/// None otherwise.
pub fn traffic_spread(
    s: &Scenario,
    ph: &Phase,
    p: &Placements,
    opt: usize,
    norm: &Normalisation,
) -> Option<TrafficSpread> {
    if ph.more_traffic.is_empty() {
        return None;
    }
    let cand = crate::backend::cpu::global_candidates(p, opt);
    let runs = crate::traffic::evaluate_sequences(ph, &cand, &mut Scratch::default());
    Some(TrafficSpread::of(
        s.traffic.arrival_stream,
        &runs,
        norm,
        &s.reward,
    ))
}

/// Both reference cases of a phase.
pub fn references(s: &Scenario, phase: usize, users: &[User]) -> References {
    References {
        seven_macro: reference_case(s, phase, users, true),
        six_macro: reference_case(s, phase, users, false),
    }
}

/// Fails unless `phase` exists in the scenario.
pub fn check_phase(s: &Scenario, phase: usize) -> Result<()> {
    if phase >= s.phases.count {
        return Err(Error::NoSuchPhase {
            phase,
            last: s.phases.count - 1,
        });
    }
    Ok(())
}

/// KPIs of the phase's `users` without any UAV (SPEC.md 9): all seven sites (`centre_on`) or
/// the six survivors.
pub fn reference_case(
    s: &Scenario,
    phase: usize,
    users: &[User],
    centre_on: bool,
) -> ReferenceKpis {
    let ph = Phase::new(s, phase, users, centre_on, None);
    let k = crate::traffic::evaluate(&ph, &[], &mut Scratch::default());
    ReferenceKpis {
        mc: k.mc,
        region: k.region,
        mean_dl_all: k.mean_dl_all,
        mean_ul_all: k.mean_ul_all,
    }
}

/// The table rows of evaluated KPIs: positions, rewards and local metrics added.
pub fn rows_from_kpis(
    s: &Scenario,
    p: &Placements,
    kpis: &[PlacementKpis],
) -> (Vec<TableRow>, Normalisation) {
    let norm = Normalisation::over(kpis);
    let rows = kpis
        .iter()
        .enumerate()
        .map(|(index, k)| table_row(s, p, index, k, &norm))
        .collect();
    (rows, norm)
}

/// The table row of placement `index` with KPIs `k`: its UAVs' positions, and R and M1..M3
/// under the bounds `norm`.
pub fn table_row(
    s: &Scenario,
    p: &Placements,
    index: usize,
    k: &PlacementKpis,
    norm: &Normalisation,
) -> TableRow {
    let c = p.decode(index);
    let pos = PerUav::from_fn(c.len(), |m| p.per_uav[m][c[m]].pos.to_array());
    let (reward, m) = rewards(k, norm, &s.reward);
    TableRow {
        index,
        pos,
        kpi: *k,
        reward,
        m,
    }
}

/// Placements further apart than this in index order are evaluated as separate ranges;
/// closer ones as one range with the placements between them: a range's fixed cost (a GPU
/// dispatch and read-back, a CPU task) outweighs a few placements nobody asked for.
const RANGE_GAP: usize = 64;

/// The KPIs of placements `indices` (each < the scenario's placements; any order, repeats
/// allowed) of phase `phase` through `backend`, in the order given: the numbers of those
/// rows of the phase's table on that backend. A failure of a GPU backend under `auto`
/// (`fallback_to_cpu`) evaluates them on the CPU instead.
pub fn evaluate_placements(
    s: &Scenario,
    phase: usize,
    indices: &[usize],
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
) -> Result<Vec<PlacementKpis>> {
    check_phase(s, phase)?;
    let placements = Placements::new(s);
    let users = phase_users(s, phase);
    let ph = Phase::try_new(s, phase, &users, false, Some(&placements))?;
    let mut sorted = indices.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let ranges = ranges_of(&sorted);
    let (evaluated, _, _) = with_fallback(backend, fallback_to_cpu, &mut |b| {
        evaluate_ranges(b, &ph, &placements, &ranges)
    })?;
    // `evaluated` holds the rows of `ranges` back to back, and `ranges` cover `sorted`.
    let mut at = Vec::with_capacity(ranges.len());
    let mut offset = 0;
    for r in &ranges {
        at.push((r.start, offset));
        offset += r.len();
    }
    Ok(indices
        .iter()
        .map(|&i| {
            let (start, offset) = at[at.partition_point(|(s, _)| *s <= i) - 1];
            evaluated[offset + i - start]
        })
        .collect())
}

/// Ranges covering the sorted distinct indices `sorted`, joined across gaps up to
/// `RANGE_GAP`.
fn ranges_of(sorted: &[usize]) -> Vec<Range<usize>> {
    let mut out: Vec<Range<usize>> = Vec::new();
    for &i in sorted {
        match out.last_mut() {
            Some(r) if i <= r.end + RANGE_GAP => r.end = i + 1,
            _ => out.push(i..i + 1),
        }
    }
    out
}

/// The rows of `ranges` of phase `ph` through `backend`, prepared once, back to back.
fn evaluate_ranges(
    backend: &dyn Evaluator,
    ph: &Phase,
    p: &Placements,
    ranges: &[Range<usize>],
) -> Result<Vec<PlacementKpis>> {
    let mut prepared = backend.prepare(ph, p)?;
    let mut out = Vec::new();
    for r in ranges {
        out.extend(prepared.evaluate_range(r.clone(), &|_| {})?);
    }
    Ok(out)
}

/// Index of the highest reward (the first on ties).
pub fn argmax_reward(rows: &[TableRow]) -> usize {
    rows.iter()
        .enumerate()
        .fold(0, |b, (i, r)| if r.reward > rows[b].reward { i } else { b })
}

/// Runs `attempt` on `backend`; when it fails on a GPU under `auto` (`fallback_to_cpu`), runs
/// it again on the CPU. Returns the result, the backend that gave it, and why it fell back.
pub(crate) fn with_fallback<'b, T>(
    backend: &'b dyn Evaluator,
    fallback_to_cpu: bool,
    attempt: &mut dyn FnMut(&dyn Evaluator) -> Result<T>,
) -> Result<(T, &'b dyn Evaluator, Option<String>)> {
    match attempt(backend) {
        Ok(t) => Ok((t, backend, None)),
        Err(e @ Error::Gpu(_)) if fallback_to_cpu && backend.name() != "cpu" => {
            let note = format!("{} failed ({e}); finished on the CPU", backend.adapter());
            Ok((attempt(&CpuEvaluator)?, &CpuEvaluator, Some(note)))
        }
        Err(e) => Err(e),
    }
}

/// The table of one phase through `backend`; a failure of a GPU backend under `auto`
/// (`fallback_to_cpu`) finishes the run on the CPU and records why.
pub fn build_phase(
    s: &Scenario,
    phase: usize,
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<PhaseTable> {
    check_phase(s, phase)?;
    let placements = Placements::new(s);
    let users = phase_users(s, phase);
    let t0 = Instant::now();
    let ph = Phase::try_new(s, phase, &users, false, Some(&placements))?;
    let (kpis, ran, fallback) = with_fallback(backend, fallback_to_cpu, &mut |b| {
        b.evaluate_all(&ph, &placements, progress)
    })?;
    let eval_seconds = t0.elapsed().as_secs_f64();
    let (rows, normalisation) = rows_from_kpis(s, &placements, &kpis);
    let opt = rows[argmax_reward(&rows)].clone();
    let ev = Evaluated {
        backend: ran.name().to_string(),
        adapter: ran.adapter(),
        fallback,
        eval_seconds,
    };
    let reference = references(s, phase, &users);
    let spread = traffic_spread(s, &ph, &placements, opt.index, &normalisation);
    let mut meta = table_meta(s, phase, rows.len(), opt, reference, normalisation, ev);
    meta.traffic_spread = spread;
    Ok(PhaseTable { meta, rows })
}

/// The tables of `phases` in order, through `backend` (with `fallback_to_cpu` as in
/// `build_phase`), with one progress bar over all their placements.
pub fn build_tables(
    s: &Scenario,
    phases: &[usize],
    backend: &dyn Evaluator,
    fallback_to_cpu: bool,
) -> Result<Vec<PhaseTable>> {
    for &p in phases {
        check_phase(s, p)?;
    }
    let n = Placements::new(s).len() as u64;
    let pb = crate::progress::bar(n * phases.len() as u64, "tables");
    let mut tables = Vec::with_capacity(phases.len());
    for (i, &p) in phases.iter().enumerate() {
        let base = i as u64 * n;
        let progress = |d: usize| pb.set_position(base + d as u64);
        tables.push(build_phase(s, p, backend, fallback_to_cpu, &progress)?);
    }
    pb.finish_and_clear();
    Ok(tables)
}
