//! The CPU backend: rayon over chunks of consecutive placements, each chunk through a
//! `link::Sweep` in f64.

use rayon::prelude::*;

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::{Evaluator, PhaseEvaluator};
use crate::error::Result;
use crate::kpi::PlacementKpis;
use crate::layout::PerUav;
use crate::link::{Scratch, Sweep};
use crate::phase::Phase;
use crate::placement::Placements;

/// Placements per work item and progress report: small enough that two threads finish
/// together (2048 left one thread idle for the last of 10 chunks), large enough that a
/// `Sweep` runs through whole runs of the third UAV.
const CHUNK: usize = 448;

/// Placements per work item with dynamic traffic, where one placement costs thousands of
/// slots: progress reports every few seconds.
const DYNAMIC_CHUNK: usize = 16;

/// The rayon evaluator.
#[derive(Debug, Clone, Copy, Default)]
pub struct CpuEvaluator;

/// Global candidate indices of placement `i`.
pub fn global_candidates(p: &Placements, i: usize) -> PerUav<usize> {
    let mut c = p.decode(i);
    let mut offset = 0;
    for (c, cands) in c.iter_mut().zip(&p.per_uav) {
        *c += offset;
        offset += cands.len();
    }
    c
}

impl Evaluator for CpuEvaluator {
    fn name(&self) -> &'static str {
        "cpu"
    }

    fn adapter(&self) -> String {
        format!(
            "rayon ({} threads, {})",
            rayon::current_num_threads(),
            crate::simd::Simd::detect().name()
        )
    }

    fn prepare<'a>(
        &'a self,
        ph: &'a Phase,
        p: &'a Placements,
    ) -> Result<Box<dyn PhaseEvaluator + 'a>> {
        Ok(Box::new(CpuPhase { ph, p }))
    }
}

/// A phase on the CPU: nothing to prepare, the gains are read where they are.
struct CpuPhase<'a> {
    ph: &'a Phase,
    p: &'a Placements,
}

impl PhaseEvaluator for CpuPhase<'_> {
    /// Chunks of `CHUNK` consecutive placements, one rayon task each, each through a `Sweep`
    /// in index order.
    fn evaluate_range(
        &mut self,
        range: Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        let (ph, p) = (self.ph, self.p);
        super::check_range(&range, p)?;
        if ph.traffic.is_some() {
            return dynamic_range(ph, p, range, progress);
        }
        let done = AtomicUsize::new(0);
        let mut out = vec![PlacementKpis::default(); range.len()];
        out.par_chunks_mut(CHUNK).enumerate().for_each_init(
            || Sweep::new(ph),
            |sweep, (ci, chunk)| {
                if crate::interrupt::requested() {
                    return;
                }
                let first = range.start + ci * CHUNK;
                for (j, row) in chunk.iter_mut().enumerate() {
                    *row = sweep.evaluate(&global_candidates(p, first + j));
                }
                let d = done.fetch_add(chunk.len(), Ordering::Relaxed) + chunk.len();
                progress(d);
            },
        );
        crate::interrupt::check()?;
        Ok(out)
    }
}

/// `evaluate_range` with dynamic traffic: chunks of `DYNAMIC_CHUNK` placements, one rayon
/// task each, every placement through `traffic::evaluate`.
fn dynamic_range(
    ph: &Phase,
    p: &Placements,
    range: Range<usize>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<PlacementKpis>> {
    let done = AtomicUsize::new(0);
    let mut out = vec![PlacementKpis::default(); range.len()];
    out.par_chunks_mut(DYNAMIC_CHUNK).enumerate().for_each_init(
        Scratch::default,
        |sc, (ci, chunk)| {
            if crate::interrupt::requested() {
                return;
            }
            let first = range.start + ci * DYNAMIC_CHUNK;
            for (j, row) in chunk.iter_mut().enumerate() {
                *row = crate::traffic::evaluate(ph, &global_candidates(p, first + j), sc);
            }
            let d = done.fetch_add(chunk.len(), Ordering::Relaxed) + chunk.len();
            progress(d);
        },
    );
    crate::interrupt::check()?;
    Ok(out)
}
