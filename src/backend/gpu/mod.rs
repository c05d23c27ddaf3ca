//! The GPU backend: the `evaluate` kernel (`shaders/link/`, `shaders/kpi.wgsl`) through
//! wgpu, one invocation per placement, in f32; for a phase with dynamic traffic
//! (docs/TRAFFIC.md) the `simulate` kernel (`shaders/traffic/`, `traffic`), one workgroup per
//! placement, over the placements' full-load networks built on the host.
//!
//! One device context per process, built on first use (`device`). `prepare` uploads a
//! phase's inputs once (`inputs`: f32 casts of `PhaseGains` and the candidates' sums); each
//! `evaluate_range` then dispatches its placements from `Params::first` on, in chunks that
//! fit the adapter's limits: its workgroups per dimension and the storage-binding size, which
//! bounds the per-invocation scratch the percentiles select in. Every wgpu error of a run comes
//! back as `Error::Gpu`, so that the oracle can finish a table on the CPU under `auto`.

use std::ops::Range;

use super::{Evaluator, PhaseEvaluator};
use crate::error::{Error, Result};
use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::PerUav;
use crate::phase::Phase;
use crate::placement::Placements;
use crate::scenario::Scenario;
use device::{context, guarded, Context};
use inputs::PhaseInputs;
use types::{GpuKpis, Params, KPIS};

mod adapter;
mod device;
mod inputs;
mod links;
pub mod shaders;
mod traffic;
pub mod types;

pub use adapter::{
    adapters_report, auto_would_use, private_runtime_dir, AdapterReport, BACKENDS_ENV,
};
pub use links::{LinkQuery, LinkResult};

/// Environment variable capping placements per dispatch (tests of the chunking).
pub const MAX_PLACEMENTS_ENV: &str = "SKYHAUL_GPU_MAX_PLACEMENTS";

/// What `MAX_PLACEMENTS_ENV` accepts, for its error message.
const MAX_PLACEMENTS_ACCEPTED: &str =
    "expected a whole number of placements per dispatch, at least 1";

/// Refuses a GPU environment knob (`BACKENDS_ENV`, `MAX_PLACEMENTS_ENV`) that holds a
/// value it does not accept, naming the variable and the accepted values. `GpuEvaluator::new`
/// calls it; so do the commands before `auto` could quietly fall back to the CPU.
pub fn check_env() -> Result<()> {
    adapter::backends_setting()?;
    max_placements_setting()?;
    Ok(())
}

/// The cap `MAX_PLACEMENTS_ENV` sets, None when unset.
fn max_placements_setting() -> Result<Option<usize>> {
    let Some(v) = adapter::env_value(MAX_PLACEMENTS_ENV, MAX_PLACEMENTS_ACCEPTED)? else {
        return Ok(None);
    };
    match v.trim().parse::<usize>() {
        Ok(n) if n > 0 => Ok(Some(n)),
        _ => Err(Error::Env {
            var: MAX_PLACEMENTS_ENV,
            value: v,
            expected: MAX_PLACEMENTS_ACCEPTED.into(),
        }),
    }
}

/// The wgpu evaluator.
#[derive(Debug, Clone)]
pub struct GpuEvaluator {
    /// Cap on placements per dispatch (None: what the adapter's limits allow).
    max_per_dispatch: Option<usize>,
}

impl GpuEvaluator {
    /// A GPU evaluator on the best adapter wgpu finds; with `hardware_only` (`auto`), refuses
    /// software adapters, which are slower than the rayon path for this work.
    pub fn new(hardware_only: bool) -> Result<Self> {
        let max_per_dispatch = max_placements_setting()?;
        adapter::backends_setting()?;
        adapter::usable(hardware_only).map_err(Error::Gpu)?;
        context().map_err(Error::Gpu)?;
        Ok(GpuEvaluator { max_per_dispatch })
    }

    /// Caps the placements of one dispatch (at least one), e.g. to exercise the chunking.
    pub fn with_max_placements_per_dispatch(mut self, n: usize) -> Self {
        self.max_per_dispatch = Some(n.max(1));
        self
    }

    /// The adapter's report.
    pub fn adapter_report(&self) -> Result<AdapterReport> {
        Ok(context().map_err(Error::Gpu)?.report.clone())
    }

    /// Path loss and sector gain of each link with the scenario's profile and antenna, on the
    /// GPU (the `links` kernel): the shader twins of `propagation` and `antenna`.
    pub fn links(&self, s: &Scenario, queries: &[LinkQuery]) -> Result<Vec<LinkResult>> {
        let ctx = context().map_err(Error::Gpu)?;
        ctx.health()?;
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        guarded(ctx, || links::run(ctx, s, queries))
    }

    /// Placements per dispatch for `scratch_stride` f32 slots of scratch per placement.
    fn chunk_len(&self, ctx: &Context, scratch_stride: usize) -> usize {
        let per = (scratch_stride * 4).max(size_of::<GpuKpis>()) as u64;
        let by_binding = (ctx.max_binding() / per) as usize;
        let mut n = ctx.max_invocations().min(by_binding).max(1);
        if let Some(cap) = self.max_per_dispatch {
            n = n.min(cap);
        }
        n
    }
}

/// A phase on the GPU: its inputs uploaded once, the output, scratch and staging buffers
/// sized for one dispatch, reused by every range.
struct GpuPhase<'a> {
    ctx: &'static Context,
    ph: &'a Phase,
    p: &'a Placements,
    params: Params,
    private_rates: bool,
    /// Placements per dispatch.
    chunk: usize,
    /// In the order of `shaders::EVALUATE_BINDINGS`, the uniform (made per dispatch) left out.
    inputs: [wgpu::Buffer; 5],
    overlap: wgpu::Buffer,
    out: wgpu::Buffer,
    scratch: wgpu::Buffer,
    staging: wgpu::Buffer,
}

impl<'a> GpuPhase<'a> {
    /// Uploads phase `ph`'s inputs (`inputs::PhaseInputs`) and makes the per-dispatch buffers.
    fn new(
        ev: &GpuEvaluator,
        ctx: &'static Context,
        ph: &'a Phase,
        p: &'a Placements,
    ) -> Result<Self> {
        let inputs = PhaseInputs::new(ph, p)?;
        let chunk = ev.chunk_len(ctx, inputs.scratch_stride).min(p.len()).max(1);
        let out_bytes = (chunk * size_of::<GpuKpis>()) as u64;
        let scratch_bytes = (chunk * inputs.scratch_stride * 4).max(4) as u64;
        Ok(GpuPhase {
            ctx,
            ph,
            p,
            params: inputs.params,
            private_rates: inputs.private_rates,
            chunk,
            inputs: [
                ctx.storage("users", bytemuck::cast_slice(&inputs.users))?,
                ctx.storage("g_um", bytemuck::cast_slice(&inputs.g_um))?,
                ctx.storage("cand_users", bytemuck::cast_slice(&inputs.cand_users))?,
                ctx.storage("cands", bytemuck::cast_slice(&inputs.cands))?,
                ctx.storage("pairs", bytemuck::cast_slice(&inputs.pairs))?,
            ],
            overlap: ctx.storage("overlap", bytemuck::cast_slice(&inputs.overlap))?,
            out: ctx.output("kpis", out_bytes, true),
            scratch: ctx.output("scratch", scratch_bytes, false),
            staging: ctx.staging("kpis staging", out_bytes),
        })
    }

    /// The dispatch loop over `range`: one dispatch per chunk of placements from `first`,
    /// each read back and checked for loops cut short.
    fn dispatch_range(
        &self,
        range: Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        let ctx = self.ctx;
        let pipelines = ctx.eval_pipelines(self.p.uavs())?;
        let pipeline = &pipelines[self.private_rates as usize];
        let mut rows = Vec::with_capacity(range.len());
        let mut first = range.start;
        while first < range.end {
            crate::interrupt::check()?;
            let n = self.chunk.min(range.end - first);
            let mut params = self.params;
            params.first = first as u32;
            params.n_placements = n as u32;
            let ubuf = ctx.uniform("params", bytemuck::bytes_of(&params));
            let [users, g_um, cand_users, cands, pairs] = &self.inputs;
            // In the order of `shaders::EVALUATE_BINDINGS`.
            let buffers = [
                &ubuf,
                users,
                g_um,
                cand_users,
                cands,
                pairs,
                &self.out,
                &self.scratch,
                &self.overlap,
            ];
            let bind = ctx.eval_bindings.bind(&ctx.device, &buffers);
            let bytes = (n * size_of::<GpuKpis>()) as u64;
            ctx.dispatch(
                "evaluate",
                pipeline,
                &bind,
                n,
                (&self.out, &self.staging, bytes),
            );
            let got: Vec<GpuKpis> = ctx.read_back(&self.staging, n)?;
            if let Some(j) = got.iter().position(|k| k.complete != 1) {
                return Err(Error::Gpu(format!(
                    "{}: the adapter cut placement {}'s loops short (llvmpipe/lavapipe allow 65 535 loop \
                     iterations per invocation); {} users are too many for this adapter",
                    ctx.report.label(),
                    first + j,
                    self.ph.gains.n_users
                )));
            }
            rows.extend(got.iter().map(|k| to_kpis(k, self.p.uavs())));
            first += n;
            progress(first - range.start);
        }
        Ok(rows)
    }
}

impl PhaseEvaluator for GpuPhase<'_> {
    fn evaluate_range(
        &mut self,
        range: Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        super::check_range(&range, self.p)?;
        self.ctx.health()?;
        guarded(self.ctx, || self.dispatch_range(range, progress))
    }
}

/// The KPIs of one placement of `uavs` UAVs.
fn to_kpis(k: &GpuKpis, uavs: usize) -> PlacementKpis {
    let kpis = |a: &[f32; KPIS]| Kpis::from_array(a.map(f64::from));
    PlacementKpis {
        mc: kpis(&k.mc),
        region: std::array::from_fn(|r| kpis(&k.region[r])),
        bh_dl: PerUav::from_fn(uavs, |m| k.bh_dl[m] as f64),
        bh_ul: PerUav::from_fn(uavs, |m| k.bh_ul[m] as f64),
        donor: PerUav::from_slice(&k.donor[..uavs]),
        mean_dl_all: k.mean_dl_all as f64,
        mean_ul_all: k.mean_ul_all as f64,
    }
}

/// A phase with dynamic traffic on the GPU (docs/TRAFFIC.md §T8): the `simulate` kernel made
/// ready for the phase's networks (`traffic::Simulator`), one per arrival sequence (§T9),
/// chunk by chunk.
struct TrafficPhase<'a> {
    ctx: &'static Context,
    ph: &'a Phase,
    p: &'a Placements,
    sims: Vec<traffic::Simulator<'a>>,
    /// Placements per chunk: the smallest of the simulators' chunks.
    chunk: usize,
}

impl<'a> TrafficPhase<'a> {
    /// The simulator for the networks of phase `ph`, sized from its first placement's.
    fn new(
        ev: &GpuEvaluator,
        ctx: &'static Context,
        ph: &'a Phase,
        p: &'a Placements,
    ) -> Result<Self> {
        if ph.traffic.is_none() {
            return Err(Error::Invalid("a full-buffer phase has no traffic".into()));
        }
        let first = traffic::networks(ph, p, 0..p.len().min(1));
        let Some((net, _)) = first.first() else {
            return Err(Error::Invalid("a phase without placements".into()));
        };
        // N sequences share the device memory of one: chunks N times smaller.
        let n = ph.traffic_sequences().count();
        let cap = (traffic::MAX_CHUNK / n).max(1);
        let cap = Some(ev.max_per_dispatch.map_or(cap, |c| c.min(cap)));
        let sims = ph
            .traffic_sequences()
            .map(|t| traffic::Simulator::new(ctx, net, t, cap))
            .collect::<Result<Vec<_>>>()?;
        let chunk = sims.iter().map(|s| s.chunk).min().unwrap_or(1);
        Ok(TrafficPhase {
            ctx,
            ph,
            p,
            sims,
            chunk,
        })
    }

    fn dispatch_range(
        &self,
        range: Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        let mut rows = Vec::with_capacity(range.len());
        let mut first = range.start;
        while first < range.end {
            crate::interrupt::check()?;
            let n = self.chunk.min(range.end - first);
            let (nets, donors): (Vec<_>, Vec<_>) =
                traffic::networks(self.ph, self.p, first..first + n)
                    .into_iter()
                    .unzip();
            rows.extend(traffic::kpis(self.ph, &self.sims, &nets, &donors)?);
            first += n;
            progress(first - range.start);
        }
        Ok(rows)
    }
}

impl PhaseEvaluator for TrafficPhase<'_> {
    fn evaluate_range(
        &mut self,
        range: Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        super::check_range(&range, self.p)?;
        self.ctx.health()?;
        guarded(self.ctx, || self.dispatch_range(range, progress))
    }
}

impl GpuEvaluator {
    /// The slot simulation of each network of `nets` under `t` on the GPU, in order: the
    /// shader twin of `traffic::simulate` (all networks of one size: users, macro cells,
    /// UAVs).
    pub fn simulate_networks(
        &self,
        nets: &[crate::traffic::Network],
        t: &crate::phase::PhaseTraffic,
    ) -> Result<Vec<crate::traffic::Outcome>> {
        let ctx = context().map_err(Error::Gpu)?;
        ctx.health()?;
        let Some(net) = nets.first() else {
            return Ok(Vec::new());
        };
        guarded(ctx, || {
            let sim = traffic::Simulator::new(ctx, net, t, self.max_per_dispatch)?;
            let mut out = Vec::with_capacity(nets.len());
            for c in nets.chunks(sim.chunk) {
                out.extend(sim.run(c)?);
            }
            Ok(out)
        })
    }
}

impl Evaluator for GpuEvaluator {
    fn name(&self) -> &'static str {
        "gpu"
    }

    fn adapter(&self) -> String {
        context()
            .map(|c| c.report.label())
            .unwrap_or_else(|e| format!("unavailable: {e}"))
    }

    fn prepare<'a>(
        &'a self,
        ph: &'a Phase,
        p: &'a Placements,
    ) -> Result<Box<dyn PhaseEvaluator + 'a>> {
        let ctx = context().map_err(Error::Gpu)?;
        ctx.health()?;
        if ph.traffic.is_some() {
            let phase = guarded(ctx, || TrafficPhase::new(self, ctx, ph, p))?;
            return Ok(Box::new(phase));
        }
        let phase = guarded(ctx, || GpuPhase::new(self, ctx, ph, p))?;
        Ok(Box::new(phase))
    }
}
