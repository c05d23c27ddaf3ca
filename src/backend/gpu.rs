//! The GPU backend (owned by the GPU work). Placeholder until it lands: reports no adapter.

use super::Evaluator;
use crate::error::{Error, Result};
use crate::gains::PhaseGains;
use crate::kpi::PlacementKpis;
use crate::placement::Placements;

/// The wgpu evaluator.
pub struct GpuEvaluator;

impl GpuEvaluator {
    /// A GPU evaluator; with `hardware_only`, refuses software adapters.
    pub fn new(_hardware_only: bool) -> Result<Self> {
        Err(Error::Gpu("not built yet".into()))
    }
}

impl Evaluator for GpuEvaluator {
    fn name(&self) -> &'static str {
        "gpu"
    }
    fn adapter(&self) -> String {
        String::new()
    }
    fn evaluate_all(&self, _g: &PhaseGains, _p: &Placements, _progress: &(dyn Fn(usize) + Sync)) -> Result<Vec<PlacementKpis>> {
        Err(Error::Gpu("not built yet".into()))
    }
}
