//! Adapter probing and ranking: which adapters wgpu finds, best first, and what `auto`
//! makes of them.

use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use crate::backend::cpu::CpuEvaluator;
use crate::backend::Evaluator;

/// Environment variable restricting the wgpu backends: `vulkan`, `gl`, `vulkan|gl`, `all`.
pub const BACKENDS_ENV: &str = "SKYHAUL_WGPU_BACKENDS";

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
pub(super) struct Probe {
    _instance: wgpu::Instance,
    pub(super) adapters: Vec<(wgpu::Adapter, AdapterReport)>,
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

/// What `skyhaul info` says of adapter `a`.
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

/// Sort key, best first: adapters that run compute shaders, by kind (discrete, integrated,
/// virtual, other, CPU), Vulkan before GL within a kind.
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

/// The process's probe, enumerated on first use.
pub(super) fn probe() -> &'static Probe {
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

/// Why there is no adapter to run on.
pub(super) fn no_adapter() -> String {
    format!(
        "no GPU adapter found (wgpu backends {:?})",
        backends_from_env()
    )
}

/// Whether the best adapter may run `--backend gpu`, or with `hardware_only` `auto`, which
/// refuses software adapters.
pub(super) fn usable(hardware_only: bool) -> Result<(), String> {
    match probe().adapters.first() {
        None => Err(no_adapter()),
        Some((_, r)) if hardware_only && !r.hardware => Err(format!(
            "{} is a software adapter; auto uses the CPU",
            r.label()
        )),
        Some(_) => Ok(()),
    }
}
