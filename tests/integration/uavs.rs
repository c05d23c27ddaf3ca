//! Any number of UAVs (1..=8): placements of K UAVs evaluated by `link::evaluate` and by a
//! `Sweep` against one placement evaluated straight from SPEC.md 6-8 (`by_definition`), every
//! sum taken user by user from the phase's gain matrices with none of `link`'s shortcuts.

use skyhaul::backend::cpu::global_candidates;
use skyhaul::kpi::{Kpis, PlacementKpis};
use skyhaul::link::{evaluate, Scratch, Sweep};
use skyhaul::mobility::phase_users;
use skyhaul::phase::gains::PhaseGains;
use skyhaul::phase::Phase;
use skyhaul::placement::Placements;
use skyhaul::Scenario;

use crate::util::{edited, ok, skyhaul, FOUR, SCATTERED, TILTED};

/// A UAV's serving cell in the definitions: a macro index, or (UAV, sector).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Cell {
    Macro(usize),
    Uav(usize, usize),
}

/// Serving cell, UL power [mW] and gain of user u: the best macro, unless a UAV sector's
/// biased RSRP is strictly higher (the first such UAV on ties), SPEC.md 6.
fn attach(g: &PhaseGains, cand: &[usize], u: usize) -> (Cell, f64, f64) {
    let n = g.n_users;
    let b = g.best_macro[u] as usize;
    let (mut best, mut on) = (
        g.rsrp_macro_mw[u],
        (Cell::Macro(b), g.p_ul_macro_mw[u], g.g_mu(b, u)),
    );
    for (m, &k) in cand.iter().enumerate() {
        let ku = k * n + u;
        if g.rsrp_uav_mw[ku] > best {
            best = g.rsrp_uav_mw[ku];
            let s = g.best_sector[ku] as usize;
            on = (Cell::Uav(m, s), g.p_ul_uav_mw[ku], g.g_au(k, s, u));
        }
    }
    on
}

/// numpy's default percentile (linear between ranks) of `v`; 0 when empty.
fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let r = p / 100.0 * (v.len() - 1) as f64;
    let (lo, hi) = (r.floor() as usize, r.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (r - lo as f64)
}

/// The six KPIs of a group of users from their DL and UL rates (None = dropped).
fn group_kpis(users: &[usize], dl: &[Option<f64>], ul: &[Option<f64>]) -> Kpis {
    let served = |r: &[Option<f64>]| -> Vec<f64> { users.iter().filter_map(|&u| r[u]).collect() };
    let drop = |s: usize| (users.len() - s) as f64 / users.len().max(1) as f64;
    let (mut sd, mut su) = (served(dl), served(ul));
    Kpis {
        drop_dl: drop(sd.len()),
        drop_ul: drop(su.len()),
        dl_p5: percentile(&mut sd, 5.0),
        ul_p5: percentile(&mut su, 5.0),
        dl_p50: percentile(&mut sd, 50.0),
        ul_p50: percentile(&mut su, 50.0),
    }
}

/// One placement from the definitions (SPEC.md 6-8): the KPIs, and the backhaul rates and
/// donors per UAV.
fn by_definition(g: &PhaseGains, cand: &[usize]) -> PlacementKpis {
    let (n, nc, kc) = (g.n_users, g.n_macro(), &g.consts);
    let on: Vec<(Cell, f64, f64)> = (0..n).map(|u| attach(g, cand, u)).collect();
    let count = |c: Cell| on.iter().filter(|o| o.0 == c).count() as f64;
    let n_macro: Vec<f64> = (0..nc).map(|c| count(Cell::Macro(c))).collect();
    let b: Vec<f64> = (0..cand.len())
        .map(|m| (0..3).map(|s| count(Cell::Uav(m, s))).sum())
        .collect();
    let donor = |m: usize| g.donor[cand[m]] as usize;
    let b_donor: Vec<f64> = (0..nc)
        .map(|d| {
            (0..cand.len())
                .filter(|&m| donor(m) == d)
                .map(|m| b[m])
                .sum()
        })
        .collect();
    let on_bh = |c: usize| n_macro[c] + b_donor[c] > 0.0;
    let uav_on = |m: usize, s: usize| count(Cell::Uav(m, s)) > 0.0;
    let p = kc.p_macro_mw;
    // UL1 at macro c: users of other macro cells, and the backhaul of the UAVs with users
    // whose donor is another cell.
    let i1 = |c: usize| -> f64 {
        let users: f64 = (0..n)
            .filter(|&u| matches!(on[u].0, Cell::Macro(x) if x != c))
            .map(|u| on[u].1 * g.g_mu(c, u))
            .sum();
        let bh: f64 = (0..cand.len())
            .filter(|&m| b[m] > 0.0 && donor(m) != c)
            .map(|m| g.p_bh_ul_mw[cand[m]] * g.g_bh(cand[m], c))
            .sum();
        users + bh
    };
    // UL2 at a cell: every user outside it, at its power, through `gain`.
    let i2 = |cell: Cell, gain: &dyn Fn(usize) -> f64| -> f64 {
        (0..n)
            .filter(|&u| on[u].0 != cell)
            .map(|u| on[u].1 * gain(u))
            .sum()
    };
    // DL2 at user u from every transmitting cell but `own`: the macro cells with users and
    // the UAV sectors with users.
    let dl2_i = |u: usize, own: Cell| -> f64 {
        let macros: f64 = (0..nc)
            .filter(|&c| n_macro[c] > 0.0 && own != Cell::Macro(c))
            .map(|c| p * g.g_mu(c, u))
            .sum();
        let uavs: f64 = (0..cand.len())
            .flat_map(|m| (0..3).map(move |s| (m, s)))
            .filter(|&(m, s)| uav_on(m, s) && own != Cell::Uav(m, s))
            .map(|(m, s)| kc.p_uav_mw * g.g_au(cand[m], s, u))
            .sum();
        macros + uavs
    };
    let w = kc.bandwidth_hz;
    let se = |x: f64| (1.0 + x).log2();
    // Backhaul (SINR, rate) DL and UL of each UAV; zero for a UAV without users.
    let bh: Vec<[f64; 4]> = (0..cand.len())
        .map(|m| {
            if b[m] == 0.0 {
                return [0.0; 4];
            }
            let (k, d) = (cand[m], donor(m));
            let i: f64 = (0..nc)
                .filter(|&j| j != d && on_bh(j))
                .map(|j| p * g.g_bh(k, j))
                .sum();
            let dl = p * g.g_bh(k, d) / (i + kc.noise_mw);
            let share = b[m] / (n_macro[d] + b_donor[d]);
            let ul = g.p_bh_ul_mw[k] * g.g_bh(k, d) / (share * (i1(d) + kc.noise_mw));
            [
                dl,
                kc.tdd[0] * w * share * se(dl),
                ul,
                kc.tdd[2] * w * share * se(ul),
            ]
        })
        .collect();
    let ok = |x: f64| x >= kc.drop_sinr;
    let mut dl = vec![None; n];
    let mut ul = vec![None; n];
    for u in 0..n {
        let (cell, pu, gain) = on[u];
        match cell {
            Cell::Macro(c) => {
                let dl1_i: f64 = (0..nc)
                    .filter(|&j| j != c && on_bh(j))
                    .map(|j| p * g.g_mu(j, u))
                    .sum();
                let s = p * gain;
                let (d1, d2) = (
                    s / (dl1_i + kc.noise_mw),
                    s / (dl2_i(u, cell) + kc.noise_mw),
                );
                let (sh_bh, sh_acc) = (1.0 / (n_macro[c] + b_donor[c]), 1.0 / n_macro[c]);
                let u1 = pu * gain / (sh_bh * (i1(c) + kc.noise_mw));
                let u2 = pu * gain / (sh_acc * (i2(cell, &|v| g.g_mu(c, v)) + kc.noise_mw));
                let rate = |a: f64, b: f64, f: [f64; 2]| {
                    w / 1e6 * (f[0] * sh_bh * se(a) + f[1] * sh_acc * se(b))
                };
                dl[u] = (ok(d1) && ok(d2)).then(|| rate(d1, d2, [kc.tdd[0], kc.tdd[1]]));
                ul[u] = (ok(u1) && ok(u2)).then(|| rate(u1, u2, [kc.tdd[2], kc.tdd[3]]));
            }
            Cell::Uav(m, s) => {
                let k = cand[m];
                let share = 1.0 / count(cell);
                let d2 = kc.p_uav_mw * gain / (dl2_i(u, cell) + kc.noise_mw);
                let u2 = pu * gain / (share * (i2(cell, &|v| g.g_au(k, s, v)) + kc.noise_mw));
                let access = |x: f64, f: f64| f * w / 1e6 * share * se(x);
                let [bd, rd, bu, ru] = bh[m];
                dl[u] = (ok(d2) && ok(bd)).then(|| access(d2, kc.tdd[1]).min(rd / 1e6 / b[m]));
                ul[u] = (ok(u2) && ok(bu)).then(|| access(u2, kc.tdd[3]).min(ru / 1e6 / b[m]));
            }
        }
    }
    let mc: Vec<usize> = (0..n).filter(|&u| g.region[u] > 0).collect();
    let region = |r: u32| -> Vec<usize> { (0..n).filter(|&u| g.region[u] == r).collect() };
    let mean = |v: &[Option<f64>]| v.iter().flatten().sum::<f64>() / n as f64;
    PlacementKpis {
        mc: group_kpis(&mc, &dl, &ul),
        region: [1, 2, 3].map(|r| group_kpis(&region(r), &dl, &ul)),
        bh_dl: skyhaul::layout::PerUav::from_fn(cand.len(), |m| bh[m][1] / 1e6),
        bh_ul: skyhaul::layout::PerUav::from_fn(cand.len(), |m| bh[m][3] / 1e6),
        donor: skyhaul::layout::PerUav::from_fn(cand.len(), |m| g.macro_ids[donor(m)]),
        mean_dl_all: mean(&dl),
        mean_ul_all: mean(&ul),
    }
}

/// Every f64 of `a` within 1e-9 (relative, or absolute near 0) of `b`'s, the donors equal.
fn assert_close(a: &PlacementKpis, b: &PlacementKpis, at: &str) {
    let va = skyhaul::table::kpis::values(a);
    let vb = skyhaul::table::kpis::values(b);
    assert_eq!(va.len(), vb.len(), "{at}");
    for (i, (x, y)) in va.iter().zip(vb.iter()).enumerate() {
        let tol = 1e-9 * x.abs().max(y.abs()).max(1.0);
        assert!(
            (x - y).abs() <= tol,
            "{at}: value {i}: {x} against {y}\n{a:?}\n{b:?}"
        );
    }
    assert_eq!(a.donor, b.donor, "{at}");
}

/// Every placement of phase `p` of `toml`: `evaluate` and a `Sweep` against the definitions.
/// Returns the placement count and how many placements have users that three or more of
/// their UAVs can take (what the candidate sums' overlap lists are hardest on).
fn check_against_definitions(toml: &str, p: usize) -> (usize, usize) {
    let s = Scenario::from_toml(toml).unwrap();
    let pl = Placements::new(&s);
    let ph = Phase::new(&s, p, &phase_users(&s, p), false, Some(&pl));
    let g = &ph.gains;
    let mut sweep = Sweep::new(&ph);
    let mut crowded = 0;
    for i in 0..pl.len() {
        let cand = global_candidates(&pl, i);
        let want = by_definition(g, &cand);
        let at = format!("{} UAVs, placement {i}", cand.len());
        assert_close(&evaluate(&ph, &cand, &mut Scratch::default()), &want, &at);
        assert_close(&sweep.evaluate(&cand), &want, &format!("{at} (sweep)"));
        let takers = |u: usize| {
            cand.iter()
                .filter(|&&k| g.rsrp_uav_mw[k * g.n_users + u] > g.rsrp_macro_mw[u])
                .count()
        };
        crowded += (0..g.n_users).any(|u| takers(u) >= 3) as usize;
    }
    (pl.len(), crowded)
}

#[test]
fn four_uavs_match_the_definitions_placement_by_placement() {
    let (n, crowded) = check_against_definitions(FOUR, 0);
    // 2·2 · 1·2 · 1·2 · 2·2 candidates.
    assert_eq!(n, 4 * 2 * 2 * 4);
    assert!(crowded > 0, "no user three of the four UAVs can take");
}

#[test]
fn one_and_two_uavs_match_the_definitions() {
    let one = "[users]\ncount = 80\n[teams]\ncount = 2\nsize = 10\n[candidates]\nuavs = 1\n";
    let two = "[users]\ncount = 80\n[teams]\ncount = 2\nsize = 10\n[candidates]\nuavs = 2\n\
        uav1 = { x_m = [85.0, 257.0], y_m = [-171.0, 0.0] }\n\
        uav2 = { x_m = [-85.0, 85.0], y_m = [-171.0] }\n";
    // UAV1's 13 ground points of the paper's grid at two heights.
    assert_eq!(check_against_definitions(one, 1).0, 26);
    assert_eq!(check_against_definitions(two, 0).0, 8 * 4);
}

#[test]
fn the_paper_scenario_matches_the_definitions_on_a_sample() {
    // The three-UAV path the paper's tables come from, against the same definitions.
    let s = Scenario::paper();
    let pl = Placements::new(&s);
    let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&pl));
    for i in (0..pl.len()).step_by(997) {
        let cand = global_candidates(&pl, i);
        let want = by_definition(&ph.gains, &cand);
        assert_close(
            &evaluate(&ph, &cand, &mut Scratch::default()),
            &want,
            &format!("placement {i}"),
        );
    }
}

#[test]
fn the_index_is_mixed_radix_with_the_last_uav_fastest() {
    let s = Scenario::from_toml(FOUR).unwrap();
    let pl = Placements::new(&s);
    let n = pl.counts();
    assert_eq!(n, [4, 2, 2, 4]);
    for i in 0..pl.len() {
        let c = pl.decode(i);
        assert_eq!(((c[0] * n[1] + c[1]) * n[2] + c[2]) * n[3] + c[3], i);
        assert_eq!(pl.index(c), i);
    }
}

/// `FOUR` with two phases, for the binary.
fn four_file(dir: &std::path::Path) -> std::path::PathBuf {
    let p = dir.join("four.toml");
    std::fs::write(&p, format!("[phases]\ncount = 2\n{FOUR}")).unwrap();
    p
}

#[test]
fn a_four_uav_table_has_four_uavs_columns_and_reads_back_in_every_form() {
    let t = tempfile::tempdir().unwrap();
    let sc = four_file(t.path());
    let sc = sc.to_str().unwrap();
    ok(&skyhaul(
        &[
            "table",
            "--scenario",
            sc,
            "--all-phases",
            "--backend",
            "cpu",
            "--out",
            "csv",
        ],
        t.path(),
    ));
    let csv = std::fs::read_to_string(t.path().join("csv/phase0.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for c in [
        "uav4_x",
        "uav4_z",
        "bh_dl_4",
        "bh_ul_4",
        "donor_4",
        "r3_ul_p50",
        "m3",
    ] {
        assert!(header.contains(&c), "no column {c}: {header:?}");
    }
    assert!(!header
        .iter()
        .any(|c| c.starts_with("uav5") || *c == "m4" || c.starts_with("r4_")));
    assert_eq!(csv.lines().count(), 1 + 64);
    let s = Scenario::from_toml(&std::fs::read_to_string(sc).unwrap()).unwrap();
    let back =
        skyhaul::table::PhaseTable::read(&t.path().join("csv"), 0, Some(&s.model_hash())).unwrap();
    assert_eq!((back.uavs(), back.rows.len()), (4, 64));
    // The same rows as Parquet, and through four shards and a merge.
    ok(&skyhaul(
        &[
            "table",
            "--scenario",
            sc,
            "--all-phases",
            "--backend",
            "cpu",
            "--format",
            "parquet",
            "--out",
            "pq",
        ],
        t.path(),
    ));
    let pq = skyhaul::table::PhaseTable::read(&t.path().join("pq"), 0, None).unwrap();
    assert_eq!(pq.rows, back.rows);
    for i in 0..4 {
        let shard = format!("{i}/4");
        ok(&skyhaul(
            &[
                "table",
                "--scenario",
                sc,
                "--all-phases",
                "--backend",
                "cpu",
                "--shard",
                &shard,
                "--out",
                "shards",
            ],
            t.path(),
        ));
    }
    ok(&skyhaul(&["merge", "shards", "--out", "merged"], t.path()));
    let merged = std::fs::read(t.path().join("merged/phase1.csv")).unwrap();
    assert_eq!(
        merged,
        std::fs::read(t.path().join("csv/phase1.csv")).unwrap()
    );
    // The learners are for three UAVs: refused with the reason, exit 1.
    let err = train_refused(sc, "csv", t.path());
    assert!(err.contains("3 UAVs") && err.contains('4'), "{err}");
}

#[test]
fn a_uav_count_outside_one_to_eight_exits_1_naming_the_field_and_range() {
    let t = tempfile::tempdir().unwrap();
    for count in ["0", "9"] {
        let p = t.path().join(format!("k{count}.toml"));
        std::fs::write(&p, format!("[candidates]\nuavs = {count}\n")).unwrap();
        let out = skyhaul(&["scenario", "check", p.to_str().unwrap()], t.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("candidates.uavs") && err.contains("[1, 8]"),
            "{err}"
        );
    }
}

/// Candidates of a UAV grid by SPEC.md 3 directly: grid points at least the separation from
/// the six surviving sites (ISD·(cos 60k°, sin 60k°)), times the heights.
fn candidates_by_hand(s: &Scenario, m: usize) -> usize {
    let g = s.candidates.grid(m);
    let isd = s.layout.isd_m;
    let clear = |x: f64, y: f64| {
        (0..6).all(|k| {
            let a = (60.0 * k as f64).to_radians();
            (x - isd * a.cos()).hypot(y - isd * a.sin()) >= s.candidates.min_site_separation_m
        })
    };
    let points = g
        .x_m
        .iter()
        .flat_map(|&x| g.y_m.iter().map(move |&y| (x, y)));
    points.filter(|&(x, y)| clear(x, y)).count() * s.candidates.z_m.len()
}

#[test]
fn the_example_scenarios_check_and_report_their_placements() {
    let t = tempfile::tempdir().unwrap();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/scenarios");
    for (file, uavs) in [("four-uav.toml", 4), ("fine-grid.toml", 3)] {
        let path = format!("{dir}/{file}");
        let s = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(s.candidates.uavs(), uavs, "{file}");
        let n: usize = (0..uavs).map(|m| candidates_by_hand(&s, m)).product();
        let out = ok(&skyhaul(&["scenario", "check", &path], t.path()));
        assert!(
            out.contains(&format!("ok ({n} placements")),
            "{file}: {out}"
        );
    }
    // Four UAVs on 3 × 3 points at two heights, none near a site; the fine grid has three
    // heights and each axis of the paper's grid with its midpoints.
    let four =
        Scenario::from_toml(&std::fs::read_to_string(format!("{dir}/four-uav.toml")).unwrap())
            .unwrap();
    assert_eq!(Placements::new(&four).len(), 18usize.pow(4));
    let fine =
        Scenario::from_toml(&std::fs::read_to_string(format!("{dir}/fine-grid.toml")).unwrap())
            .unwrap();
    let paper = Scenario::paper();
    for m in 0..3 {
        let (g, p) = (fine.candidates.grid(m), paper.candidates.grid(m));
        assert_eq!(
            (g.x_m.len(), g.y_m.len()),
            (2 * p.x_m.len() - 1, 2 * p.y_m.len() - 1)
        );
        assert!(p.x_m.iter().all(|x| g.x_m.contains(x)) && p.y_m.iter().all(|y| g.y_m.contains(y)));
    }
    assert_eq!(fine.candidates.z_m.len(), 3);
}

#[test]
fn a_tilt_axis_multiplies_the_candidates_and_each_has_its_tilts_gains() {
    let s = Scenario::from_toml(TILTED).unwrap();
    let p = Placements::new(&s);
    assert_eq!(p.counts(), [4, 6, 2, 8]);
    // Tilt fastest: UAV2's candidates are (z, tilt) = (10, 0), (10, 5), (10, 20), (20, 0), ...
    let c = &p.per_uav[1];
    assert_eq!(
        c.iter().map(|c| c.tilt_deg).collect::<Vec<_>>(),
        [0.0, 5.0, 20.0, 0.0, 5.0, 20.0]
    );
    assert_eq!(c[3].pos.z, 20.0);
    let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
    // Each tilted candidate's gains are those of the same point in a scenario whose UAVs all
    // have that tilt (`uav.downtilt_deg`), and the tilts give different gains.
    for (i, &t) in [0.0, 5.0, 20.0].iter().enumerate() {
        let one = format!(
            "{}[uav]\ndowntilt_deg = {t:?}\n",
            edited(
                &edited(TILTED, ", downtilt_deg = [0.0, 5.0, 20.0]", ""),
                ", downtilt_deg = [-10.0, 40.0]",
                ""
            )
        );
        let s1 = Scenario::from_toml(&one).unwrap();
        let p1 = Placements::new(&s1);
        let ph1 = Phase::new(&s1, 0, &phase_users(&s1, 0), false, Some(&p1));
        let (k, k1) = (p.offset(1) + i, p1.offset(1));
        let n = ph.gains.n_users;
        let row = |g: &PhaseGains, k: usize| g.g_au[3 * k * n..3 * (k + 1) * n].to_vec();
        assert_eq!(row(&ph.gains, k), row(&ph1.gains, k1), "tilt {t}");
        assert_eq!(
            ph.gains.g_bh[k * ph.gains.n_macro()..][..ph.gains.n_macro()],
            ph1.gains.g_bh[k1 * ph1.gains.n_macro()..][..ph1.gains.n_macro()]
        );
    }
    let n = ph.gains.n_users;
    let g_au = |k: usize| ph.gains.g_au[3 * k * n..3 * (k + 1) * n].to_vec();
    assert_ne!(g_au(p.offset(1)), g_au(p.offset(1) + 1));
    // And the placements against the definitions, as for the other counts.
    let (count, _) = check_against_definitions(TILTED, 0);
    assert_eq!(count, 4 * 6 * 2 * 8);
}

#[test]
fn a_tilt_key_out_of_range_is_refused_and_the_learners_refuse_tilts() {
    let e = Scenario::from_toml("[candidates.uav2]\ndowntilt_deg = [5.0, 100.0]\n").unwrap_err();
    assert!(
        e.to_string().contains("candidates.uav2.downtilt_deg"),
        "{e}"
    );
    // The paper's text has no tilt key: its model hash is unchanged.
    assert!(!Scenario::paper().to_toml().contains("downtilt_deg = ["));
    let three = "[users]\ncount = 80\n[teams]\ncount = 2\nsize = 10\n[phases]\ncount = 1\n\
        [candidates]\nuav1 = { x_m = [257.0], y_m = [-171.0], downtilt_deg = [0.0, 10.0] }\n\
        uav2 = { x_m = [-257.0], y_m = [-171.0] }\nuav3 = { x_m = [0.0], y_m = [171.0] }\n";
    let s = Scenario::from_toml(three).unwrap();
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    let t = tempfile::tempdir().unwrap();
    let sc = t.path().join("tilted.toml");
    std::fs::write(&sc, three).unwrap();
    let sc = sc.to_str().unwrap();
    ok(&skyhaul(
        &[
            "table",
            "--scenario",
            sc,
            "--all-phases",
            "--backend",
            "cpu",
            "--out",
            "t",
        ],
        t.path(),
    ));
    let err = train_refused(sc, "t", t.path());
    assert!(err.contains("downtilt"), "{err}");
}

/// `reproduce` trains the learners, which are for three UAVs: a four-UAV scenario is refused
/// before any table is computed, and nothing is written.
#[test]
fn reproduce_refuses_another_uav_count_before_any_work() {
    let t = tempfile::tempdir().unwrap();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenarios/four-uav.toml"
    );
    let out = skyhaul(
        &[
            "reproduce",
            "--scenario",
            path,
            "--backend",
            "cpu",
            "--seeds",
            "1",
            "--out",
            "run",
        ],
        t.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("3 UAVs") && err.contains("has 4"), "{err}");
    assert!(!t.path().join("run").exists());
    assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 0);
}

/// `skyhaul train` of scenario `sc` on the tables in `tables` (relative to `dir`), which the
/// learners must refuse: asserts exit status 1 and returns the error text.
fn train_refused(sc: &str, tables: &str, dir: &std::path::Path) -> String {
    let train = skyhaul(
        &[
            "train",
            "--scenario",
            sc,
            "--tables",
            tables,
            "--seeds",
            "1",
            "--method",
            "irl",
            "--out",
            "runs",
        ],
        dir,
    );
    let err = String::from_utf8_lossy(&train.stderr).into_owned();
    assert_eq!(train.status.code(), Some(1), "{err}");
    err
}

/// `FOUR` with UAV1 and UAV4 given as lists of the same ground points, in the grid's order.
pub const LISTED: &str = "[users]\ncount = 80\n[teams]\ncount = 2\nsize = 10\n\
    [candidates]\nuavs = 4\nz_m = [10.0, 20.0]\n\
    uav1 = { points_m = [[171.0, -171.0], [257.0, -171.0]] }\n\
    uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
    uav3 = { x_m = [-171.0], y_m = [171.0] }\n\
    uav4 = { points_m = [[85.0, 171.0], [171.0, 171.0]] }\n";

#[test]
fn a_point_list_is_its_grid_and_scattered_points_match_the_definitions() {
    // The same points as a list or a grid: the same candidates and the same table bits.
    let (grid, listed) = (
        Scenario::from_toml(FOUR).unwrap(),
        Scenario::from_toml(LISTED).unwrap(),
    );
    assert_eq!(Placements::new(&listed), Placements::new(&grid));
    assert_eq!(Scenario::from_toml(&listed.to_toml()).unwrap(), listed);
    let t = tempfile::tempdir().unwrap();
    for (name, toml) in [("grid", FOUR), ("listed", LISTED)] {
        std::fs::write(t.path().join(format!("{name}.toml")), toml).unwrap();
        let args = [
            "table",
            "--scenario",
            &format!("{name}.toml"),
            "--backend",
            "cpu",
            "--out",
            name,
        ];
        ok(&skyhaul(&args, t.path()));
    }
    let read = |d: &str| std::fs::read(t.path().join(d).join("phase0.csv")).unwrap();
    assert_eq!(read("listed"), read("grid"));
    // Points in no grid's product, placement by placement against the definitions: three
    // of the four survive the separation rule, at two heights.
    let s = Scenario::from_toml(SCATTERED).unwrap();
    let pl = Placements::new(&s);
    assert_eq!(pl.counts(), [2, 2, 6]);
    let listed_xy: Vec<[f64; 2]> = pl.per_uav[2].iter().map(|c| [c.pos.x, c.pos.y]).collect();
    assert_eq!(listed_xy[..2], [[0.0, 300.0], [0.0, 300.0]]);
    assert_eq!(listed_xy[4], [-60.0, 190.0]);
    assert_eq!(check_against_definitions(SCATTERED, 1).0, 24);
}

#[test]
fn a_bad_point_list_is_refused_naming_it_and_the_learners_refuse_lists() {
    let cases = [
        (
            "uav3 = { x_m = [0.0], points_m = [[0.0, 300.0]] }",
            "not both",
        ),
        (
            "uav3 = { points_m = [[0.0, 300.0], [0.0, 300.0]] }",
            "point 2 repeats point 1",
        ),
        (
            "uav3 = { points_m = [[0.0, 300.0, 10.0]] }",
            "point 1 has 3 values, not 2",
        ),
        ("uav3 = { points_m = [] }", "≥ 1 points"),
        (
            "uav3 = { points_m = [[0.0, 3000.0]] }",
            "outside the layout",
        ),
    ];
    for (line, problem) in cases {
        let e = Scenario::from_toml(&format!("[candidates]\n{line}\n")).unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("candidates.uav3") && e.contains(problem),
            "{line}: {e}"
        );
    }
    // The paper's text has no point key: its model hash is unchanged.
    assert!(!Scenario::paper().to_toml().contains("points_m"));
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("s.toml"), SCATTERED).unwrap();
    let table = [
        "table",
        "--scenario",
        "s.toml",
        "--all-phases",
        "--backend",
        "cpu",
        "--out",
        "t",
    ];
    ok(&skyhaul(&table, t.path()));
    let err = train_refused("s.toml", "t", t.path());
    assert!(err.contains("points_m"), "{err}");
}
