//! The CPU backend: rayon over placements, each through `link::evaluate` in f64.

use rayon::prelude::*;

use super::Evaluator;
use crate::error::Result;
use crate::kpi::PlacementKpis;
use crate::layout::UAVS;
use crate::link::Sweep;
use crate::phase::Phase;
use crate::placement::Placements;

/// Placements per work item and progress report: small enough that two threads finish
/// together (2048 left one thread idle for the last of 10 chunks), large enough that a
/// `Sweep` runs through whole runs of the third UAV.
const CHUNK: usize = 448;

/// The rayon evaluator.
#[derive(Debug, Clone, Copy, Default)]
pub struct CpuEvaluator;

/// Global candidate indices of placement `i`.
pub fn global_candidates(p: &Placements, i: usize) -> [usize; UAVS] {
    let c = p.decode(i);
    std::array::from_fn(|m| p.offset(m) + c[m])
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

    fn evaluate_all(
        &self,
        ph: &Phase,
        p: &Placements,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        let n = p.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let mut out = vec![PlacementKpis::default(); n];
        out.par_chunks_mut(CHUNK).enumerate().for_each_init(
            || Sweep::new(ph),
            |sweep, (ci, chunk)| {
                if crate::interrupt::requested() {
                    return;
                }
                for (j, row) in chunk.iter_mut().enumerate() {
                    *row = sweep.evaluate(&global_candidates(p, ci * CHUNK + j));
                }
                let d =
                    done.fetch_add(chunk.len(), std::sync::atomic::Ordering::Relaxed) + chunk.len();
                progress(d);
            },
        );
        crate::interrupt::check()?;
        Ok(out)
    }
}
