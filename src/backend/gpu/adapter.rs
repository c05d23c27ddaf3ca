//! Adapter probing and ranking: which adapters wgpu finds, best first, and what `auto`
//! makes of them.

use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use crate::backend::cpu::CpuEvaluator;
use crate::backend::Evaluator;
use crate::error::{Error, Result};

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

/// What `BACKENDS_ENV` accepts, for its error message.
const BACKENDS_ACCEPTED: &str =
    "expected vulkan (or vk), gl (or gles, opengl), all, or several joined by | or ,";

/// The value of environment variable `var`; None when unset or empty (`VAR= skyhaul …`
/// means unset), an error when it is not UTF-8.
pub(super) fn env_value(var: &'static str, expected: &str) -> Result<Option<String>> {
    match std::env::var(var) {
        Ok(v) if v.trim().is_empty() => Ok(None),
        Ok(v) => Ok(Some(v)),
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(v)) => Err(Error::Env {
            var,
            value: v.to_string_lossy().into_owned(),
            expected: expected.to_string(),
        }),
    }
}

/// The backends `BACKENDS_ENV` names, None when unset; an unknown name is an error that
/// names the variable and what it accepts.
pub(super) fn backends_setting() -> Result<Option<wgpu::Backends>> {
    let Some(v) = env_value(BACKENDS_ENV, BACKENDS_ACCEPTED)? else {
        return Ok(None);
    };
    let mut backends = wgpu::Backends::empty();
    for b in v.split(['|', ',']) {
        backends |= match b.trim().to_ascii_lowercase().as_str() {
            "vulkan" | "vk" => wgpu::Backends::VULKAN,
            "gl" | "gles" | "opengl" => wgpu::Backends::GL,
            "all" => wgpu::Backends::all(),
            other => {
                return Err(Error::Env {
                    var: BACKENDS_ENV,
                    value: v.clone(),
                    expected: format!("unknown backend {other:?}; {BACKENDS_ACCEPTED}"),
                })
            }
        };
    }
    Ok(Some(backends))
}

/// The backends to probe, in turn: the env var's choice, or Vulkan and then GL only if
/// Vulkan has no adapter (a second driver stack costs start-up time and adds nothing when
/// Vulkan already answered). A bad value probes nothing; `GpuEvaluator::new` and the
/// commands refuse it first (`check_env`).
fn backends_from_env() -> Vec<wgpu::Backends> {
    match backends_setting() {
        Ok(Some(b)) => vec![b],
        Ok(None) => vec![wgpu::Backends::VULKAN, wgpu::Backends::GL],
        Err(_) => vec![wgpu::Backends::empty()],
    }
}

/// Sets `XDG_RUNTIME_DIR` to a private folder when it is unset or empty: Mesa's drivers
/// print "error: XDG_RUNTIME_DIR is invalid or not set in the environment." on every adapter
/// probe without it (headless machines, batch jobs, containers). The folder is
/// `skyhaul-runtime-<uid>` in the temporary folder, made with mode 0700 and kept for later
/// runs (one per user, as Qt does with `runtime-<user>`), so that no run, not even a killed
/// one, leaves a folder of its own behind. It is used only if it is a real folder (not a
/// symlink) of this user that no one else may enter; otherwise the variable stays unset.
/// Call before any other thread starts: changing the environment races with threads reading
/// it.
pub fn private_runtime_dir() {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    const VAR: &str = "XDG_RUNTIME_DIR";
    if std::env::var_os(VAR).is_some_and(|v| !v.is_empty()) {
        return;
    }
    // SAFETY: geteuid has no preconditions and cannot fail.
    let uid = unsafe { libc::geteuid() };
    let dir = std::env::temp_dir().join(format!("skyhaul-runtime-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    let private = std::fs::symlink_metadata(&dir)
        .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.mode() & 0o077 == 0);
    if private {
        std::env::set_var(VAR, &dir);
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
pub(super) fn usable(hardware_only: bool) -> std::result::Result<(), String> {
    match probe().adapters.first() {
        None => Err(no_adapter()),
        Some((_, r)) if hardware_only && !r.hardware => Err(format!(
            "{} is a software adapter; auto uses the CPU",
            r.label()
        )),
        Some(_) => Ok(()),
    }
}
