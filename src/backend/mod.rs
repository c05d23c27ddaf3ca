//! Backends that evaluate every placement of a phase: `cpu` (rayon, f64, the reference) and
//! `gpu` (WGSL through wgpu, f32). `auto` picks a hardware GPU when there is one, else the CPU.

pub mod cpu;
pub mod gpu;

use std::ops::Range;
use std::str::FromStr;

use crate::error::{Error, Result};
use crate::kpi::PlacementKpis;
use crate::phase::Phase;
use crate::placement::Placements;

/// Evaluates the placements of a phase.
pub trait Evaluator: Send + Sync {
    /// "cpu" or "gpu".
    fn name(&self) -> &'static str;
    /// What ran it: adapter name and kind, or the CPU thread count.
    fn adapter(&self) -> String;
    /// Phase `ph` made ready for its placements `p`: what is done once per phase (the GPU's
    /// upload of the phase's inputs) is done here, so that a table made range by range pays it
    /// once.
    fn prepare<'a>(
        &'a self,
        ph: &'a Phase,
        p: &'a Placements,
    ) -> Result<Box<dyn PhaseEvaluator + 'a>>;
    /// KPIs of every placement, in index order. `progress(done)` is called now and then with
    /// the number of placements finished.
    fn evaluate_all(
        &self,
        ph: &Phase,
        p: &Placements,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        self.prepare(ph, p)?.evaluate_range(0..p.len(), progress)
    }
}

/// A phase prepared by `Evaluator::prepare`.
pub trait PhaseEvaluator {
    /// KPIs of placements `range` (indices of `Placements`), in index order; the numbers are
    /// those `evaluate_all` gives for the same indices, whatever the range. `progress(done)`
    /// counts the placements of the range finished.
    fn evaluate_range(
        &mut self,
        range: Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>>;
}

/// Fails unless `range` lies within the placements `p`.
fn check_range(range: &Range<usize>, p: &Placements) -> Result<()> {
    if range.start > range.end || range.end > p.len() {
        return Err(Error::Invalid(format!(
            "placements {}..{} requested of a phase with {}",
            range.start,
            range.end,
            p.len()
        )));
    }
    Ok(())
}

/// The `--backend` option.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendChoice {
    /// A hardware GPU if wgpu finds one, else the CPU.
    Auto,
    /// The GPU path on whatever adapter exists (software adapters included).
    Gpu,
    /// The rayon path.
    Cpu,
}

impl FromStr for BackendChoice {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(BackendChoice::Auto),
            "gpu" => Ok(BackendChoice::Gpu),
            "cpu" => Ok(BackendChoice::Cpu),
            other => Err(Error::Invalid(format!(
                "unknown backend {other:?}: expected auto, gpu or cpu"
            ))),
        }
    }
}

/// The evaluator for a choice and a scenario: `select`, whatever the scenario's traffic model,
/// since both backends simulate both (the full-buffer model, and the dynamic one of
/// docs/TRAFFIC.md: `traffic::evaluate` on the CPU, the `simulate` kernel on the GPU, §T8).
/// `auto` keeps its rule: a hardware GPU, else the CPU.
pub fn select_for(choice: BackendChoice, _s: &crate::Scenario) -> Result<Box<dyn Evaluator>> {
    select(choice)
}

/// The evaluator for a choice. `Gpu` fails with a clear message when no adapter exists.
pub fn select(choice: BackendChoice) -> Result<Box<dyn Evaluator>> {
    match choice {
        BackendChoice::Cpu => Ok(Box::new(cpu::CpuEvaluator)),
        BackendChoice::Gpu => Ok(Box::new(gpu::GpuEvaluator::new(false)?)),
        BackendChoice::Auto => match gpu::GpuEvaluator::new(true) {
            Ok(g) => Ok(Box::new(g)),
            Err(_) => Ok(Box::new(cpu::CpuEvaluator)),
        },
    }
}
