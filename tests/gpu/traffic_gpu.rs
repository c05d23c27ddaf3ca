//! The GPU twin of the dynamic traffic model (docs/TRAFFIC.md §T8) against the CPU's
//! `traffic::simulate`: its module through naga, the sessions and KPIs of sampled placements
//! of `paper` and of a 5 000-user case, the Opt placement of a small table, and the two-cell
//! case of tests/integration/traffic.rs worked by hand, and the GPU's dynamic tables
//! through the binary.

use std::ops::Range;

use skyhaul::backend::cpu::{global_candidates, CpuEvaluator};
use skyhaul::backend::gpu::shaders;
use skyhaul::backend::Evaluator;
use skyhaul::kpi::{Kpis, PlacementKpis};
use skyhaul::link::{evaluate, Scratch};
use skyhaul::mobility::phase_users;
use skyhaul::phase::Phase;
use skyhaul::placement::Placements;
use skyhaul::traffic::{simulate, Network, Outcome};
use skyhaul::Scenario;

tests! {
    Nothing the_traffic_module_parses_and_validates_with_naga,
    Nothing traffic_shaders_carry_the_rust_function_names,
    Adapter gpu_sessions_and_kpis_match_the_cpu_on_paper_samples,
    Adapter gpu_matches_the_cpu_with_5000_users_over_many_dispatches,
    Adapter gpu_opt_of_a_small_dynamic_table_is_the_cpus,
    Adapter the_two_cell_case_worked_by_hand_on_the_gpu,
    Adapter gpu_averages_several_arrival_sequences_as_the_cpu,
    Adapter the_gpu_backend_simulates_dynamic_traffic,
}

/// SPEC.md 11: every KPI within 1e-3 relative or 1e-3 Mbps absolute ...
const KPI_REL: f64 = 1e-3;
const KPI_ABS_MBPS: f64 = 1e-3;
/// ... and the GPU's Opt, scored on the CPU, within 1e-4 of the CPU's Opt
/// (`assert_opt_rule`).
/// docs/TRAFFIC.md §T8 [choice]: the end of a session may move by one slot of its direction
/// between f32 and f64 (its last bits arrive one slot of the direction later or earlier):
/// the next slot of a direction is at most 4 slots away (DL: 3, UL: 4; `FRAME`).
const MAX_END_SHIFT_SLOTS: u32 = 4;
/// ... at most this fraction of the finished sessions shift so.
const MAX_SHIFTED_FRACTION: f64 = 0.01;

use crate::util::{ok, skyhaul, two_cells, write};
use crate::{assert_opt_rule, gpu, note};

/// `paper` with dynamic traffic and `extra` TOML, its placements and phase 0.
fn dynamic(traffic: &str, extra: &str) -> (Scenario, Placements, Phase) {
    let toml = format!("{extra}\n[traffic]\nmodel = \"dynamic\"\n{traffic}");
    let s = Scenario::from_toml(&toml).expect("scenario");
    let p = Placements::new(&s);
    let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
    (s, p, ph)
}

/// `k` ranges of `len` placements spread over `n`, the first at 0 and the last at the end.
fn spread(n: usize, k: usize, len: usize) -> Vec<Range<usize>> {
    (0..k)
        .map(|i| {
            let start = (n - len) * i / (k - 1).max(1);
            start..start + len
        })
        .collect()
}

/// The rows of `ranges` on evaluator `e`, phase prepared once.
fn rows_of(
    e: &dyn Evaluator,
    ph: &Phase,
    p: &Placements,
    ranges: &[Range<usize>],
) -> Vec<PlacementKpis> {
    let mut prepared = e.prepare(ph, p).expect("prepare");
    ranges
        .iter()
        .flat_map(|r| {
            prepared
                .evaluate_range(r.clone(), &|_| {})
                .expect("evaluate_range")
        })
        .collect()
}

/// The named KPI columns of one placement.
fn columns(k: &PlacementKpis) -> Vec<(String, f64)> {
    let group = |name: &str, g: &Kpis| -> Vec<(String, f64)> {
        Kpis::NAMES
            .iter()
            .zip(g.to_array())
            .map(|(c, v)| (format!("{name}.{c}"), v))
            .collect()
    };
    let mut out = group("mc", &k.mc);
    for (r, g) in k.region.iter().enumerate() {
        out.extend(group(&format!("region{}", r + 1), g));
    }
    for (m, (dl, ul)) in k.bh_dl.iter().zip(k.bh_ul.iter()).enumerate() {
        out.push((format!("bh_dl{}", m + 1), *dl));
        out.push((format!("bh_ul{}", m + 1), *ul));
    }
    out.push(("mean_dl_all".into(), k.mean_dl_all));
    out.push(("mean_ul_all".into(), k.mean_ul_all));
    out
}

/// Relative error of `b` against `a` (0 when both are 0).
fn rel_err(a: f64, b: f64) -> f64 {
    let scale = a.abs().max(b.abs());
    if scale == 0.0 {
        0.0
    } else {
        (a - b).abs() / scale
    }
}

/// Relative error of `b` against `a` where it counts: 0 within 1e-3 absolute.
fn rel_err_beyond_abs(a: f64, b: f64) -> f64 {
    if (a - b).abs() <= KPI_ABS_MBPS {
        0.0
    } else {
        rel_err(a, b)
    }
}

/// Every column within SPEC.md 11's 1e-3 relative (or 1e-3 Mbps), donors equal; prints the
/// worst relative error per KPI; returns the worst relative error of all.
fn assert_kpis(label: &str, cpu: &[PlacementKpis], gpu: &[PlacementKpis]) -> f64 {
    assert_eq!(cpu.len(), gpu.len());
    let names: Vec<String> = columns(&cpu[0]).into_iter().map(|(n, _)| n).collect();
    let mut worst = vec![(0.0f64, 0usize); names.len()];
    for (i, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        assert_eq!(c.donor, g.donor, "{label} placement {i}: donors");
        for (j, ((name, a), (_, b))) in columns(c).into_iter().zip(columns(g)).enumerate() {
            let e = rel_err(a, b);
            assert!(
                rel_err_beyond_abs(a, b) <= KPI_REL,
                "{label} placement {i} {name}: cpu {a} gpu {b} (relative {e:.2e})"
            );
            if e > worst[j].0 {
                worst[j] = (e, i);
            }
        }
    }
    let report: Vec<String> = (names.iter().zip(&worst))
        .map(|(n, (e, _))| format!("{n} {e:.1e}"))
        .collect();
    note(&format!(
        "{label}: {} placements; worst relative error per KPI: {}",
        cpu.len(),
        report.join(", ")
    ));
    worst.iter().map(|w| w.0).fold(0.0, f64::max)
}

/// Each placement's network of `ranges`, as `traffic::evaluate` builds it.
fn networks(ph: &Phase, p: &Placements, ranges: &[Range<usize>]) -> Vec<Network> {
    let mut sc = Scratch::default();
    ranges
        .iter()
        .flat_map(|r| r.clone())
        .map(|i| {
            let cand = global_candidates(p, i);
            evaluate(ph, &cand, &mut sc);
            Network::of_placement(&ph.gains, &cand, &sc)
        })
        .collect()
}

/// The same sessions in the same order (user, direction, start, dropped); ends within
/// `MAX_END_SHIFT_SLOTS` and at most `MAX_SHIFTED_FRACTION` of them moved; the delivered
/// bits of the unfinished ones within 1e-3 relative (or one slot's worth moved with the end);
/// the backhaul bits within 1e-3. Returns (sessions, shifted, largest shift).
fn compare_outcomes(label: &str, cpu: &[Outcome], gpu: &[Outcome]) -> (usize, usize, u32) {
    let (mut total, mut shifted, mut largest, mut worst_bits) = (0, 0, 0, 0.0f64);
    let mut worst_bh = 0.0f64;
    // Active sessions per slot and direction, summed over the placements.
    let mut active = [0.0f64; 2];
    for (i, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        assert_eq!(c.slots, g.slots);
        assert_eq!(
            c.sessions.len(),
            g.sessions.len(),
            "{label} placement {i}: sessions"
        );
        for (a, b) in c.sessions.iter().zip(&g.sessions) {
            let key = |s: &skyhaul::traffic::Session| (s.user, s.dir, s.start, s.dropped);
            if !a.dropped {
                let last = a.end.map_or(c.slots as u32, |e| e + 1);
                active[a.dir as usize] += (last - a.start) as f64 / c.slots as f64;
            }
            assert_eq!(key(a), key(b), "{label} placement {i}: session order");
            total += 1;
            match (a.end, b.end) {
                (Some(x), Some(y)) => {
                    let d = x.abs_diff(y);
                    assert!(
                        d <= MAX_END_SHIFT_SLOTS,
                        "{label} placement {i}: {a:?} vs {b:?}"
                    );
                    shifted += (d > 0) as usize;
                    largest = largest.max(d);
                }
                (None, None) => {
                    let e = rel_err(a.delivered_bits, b.delivered_bits);
                    worst_bits = worst_bits.max(e);
                    assert!(e <= 1e-3, "{label} placement {i}: {a:?} vs {b:?}");
                }
                // A session whose last bits land in or after the last slots.
                _ => {
                    let end = a.end.or(b.end).expect("one end");
                    assert!(
                        c.slots as u32 - end <= MAX_END_SHIFT_SLOTS,
                        "{label} placement {i}: {a:?} vs {b:?}"
                    );
                    shifted += 1;
                }
            }
        }
        for (x, y) in c.backhaul_bits.iter().zip(&g.backhaul_bits) {
            for d in 0..2 {
                let e = rel_err(x[d], y[d]);
                worst_bh = worst_bh.max(e);
                assert!(e <= 1e-3, "{label} placement {i}: backhaul {x:?} vs {y:?}");
            }
        }
    }
    assert!(
        shifted as f64 <= MAX_SHIFTED_FRACTION * total as f64,
        "{label}: {shifted} of {total} sessions end in another slot"
    );
    note(&format!(
        "{label}: {total} sessions, {shifted} end in another slot (at most {largest} slots); \
         worst relative error of the bits of an open session {worst_bits:.1e}, of a backhaul's {worst_bh:.1e}; \
         users active per slot DL {:.1}, UL {:.1}",
        active[0] / cpu.len() as f64,
        active[1] / cpu.len() as f64
    ));
    (total, shifted, largest)
}

fn the_traffic_module_parses_and_validates_with_naga() {
    // No UAV: a hand-made network.
    for uavs in 0..=skyhaul::layout::MAX_UAVS {
        for rows in [1, 8, 79] {
            let src = shaders::traffic_module(uavs, rows);
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{uavs} UAVs, {rows} rows: {}", e.emit_to_string(&src)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::empty(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{uavs} UAVs, {rows} rows: {e:?}"));
        }
    }
    assert_eq!(shaders::user_rows(500), 8);
    assert_eq!(shaders::user_rows(5000), 79);
    // FRAME: DL1 DL1 UL1 DL1 | DL2 DL2 UL2 DL2, two bits per slot.
    assert_eq!(shaders::frame_cases(), 0b01_11_01_01_00_10_00_00);
}

fn traffic_shaders_carry_the_rust_function_names() {
    // The CPU/GPU twin rule (docs/DESIGN.md): each step of src/traffic/<stem>.rs has a WGSL
    // function of its name in shaders/traffic/<stem>.wgsl.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let steps: [(&str, &[&str]); 2] = [
        ("network", &["n_users", "n_cells", "g", "uav_of"]),
        (
            "slots",
            &[
                "simulate",
                "arrive",
                "serve",
                "count_active",
                "slot_bits",
                "dl_sinr",
                "backhaul_share",
                "deliver",
                "dl1",
                "dl2",
                "ul1",
                "ul2",
                "close_finished",
                "record_unfinished",
            ],
        ),
    ];
    for (stem, fns) in steps {
        let rust = std::fs::read_to_string(root.join(format!("src/traffic/{stem}.rs")))
            .expect("the Rust twin");
        let (_, wgsl) = shaders::TRAFFIC_STAGES
            .iter()
            .find(|(s, _)| *s == stem)
            .expect("the stage");
        for f in fns {
            assert!(
                rust.contains(&format!("fn {f}(")),
                "src/traffic/{stem}.rs lacks {f}"
            );
            assert!(
                wgsl.contains(&format!("fn {f}(")),
                "shaders/traffic/{stem}.wgsl lacks {f}"
            );
        }
    }
}

fn gpu_sessions_and_kpis_match_the_cpu_on_paper_samples() {
    let ev = gpu();
    let (s, p, ph) = dynamic("", "");
    assert_eq!(p.len(), 18_928);
    let ranges = spread(p.len(), 4, 3);
    let nets = networks(&ph, &p, &ranges);
    let t = ph.traffic.as_ref().expect("dynamic");
    let cpu_out: Vec<Outcome> = nets.iter().map(|n| simulate(n, t)).collect();
    let gpu_out = ev.simulate_networks(&nets, t).expect("GPU simulation");
    compare_outcomes("paper, 2 s", &cpu_out, &gpu_out);
    let cpu = rows_of(&CpuEvaluator, &ph, &p, &ranges);
    let gpu = rows_of(&ev, &ph, &p, &ranges);
    assert_kpis("paper, 2 s", &cpu, &gpu);
    let _ = s;
}

fn gpu_matches_the_cpu_with_5000_users_over_many_dispatches() {
    let ev = gpu();
    // 79 users per invocation; 0.2 s = 400 slots, cut into several dispatches.
    let (_, p, ph) = dynamic(
        "duration_s = 0.2\narrival_rate_per_s = 2700.0\n",
        "[users]\ncount = 5000\n",
    );
    assert_eq!(ph.gains.n_users, 5000);
    let ranges = spread(p.len(), 3, 1);
    let nets = networks(&ph, &p, &ranges);
    let t = ph.traffic.as_ref().expect("dynamic");
    let cpu_out: Vec<Outcome> = nets.iter().map(|n| simulate(n, t)).collect();
    // Two placements per dispatch: the chunking too.
    let ev = ev.with_max_placements_per_dispatch(2);
    let gpu_out = ev.simulate_networks(&nets, t).expect("GPU simulation");
    compare_outcomes("5000 users, 0.2 s", &cpu_out, &gpu_out);
    let cpu = rows_of(&CpuEvaluator, &ph, &p, &ranges);
    let gpu = rows_of(&ev, &ph, &p, &ranges);
    assert_kpis("5000 users, 0.2 s", &cpu, &gpu);
}

fn gpu_opt_of_a_small_dynamic_table_is_the_cpus() {
    let ev = gpu();
    // 32 placements (traffic.rs's SMALL grid), 1 s.
    let grid = "[candidates]\n\
        uav1 = { x_m = [257.0], y_m = [-342.0, -171.0] }\n\
        uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
        uav3 = { x_m = [-85.0, 85.0], y_m = [171.0] }\n";
    let (s, p, ph) = dynamic("duration_s = 1.0\n", grid);
    assert_eq!(p.len(), 32);
    let cpu = CpuEvaluator.evaluate_all(&ph, &p, &|_| {}).expect("cpu");
    let gpu = ev.evaluate_all(&ph, &p, &|_| {}).expect("gpu");
    assert_kpis("small table, 1 s", &cpu, &gpu);
    let (ci, gi, gap) = assert_opt_rule("small table, 1 s", &s, &p, &cpu, &gpu);
    note(&format!(
        "small table, 1 s: Opt cpu {ci} gpu {gi} (reward gap {gap:.2e})"
    ));
}

fn the_two_cell_case_worked_by_hand_on_the_gpu() {
    let ev = gpu();
    // tests/integration/traffic.rs's two macro cells: every slot carries 500 or 1000 bits, so the GPU's
    // sessions are the CPU's (checked by hand there): the same ends, and the open sessions'
    // bits to the f32 rounding of log2 (an adapter's log2(4) may be 2 + 1 ulp).
    let net = two_cells();
    let t = skyhaul::phase::PhaseTraffic {
        slots: 24,
        file_bits: [3000.0, 2000.0],
        arrivals: vec![(0, 0), (1, 1), (4, 0), (16, 0), (20, 1)],
    };
    let gpu = ev
        .simulate_networks(std::slice::from_ref(&net), &t)
        .expect("GPU simulation");
    let cpu = simulate(&net, &t);
    assert_eq!(gpu[0].sessions.len(), cpu.sessions.len());
    for (g, c) in gpu[0].sessions.iter().zip(&cpu.sessions) {
        assert!(
            rel_err(g.delivered_bits, c.delivered_bits) <= 1e-6,
            "{g:?} vs {c:?}"
        );
        let exact = skyhaul::traffic::Session {
            delivered_bits: c.delivered_bits,
            ..g.clone()
        };
        assert_eq!(&exact, c);
    }
}

fn gpu_averages_several_arrival_sequences_as_the_cpu() {
    let ev = gpu();
    // docs/TRAFFIC.md §T9: three sequences per placement, one simulator each; the 32
    // placements of traffic.rs's SMALL grid over 0.25 s.
    let grid = "[candidates]\n\
        uav1 = { x_m = [257.0], y_m = [-342.0, -171.0] }\n\
        uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
        uav3 = { x_m = [-85.0, 85.0], y_m = [171.0] }\n";
    let (_, p, ph) = dynamic("duration_s = 0.25\nseeds = 3\n", grid);
    assert_eq!(ph.traffic_sequences().count(), 3);
    let cpu = CpuEvaluator.evaluate_all(&ph, &p, &|_| {}).expect("cpu");
    let gpu = ev.evaluate_all(&ph, &p, &|_| {}).expect("gpu");
    assert_kpis("three sequences, 0.25 s", &cpu, &gpu);
    // Not the first sequence's numbers alone: the mean moved them.
    let mut one = ph.clone();
    one.more_traffic.clear();
    let first = ev
        .evaluate_all(&one, &p, &|_| {})
        .expect("gpu, one sequence");
    assert!(first.iter().zip(&gpu).any(|(a, b)| a.mc != b.mc));
}

/// The GPU backend's dynamic tables through the binary, and `bench --backend all`: 32
/// placements, 120 users, 0.1 s (the GPU twin on a software adapter is slow; its parity at
/// the paper's size is `gpu_sessions_and_kpis_match_the_cpu_on_paper_samples`).
fn the_gpu_backend_simulates_dynamic_traffic() {
    let t = tempfile::tempdir().unwrap();
    let scenario = "[users]\ncount = 120\n[teams]\ncount = 2\nsize = 10\n\
        [candidates]\n\
        uav1 = { x_m = [257.0], y_m = [-342.0, -171.0] }\n\
        uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
        uav3 = { x_m = [-85.0, 85.0], y_m = [171.0] }\n\
        [traffic]\nmodel = \"dynamic\"\nduration_s = 0.1\n";
    write(t.path(), "d.toml", scenario);
    let args = [
        "table",
        "--scenario",
        "d.toml",
        "--backend",
        "gpu",
        "--out",
        "o",
    ];
    ok(&skyhaul(&args, t.path()));
    assert!(t.path().join("o/phase0.csv").exists());
    let json = std::fs::read(t.path().join("o/phase0.json")).unwrap();
    let meta: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(meta["backend"], "gpu");
    // `bench --backend all` times both.
    let bench = [
        "bench",
        "--scenario",
        "d.toml",
        "--backend",
        "all",
        "--runs",
        "1",
    ];
    let out = ok(&skyhaul(&bench, t.path()));
    assert!(out.contains(" cpu: median"), "{out}");
    assert!(out.contains(" gpu: median"), "{out}");
}
