//! The GPU backend against the CPU reference (SPEC.md 11), and the shaders through naga.

use std::path::Path;

use glam::DVec3;
use skyhaul::antenna::{sector_gain_dbi, Sector};
use skyhaul::backend::cpu::{global_candidates, CpuEvaluator};
use skyhaul::backend::gpu::{self, shaders, GpuEvaluator, LinkQuery};
use skyhaul::backend::Evaluator;
use skyhaul::kpi::{Kpis, PlacementKpis};
use skyhaul::layout::macro_cells;
use skyhaul::link::{associate, cell_load};
use skyhaul::mobility::phase_users;
use skyhaul::oracle::build_phase;
use skyhaul::phase::Phase;
use skyhaul::placement::Placements;
use skyhaul::propagation::{link_loss, LinkKind, PathModel};
use skyhaul::scenario::RateModel;
use skyhaul::Scenario;

use crate::util::{FOUR, SCATTERED, SMALL, TILTED};
use crate::{assert_opt_rule, note};

tests! {
    Nothing every_shader_parses_and_validates_with_naga,
    Nothing generated_constants_are_the_rust_values,
    Nothing shared_structs_have_the_rust_sizes_and_offsets,
    Nothing shader_twins_carry_the_rust_function_names,
    Nothing adapters_report_and_auto_choice_are_consistent,
    Adapter links_kernel_matches_propagation_and_antenna,
    Adapter parity_paper_phase0,
    Adapter parity_one_two_and_four_uavs_downtilt_axes_and_point_lists,
    Adapter parity_other_heights_and_a_later_phase,
    Adapter parity_heights_above_22_5_m_under_both_access_models,
    Adapter parity_38901_with_shadow_fading_and_truncated_shannon,
    Adapter parity_donor_without_own_users,
    Adapter parity_region_without_mc_users,
    Adapter parity_ten_times_the_users_over_many_dispatches,
    Adapter chunk_boundaries_do_not_change_results,
    Adapter build_phase_records_the_gpu_and_its_adapter,
    Adapter a_failed_gpu_run_is_an_error_not_a_panic,
    Adapter a_kernel_cut_short_by_the_adapter_is_an_error_not_wrong_numbers,
    Adapter gpu_ranges_give_the_bits_of_one_dispatch_loop,
}

/// SPEC.md 11: every KPI within 1e-3 relative ...
const KPI_REL: f64 = 1e-3;
/// ... or 1e-3 Mbps absolute near 0 (throughputs, backhaul rates, means).
const KPI_ABS_MBPS: f64 = 1e-3;
/// f32 vs f64 can move a SINR that sits on Υmin across it: at most this many users of one
/// group (a region, or all MC users) may change their drop decision in a placement. Such a
/// group's percentiles are then over different user sets and are not compared; its drop rate
/// must differ by exactly those users.
const MAX_DROP_FLIPS_PER_GROUP: usize = 1;
/// ... and at most this fraction of a table's placements may have any such flip.
const MAX_FLIPPED_PLACEMENT_FRACTION: f64 = 0.01;
/// `links` kernel vs `propagation`/`antenna` in f64: dB quantities, distances (relative),
/// probabilities.
const LINK_DB_TOL: f64 = 2e-3;
const LINK_REL_TOL: f64 = 1e-5;
const LINK_PROB_TOL: f64 = 1e-5;

/// A small candidate grid (2×2 ground points × 2 heights per UAV = 512 placements) for the
/// scenarios whose point is not the grid.
const SMALL_GRID: &str = r#"
[candidates.uav1]
x_m = [257.0, 428.0]
y_m = [-342.0, -171.0]
[candidates.uav2]
x_m = [-428.0, -257.0]
y_m = [-342.0, -171.0]
[candidates.uav3]
x_m = [-257.0, 257.0]
y_m = [171.0, 342.0]
"#;

struct Run {
    s: Scenario,
    p: Placements,
    ph: Phase,
    cpu: Vec<PlacementKpis>,
    gpu: Vec<PlacementKpis>,
}

fn run_both(s: Scenario, phase: usize, ev: &GpuEvaluator) -> Run {
    let p = Placements::new(&s);
    let users = phase_users(&s, phase);
    let ph = Phase::new(&s, phase, &users, false, Some(&p));
    let cpu = CpuEvaluator
        .evaluate_all(&ph, &p, &|_| {})
        .expect("the CPU path never fails");
    let gpu = ev.evaluate_all(&ph, &p, &|_| {}).expect("GPU evaluation");
    assert_eq!(gpu.len(), p.len());
    Run { s, p, ph, cpu, gpu }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= KPI_ABS_MBPS.max(KPI_REL * a.abs().max(b.abs()))
}

/// Compares one group's KPIs; returns the number of users whose drop decision flipped (max of
/// DL and UL), or panics with the column.
fn compare_group(what: &str, row: usize, n: usize, c: &Kpis, g: &Kpis) -> usize {
    let users = n.max(1) as f64;
    let flips = |a: f64, b: f64| ((a - b).abs() * users).round() as usize;
    let (fd, fu) = (flips(c.drop_dl, g.drop_dl), flips(c.drop_ul, g.drop_ul));
    for (name, a, b, f) in [
        ("drop_dl", c.drop_dl, g.drop_dl, fd),
        ("drop_ul", c.drop_ul, g.drop_ul, fu),
    ] {
        assert!(
            f <= MAX_DROP_FLIPS_PER_GROUP && ((a - b).abs() * users - f as f64).abs() < 1e-3,
            "placement {row} {what}.{name}: cpu {a} gpu {b} ({f} of {n} users flipped)"
        );
    }
    let cols = [
        ("dl_p5", c.dl_p5, g.dl_p5, fd),
        ("ul_p5", c.ul_p5, g.ul_p5, fu),
        ("dl_p50", c.dl_p50, g.dl_p50, fd),
        ("ul_p50", c.ul_p50, g.ul_p50, fu),
    ];
    for (name, a, b, f) in cols {
        if f == 0 {
            assert!(
                close(a, b),
                "placement {row} {what}.{name}: cpu {a} gpu {b}"
            );
        }
    }
    fd.max(fu)
}

/// Every column of every placement within the named tolerances; the Opt check; returns the
/// number of placements with a drop flip (reported by the caller).
fn assert_parity(label: &str, r: &Run) -> usize {
    let mut n_region = [0usize; 3];
    for reg in &r.ph.gains.region {
        if *reg > 0 {
            n_region[*reg as usize - 1] += 1;
        }
    }
    let n_mc: usize = n_region.iter().sum();
    let mut flipped_rows = 0;
    let mut worst_rel = 0.0f64;
    for (i, (c, g)) in r.cpu.iter().zip(&r.gpu).enumerate() {
        let mut flips = compare_group("mc", i, n_mc, &c.mc, &g.mc);
        for (m, &n) in n_region.iter().enumerate() {
            flips += compare_group(
                &format!("region{}", m + 1),
                i,
                n,
                &c.region[m],
                &g.region[m],
            );
        }
        if flips > 0 {
            flipped_rows += 1;
        }
        assert_eq!(c.donor, g.donor, "placement {i}: donors");
        assert_eq!(c.bh_dl.len(), r.p.uavs(), "placement {i}: UAVs");
        let per_uav = |name: &str, a: &[f64], b: &[f64]| -> Vec<(String, f64, f64)> {
            let pairs = a.iter().zip(b).enumerate();
            pairs
                .map(|(m, (x, y))| (format!("{name}{}", m + 1), *x, *y))
                .collect()
        };
        let mut cols = per_uav("bh_dl", &c.bh_dl, &g.bh_dl);
        cols.extend(per_uav("bh_ul", &c.bh_ul, &g.bh_ul));
        cols.push(("mean_dl_all".into(), c.mean_dl_all, g.mean_dl_all));
        cols.push(("mean_ul_all".into(), c.mean_ul_all, g.mean_ul_all));
        for (name, a, b) in cols {
            assert!(close(a, b), "placement {i} {name}: cpu {a} gpu {b}");
            if a.abs() > 1.0 {
                worst_rel = worst_rel.max((a - b).abs() / a.abs());
            }
        }
    }
    let frac = flipped_rows as f64 / r.cpu.len() as f64;
    assert!(
        frac <= MAX_FLIPPED_PLACEMENT_FRACTION,
        "{label}: {flipped_rows} of {} placements have a drop decision flipped between f32 and f64",
        r.cpu.len()
    );

    let (ci, gi, gap) = assert_opt_rule(label, &r.s, &r.p, &r.cpu, &r.gpu);
    note(&format!(
        "{label}: {} placements, {} users ({n_mc} MC, rates in {}), parity ok; worst relative error of bh/mean columns \
         {worst_rel:.2e}; {flipped_rows} placements with a drop flip; Opt cpu {ci} gpu {gi} (reward gap {gap:.2e})",
        r.cpu.len(),
        r.ph.gains.n_users,
        if shaders::private_rates(n_mc) { "private memory" } else { "the scratch buffer" }
    ));
    flipped_rows
}

/// `src` (a module: generated constants and files) parsed and validated by naga.
fn naga_module(name: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    module
}

/// The files under `shaders/` on disk, relative to it.
fn wgsl_on_disk(dir: &Path, under: &str, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir.join(under)).expect("shaders/") {
        let e = e.expect("shaders/ entry");
        let rel = format!("{under}{}", e.file_name().to_string_lossy());
        if e.file_type().expect("file type").is_dir() {
            wgsl_on_disk(dir, &format!("{rel}/"), out);
        } else if rel.ends_with(".wgsl") {
            out.push(rel);
        }
    }
}

fn every_shader_parses_and_validates_with_naga() {
    let mut modules = vec![
        ("links module".to_string(), shaders::links_module()),
        ("types.wgsl".into(), shaders::module(&[shaders::TYPES], 3)),
        (
            "propagation.wgsl".into(),
            shaders::module(&[shaders::TYPES, shaders::PROPAGATION], 3),
        ),
        (
            "antenna.wgsl".into(),
            shaders::module(&[shaders::TYPES, shaders::ANTENNA], 3),
        ),
    ];
    // One module per UAV count, each count from 1 to 8.
    for uavs in 1..=skyhaul::layout::MAX_UAVS {
        for private in [false, true] {
            let name = format!("evaluate module ({uavs} UAVs, private rates: {private})");
            modules.push((name, shaders::evaluate_module(private, uavs)));
        }
        // The dynamic traffic model's (more in traffic_gpu.rs).
        let name = format!("traffic module ({uavs} UAVs, 8 users per invocation)");
        modules.push((name, shaders::traffic_module(uavs, 8)));
    }
    for (name, src) in &modules {
        naga_module(name, src);
    }
    // Every file on disk is compiled in, and every file compiled in is in some module.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut on_disk = Vec::new();
    wgsl_on_disk(&dir, "", &mut on_disk);
    let mut known: Vec<String> = shaders::files().into_iter().map(|(n, _)| n).collect();
    on_disk.sort();
    known.sort();
    assert_eq!(on_disk, known, "shaders/ on disk vs shaders::files()");
    for (name, src) in shaders::files() {
        assert!(
            modules.iter().any(|(_, m)| m.contains(src)),
            "{name} is in no module"
        );
    }
}

fn generated_constants_are_the_rust_values() {
    let src = shaders::constants(5);
    let module = naga_module("constants", &src);
    let value = |name: &str| {
        let c = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("{name} missing from\n{src}"))
            .1;
        match module.global_expressions[c.init] {
            naga::Expression::Literal(l) => l,
            ref e => panic!("{name}: {e:?} is no literal"),
        }
    };
    for (name, v) in shaders::U32_CONSTANTS {
        assert_eq!(value(name), naga::Literal::U32(v as u32), "{name}");
    }
    // The UAV count's two: the count and its sectors.
    assert_eq!(value("UAVS"), naga::Literal::U32(5));
    assert_eq!(value("UAV_CELLS"), naga::Literal::U32(15));
    for (name, v) in shaders::F32_CONSTANTS {
        match value(name) {
            naga::Literal::F32(x) => assert_eq!(x.to_bits(), (v as f32).to_bits(), "{name}"),
            l => panic!("{name}: {l:?} is no f32"),
        }
    }
    let n = 2 + shaders::U32_CONSTANTS.len() + shaders::F32_CONSTANTS.len();
    assert_eq!(module.constants.len(), n, "{src}");
}

/// A Rust struct shared with WGSL: its name, size and the offsets of the fields WGSL names
/// alike.
struct Twin {
    name: &'static str,
    size: usize,
    fields: Vec<(&'static str, usize)>,
}

macro_rules! twin {
    ($t:ident { $($f:ident),* }) => {
        Twin {
            name: stringify!($t),
            size: size_of::<$t>(),
            fields: vec![$((stringify!($f), std::mem::offset_of!($t, $f))),*],
        }
    };
}

fn shared_structs_have_the_rust_sizes_and_offsets() {
    use skyhaul::backend::gpu::types::*;
    let twins = [
        twin!(Params {
            n_users,
            n_macro,
            n_cand,
            n_placements,
            first,
            scratch_stride,
            n_mc,
            truncated,
            canary_len,
            n_takeable,
            counts,
            offsets,
            seg_start,
            seg_len,
            power,
            tdd,
            band,
            trunc_att_min,
            trunc_max,
            ul_macro_users,
            macro_ids,
            n_best_macro
        }),
        twin!(GpuUser { on_macro, rates }),
        twin!(GpuCandUser { gain_rsrp, winner }),
        twin!(GpuCand {
            ul_alone_mw,
            n_alone,
            donor,
            p_bh_ul_mw,
            n_alone_macro,
            ul1_moves_mw,
            ul2_moves_mw,
            g_bh
        }),
        twin!(GpuPair {
            ul_moves_mw,
            overlap
        }),
        twin!(GpuKpis {
            mc,
            region,
            bh_dl,
            bh_ul,
            donor,
            mean_dl_all,
            mean_ul_all,
            complete
        }),
        twin!(TrafficParams {
            n_users,
            n_macro,
            n_cells,
            n_placements,
            n_arrivals,
            slots,
            k0,
            k1,
            first_arrival,
            stride_f,
            stride_u,
            canary_len,
            truncated,
            link,
            file_bits,
            trunc_att_min,
            trunc_max
        }),
        twin!(GpuFlow { hops, done, open }),
        twin!(LinkParams {
            profile,
            mechanical,
            n,
            uav_access,
            fc_ghz,
            max_gain_dbi,
            beamwidth_deg,
            max_attenuation_db,
            a2g
        }),
        // WGSL spells the positions out (`from_x`, ...): a vec3 member would be 16-aligned.
        twin!(GpuLinkQuery {
            azimuth_deg,
            downtilt_deg,
            kind
        }),
        twin!(GpuLinkResult {
            d2d,
            d3d,
            p_los,
            pl_los_db,
            pl_nlos_db,
            pl_db,
            gain_dbi
        }),
    ];
    let module = naga_module("types.wgsl", &shaders::module(&[shaders::TYPES], 3));
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layouts");
    for t in &twins {
        let (h, ty) = module
            .types
            .iter()
            .find(|(_, ty)| ty.name.as_deref() == Some(t.name))
            .unwrap_or_else(|| panic!("types.wgsl lacks {}", t.name));
        assert_eq!(
            layouter[h].size as usize, t.size,
            "{}: WGSL size (naga) vs Rust size_of",
            t.name
        );
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{} is no struct", t.name)
        };
        for &(field, offset) in &t.fields {
            let m = members
                .iter()
                .find(|m| m.name.as_deref() == Some(field))
                .unwrap_or_else(|| panic!("{}.{field}: not in types.wgsl", t.name));
            assert_eq!(m.offset as usize, offset, "{}.{field}: offset", t.name);
        }
    }
}

/// The names of the functions `src` defines (`fn name(` or `fn name<`), in order.
fn fn_names(src: &str) -> Vec<String> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = Vec::new();
    for (i, _) in src.match_indices("fn ") {
        if src[..i].chars().next_back().is_some_and(ident) {
            continue;
        }
        let rest = &src[i + 3..];
        let name: String = rest.chars().take_while(|&c| ident(c)).collect();
        if !name.is_empty() && rest[name.len()..].starts_with(['(', '<']) {
            out.push(name);
        }
    }
    out
}

/// The Rust twin of `shaders/link/<stem>.wgsl`: `src/link/<stem>.rs` (path, source).
fn rust_twin_of_stage(stem: &str) -> (String, String) {
    let path = format!("src/link/{stem}.rs");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(root.join(&path))
        .unwrap_or_else(|e| panic!("shaders/link/{stem}.wgsl has no Rust twin {path}: {e}"));
    (path, src)
}

/// A WGSL file of the `evaluate` kernel and its Rust twin (path, source), if it has one.
struct Stage {
    name: String,
    src: &'static str,
    twin: Option<(String, String)>,
}

fn shader_twins_carry_the_rust_function_names() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let kpi_rs = std::fs::read_to_string(root.join("src/kpi.rs")).expect("src/kpi.rs");
    // Every Rust fn of the link stages and of kpi.rs: a WGSL function of one of these names
    // is a twin, and must sit in the file of its twin's stem.
    let mut rust_fns: Vec<String> = fn_names(&kpi_rs);
    for e in std::fs::read_dir(root.join("src/link")).expect("src/link") {
        let src = std::fs::read_to_string(e.expect("src/link entry").path()).expect("src/link");
        rust_fns.extend(fn_names(&src));
    }
    let mut stages: Vec<Stage> = shaders::files()
        .into_iter()
        .filter_map(|(name, src)| {
            let stem = name
                .strip_prefix("link/")?
                .strip_suffix(".wgsl")?
                .to_string();
            // The storage variants of the rates (rates_private, rates_scratch) have no twin.
            let twin = shaders::LINK_STAGES
                .iter()
                .any(|(s, _)| *s == stem)
                .then(|| rust_twin_of_stage(&stem));
            Some(Stage { name, src, twin })
        })
        .collect();
    stages.push(Stage {
        name: "kpi.wgsl".into(),
        src: shaders::KPI,
        twin: Some(("src/kpi.rs".into(), kpi_rs)),
    });
    assert_eq!(stages.len(), shaders::LINK_STAGES.len() + 3);
    let mut wgsl_fns = Vec::new();
    for Stage { name, src, twin } in &stages {
        for f in fn_names(src) {
            if rust_fns.contains(&f) {
                let (path, rust) = twin.as_ref().unwrap_or_else(|| {
                    panic!("shaders/{name}: {f} has a Rust twin, but the file has no stem in src/link/")
                });
                assert!(
                    fn_names(rust).contains(&f),
                    "shaders/{name}: {f}'s Rust twin is not in {path}"
                );
            }
            wgsl_fns.push(f);
        }
    }
    for f in [
        "spectral_efficiency",
        "associate",
        "book_on_donors",
        "ul_interference",
        "backhaul",
        "macro_dl_power",
        "uav_dl_power",
        "macro_user_rates",
        "uav_user_rates",
        "percentile",
        "evaluate",
    ] {
        assert!(
            wgsl_fns.iter().any(|w| w == f),
            "shaders/link/ and kpi.wgsl lack {f}"
        );
        assert!(
            rust_fns.iter().any(|r| r == f),
            "src/link/ and src/kpi.rs lack {f}"
        );
    }
    for f in [
        "c_prime",
        "los_probability",
        "path_loss_los",
        "path_loss_nlos",
        "path_loss_los_38901",
        "model_of",
        "uma_av_los_probability",
        "uma_av_path_loss_nlos",
        "uma_av_sigmas_db",
        "free_space_db",
        "a2g_los_probability",
        "link_loss",
        "distances",
        "combined",
        "uma_av_loss",
        "a2g_loss",
        "uma_loss",
        "shadow_sigma_db",
    ] {
        assert!(
            shaders::PROPAGATION.contains(&format!("fn {f}(")),
            "propagation.wgsl lacks {f}"
        );
    }
    for f in [
        "wrap_deg",
        "zenith_deg",
        "azimuth_deg",
        "element_gain_dbi",
        "sector_gain_dbi",
        "rotate_mechanical",
    ] {
        assert!(
            shaders::ANTENNA.contains(&format!("fn {f}(")),
            "antenna.wgsl lacks {f}"
        );
    }
}

fn adapters_report_and_auto_choice_are_consistent() {
    let adapters = gpu::adapters_report();
    let auto = gpu::auto_would_use();
    for a in &adapters {
        note(&format!("adapter: {a}"));
    }
    note(&format!("auto would use: {auto}"));
    match adapters.first() {
        Some(a) if a.hardware => assert!(auto.starts_with("gpu")),
        _ => assert!(auto.starts_with("cpu")),
    }
    // auto never takes a software adapter; gpu takes any.
    let hw = adapters.first().is_some_and(|a| a.hardware);
    assert_eq!(GpuEvaluator::new(true).is_ok(), hw);
    match GpuEvaluator::new(false) {
        Ok(g) => assert!(adapters.first().is_some_and(|a| g.adapter() == a.label())),
        Err(e) => {
            assert!(
                adapters.is_empty() || !adapters[0].compute,
                "gpu failed with an adapter present: {e}"
            );
            assert!(e.to_string().contains("GPU backend"));
        }
    }
}

fn links_kernel_matches_propagation_and_antenna() {
    let ev = crate::gpu();
    for toml in [
        "",
        "[propagation]\nprofile = \"38901\"\n[antenna]\nmechanical_tilt = true\n",
        "[propagation]\nprofile = \"38901\"\n",
        // SPEC.md 4.1: UAVs on both sides of 22.5 m and 100 m, both access models.
        "[candidates]\nz_m = [10.0, 22.5, 22.6, 50.0, 100.0, 150.0, 300.0]\n",
        "[propagation]\nprofile = \"38901\"\n[candidates]\nz_m = [20.0, 40.0, 120.0]\n",
        "[propagation]\nuav_access = \"a2g\"\n[candidates]\nz_m = [10.0, 60.0, 300.0]\n",
        "[propagation]\nuav_access = \"a2g\"\na2g_environment = \"highrise_urban\"\n[candidates]\nz_m = [30.0]\n",
    ] {
        let s = Scenario::from_toml(toml).expect("scenario");
        let p = Placements::new(&s);
        let users = phase_users(&s, 0);
        let cells = macro_cells(&s, true);
        let mut q = Vec::new();
        for c in &cells {
            let sector = Sector {
                azimuth_deg: c.azimuth_deg,
                downtilt_deg: s.macro_bs.downtilt_deg,
            };
            q.extend(users.iter().map(|u| LinkQuery {
                from: c.pos,
                to: u.pos,
                sector,
                kind: LinkKind::Ground,
            }));
            q.extend(p.all().iter().map(|k| LinkQuery {
                from: c.pos,
                to: k.pos,
                sector,
                kind: LinkKind::Backhaul,
            }));
        }
        for k in p.all() {
            for az in s.layout.sector_azimuths_deg {
                let sector = Sector {
                    azimuth_deg: az,
                    downtilt_deg: s.uav.downtilt_deg,
                };
                q.extend(users.iter().step_by(7).map(|u| LinkQuery {
                    from: k.pos,
                    to: u.pos,
                    sector,
                    kind: LinkKind::Access,
                }));
            }
        }
        // Co-located ends and the 18 m LOS edge.
        q.push(LinkQuery {
            from: DVec3::new(0.0, 0.0, 20.0),
            to: DVec3::new(0.0, 0.0, 1.5),
            sector: Sector {
                azimuth_deg: 30.0,
                downtilt_deg: 5.0,
            },
            kind: LinkKind::Access,
        });
        q.push(LinkQuery {
            from: DVec3::new(0.0, 0.0, 20.0),
            to: DVec3::new(18.5, 0.0, 1.5),
            sector: Sector {
                azimuth_deg: 30.0,
                downtilt_deg: 5.0,
            },
            kind: LinkKind::Access,
        });
        let got = ev.links(&s, &q).expect("links kernel");
        let mech = s.antenna.mechanical_tilt;
        for (q, r) in q.iter().zip(&got) {
            let l = link_loss(&PathModel::new(&s), q.kind, q.from, q.to);
            let gdb = sector_gain_dbi(&s.antenna, q.sector, q.from, q.to, mech);
            let ctx = format!("{toml:?} {q:?}: cpu {l:?} {gdb} gpu {r:?}");
            assert!(
                (l.d2d - r.loss.d2d).abs() <= LINK_REL_TOL * l.d2d.max(1.0),
                "d2d {ctx}"
            );
            assert!(
                (l.d3d - r.loss.d3d).abs() <= LINK_REL_TOL * l.d3d,
                "d3d {ctx}"
            );
            assert!(
                (l.p_los - r.loss.p_los).abs() <= LINK_PROB_TOL,
                "p_los {ctx}"
            );
            assert!(
                (l.pl_los_db - r.loss.pl_los_db).abs() <= LINK_DB_TOL,
                "pl_los {ctx}"
            );
            assert!(
                (l.pl_nlos_db - r.loss.pl_nlos_db).abs() <= LINK_DB_TOL,
                "pl_nlos {ctx}"
            );
            assert!((l.pl_db - r.loss.pl_db).abs() <= LINK_DB_TOL, "pl {ctx}");
            assert!((gdb - r.gain_dbi).abs() <= LINK_DB_TOL, "gain {ctx}");
        }
        note(&format!(
            "links kernel: {} links of {toml:?} match the f64 twins",
            q.len()
        ));
    }
}

fn parity_paper_phase0() {
    let ev = crate::gpu();
    let r = run_both(Scenario::paper(), 0, &ev);
    assert_eq!(r.cpu.len(), 18_928);
    // The module with the MC users' rates in private memory (109 of them).
    assert!(shaders::private_rates(r.ph.gains.mc.users.len()));
    assert_parity("paper phase 0", &r);
}

fn parity_one_two_and_four_uavs_downtilt_axes_and_point_lists() {
    let ev = crate::gpu();
    let four = format!("{}[phases]\ncount = 2\n", FOUR);
    let cases = [
        ("one UAV, phase 1", "[candidates]\nuavs = 1\n", 1, 26),
        (
            "two UAVs",
            "[candidates]\nuavs = 2\nuav2 = { x_m = [-257.0, -85.0], y_m = [-342.0, -171.0] }\n",
            0,
            26 * 8,
        ),
        ("four UAVs, phase 1", four.as_str(), 1, 64),
        // UAV2 with three downtilts, UAV4 with two: a tilt per candidate.
        ("four UAVs with downtilt axes", TILTED, 0, 4 * 6 * 2 * 8),
        // UAV3 on a list of points that no grid holds.
        ("three UAVs, UAV3 on listed points", SCATTERED, 1, 24),
    ];
    for (label, toml, phase, n) in cases {
        let s = Scenario::from_toml(toml).expect("scenario");
        let r = run_both(s, phase, &ev);
        assert_eq!(r.cpu.len(), n, "{label}");
        assert_parity(label, &r);
    }
    // The paper's four quadrants at two heights, 104 976 placements, 500 users.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenarios/four-uav.toml"
    );
    let s = Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_parity("examples/scenarios/four-uav.toml", &run_both(s, 0, &ev));
}

fn parity_other_heights_and_a_later_phase() {
    let ev = crate::gpu();
    let s = Scenario::from_toml(&format!(
        "[candidates]\nz_m = [12.0, 17.0, 22.0]\n{SMALL_GRID}"
    ))
    .expect("scenario");
    assert_parity("heights 12/17/22 m, phase 3", &run_both(s, 3, &ev));
}

fn parity_heights_above_22_5_m_under_both_access_models() {
    let ev = crate::gpu();
    // SPEC.md 4.1: four heights on both sides of 22.5 m and of 100 m (4 · 4 · 4 candidates
    // per UAV, 4096 placements), TR 36.777 UMa-AV and the a2g model on the access links;
    // under 38901 with shadow fading UMa-AV's height-dependent σ_LOS too.
    let z = "[candidates]\nz_m = [10.0, 20.0, 50.0, 150.0]\n";
    let cases = [
        ("heights 10/20/50/150 m, UMa-AV", String::new(), 0),
        (
            "heights 10/20/50/150 m, a2g urban, phase 1",
            "[propagation]\nuav_access = \"a2g\"\n".to_string(),
            1,
        ),
        (
            "heights 10/20/50/150 m, a2g dense urban, 38901 + shadow fading",
            "[propagation]\nprofile = \"38901\"\nshadow_fading = true\nuav_access = \"a2g\"\na2g_environment = \"dense_urban\"\n".to_string(),
            0,
        ),
        (
            "heights 10/20/50/150 m, UMa-AV, 38901 + shadow fading, phase 2",
            "[propagation]\nprofile = \"38901\"\nshadow_fading = true\n".to_string(),
            2,
        ),
    ];
    for (label, extra, phase) in cases {
        let s = Scenario::from_toml(&format!("{extra}{z}{SMALL_GRID}")).expect("scenario");
        let r = run_both(s, phase, &ev);
        assert_eq!(r.cpu.len(), 4096, "{label}");
        assert_parity(label, &r);
    }
}

fn parity_38901_with_shadow_fading_and_truncated_shannon() {
    let ev = crate::gpu();
    let s = Scenario::from_toml(&format!(
        "[propagation]\nprofile = \"38901\"\nshadow_fading = true\n[link]\nrate = \"truncated\"\n{SMALL_GRID}"
    ))
    .expect("scenario");
    assert_eq!(s.link.rate, RateModel::Truncated);
    assert_parity(
        "38901 + shadow fading + truncated Shannon",
        &run_both(s, 0, &ev),
    );
}

fn parity_donor_without_own_users() {
    let ev = crate::gpu();
    // Only first responders, all in the MC area: the surviving sectors around it keep few
    // users of their own once the UAVs attach them.
    let s = Scenario::from_toml(&format!("[users]\ncount = 60\n{SMALL_GRID}")).expect("scenario");
    let r = run_both(s, 0, &ev);
    let n = r.ph.gains.n_users;
    let mut cell = vec![0u32; n];
    let mut hits = 0;
    for i in 0..r.p.len() {
        let cand = global_candidates(&r.p, i);
        for (u, c) in cell.iter_mut().enumerate() {
            *c = associate(&r.ph.gains, &cand, u).0;
        }
        let nc = r.ph.gains.n_macro() as u32;
        let uav_users: Vec<u32> = (0..n as u32).filter(|&u| cell[u as usize] >= nc).collect();
        let load: skyhaul::link::Load = cell_load(&r.ph.gains, &cand, &cell, &uav_users);
        if cand.iter().any(|k| {
            let d = r.ph.gains.donor[*k] as usize;
            load.n_macro[d] == 0 && load.b_donor[d] > 0
        }) {
            hits += 1;
        }
    }
    assert!(hits > 0, "the scenario must have a donor without own users");
    note(&format!(
        "donor without own users in {hits} of {} placements",
        r.p.len()
    ));
    assert_parity("donor without own users", &r);
}

fn parity_region_without_mc_users() {
    let ev = crate::gpu();
    let s = Scenario::from_toml(&format!(
        "[users]\ncount = 150\n[teams]\ncount = 0\n[mc_area]\nradius_m = 120.0\n{SMALL_GRID}"
    ))
    .expect("scenario");
    let users = phase_users(&s, 0);
    let per: Vec<usize> = (1..=3)
        .map(|r| users.iter().filter(|u| u.region == r).count())
        .collect();
    assert!(
        per.contains(&0) && per.iter().any(|n| *n > 0),
        "want an empty and a non-empty region, got {per:?}"
    );
    let r = run_both(s, 0, &ev);
    for (c, g) in r.cpu.iter().zip(&r.gpu) {
        for (m, &n) in per.iter().enumerate() {
            if n == 0 {
                assert_eq!(
                    g.region[m],
                    Kpis::default(),
                    "an empty region's KPIs are all 0"
                );
                assert_eq!(c.region[m], Kpis::default());
            }
        }
    }
    assert_parity(&format!("MC users per region {per:?}"), &r);
}

fn parity_ten_times_the_users_over_many_dispatches() {
    let ev = crate::gpu();
    let s = Scenario::from_toml(&format!("[users]\ncount = 5000\n{SMALL_GRID}")).expect("scenario");
    // 512 placements in dispatches of 100: six dispatches, the last one partial.
    let ev = ev.with_max_placements_per_dispatch(100);
    let r = run_both(s, 0, &ev);
    // The module with the MC users' rates in the scratch buffer.
    assert!(!shaders::private_rates(r.ph.gains.mc.users.len()));
    assert_parity("5000 users, 100 placements per dispatch", &r);
}

fn chunk_boundaries_do_not_change_results() {
    let ev = crate::gpu();
    let s = Scenario::from_toml(SMALL_GRID).expect("scenario");
    let p = Placements::new(&s);
    let g = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
    let whole = ev.evaluate_all(&g, &p, &|_| {}).expect("one dispatch");
    let seen = std::sync::Mutex::new(Vec::new());
    let chunked = ev
        .clone()
        .with_max_placements_per_dispatch(63)
        .evaluate_all(&g, &p, &|d| seen.lock().expect("progress").push(d))
        .expect("dispatches of 63");
    assert_eq!(whole, chunked, "chunking changed a result");
    let seen = seen.into_inner().expect("progress");
    assert_eq!(seen.len(), p.len().div_ceil(63));
    assert_eq!(seen.last(), Some(&p.len()));
}

fn build_phase_records_the_gpu_and_its_adapter() {
    let ev = crate::gpu();
    let s = Scenario::from_toml(SMALL_GRID).expect("scenario");
    let t = build_phase(&s, 0, &ev, true, &|_| {}).expect("table");
    assert_eq!(t.meta.backend, "gpu");
    assert_eq!(t.meta.adapter, ev.adapter());
    assert!(t.meta.fallback.is_none());
}

fn a_failed_gpu_run_is_an_error_not_a_panic() {
    let ev = crate::gpu();
    // Reference-case gains (no candidates) are not a placement table: refused cleanly, and
    // build_phase's fallback contract needs exactly that (Err, never a panic).
    let s = Scenario::paper();
    let g = Phase::new(&s, 0, &phase_users(&s, 0), true, None);
    let e = ev
        .evaluate_all(&g, &Placements::new(&s), &|_| {})
        .expect_err("no candidates");
    assert!(e.to_string().contains("GPU backend"), "{e}");
}

fn a_kernel_cut_short_by_the_adapter_is_an_error_not_wrong_numbers() {
    let ev = crate::gpu();
    // One placement, 30 000 users: the passes over the users exceed the 65 535 loop
    // iterations llvmpipe/lavapipe grant an invocation. A hardware GPU evaluates it; a
    // software adapter must refuse it (the `canary` flag), never return truncated sums.
    let s = Scenario::from_toml(
        "[users]\ncount = 30000\n[candidates]\nz_m = [10.0]\n[candidates.uav1]\nx_m = [257.0]\ny_m = [-342.0]\n\
         [candidates.uav2]\nx_m = [-257.0]\ny_m = [-342.0]\n[candidates.uav3]\nx_m = [257.0]\ny_m = [342.0]\n",
    )
    .expect("scenario");
    let p = Placements::new(&s);
    let g = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
    match ev.evaluate_all(&g, &p, &|_| {}) {
        Ok(gpu) => {
            let cpu = CpuEvaluator.evaluate_all(&g, &p, &|_| {}).expect("cpu");
            assert_parity(
                "30 000 users",
                &Run {
                    s,
                    p,
                    ph: g,
                    cpu,
                    gpu,
                },
            );
        }
        Err(e) => {
            assert!(e.to_string().contains("cut placement"), "{e}");
            note(&format!(
                "30 000 users refused as expected on {}: {e}",
                ev.adapter()
            ));
        }
    }
}

fn gpu_ranges_give_the_bits_of_one_dispatch_loop() {
    let ev = crate::gpu().with_max_placements_per_dispatch(100);
    let s = Scenario::from_toml(SMALL).unwrap();
    let p = Placements::new(&s);
    let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
    let whole = ev.evaluate_all(&ph, &p, &|_| {}).unwrap();
    let mut prepared = ev.prepare(&ph, &p).unwrap();
    let mut parts = Vec::new();
    // Ranges that start and end inside dispatches and inside runs of the third UAV.
    for r in [0..37, 37..250, 250..251, 251..512] {
        parts.extend(prepared.evaluate_range(r, &|_| {}).unwrap());
    }
    assert_eq!(parts, whole);
    assert!(prepared.evaluate_range(500..513, &|_| {}).is_err());
}
