//! Backends that evaluate every placement of a phase: `cpu` (rayon, f64, the reference) and
//! `gpu` (WGSL through wgpu, f32). `auto` picks a hardware GPU when there is one, else the CPU.

pub mod cpu;
pub mod gpu;

use std::str::FromStr;

use crate::error::{Error, Result};
use crate::kpi::PlacementKpis;
use crate::phase::Phase;
use crate::placement::Placements;

/// Evaluates all placements of a phase.
pub trait Evaluator: Send + Sync {
    /// "cpu" or "gpu".
    fn name(&self) -> &'static str;
    /// What ran it: adapter name and kind, or the CPU thread count.
    fn adapter(&self) -> String;
    /// KPIs of every placement, in index order. `progress(done)` is called now and then with
    /// the number of placements finished.
    fn evaluate_all(
        &self,
        ph: &Phase,
        p: &Placements,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>>;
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
