//! The GPU twin of the dynamic traffic model (docs/TRAFFIC.md §T8): the `simulate` kernel
//! (`shaders/traffic/`), one placement per workgroup, over the placements' `traffic::Network`s
//! packed in f32.
//!
//! Per chunk of placements the host evaluates each at full load on the CPU (`link::evaluate`,
//! for the association, UL powers, drops and donors, as `traffic::evaluate` does), packs its
//! network (`pack`) and uploads the chunk; the kernel then runs the slots in dispatches of at
//! most a software adapter's loop budget (`slot_batches`), and the host turns each
//! placement's session rows back into the CPU's `traffic::Outcome` (`outcome`), whose KPIs
//! `traffic::session_kpis` computes as on the CPU.

use rayon::prelude::*;

use super::device::Context;
use super::shaders::{
    self, DROP_DL_FLAG, SESSION_DROPPED, SESSION_IGNORED, SESSION_OPEN, WORKGROUP_SIZE,
};
use super::types::{GpuFlow, TrafficParams};
use crate::error::{Error, Result};
use crate::kpi::PlacementKpis;
use crate::layout::{PerUav, MAX_MACRO, MAX_UAVS, SECTORS};
use crate::link::Scratch;
use crate::phase::{Phase, PhaseTraffic};
use crate::placement::Placements;
use crate::scenario::TDD_SLOT_S;
use crate::traffic::{session_kpis, Network, Outcome, Session, FRAME};

/// Loop iterations one invocation may run on llvmpipe/lavapipe before the adapter breaks out
/// of every loop.
const LOOP_BUDGET: usize = 65_535;

/// The share of `LOOP_BUDGET` a dispatch plans for: the rest is margin for the loops of
/// constant trip count that `slot_batches` counts as free (a compiler may not unroll all).
const PLANNED_BUDGET: usize = LOOP_BUDGET / 2;

/// Placements per chunk at most: each chunk's networks are built and packed on the host while
/// the device waits, and progress is reported per chunk.
pub(super) const MAX_CHUNK: usize = 2048;

/// The sizes every network of one kernel run shares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Shape {
    n_users: usize,
    n_macro: usize,
    uavs: usize,
}

impl Shape {
    fn of(net: &Network) -> Self {
        Shape {
            n_users: net.n_users(),
            n_macro: net.n_macro,
            uavs: net.uavs.len(),
        }
    }

    fn n_cells(&self) -> usize {
        self.n_macro + SECTORS * self.uavs
    }

    /// f32 words of one packed network: gain rows, UL powers, DL powers, backhaul gains and
    /// powers, to a multiple of 4 (shaders/traffic/network.wgsl).
    fn stride_f(&self) -> usize {
        let (n, cells) = (self.n_users, self.n_cells());
        let words = n * cell_row(self.uavs) + n + cells + self.uavs * (self.n_macro + 1);
        words.next_multiple_of(4)
    }

    /// u32 words of one packed network: the users' words, the donors.
    fn stride_u(&self) -> usize {
        self.n_users + self.uavs
    }
}

/// Padded cells of a gain row with `uavs` UAVs: macro cell c at c, UAV sector s at
/// MAX_MACRO + s, to a multiple of 4 (`CELL_ROW` of shaders/traffic/network.wgsl).
fn cell_row(uavs: usize) -> usize {
    (MAX_MACRO + SECTORS * uavs).next_multiple_of(4)
}

/// Appends `net` in the layout of shaders/traffic/network.wgsl.
fn pack(net: &Network, f: &mut Vec<f32>, u: &mut Vec<u32>) {
    let (n, nc, uavs) = (net.n_users(), net.n_macro, net.uavs.len());
    let start = f.len();
    // Vec4 r of every user's padded row, then vec4 r + 1 (`gain_row`).
    let cell_at = |q: usize| match q {
        q if q < nc => Some(q),
        q if q >= MAX_MACRO && q - MAX_MACRO < SECTORS * uavs => Some(nc + q - MAX_MACRO),
        _ => None,
    };
    for r in 0..cell_row(uavs) / 4 {
        for i in 0..n {
            f.extend((4 * r..4 * r + 4).map(|q| cell_at(q).map_or(0.0, |c| net.g(c, i) as f32)));
        }
    }
    f.extend(net.p_ul_mw.iter().map(|&x| x as f32));
    f.extend(net.p_tx_mw.iter().map(|&x| x as f32));
    for b in &net.uavs {
        f.extend(b.g_bh.iter().map(|&x| x as f32));
    }
    f.extend(net.uavs.iter().map(|b| b.p_ul_mw as f32));
    f.resize(start + Shape::of(net).stride_f(), 0.0);
    let word = |i: usize| {
        let drops = (0..2)
            .filter(|&d| net.dropped[d][i])
            .map(|d| DROP_DL_FLAG << d)
            .sum::<u32>();
        net.cell[i] | drops
    };
    u.extend((0..n).map(word));
    u.extend(net.uavs.iter().map(|b| b.donor as u32));
}

/// One dispatch's slots `k0..k1` and the index of its first arrival.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Batch {
    k0: u32,
    k1: u32,
    first_arrival: u32,
}

/// The slots of `t` cut into dispatches whose loops stay within `PLANNED_BUDGET` iterations
/// per invocation with `rows` users per invocation: per slot the slot loop, its arrivals,
/// the count and serve passes over the rows, and in a UL slot the interference pass and the
/// sum over the invocations' rows; per dispatch the loads, stores and final sums.
fn slot_batches(t: &PhaseTraffic, rows: usize) -> Vec<Batch> {
    let wg = WORKGROUP_SIZE as usize;
    let fixed = 3 * rows + wg + 2 * MAX_UAVS + 4;
    let mut out = Vec::new();
    let (mut k0, mut a0, mut used, mut a) = (0usize, 0usize, fixed, 0usize);
    for k in 0..t.slots {
        let start = a;
        while a < t.arrivals.len() && t.arrivals[a].0 as usize == k {
            a += 1;
        }
        let ul = FRAME[k % FRAME.len()].dir() == 1;
        let cost = 2 + (a - start) + 2 * rows + if ul { rows + wg } else { 0 };
        if used + cost > PLANNED_BUDGET && k > k0 {
            out.push(Batch {
                k0: k0 as u32,
                k1: k as u32,
                first_arrival: a0 as u32,
            });
            (k0, a0, used) = (k, start, fixed);
        }
        used += cost;
    }
    out.push(Batch {
        k0: k0 as u32,
        k1: t.slots as u32,
        first_arrival: a0 as u32,
    });
    out
}

/// The session rows of one placement (`[arrival][dir]` = (code, bits)) and its backhaul
/// bits (`[m][dir]`, MAX_UAVS rows) as the CPU's `Outcome`, sessions in the order
/// `slots::simulate` opens them: arrival by arrival, DL then UL, ignored arrivals left out.
fn outcome(t: &PhaseTraffic, rows: &[[u32; 2]], bh: &[f32], uavs: usize) -> Result<Outcome> {
    let mut sessions = Vec::with_capacity(2 * t.arrivals.len());
    for (a, &(start, user)) in t.arrivals.iter().enumerate() {
        if rows[2 * a][0] == SESSION_IGNORED {
            continue;
        }
        for dir in 0..2 {
            let [code, bits] = rows[2 * a + dir];
            let (end, delivered_bits, dropped) = match code {
                SESSION_DROPPED => (Some(start), 0.0, true),
                SESSION_OPEN => (None, f32::from_bits(bits) as f64, false),
                end if end >= start && (end as usize) < t.slots => {
                    (Some(end), t.file_bits[dir], false)
                }
                other => {
                    return Err(Error::Gpu(format!(
                        "the traffic kernel gave arrival {a} direction {dir} the code {other:#x}"
                    )))
                }
            };
            sessions.push(Session {
                user,
                dir: dir as u8,
                start,
                end,
                delivered_bits,
                dropped,
            });
        }
    }
    let backhaul_bits = (0..uavs)
        .map(|m| [bh[2 * m] as f64, bh[2 * m + 1] as f64])
        .collect();
    Ok(Outcome {
        sessions,
        backhaul_bits,
        slots: t.slots,
    })
}

/// The `simulate` kernel made ready for networks of one shape under one phase's traffic:
/// the arrivals uploaded, the buffers of one chunk made, the slots cut into dispatches.
pub(super) struct Simulator<'t> {
    ctx: &'static Context,
    t: &'t PhaseTraffic,
    shape: Shape,
    params: TrafficParams,
    /// Placements per chunk.
    pub(super) chunk: usize,
    batches: Vec<Batch>,
    pipeline: wgpu::ComputePipeline,
    /// In the order of `shaders::TRAFFIC_BINDINGS`, the uniform (made per dispatch) left out.
    buffers: [wgpu::Buffer; 7],
    /// Staging of `backhaul`, `sessions`, `complete`.
    staging: [wgpu::Buffer; 3],
}

impl<'t> Simulator<'t> {
    /// For networks like `net` (their sizes and link constants), under `t`, at most
    /// `cap` placements per chunk.
    pub(super) fn new(
        ctx: &'static Context,
        net: &Network,
        t: &'t PhaseTraffic,
        cap: Option<usize>,
    ) -> Result<Self> {
        let (shape, kc) = (Shape::of(net), &net.consts);
        let rows = shaders::user_rows(shape.n_users);
        let n_arr = t.arrivals.len();
        let per = [
            shape.stride_f() * 4,
            shape.n_users * size_of::<GpuFlow>(),
            n_arr * 16,
        ]
        .into_iter()
        .max()
        .unwrap_or(4)
        .max(4) as u64;
        let by_binding = (ctx.max_binding() / per) as usize;
        let by_groups = ctx.limits.max_compute_workgroups_per_dimension as usize;
        let chunk = [by_binding, by_groups, MAX_CHUNK, cap.unwrap_or(usize::MAX)]
            .into_iter()
            .min()
            .unwrap_or(1)
            .max(1);
        let bytes = |words: usize| (words * 4).max(4) as u64;
        let arrivals: Vec<[u32; 2]> = t.arrivals.iter().map(|&(k, u)| [k, u]).collect();
        let buffers = [
            ctx.storage("arrivals", bytemuck::cast_slice(&arrivals))?,
            upload(ctx, "net_f", bytes(chunk * shape.stride_f())),
            upload(ctx, "net_u", bytes(chunk * shape.stride_u())),
            ctx.output("flows", bytes(chunk * shape.n_users * 8), false),
            ctx.output("backhaul", bytes(chunk * 2 * MAX_UAVS), true),
            ctx.output("sessions", bytes(chunk * n_arr * 4), true),
            ctx.output("complete", bytes(chunk), true),
        ];
        let staging = [
            ctx.staging("backhaul staging", bytes(chunk * 2 * MAX_UAVS)),
            ctx.staging("sessions staging", bytes(chunk * n_arr * 4)),
            ctx.staging("complete staging", bytes(chunk)),
        ];
        let params = TrafficParams {
            n_users: shape.n_users as u32,
            n_macro: shape.n_macro as u32,
            n_cells: shape.n_cells() as u32,
            n_placements: 0,
            n_arrivals: n_arr as u32,
            slots: t.slots as u32,
            k0: 0,
            k1: 0,
            first_arrival: 0,
            stride_f: shape.stride_f() as u32,
            stride_u: shape.stride_u() as u32,
            canary_len: 2,
            truncated: kc.truncated as u32,
            _pad1: 0,
            _pad2: 0,
            _pad3: 0,
            link: [kc.noise_mw, kc.bandwidth_hz, TDD_SLOT_S, 0.0].map(|x| x as f32),
            file_bits: [t.file_bits[0], t.file_bits[1], 0.0, 0.0].map(|x| x as f32),
            trunc_att_min: super::inputs::truncation_rows(kc).0,
            trunc_max: super::inputs::truncation_rows(kc).1,
        };
        Ok(Simulator {
            ctx,
            t,
            shape,
            params,
            chunk,
            batches: slot_batches(t, rows),
            pipeline: ctx.traffic_pipeline(shape.uavs, rows)?,
            buffers,
            staging,
        })
    }

    /// The outcomes of `nets` (at most `chunk`, all of this simulator's shape), in order.
    pub(super) fn run(&self, nets: &[Network]) -> Result<Vec<Outcome>> {
        let n = nets.len();
        assert!(n <= self.chunk, "{n} networks in a chunk of {}", self.chunk);
        if n == 0 {
            return Ok(Vec::new());
        }
        let (mut f, mut u) = (Vec::new(), Vec::new());
        for net in nets {
            if Shape::of(net) != self.shape {
                return Err(Error::Invalid(format!(
                    "networks of one run must share their sizes: {:?} and {:?}",
                    self.shape,
                    Shape::of(net)
                )));
            }
            pack(net, &mut f, &mut u);
        }
        let ctx = self.ctx;
        ctx.queue
            .write_buffer(&self.buffers[1], 0, bytemuck::cast_slice(&f));
        ctx.queue
            .write_buffer(&self.buffers[2], 0, bytemuck::cast_slice(&u));
        let n_arr = self.t.arrivals.len();
        let sizes = [2 * MAX_UAVS * n, 4 * n_arr * n, n].map(|w| (w * 4) as u64);
        for (i, b) in self.batches.iter().enumerate() {
            crate::interrupt::check()?;
            let mut params = self.params;
            params.n_placements = n as u32;
            (params.k0, params.k1, params.first_arrival) = (b.k0, b.k1, b.first_arrival);
            let last = i + 1 == self.batches.len();
            self.dispatch(&params, n, last.then_some(sizes));
        }
        let bh: Vec<f32> = self.read(0, sizes[0])?;
        let rows: Vec<[u32; 2]> = self.read(1, sizes[1])?;
        let complete: Vec<u32> = self.read(2, sizes[2])?;
        if let Some(j) = complete.iter().position(|&c| c != 1) {
            return Err(Error::Gpu(format!(
                "{}: the adapter cut network {j}'s loops short ({} users, {} slots)",
                ctx.report.label(),
                self.shape.n_users,
                self.t.slots
            )));
        }
        (0..n)
            .map(|p| {
                let rows = &rows[p * 2 * n_arr..(p + 1) * 2 * n_arr];
                let bh = &bh[p * 2 * MAX_UAVS..(p + 1) * 2 * MAX_UAVS];
                outcome(self.t, rows, bh, self.shape.uavs)
            })
            .collect()
    }

    /// One dispatch of `n` workgroups with `params`; with `copy` (bytes of `backhaul`,
    /// `sessions`, `complete`), the outputs copied to their staging buffers after it.
    fn dispatch(&self, params: &TrafficParams, n: usize, copy: Option<[u64; 3]>) {
        let ctx = self.ctx;
        let ubuf = ctx.uniform("traffic params", bytemuck::bytes_of(params));
        let mut list: Vec<&wgpu::Buffer> = vec![&ubuf];
        list.extend(self.buffers.iter());
        let bind = ctx.traffic_bindings.bind(&ctx.device, &list);
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("simulate"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("simulate"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(n as u32, 1, 1);
        }
        if let Some(sizes) = copy {
            for (i, bytes) in sizes.into_iter().enumerate() {
                enc.copy_buffer_to_buffer(&self.buffers[4 + i], 0, &self.staging[i], 0, bytes);
            }
        }
        ctx.queue.submit([enc.finish()]);
    }

    /// The first `bytes` of staging buffer `i`.
    fn read<T: bytemuck::Pod>(&self, i: usize, bytes: u64) -> Result<Vec<T>> {
        self.ctx
            .read_back(&self.staging[i], bytes as usize / size_of::<T>())
    }
}

/// A storage buffer of `size` bytes the host writes per chunk.
fn upload(ctx: &Context, label: &str, size: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Each placement's network and donors under phase `ph`: its full-load evaluation
/// (`link::evaluate`), as `traffic::evaluate` does on the CPU.
pub(super) fn networks(
    ph: &Phase,
    p: &Placements,
    range: std::ops::Range<usize>,
) -> Vec<(Network, PerUav<u32>)> {
    range
        .into_par_iter()
        .map_init(Scratch::default, |sc, i| {
            let cand = crate::backend::cpu::global_candidates(p, i);
            let full = crate::link::evaluate(ph, &cand, sc);
            (Network::of_placement(&ph.gains, &cand, sc), full.donor)
        })
        .collect()
}

/// The KPIs of `nets` (with their donors `donors`) under every arrival sequence of the
/// phase, one simulator each (`sims`), averaged over the sequences as on the CPU
/// (`traffic::evaluate`, docs/TRAFFIC.md §T9).
pub(super) fn kpis(
    ph: &Phase,
    sims: &[Simulator],
    nets: &[Network],
    donors: &[PerUav<u32>],
) -> Result<Vec<PlacementKpis>> {
    let mut runs: Vec<Vec<PlacementKpis>> = vec![Vec::with_capacity(sims.len()); nets.len()];
    for sim in sims {
        let outs = sim.run(nets)?;
        for ((o, d), r) in outs.iter().zip(donors).zip(&mut runs) {
            r.push(session_kpis(&ph.gains.region, o, *d));
        }
    }
    Ok(runs.iter().map(|r| PlacementKpis::mean(r)).collect())
}
