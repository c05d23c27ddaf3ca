//! The device side: one [`Context`] per process (device, queue, both kernels' pipelines and
//! bind-group layouts), its error scopes and health, and the buffers a run uploads and
//! reads back. Every wgpu error of a run — validation, out of memory, device lost, a panic
//! inside wgpu — comes back as `Error::Gpu` ([`guarded`]).

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{mpsc, Arc, Mutex, OnceLock};

use wgpu::util::DeviceExt;

use super::adapter::{no_adapter, probe, AdapterReport};
use super::shaders::{
    self, Binding, EVALUATE_BINDINGS, LINKS_BINDINGS, TRAFFIC_BINDINGS, WORKGROUP_SIZE,
};
use crate::error::{Error, Result};
use crate::layout::PAPER_UAVS;

/// Polls, 100 ms apart, before a mapping that has not come back is an error.
const MAP_TRIES: usize = 100;

/// A kernel's bind-group layout, built from its ordered binding kinds; [`Bindings::bind`]
/// binds an ordered list of buffers to it, binding i the i-th.
pub(super) struct Bindings {
    label: &'static str,
    kinds: &'static [Binding],
    layout: wgpu::BindGroupLayout,
}

impl Bindings {
    fn new(device: &wgpu::Device, label: &'static str, kinds: &'static [Binding]) -> Self {
        let entries: Vec<_> = kinds
            .iter()
            .enumerate()
            .map(|(i, kind)| wgpu::BindGroupLayoutEntry {
                binding: i as u32,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: match kind {
                        Binding::Uniform => wgpu::BufferBindingType::Uniform,
                        Binding::Read => wgpu::BufferBindingType::Storage { read_only: true },
                        Binding::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        });
        Bindings {
            label,
            kinds,
            layout,
        }
    }

    /// The bind group of `buffers`, one per binding kind, in the same order.
    pub(super) fn bind(&self, device: &wgpu::Device, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        debug_assert_eq!(buffers.len(), self.kinds.len(), "{}: buffers", self.label);
        let entries: Vec<_> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(self.label),
            layout: &self.layout,
            entries: &entries,
        })
    }
}

/// Device, queue, pipelines and layouts, built once per process on the best adapter.
pub(super) struct Context {
    pub(super) report: AdapterReport,
    pub(super) limits: wgpu::Limits,
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) eval_bindings: Bindings,
    /// The `evaluate` kernel with the MC users' rates in the scratch buffer, and in private
    /// memory (`shaders::evaluate_module`), per UAV count: the paper's built with the
    /// context, others when a phase first needs them (`eval_pipelines`).
    eval_pipelines: Mutex<HashMap<usize, [wgpu::ComputePipeline; 2]>>,
    pub(super) links_bindings: Bindings,
    pub(super) links_pipeline: wgpu::ComputePipeline,
    pub(super) traffic_bindings: Bindings,
    /// The `simulate` kernel per (UAV count, users per invocation), built when a phase first
    /// needs it (`traffic_pipeline`).
    traffic_pipelines: Mutex<HashMap<(usize, usize), wgpu::ComputePipeline>>,
    /// Errors outside any error scope; wgpu's default handler would panic.
    uncaptured: Arc<Mutex<Vec<String>>>,
    /// Why the device was lost, once it is.
    lost: Arc<Mutex<Option<String>>>,
}

/// Pushes the three error scopes a run needs; `pop_scopes` returns the first error caught.
fn push_scopes(device: &wgpu::Device) -> [wgpu::ErrorScopeGuard; 3] {
    [
        device.push_error_scope(wgpu::ErrorFilter::Validation),
        device.push_error_scope(wgpu::ErrorFilter::OutOfMemory),
        device.push_error_scope(wgpu::ErrorFilter::Internal),
    ]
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

/// What naga adds to our shaders: everything wgpu adds by default except the counter it
/// puts in every loop so that a malicious shader cannot hang the device. Our loops all end:
/// the `for` loops run to counts from `Params` and the host's `GpuPair` rows, and Wirth's
/// selection (`select_rank`) narrows its range on every pass. The counters cost a sizeable
/// share of a table on lavapipe, whose own loop budget and the canary (`canary` in
/// shaders/link/mod.wgsl) still catch a loop cut short. Index clamps stay: they guard every
/// access, and on lavapipe the table is faster with them than without.
fn runtime_checks() -> wgpu::ShaderRuntimeChecks {
    let mut checks = wgpu::ShaderRuntimeChecks::checked();
    checks.force_loop_bounding = false;
    checks
}

/// The `evaluate` kernel's two pipelines (scratch, private rates) for `uavs` UAVs.
fn eval_pipelines_for(
    device: &wgpu::Device,
    bindings: &Bindings,
    uavs: usize,
) -> [wgpu::ComputePipeline; 2] {
    [false, true].map(|p| {
        pipeline(
            device,
            bindings,
            shaders::evaluate_module(p, uavs),
            "evaluate",
        )
    })
}

/// The compute pipeline of `entry` in module `source` over `bindings`.
fn pipeline(
    device: &wgpu::Device,
    bindings: &Bindings,
    source: String,
    entry: &str,
) -> wgpu::ComputePipeline {
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(entry),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    };
    // SAFETY: `runtime_checks` keeps every check but the loop bound, and every loop of
    // shaders/ ends (see there).
    let module = unsafe { device.create_shader_module_trusted(desc, runtime_checks()) };
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(entry),
        bind_group_layouts: &[Some(&bindings.layout)],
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
        let eval_bindings = Bindings::new(&device, "evaluate", &EVALUATE_BINDINGS);
        let links_bindings = Bindings::new(&device, "links", &LINKS_BINDINGS);
        let traffic_bindings = Bindings::new(&device, "simulate", &TRAFFIC_BINDINGS);
        let paper = eval_pipelines_for(&device, &eval_bindings, PAPER_UAVS);
        let eval_pipelines = Mutex::new(HashMap::from([(PAPER_UAVS, paper)]));
        let links_pipeline = pipeline(&device, &links_bindings, shaders::links_module(), "links");
        if let Some(e) = pop_scopes(scopes) {
            return Err(format!("building the pipelines on {}: {e}", report.label()));
        }
        Ok(Context {
            report,
            limits,
            device,
            queue,
            eval_bindings,
            eval_pipelines,
            links_bindings,
            links_pipeline,
            traffic_bindings,
            traffic_pipelines: Mutex::new(HashMap::new()),
            uncaptured,
            lost,
        })
    }

    /// The `evaluate` pipelines for `uavs` UAVs (scratch, private), built on first use.
    pub(super) fn eval_pipelines(&self, uavs: usize) -> Result<[wgpu::ComputePipeline; 2]> {
        let mut map = self
            .eval_pipelines
            .lock()
            .map_err(|_| Error::Gpu("the pipeline cache is poisoned".into()))?;
        if let Some(p) = map.get(&uavs) {
            return Ok(p.clone());
        }
        let scopes = push_scopes(&self.device);
        let p = eval_pipelines_for(&self.device, &self.eval_bindings, uavs);
        if let Some(e) = pop_scopes(scopes) {
            return Err(Error::Gpu(format!(
                "building the {uavs}-UAV pipelines: {e}"
            )));
        }
        map.insert(uavs, p.clone());
        Ok(p)
    }

    /// The `simulate` pipeline for `uavs` UAVs and `user_rows` users per invocation, built on
    /// first use.
    pub(super) fn traffic_pipeline(
        &self,
        uavs: usize,
        user_rows: usize,
    ) -> Result<wgpu::ComputePipeline> {
        let mut map = self
            .traffic_pipelines
            .lock()
            .map_err(|_| Error::Gpu("the pipeline cache is poisoned".into()))?;
        if let Some(p) = map.get(&(uavs, user_rows)) {
            return Ok(p.clone());
        }
        let scopes = push_scopes(&self.device);
        let source = shaders::traffic_module(uavs, user_rows);
        let p = pipeline(&self.device, &self.traffic_bindings, source, "simulate");
        if let Some(e) = pop_scopes(scopes) {
            return Err(Error::Gpu(format!(
                "building the traffic pipeline ({uavs} UAVs, {user_rows} users per invocation): {e}"
            )));
        }
        map.insert((uavs, user_rows), p.clone());
        Ok(p)
    }

    /// Fails once the device is lost or an error escaped the scopes.
    pub(super) fn health(&self) -> Result<()> {
        if let Some(l) = self.lost.lock().ok().and_then(|l| l.clone()) {
            return Err(Error::Gpu(format!("{}: {l}", self.report.label())));
        }
        if let Some(e) = self.uncaptured.lock().ok().and_then(|mut v| v.pop()) {
            return Err(Error::Gpu(format!("{}: {e}", self.report.label())));
        }
        Ok(())
    }

    /// Largest single storage binding / buffer this device takes [bytes].
    pub(super) fn max_binding(&self) -> u64 {
        self.limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
    }

    /// Invocations one dispatch can run: workgroups per dimension times their size.
    pub(super) fn max_invocations(&self) -> usize {
        self.limits.max_compute_workgroups_per_dimension as usize * WORKGROUP_SIZE as usize
    }

    /// A read-only storage buffer holding `bytes`, refused when it exceeds a binding.
    pub(super) fn storage(&self, label: &str, bytes: &[u8]) -> Result<wgpu::Buffer> {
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

    pub(super) fn uniform(&self, label: &str, bytes: &[u8]) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            })
    }

    /// A storage buffer of `size` bytes the kernel writes; with `copied`, also a copy source
    /// (the results, copied to a staging buffer).
    pub(super) fn output(&self, label: &str, size: u64, copied: bool) -> wgpu::Buffer {
        let copy = if copied {
            wgpu::BufferUsages::COPY_SRC
        } else {
            wgpu::BufferUsages::empty()
        };
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::STORAGE | copy,
            mapped_at_creation: false,
        })
    }

    pub(super) fn staging(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Runs `pipeline` with `bind` over `n` invocations, then copies the first `bytes` of
    /// `out` into `staging`.
    pub(super) fn dispatch(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        bind: &wgpu::BindGroup,
        n: usize,
        (out, staging, bytes): (&wgpu::Buffer, &wgpu::Buffer, u64),
    ) {
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP_SIZE), 1, 1);
        }
        enc.copy_buffer_to_buffer(out, 0, staging, 0, bytes);
        self.queue.submit([enc.finish()]);
    }

    /// Waits for the queue and maps `staging` for reading.
    pub(super) fn read_back<T: bytemuck::Pod>(
        &self,
        staging: &wgpu::Buffer,
        n: usize,
    ) -> Result<Vec<T>> {
        let (tx, rx) = mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        let label = self.report.label();
        // Another thread polling the same device (tests, `auto` beside a shard) may have
        // collected the callback during its own poll: it fires it moments later, so wait a
        // little and poll again rather than fail.
        let mut mapped = None;
        for _ in 0..MAP_TRIES {
            self.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| Error::Gpu(format!("{label}: waiting for the dispatch: {e}")))?;
            match rx.recv_timeout(std::time::Duration::from_millis(100)) {
                Ok(r) => {
                    mapped = Some(r);
                    break;
                }
                Err(mpsc::RecvTimeoutError::Timeout) => continue,
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
        match mapped {
            Some(Ok(())) => {}
            Some(Err(e)) => return Err(Error::Gpu(format!("{label}: mapping the results: {e}"))),
            None => {
                return Err(Error::Gpu(format!(
                    "{label}: the results were never mapped"
                )))
            }
        }
        let out = {
            let view = staging
                .get_mapped_range(..)
                .map_err(|e| Error::Gpu(format!("{label}: reading the results: {e:?}")))?;
            bytemuck::cast_slice::<u8, T>(&view)[..n].to_vec()
        };
        staging.unmap();
        Ok(out)
    }
}

/// The process's context, built on first use on the best adapter.
pub(super) fn context() -> std::result::Result<&'static Context, String> {
    static CONTEXT: OnceLock<std::result::Result<Context, String>> = OnceLock::new();
    CONTEXT
        .get_or_init(|| {
            let (adapter, report) = probe().adapters.first().ok_or_else(no_adapter)?;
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

/// Runs `f` inside error scopes, turning every wgpu failure (scoped error, uncaptured error,
/// device loss, panic) into `Error::Gpu`.
pub(super) fn guarded<T>(ctx: &Context, f: impl FnOnce() -> Result<T>) -> Result<T> {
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
