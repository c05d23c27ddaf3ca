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
    /// Chunks of `CHUNK` consecutive placements, each through a `Sweep` in index order; with
    /// dynamic traffic, chunks of `DYNAMIC_CHUNK`, each placement through `traffic::evaluate`.
    fn evaluate_range(
        &mut self,
        range: Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        let (ph, p) = (self.ph, self.p);
        super::check_range(&range, p)?;
        if ph.traffic.is_some() {
            let eval = |sc: &mut Scratch, c: &[usize]| crate::traffic::evaluate(ph, c, sc);
            return in_chunks(p, range, DYNAMIC_CHUNK, progress, Scratch::default, eval);
        }
        let eval = |sweep: &mut Sweep, c: &[usize]| sweep.evaluate(c);
        in_chunks(p, range, CHUNK, progress, || Sweep::new(ph), eval)
    }
}

/// The rows of `range` in chunks of `chunk` consecutive placements, one rayon task each:
/// every placement's global candidates through `eval` with the task's state from `init`,
/// the interrupt checked and progress reported between chunks.
fn in_chunks<S>(
    p: &Placements,
    range: Range<usize>,
    chunk: usize,
    progress: &(dyn Fn(usize) + Sync),
    init: impl Fn() -> S + Sync + Send,
    eval: impl Fn(&mut S, &[usize]) -> PlacementKpis + Sync + Send,
) -> Result<Vec<PlacementKpis>> {
    let done = AtomicUsize::new(0);
    let mut out = vec![PlacementKpis::default(); range.len()];
    out.par_chunks_mut(chunk)
        .enumerate()
        .for_each_init(init, |state, (ci, rows)| {
            if crate::interrupt::requested() {
                return;
            }
            let first = range.start + ci * chunk;
            for (j, row) in rows.iter_mut().enumerate() {
                *row = eval(state, &global_candidates(p, first + j));
            }
            let d = done.fetch_add(rows.len(), Ordering::Relaxed) + rows.len();
            progress(d);
        });
    crate::interrupt::check()?;
    Ok(out)
}
