//! The GPU backend: `shaders/link.wgsl` through wgpu, one invocation per placement, in f32.
//!
//! One [`Context`] per process (instance, adapter, device, pipelines, bind-group layouts),
//! built on first use. Each `evaluate_all` uploads the phase's gains once (f32 casts of
//! `PhaseGains`) and dispatches the placements in chunks that fit the adapter's limits:
//! 65 535 workgroups per dimension and the storage-binding size, which bounds the per-
//! invocation scratch the percentiles sort in. Every wgpu error of a run — validation, out
//! of memory, device lost, a panic inside wgpu — comes back as `Error::Gpu`, so that
//! `oracle::build_phase` can finish on the CPU under `auto`.

use std::borrow::Cow;
use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{mpsc, Arc, Mutex, OnceLock};

use bytemuck::Zeroable;
use glam::DVec3;
use wgpu::util::DeviceExt;

use super::cpu::CpuEvaluator;
use super::Evaluator;
use crate::antenna::Sector;
use crate::error::{Error, Result};
use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::{MAX_MACRO, SECTORS, UAVS};
use crate::phase::cand_sums::{takes_by, CandidateSums};
use crate::phase::gains::{PhaseGains, MACRO_ROW};
use crate::phase::Phase;
use crate::placement::Placements;
use crate::propagation::LinkLoss;
use crate::scenario::{Profile, Scenario};
use types::{
    GpuCand, GpuCandUser, GpuKpis, GpuLinkQuery, GpuLinkResult, GpuPair, GpuUser, LinkParams,
    Params,
};

pub mod types;

/// WGSL sources. WGSL has no `#include`: each module is its files concatenated, types first.
pub mod shaders {
    pub const TYPES: &str = include_str!("../../../shaders/types.wgsl");
    pub const PROPAGATION: &str = include_str!("../../../shaders/propagation.wgsl");
    pub const ANTENNA: &str = include_str!("../../../shaders/antenna.wgsl");
    pub const LINK: &str = include_str!("../../../shaders/link.wgsl");
    pub const RATES_SCRATCH: &str = include_str!("../../../shaders/rates_scratch.wgsl");
    pub const RATES_PRIVATE: &str = include_str!("../../../shaders/rates_private.wgsl");
    pub const LINKS: &str = include_str!("../../../shaders/links.wgsl");

    /// Every shader file with the files it needs before it, in order: (name, sources).
    pub const FILES: [(&str, &[&str]); 6] = [
        ("types.wgsl", &[TYPES]),
        ("propagation.wgsl", &[TYPES, PROPAGATION]),
        ("antenna.wgsl", &[TYPES, ANTENNA]),
        ("link.wgsl", &[TYPES, RATES_SCRATCH, LINK]),
        ("rates_private.wgsl", &[TYPES, RATES_PRIVATE, LINK]),
        ("links.wgsl", &[TYPES, PROPAGATION, ANTENNA, LINKS]),
    ];

    /// Most MC users whose rates the `evaluate` kernel keeps in private memory
    /// (`rates_private.wgsl`); phases with more use the scratch buffer (`rates_scratch.wgsl`).
    /// Kept in sync with shaders/rates_private.wgsl `PRIVATE_MC`.
    pub const PRIVATE_MC: usize = 128;

    /// Whether a phase with `n_mc` MC users runs the private-memory module.
    pub fn private_rates(n_mc: usize) -> bool {
        n_mc <= PRIVATE_MC
    }

    /// The module of the `evaluate` kernel, with the MC users' rates in private memory or in
    /// the scratch buffer.
    pub fn evaluate_module(private_rates: bool) -> String {
        let rates = if private_rates {
            RATES_PRIVATE
        } else {
            RATES_SCRATCH
        };
        [TYPES, rates, LINK].join("\n")
    }

    /// The module of the `links` kernel.
    pub fn links_module() -> String {
        [TYPES, PROPAGATION, ANTENNA, LINKS].join("\n")
    }
}

/// Workgroup size of both kernels (`@workgroup_size(64)` in the shaders).
pub const WORKGROUP_SIZE: u32 = 64;

/// Environment variable restricting the wgpu backends: `vulkan`, `gl`, `vulkan|gl`, `all`.
pub const BACKENDS_ENV: &str = "SKYHAUL_WGPU_BACKENDS";
/// Environment variable capping placements per dispatch (tests of the chunking).
pub const MAX_PLACEMENTS_ENV: &str = "SKYHAUL_GPU_MAX_PLACEMENTS";

/// One adapter wgpu found, as `skyhaul info` prints it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterReport {
    pub name: String,
    /// "Vulkan", "Gl", ...
    pub backend: String,
    /// "DiscreteGpu", "IntegratedGpu", "VirtualGpu", "Cpu", "Other".
    pub device_type: String,
    pub driver: String,
    /// A hardware adapter (discrete, integrated or virtual GPU): what `auto` accepts.
    pub hardware: bool,
    /// Whether it runs compute shaders at all (some GL adapters do not).
    pub compute: bool,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_invocations_per_workgroup: u32,
    pub max_storage_buffers_per_shader_stage: u32,
}

impl AdapterReport {
    /// "name [Backend, DeviceType]", the form `Evaluator::adapter` and the table JSON use.
    pub fn label(&self) -> String {
        format!("{} [{}, {}]", self.name, self.backend, self.device_type)
    }
}

impl fmt::Display for AdapterReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: driver {:?}, {}, compute {}, max storage binding {} MiB, max buffer {} MiB, \
             {} workgroups/dim, {} invocations/workgroup, {} storage buffers/stage",
            self.label(),
            self.driver,
            if self.hardware {
                "hardware"
            } else {
                "software"
            },
            if self.compute { "yes" } else { "no" },
            self.max_storage_buffer_binding_size >> 20,
            self.max_buffer_size >> 20,
            self.max_compute_workgroups_per_dimension,
            self.max_compute_invocations_per_workgroup,
            self.max_storage_buffers_per_shader_stage,
        )
    }
}

/// The adapters wgpu finds, best first (hardware before software, Vulkan before GL).
pub fn adapters_report() -> Vec<AdapterReport> {
    probe().adapters.iter().map(|(_, r)| r.clone()).collect()
}

/// Which backend `--backend auto` would use and why, one line for `skyhaul info`.
pub fn auto_would_use() -> String {
    match probe().adapters.first() {
        Some((_, r)) if r.hardware && r.compute => format!("gpu: {}", r.label()),
        Some((_, r)) => format!(
            "cpu: {}; the best adapter, {}, is a software adapter, slower than rayon for \
             this work",
            CpuEvaluator.adapter(),
            r.label()
        ),
        None => format!("cpu: {}; no GPU adapter found", CpuEvaluator.adapter()),
    }
}

/// The instance and its adapters, enumerated once per process.
struct Probe {
    _instance: wgpu::Instance,
    adapters: Vec<(wgpu::Adapter, AdapterReport)>,
}

/// The backends to probe, in turn: the env var's choice, or Vulkan and then GL only if
/// Vulkan has no adapter (a second driver stack costs start-up time and adds nothing when
/// Vulkan already answered).
fn backends_from_env() -> Vec<wgpu::Backends> {
    match std::env::var(BACKENDS_ENV) {
        Ok(v) => vec![v
            .split(['|', ','])
            .map(|b| match b.trim().to_ascii_lowercase().as_str() {
                "vulkan" | "vk" => wgpu::Backends::VULKAN,
                "gl" | "gles" | "opengl" => wgpu::Backends::GL,
                "all" => wgpu::Backends::all(),
                _ => wgpu::Backends::empty(),
            })
            .fold(wgpu::Backends::empty(), |a, b| a | b)],
        Err(_) => vec![wgpu::Backends::VULKAN, wgpu::Backends::GL],
    }
}

fn report(a: &wgpu::Adapter) -> AdapterReport {
    let info = a.get_info();
    let l = a.limits();
    AdapterReport {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: [info.driver.as_str(), info.driver_info.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" "),
        hardware: matches!(
            info.device_type,
            wgpu::DeviceType::DiscreteGpu
                | wgpu::DeviceType::IntegratedGpu
                | wgpu::DeviceType::VirtualGpu
        ),
        compute: a
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS),
        max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
        max_buffer_size: l.max_buffer_size,
        max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
        max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
        max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
    }
}

fn rank(r: &AdapterReport) -> (u8, u8) {
    let kind = match r.device_type.as_str() {
        "DiscreteGpu" => 0,
        "IntegratedGpu" => 1,
        "VirtualGpu" => 2,
        "Other" => 3,
        _ => 4,
    };
    (
        if r.compute { kind } else { 9 },
        if r.backend == "Vulkan" { 0 } else { 1 },
    )
}

fn probe() -> &'static Probe {
    static PROBE: OnceLock<Probe> = OnceLock::new();
    PROBE.get_or_init(|| {
        let mut last = None;
        for backends in backends_from_env() {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.backends = backends;
            let instance = wgpu::Instance::new(desc);
            // A broken driver can panic inside enumeration; that is "no adapter", not a crash.
            let found = catch_unwind(AssertUnwindSafe(|| {
                pollster::block_on(instance.enumerate_adapters(backends))
            }))
            .unwrap_or_default();
            let mut adapters: Vec<_> = found
                .into_iter()
                .map(|a| {
                    let r = report(&a);
                    (a, r)
                })
                .collect();
            adapters.sort_by_key(|(_, r)| rank(r));
            let probe = Probe {
                _instance: instance,
                adapters,
            };
            if probe.adapters.iter().any(|(_, r)| r.compute) {
                return probe;
            }
            last = Some(probe);
        }
        last.unwrap_or(Probe {
            _instance: wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle()),
            adapters: Vec::new(),
        })
    })
}

/// Device, queue, pipelines and layouts, built once per process on the best adapter.
struct Context {
    report: AdapterReport,
    limits: wgpu::Limits,
    device: wgpu::Device,
    queue: wgpu::Queue,
    eval_layout: wgpu::BindGroupLayout,
    /// The `evaluate` kernel with the MC users' rates in the scratch buffer, and in private
    /// memory (`shaders::evaluate_module`).
    eval_pipelines: [wgpu::ComputePipeline; 2],
    links_layout: wgpu::BindGroupLayout,
    links_pipeline: wgpu::ComputePipeline,
    /// Errors outside any error scope; wgpu's default handler would panic.
    uncaptured: Arc<Mutex<Vec<String>>>,
    /// Why the device was lost, once it is.
    lost: Arc<Mutex<Option<String>>>,
}

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// Pushes the three error scopes a run needs; `pop_scopes` returns the first error caught.
fn push_scopes(device: &wgpu::Device) -> [wgpu::ErrorScopeGuard; 3] {
    [
        device.push_error_scope(wgpu::ErrorFilter::Validation),
        device.push_error_scope(wgpu::ErrorFilter::OutOfMemory),
        device.push_error_scope(wgpu::ErrorFilter::Internal),
    ]
}

/// What naga adds to our shaders: everything wgpu adds by default except the counter it
/// puts in every loop so that a malicious shader cannot hang the device. Our loops all end:
/// the `for` loops run to counts from `Params` and the host's `GpuPair` rows, and Wirth's
/// selection (`select_rank`) narrows its range on every pass. The counters cost 12-17 % of
/// a table on lavapipe (medians 438-444 against 363-387 ms, alternated); on lavapipe the
/// driver's own loop budget and the canary (`canary` in shaders/link.wgsl) still catch a
/// loop cut short.
/// Index clamps stay: without them the table took 580-618 ms instead of 404-421.
fn runtime_checks() -> wgpu::ShaderRuntimeChecks {
    let mut checks = wgpu::ShaderRuntimeChecks::checked();
    checks.force_loop_bounding = false;
    checks
}

fn pop_scopes(scopes: [wgpu::ErrorScopeGuard; 3]) -> Option<String> {
    let mut first = None;
    for s in scopes.into_iter().rev() {
        if let Some(e) = pollster::block_on(s.pop()) {
            first.get_or_insert_with(|| e.to_string());
        }
    }
    first
}

impl Context {
    fn new(adapter: &wgpu::Adapter, report: AdapterReport) -> std::result::Result<Self, String> {
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("skyhaul"),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| format!("requesting a device on {}: {e}", report.label()))?;
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        let lost = Arc::new(Mutex::new(None));
        let lost_sink = lost.clone();
        device.set_device_lost_callback(move |reason, msg| {
            if let Ok(mut l) = lost_sink.lock() {
                *l = Some(format!("device lost ({reason:?}): {msg}"));
            }
        });

        let scopes = push_scopes(&device);
        let eval_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("evaluate"),
            entries: &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, true),
                storage_entry(4, true),
                storage_entry(5, true),
                storage_entry(6, false),
                storage_entry(7, false),
                storage_entry(8, true),
            ],
        });
        let links_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("links"),
            entries: &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, false),
            ],
        });
        let pipeline = |layout: &wgpu::BindGroupLayout, source: String, entry: &str| {
            let desc = wgpu::ShaderModuleDescriptor {
                label: Some(entry),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            };
            // SAFETY: `runtime_checks` keeps every check but the loop bound, and every loop
            // of shaders/ ends (see there).
            let module = unsafe { device.create_shader_module_trusted(desc, runtime_checks()) };
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let eval_pipelines =
            [false, true].map(|p| pipeline(&eval_layout, shaders::evaluate_module(p), "evaluate"));
        let links_pipeline = pipeline(&links_layout, shaders::links_module(), "links");
        if let Some(e) = pop_scopes(scopes) {
            return Err(format!("building the pipelines on {}: {e}", report.label()));
        }
        Ok(Context {
            report,
            limits,
            device,
            queue,
            eval_layout,
            eval_pipelines,
            links_layout,
            links_pipeline,
            uncaptured,
            lost,
        })
    }

    /// Fails once the device is lost or an error escaped the scopes.
    fn health(&self) -> Result<()> {
        if let Some(l) = self.lost.lock().ok().and_then(|l| l.clone()) {
            return Err(Error::Gpu(format!("{}: {l}", self.report.label())));
        }
        if let Some(e) = self.uncaptured.lock().ok().and_then(|mut v| v.pop()) {
            return Err(Error::Gpu(format!("{}: {e}", self.report.label())));
        }
        Ok(())
    }

    /// Largest single storage binding / buffer this device takes [bytes].
    fn max_binding(&self) -> u64 {
        self.limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
    }

    fn storage(&self, label: &str, bytes: &[u8]) -> Result<wgpu::Buffer> {
        // wgpu refuses zero-sized bindings; an empty input still gets one word.
        let padded;
        let contents = if bytes.is_empty() {
            padded = [0u8; 4];
            &padded[..]
        } else {
            bytes
        };
        if contents.len() as u64 > self.max_binding() {
            return Err(Error::Gpu(format!(
                "{label}: {} MiB exceeds the adapter's {} MiB storage binding",
                contents.len() >> 20,
                self.max_binding() >> 20
            )));
        }
        Ok(self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            }))
    }

    fn uniform(&self, label: &str, bytes: &[u8]) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            })
    }

    /// Waits for the queue and maps `staging` for reading.
    fn read_back<T: bytemuck::Pod>(&self, staging: &wgpu::Buffer, n: usize) -> Result<Vec<T>> {
        let (tx, rx) = mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| {
                Error::Gpu(format!(
                    "{}: waiting for the dispatch: {e}",
                    self.report.label()
                ))
            })?;
        match rx.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                return Err(Error::Gpu(format!(
                    "{}: mapping the results: {e}",
                    self.report.label()
                )))
            }
            Err(_) => {
                return Err(Error::Gpu(format!(
                    "{}: the results were never mapped",
                    self.report.label()
                )))
            }
        }
        let out = {
            let view = staging.get_mapped_range(..).map_err(|e| {
                Error::Gpu(format!(
                    "{}: reading the results: {e:?}",
                    self.report.label()
                ))
            })?;
            bytemuck::cast_slice::<u8, T>(&view)[..n].to_vec()
        };
        staging.unmap();
        Ok(out)
    }

    fn staging(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }
}

fn context() -> std::result::Result<&'static Context, String> {
    static CONTEXT: OnceLock<std::result::Result<Context, String>> = OnceLock::new();
    CONTEXT
        .get_or_init(|| {
            let (adapter, report) = probe().adapters.first().ok_or_else(|| {
                format!(
                    "no GPU adapter found (wgpu backends {:?})",
                    backends_from_env()
                )
            })?;
            if !report.compute {
                return Err(format!("{} cannot run compute shaders", report.label()));
            }
            catch_unwind(AssertUnwindSafe(|| Context::new(adapter, report.clone()))).unwrap_or_else(
                |_| Err(format!("wgpu panicked while setting up {}", report.label())),
            )
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// One link for [`GpuEvaluator::links`]: a BS sector at `from` towards a receiver at `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkQuery {
    pub from: DVec3,
    pub to: DVec3,
    pub sector: Sector,
}

/// What the `links` kernel computes for a link: `propagation::link_loss` and
/// `antenna::sector_gain_dbi`, in f32.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkResult {
    pub loss: LinkLoss,
    pub gain_dbi: f64,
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
        match probe().adapters.first() {
            None => {
                return Err(Error::Gpu(format!(
                    "no GPU adapter found (wgpu backends {:?})",
                    backends_from_env()
                )))
            }
            Some((_, r)) if hardware_only && !r.hardware => {
                return Err(Error::Gpu(format!(
                    "{} is a software adapter; auto uses the CPU",
                    r.label()
                )))
            }
            Some(_) => {}
        }
        context().map_err(Error::Gpu)?;
        let max_per_dispatch = std::env::var(MAX_PLACEMENTS_ENV)
            .ok()
            .and_then(|v| v.parse().ok())
            .filter(|n| *n > 0);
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

    /// Placements per dispatch for `scratch_stride` f32 slots of scratch per placement.
    fn chunk_len(&self, ctx: &Context, scratch_stride: usize) -> usize {
        let by_groups =
            ctx.limits.max_compute_workgroups_per_dimension as usize * WORKGROUP_SIZE as usize;
        let per = (scratch_stride * 4).max(size_of::<GpuKpis>()) as u64;
        let by_binding = (ctx.max_binding() / per) as usize;
        let mut n = by_groups.min(by_binding).max(1);
        if let Some(cap) = self.max_per_dispatch {
            n = n.min(cap);
        }
        n
    }

    /// Path loss and sector gain of each link with the scenario's profile and antenna, on the
    /// GPU (the `links` kernel): the shader twins of `propagation` and `antenna`.
    pub fn links(&self, s: &Scenario, queries: &[LinkQuery]) -> Result<Vec<LinkResult>> {
        let ctx = context().map_err(Error::Gpu)?;
        ctx.health()?;
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        guarded(ctx, || self.links_inner(ctx, s, queries))
    }

    fn links_inner(
        &self,
        ctx: &Context,
        s: &Scenario,
        queries: &[LinkQuery],
    ) -> Result<Vec<LinkResult>> {
        let tr = s.propagation.profile == Profile::Tr38901;
        let n = queries.len();
        let by_groups =
            ctx.limits.max_compute_workgroups_per_dimension as usize * WORKGROUP_SIZE as usize;
        if n > by_groups {
            return Err(Error::Gpu(format!(
                "{n} links exceed one dispatch ({by_groups})"
            )));
        }
        let lp = LinkParams {
            profile: tr as u32,
            mechanical: s.mechanical_tilt() as u32,
            n: n as u32,
            _pad: 0,
            fc_ghz: s.layout.carrier_ghz as f32,
            max_gain_dbi: s.antenna.max_gain_dbi as f32,
            beamwidth_deg: s.antenna.beamwidth_deg as f32,
            max_attenuation_db: s.antenna.max_attenuation_db as f32,
        };
        let q: Vec<GpuLinkQuery> = queries
            .iter()
            .map(|q| GpuLinkQuery {
                from: q.from.as_vec3().to_array(),
                azimuth_deg: q.sector.azimuth_deg as f32,
                to: q.to.as_vec3().to_array(),
                downtilt_deg: q.sector.downtilt_deg as f32,
            })
            .collect();
        let out_bytes = (n * size_of::<GpuLinkResult>()) as u64;
        let params = ctx.uniform("links params", bytemuck::bytes_of(&lp));
        let input = ctx.storage("links queries", bytemuck::cast_slice(&q))?;
        let output = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("links results"),
            size: out_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = ctx.staging("links staging", out_bytes);
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("links"),
            layout: &ctx.links_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: input.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: output.as_entire_binding(),
                },
            ],
        });
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("links"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("links"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&ctx.links_pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP_SIZE), 1, 1);
        }
        enc.copy_buffer_to_buffer(&output, 0, &staging, 0, out_bytes);
        ctx.queue.submit([enc.finish()]);
        let r: Vec<GpuLinkResult> = ctx.read_back(&staging, n)?;
        Ok(r.iter()
            .map(|r| LinkResult {
                loss: LinkLoss {
                    d2d: r.d2d as f64,
                    d3d: r.d3d as f64,
                    p_los: r.p_los as f64,
                    pl_los_db: r.pl_los_db as f64,
                    pl_nlos_db: r.pl_nlos_db as f64,
                    pl_db: r.pl_db as f64,
                },
                gain_dbi: r.gain_dbi as f64,
            })
            .collect())
    }

    fn evaluate_inner(
        &self,
        ctx: &Context,
        ph: &Phase,
        p: &Placements,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        let g = &ph.gains;
        let inputs = PhaseInputs::new(ph, p)?;
        let total = p.len();
        let chunk = self.chunk_len(ctx, inputs.scratch_stride).min(total);
        let users = ctx.storage("users", bytemuck::cast_slice(&inputs.users))?;
        let g_um = ctx.storage("g_um", bytemuck::cast_slice(&inputs.g_um))?;
        let cand_users = ctx.storage("cand_users", bytemuck::cast_slice(&inputs.cand_users))?;
        let cands = ctx.storage("cands", bytemuck::cast_slice(&inputs.cands))?;
        let pairs = ctx.storage("pairs", bytemuck::cast_slice(&inputs.pairs))?;
        let overlap = ctx.storage("overlap", bytemuck::cast_slice(&inputs.overlap))?;
        let out_bytes = (chunk * size_of::<GpuKpis>()) as u64;
        let out = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kpis"),
            size: out_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let scratch = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scratch"),
            size: (chunk * inputs.scratch_stride * 4).max(4) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let staging = ctx.staging("kpis staging", out_bytes);
        let mut rows = Vec::with_capacity(total);
        let mut first = 0;
        while first < total {
            let n = chunk.min(total - first);
            let mut params = inputs.params;
            params.first = first as u32;
            params.n_placements = n as u32;
            let ubuf = ctx.uniform("params", bytemuck::bytes_of(&params));
            let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("evaluate"),
                layout: &ctx.eval_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: ubuf.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: users.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: g_um.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: cand_users.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: cands.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: pairs.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: out.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: scratch.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 8,
                        resource: overlap.as_entire_binding(),
                    },
                ],
            });
            let mut enc = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("evaluate"),
                });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("evaluate"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&ctx.eval_pipelines[inputs.private_rates as usize]);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP_SIZE), 1, 1);
            }
            enc.copy_buffer_to_buffer(&out, 0, &staging, 0, (n * size_of::<GpuKpis>()) as u64);
            ctx.queue.submit([enc.finish()]);
            let got: Vec<GpuKpis> = ctx.read_back(&staging, n)?;
            if let Some(j) = got.iter().position(|k| k.complete != 1) {
                return Err(Error::Gpu(format!(
                    "{}: the adapter cut placement {}'s loops short (llvmpipe/lavapipe allow 65 535 loop \
                     iterations per invocation); {} users are too many for this adapter",
                    ctx.report.label(),
                    first + j,
                    g.n_users
                )));
            }
            rows.extend(got.iter().map(to_kpis));
            first += n;
            progress(first);
        }
        Ok(rows)
    }
}

/// Runs `f` inside error scopes, turning every wgpu failure (scoped error, uncaptured error,
/// device loss, panic) into `Error::Gpu`.
fn guarded<T>(ctx: &Context, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let scopes = push_scopes(&ctx.device);
    let r = catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| {
        Err(Error::Gpu(format!(
            "{}: wgpu panicked during the run",
            ctx.report.label()
        )))
    });
    let scoped = pop_scopes(scopes);
    ctx.health()?;
    match (r, scoped) {
        (_, Some(e)) => Err(Error::Gpu(format!("{}: {e}", ctx.report.label()))),
        (r, None) => r,
    }
}

fn to_kpis(k: &GpuKpis) -> PlacementKpis {
    let kpis = |a: &[f32; 6]| Kpis::from_array(a.map(f64::from));
    PlacementKpis {
        mc: kpis(&k.mc),
        region: std::array::from_fn(|r| kpis(&k.region[r])),
        bh_dl: k.bh_dl.map(f64::from),
        bh_ul: k.bh_ul.map(f64::from),
        donor: k.donor,
        mean_dl_all: k.mean_dl_all as f64,
        mean_ul_all: k.mean_ul_all as f64,
    }
}

/// The f32 buffers of one phase and the constant part of `Params`.
struct PhaseInputs {
    params: Params,
    scratch_stride: usize,
    /// Whether the MC users' rates fit in private memory (`shaders::private_rates`).
    private_rates: bool,
    users: Vec<GpuUser>,
    g_um: Vec<[f32; 4]>,
    cand_users: Vec<GpuCandUser>,
    cands: Vec<GpuCand>,
    pairs: Vec<GpuPair>,
    overlap: Vec<u32>,
}

impl PhaseInputs {
    fn new(ph: &Phase, p: &Placements) -> Result<Self> {
        let g = &ph.gains;
        let (n, nc, nk) = (g.n_users, g.n_macro(), g.n_cand);
        if nc > MAX_MACRO || nk == 0 || p.all().len() != nk {
            return Err(Error::Gpu(format!(
                "the GPU evaluates placements of the disaster case: got {nc} macro cells and {nk} candidates for {} placements",
                p.len()
            )));
        }
        if p.len() > u32::MAX as usize || nk * n > u32::MAX as usize {
            return Err(Error::Gpu("the scenario exceeds 32-bit indices".into()));
        }
        let kc = &g.consts;
        let sums = kernel_sums(ph);
        let order = visit_order(g, &sums.takes);
        // The MC users come first, in `g.mc`'s order, so its regions are the segments.
        let start = g.mc.start.map(|x| x as u32);
        let seg_start = [start[0], start[1], start[2], 0];
        let seg_len = [
            start[1] - start[0],
            start[2] - start[1],
            start[3] - start[2],
            start[3],
        ];
        let counts = p.counts();
        let rows = |v: &[f64]| -> [[f32; 4]; 6] {
            std::array::from_fn(|r| {
                std::array::from_fn(|l| v.get(4 * r + l).map_or(0.0, |x| *x as f32))
            })
        };
        let private_rates = shaders::private_rates(seg_len[3] as usize);
        // f32 slots of scratch per invocation: none when the rates stay in private memory.
        let scratch_stride = if private_rates { 0 } else { 2 * seg_len[3] };
        let mut n_best_macro = [[0u32; 4]; 6];
        for &b in &g.best_macro {
            n_best_macro[b as usize / 4][b as usize % 4] += 1;
        }
        let params = Params {
            n_users: n as u32,
            n_macro: nc as u32,
            n_cand: nk as u32,
            n_placements: 0,
            first: 0,
            scratch_stride,
            n_mc: seg_len[3],
            truncated: kc.truncated as u32,
            canary_len: 2,
            n_takeable: order.n_takeable as u32,
            _pad: [0; 2],
            counts: [counts[0] as u32, counts[1] as u32, counts[2] as u32, 0],
            offsets: [
                p.offset(0) as u32,
                p.offset(1) as u32,
                p.offset(2) as u32,
                0,
            ],
            seg_start,
            seg_len,
            power: [kc.p_macro_mw, kc.p_uav_mw, kc.noise_mw, kc.drop_sinr].map(|x| x as f32),
            tdd: kc.tdd.map(|x| x as f32),
            band: [kc.bandwidth_hz as f32, 0.0, 0.0, 0.0],
            trunc_att_min: [
                kc.trunc_att[0],
                kc.trunc_att[1],
                kc.trunc_min_sinr[0],
                kc.trunc_min_sinr[1],
            ]
            .map(|x| x as f32),
            trunc_max: [kc.trunc_max[0] as f32, kc.trunc_max[1] as f32, 0.0, 0.0],
            ul_macro_users: rows(&g.ul_macro_users_mw),
            macro_ids: std::array::from_fn(|r| {
                std::array::from_fn(|l| g.macro_ids.get(4 * r + l).copied().unwrap_or(0))
            }),
            n_best_macro,
        };
        let users = order
            .users
            .iter()
            .map(|&u| {
                let b = g.best_macro[u];
                let rx = g.p_ul_macro_mw[u] * g.g_mu(b as usize, u);
                let [rsrp, other, p_ul] = [
                    g.rsrp_macro_mw[u],
                    g.dl_other_macro_mw[u],
                    g.p_ul_macro_mw[u],
                ]
                .map(|x| x as f32);
                GpuUser {
                    on_macro: [rsrp.to_bits(), p_ul.to_bits(), b, 0],
                    rates: [rsrp.to_bits(), other.to_bits(), (rx as f32).to_bits(), b],
                }
            })
            .collect();
        let g_um = order
            .users
            .iter()
            .flat_map(|&u| g.g_um[u * MACRO_ROW..][..MACRO_ROW].chunks_exact(4))
            .map(|c| std::array::from_fn(|l| c[l] as f32))
            .collect();
        let mut cand_users = Vec::with_capacity(nk * n);
        for k in 0..nk {
            for &u in &order.users {
                let best = g.best_sector[k * n + u];
                let gain: [f32; 3] = std::array::from_fn(|s| g.g_au(k, s, u) as f32);
                cand_users.push(GpuCandUser {
                    gain_rsrp: [gain[0], gain[1], gain[2], rsrp_uav_f32(g, k, u)],
                    winner: [(g.p_ul_uav_mw[k * n + u] as f32).to_bits(), best],
                    _pad: [0; 2],
                });
            }
        }
        let cands = (0..nk).map(|k| gpu_cand(g, &sums, k)).collect();
        let (pairs, overlap) = gpu_pairs(g, p, &sums, &order);
        debug_assert_eq!(SECTORS * UAVS, 9);
        Ok(PhaseInputs {
            params,
            scratch_stride: scratch_stride as usize,
            private_rates,
            users,
            g_um,
            cand_users,
            cands,
            pairs,
            overlap,
        })
    }
}

// The kernel reads `PhaseGains::g_um`'s padded user rows as MACRO_ROWS = 6 vec4 rows.
const _: () = assert!(MACRO_ROW == 24);

/// The biased RSRP `link::associate` compares (`PhaseGains::rsrp_uav_mw`) [mW], rounded once,
/// so that the kernel compares the numbers the CPU does.
fn rsrp_uav_f32(g: &PhaseGains, k: usize, u: usize) -> f32 {
    g.rsrp_uav_mw[k * g.n_users + u] as f32
}

/// The candidates' sums for the users the kernel's f32 comparison lets each candidate take
/// (`takes_user`): the phase's own where that comparison agrees with the f64 one for every
/// candidate and user (nearly always), else summed again.
fn kernel_sums(ph: &Phase) -> Cow<'_, CandidateSums> {
    let g = &ph.gains;
    let takes = takes_by(g, |k, u| takes_user(g, k, u));
    if takes == ph.sums.takes {
        Cow::Borrowed(&ph.sums)
    } else {
        Cow::Owned(CandidateSums::with_takes(g, takes))
    }
}

/// Candidate k's row of the sums in f32 (`GpuCand`).
fn gpu_cand(g: &PhaseGains, cs: &CandidateSums, k: usize) -> GpuCand {
    let mut c = GpuCand::zeroed();
    for s in 0..SECTORS {
        c.n_alone[s] = cs.n_alone[k * SECTORS + s];
        c.ul_alone_mw[s] = cs.ul_alone_mw[k * SECTORS + s] as f32;
    }
    for v in 0..g.n_macro() {
        let (r, l) = (v / 4, v % 4);
        c.n_alone_macro[r][l] = cs.n_alone_macro[k * MACRO_ROW + v];
        c.ul1_moves_mw[r][l] = cs.ul1_moves_mw[k * MACRO_ROW + v] as f32;
        c.ul2_moves_mw[r][l] = cs.ul2_moves_mw[k * MACRO_ROW + v] as f32;
        c.g_bh[r][l] = g.g_bh(k, v) as f32;
    }
    c.donor = g.donor[k];
    c.p_bh_ul_mw = g.p_bh_ul_mw[k] as f32;
    c
}

/// Every (from, to) pair of candidates of different UAVs in f32 (`GpuPair`), and the users
/// both can take as positions in visiting order (listed once, where from's UAV is first).
fn gpu_pairs(
    g: &PhaseGains,
    p: &Placements,
    cs: &CandidateSums,
    order: &VisitOrder,
) -> (Vec<GpuPair>, Vec<u32>) {
    let nk = g.n_cand;
    let uav: Vec<usize> = (0..nk)
        .map(|k| (0..UAVS).rfind(|&m| p.offset(m) <= k).unwrap_or(0))
        .collect();
    let mut position = vec![0u32; g.n_users];
    for (i, &u) in order.users.iter().enumerate() {
        position[u] = i as u32;
    }
    let mut pairs = vec![GpuPair::zeroed(); nk * nk];
    let mut overlap = Vec::new();
    for from in 0..nk {
        for to in (0..nk).filter(|&to| uav[to] != uav[from]) {
            let pair = &mut pairs[from * nk + to];
            for (s, d) in cs.moves_at(from, to).iter().enumerate() {
                pair.ul_moves_mw[s] = *d as f32;
            }
            if uav[from] < uav[to] {
                let start = overlap.len();
                overlap.extend(cs.overlap(from, to).iter().map(|&u| position[u as usize]));
                overlap[start..].sort_unstable();
                pair.overlap = [start as u32, (overlap.len() - start) as u32];
            }
        }
    }
    (pairs, overlap)
}

/// Whether candidate k's biased RSRP beats the macro's for user u, in the f32 the kernel
/// compares.
fn takes_user(g: &PhaseGains, k: usize, u: usize) -> bool {
    rsrp_uav_f32(g, k, u) > g.rsrp_macro_mw[u] as f32
}

/// The order the kernel visits the users in (see link.wgsl): the MC users region by region,
/// then the others that some candidate can take (in some list of `takes`, the kernel's
/// `kernel_sums`), then those none can take, which are never on a UAV.
struct VisitOrder {
    /// Original user indices in visiting order.
    users: Vec<usize>,
    /// The MC users and those some candidate can take, the users before the rest.
    n_takeable: usize,
}

fn visit_order(g: &PhaseGains, takes: &[Vec<u32>]) -> VisitOrder {
    let n = g.n_users;
    let mut can_take = vec![false; n];
    for &u in takes.iter().flatten() {
        can_take[u as usize] = true;
    }
    let takeable = |u: usize| can_take[u];
    let mut users: Vec<usize> = g.mc.users.iter().map(|&u| u as usize).collect();
    let (mut can, mut never): (Vec<usize>, Vec<usize>) = (0..n)
        .filter(|&u| g.region[u] == 0)
        .partition(|&u| takeable(u));
    users.append(&mut can);
    let n_takeable = users.len();
    users.append(&mut never);
    VisitOrder { users, n_takeable }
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

    fn evaluate_all(
        &self,
        ph: &Phase,
        p: &Placements,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PlacementKpis>> {
        let ctx = context().map_err(Error::Gpu)?;
        ctx.health()?;
        guarded(ctx, || self.evaluate_inner(ctx, ph, p, progress))
    }
}
