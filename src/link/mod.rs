//! One placement, end to end (SPEC.md 6-8), one file per step, in the spec's order:
//!
//! 1. `associate`: every user's serving cell, its UL power and the gain to it (6).
//! 2. `cells`: users per cell, each UAV's users booked on its donor, the shares, the cells
//!    on air (6-7); with `ul`, the UL1/UL2 interference at every receiver (7).
//! 3. `rates::backhaul`: each UAV's DL1/UL1 backhaul SINR and rate (7).
//! 4. `sinr`: every user's SINR in DL1, DL2, UL1, UL2 and its log2(1 + SINR) (7).
//! 5. `rates`: every user's DL and UL rate, the drops and the backhaul bottleneck (7).
//! 6. `crate::kpi`: the placement's KPIs (8).
//!
//! `scratch` holds the per-thread rows the steps write. Imports run one way, down this list:
//! `rates` → `sinr` → `ul`, `scratch` → `cells`, `associate`; this file runs them all.
//! Twin: shaders/link/, the same steps in files of the same stems with the same function
//! names. The CPU path is the reference (f64).

mod associate;
mod cells;
mod rates;
mod scratch;
mod sinr;
mod ul;

pub use associate::associate;
pub use cells::{cell_load, silent_cells, Load, Silent};
pub use rates::{
    backhaul, macro_user_rates, spectral_efficiency, uav_user_rates, Backhaul, UavAccess,
};
pub use scratch::Scratch;
pub use sinr::{dl_sinr, macro_dl_power, uav_dl_power};
pub use ul::{ul_interference, ul_interference_per_user, UlInterference};

use crate::kpi::{mc_kpis, served_sum, PlacementKpis};
use crate::layout::{PerUav, MAX_UAVS, PAPER_UAVS, SECTORS, UAV_CELLS};
use crate::phase::gains::PhaseGains;
use crate::phase::gains::UAV_ROW;
use crate::phase::Phase;
use crate::simd::Simd;
use associate::{associate_all, uav_users_of};
use rates::user_rates;
use sinr::user_sinrs;
use ul::{distinct, UAV_LANES};

/// Evaluates one placement: `cand[m]` is UAV m's global candidate index (an empty slice for
/// the reference cases without UAVs). Each step is one short pass over the users or cells.
/// For many placements of one phase, `Sweep` is faster.
pub fn evaluate(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    // `sc` may come from another phase: nothing of it is reused.
    sc.pair_of = None;
    evaluate_simd(ph, cand, sc)
}

/// Placements of one phase evaluated one after another. Consecutive table indices differ
/// in the last UAV only, so the association of the others is kept while they stay put;
/// holding the phase borrowed is what makes that safe.
#[derive(Debug)]
pub struct Sweep<'g> {
    ph: &'g Phase,
    sc: Scratch,
}

impl<'g> Sweep<'g> {
    pub fn new(ph: &'g Phase) -> Self {
        Sweep {
            ph,
            sc: Scratch::default(),
        }
    }

    /// `evaluate` of `cand` (the same numbers).
    pub fn evaluate(&mut self, cand: &[usize]) -> PlacementKpis {
        evaluate_simd(self.ph, cand, &mut self.sc)
    }
}

/// Compiled for plain x86-64, AVX2 and AVX-512F, the widest the CPU has picked at run time
/// (`Simd::detect`): the passes are written for SIMD, and the baseline's SSE2 has a quarter
/// of AVX-512's width and no gathers. No build fuses multiply-adds, so all give the same bits.
fn evaluate_simd(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    match Simd::detect() {
        // SAFETY: `detect` has checked the CPU for the build's instruction set.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { evaluate_avx512(ph, cand, sc) },
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { evaluate_avx2(ph, cand, sc) },
        _ => evaluate_passes(ph, cand, sc),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn evaluate_avx512(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    evaluate_passes(ph, cand, sc)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn evaluate_avx2(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    evaluate_passes(ph, cand, sc)
}

/// The steps of SPEC.md 6-8 for one placement. Up to the paper's three UAVs the per-cell
/// rows are the paper's nine cells and twelve sector lanes, beyond it `MAX_UAVS`' (the
/// same steps: zeroing and copying rows sized for eight UAVs costs the paper some 4 %).
#[inline(always)]
fn evaluate_passes(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    if cand.len() <= PAPER_UAVS {
        evaluate_sized::<{ PAPER_UAVS * SECTORS }, { PAPER_UAVS * UAV_ROW }>(ph, cand, sc)
    } else {
        evaluate_sized::<UAV_CELLS, UAV_LANES>(ph, cand, sc)
    }
}

/// The steps of SPEC.md 6-8 for one placement, in order: association, cell loads and UL
/// interference, backhaul, SINR, rates, KPIs; `J` UAV cells and `L` sector lanes hold the
/// placement's UAVs.
#[inline(always)]
fn evaluate_sized<const J: usize, const L: usize>(
    ph: &Phase,
    cand: &[usize],
    sc: &mut Scratch,
) -> PlacementKpis {
    let g = &ph.gains;
    let pair = cand
        .split_last()
        .map(|(_, prefix)| PerUav::from_slice(prefix));
    let reuse = pair.is_some() && sc.pair_of == pair;
    if !reuse {
        // The DL sums kept over all but the last UAV's sectors belong to those candidates.
        sc.pair_dl_of = None;
    }
    associate_all(g, cand, &mut sc.assoc, reuse);
    sc.pair_of = pair;
    let (load, q, ui) = cells_and_ul::<J, L>(ph, cand, sc);
    let bh = backhaul_all(g, cand, &load, &ui);
    user_sinrs(g, cand, &q, &load, &ui, sc);
    user_rates(g, &q, &load, &bh, sc);
    placement_kpis(g, cand, &bh, sc)
}

/// Every UAV's backhaul (`rates::backhaul`) under the cell loads `load` and UL interference
/// `ui` of placement `cand`; UAV slots past `cand.len()` stay default.
#[inline(always)]
fn backhaul_all<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    load: &Load<J>,
    ui: &UlInterference<J>,
) -> [Backhaul; MAX_UAVS] {
    let mut bh = [Backhaul::default(); MAX_UAVS];
    for (m, &k) in cand.iter().enumerate() {
        bh[m] = backhaul(g, load, ui, m, k);
    }
    bh
}

/// Each UAV's DL1 and UL1 backhaul of placement `cand` (global candidate indices, one per
/// UAV): its SINRs [linear] and rates [bit/s] (SPEC.md 7; 0 for a UAV without users). The
/// steps of `evaluate` up to the backhaul, from a fresh association, so the rates are the
/// placement's `bh_dl`, `bh_ul` columns (× 10⁶) and the SINRs the ones its drops were
/// decided on. For the few placements a study reports: a table's columns carry the rates
/// only.
pub fn backhauls(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PerUav<Backhaul> {
    // Nothing of an earlier placement in `sc` is reused, and nothing of this one is left
    // for the next.
    sc.pair_of = None;
    sc.pair_dl_of = None;
    let bh = if cand.len() <= PAPER_UAVS {
        backhauls_sized::<{ PAPER_UAVS * SECTORS }, { PAPER_UAVS * UAV_ROW }>(ph, cand, sc)
    } else {
        backhauls_sized::<UAV_CELLS, UAV_LANES>(ph, cand, sc)
    };
    sc.pair_of = None;
    PerUav::from_fn(cand.len(), |m| bh[m])
}

/// `backhauls` with `J` UAV cells and `L` sector lanes (as `evaluate_sized`).
fn backhauls_sized<const J: usize, const L: usize>(
    ph: &Phase,
    cand: &[usize],
    sc: &mut Scratch,
) -> [Backhaul; MAX_UAVS] {
    associate_all(&ph.gains, cand, &mut sc.assoc, false);
    let (load, _, ui) = cells_and_ul::<J, L>(ph, cand, sc);
    backhaul_all(&ph.gains, cand, &load, &ui)
}

/// Cell loads, the cells on air and UL interference of the association in `sc`: from the
/// candidates' sums where the candidates differ, else user by user.
#[inline(always)]
fn cells_and_ul<const J: usize, const L: usize>(
    ph: &Phase,
    cand: &[usize],
    sc: &mut Scratch,
) -> (Load<J>, Silent<J>, UlInterference<J>) {
    let g = &ph.gains;
    let now = &sc.assoc.now;
    if distinct(cand) {
        let (load, ui) = ul_interference::<J, L>(g, &ph.sums, cand, &now.cell);
        (load, silent_cells(g, cand, &load), ui)
    } else {
        uav_users_of(g.n_macro() as u32, &now.cell, &mut sc.uav_users);
        let load = cell_load(g, cand, &now.cell, &sc.uav_users);
        let q = silent_cells(g, cand, &load);
        let (cell, p_ul) = (&now.cell, &now.p_ul);
        let ui = ul_interference_per_user(g, cand, &load, &q, &sc.uav_users, cell, p_ul);
        (load, q, ui)
    }
}

/// The placement's KPIs (SPEC.md 8) from the rates in `sc.rate` and the backhaul `bh`.
#[inline(always)]
fn placement_kpis(
    g: &PhaseGains,
    cand: &[usize],
    bh: &[Backhaul; MAX_UAVS],
    sc: &mut Scratch,
) -> PlacementKpis {
    let n = g.n_users;
    let (dl, ul) = sc.rate.split_at(n);
    let [mc, r1, r2, r3] = mc_kpis(&g.mc, dl, ul, &mut sc.kpi);
    PlacementKpis {
        mc,
        region: [r1, r2, r3],
        mean_dl_all: served_sum(dl) / n as f64,
        mean_ul_all: served_sum(ul) / n as f64,
        bh_dl: PerUav::from_fn(cand.len(), |m| bh[m].rate_dl / 1e6),
        bh_ul: PerUav::from_fn(cand.len(), |m| bh[m].rate_ul / 1e6),
        donor: PerUav::from_fn(cand.len(), |m| g.macro_ids[g.donor[cand[m]] as usize]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::cpu::global_candidates;
    use crate::mobility::phase_users;
    use crate::placement::Placements;
    use crate::Scenario;

    #[test]
    fn every_build_gives_the_same_bits() {
        // The AVX2 and AVX-512 builds must agree exactly with the baseline one (no fused
        // multiply-adds, same order of operations), or a table would depend on the machine.
        let mut s = Scenario::paper();
        s.link.rate = crate::scenario::RateModel::Truncated;
        for s in [Scenario::paper(), s] {
            let p = Placements::new(&s);
            let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let mut sc = Scratch::default();
            for i in (0..p.len()).step_by(1009) {
                let cand = global_candidates(&p, i);
                let base = evaluate_passes(&ph, &cand, &mut sc);
                assert_eq!(evaluate(&ph, &cand, &mut sc), base, "placement {i}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: checked just above.
                    assert_eq!(unsafe { evaluate_avx2(&ph, &cand, &mut sc) }, base);
                }
            }
        }
    }

    #[test]
    fn the_eight_uav_rows_give_the_three_uav_rows_bits() {
        // The paper's placements through the rows sized for `MAX_UAVS` (the path of four
        // UAVs and more) and through the nine-cell rows `evaluate` takes for them: the same
        // steps in the same order, so the same bits, also across a run of placements that
        // keeps the first two UAVs (one scratch each).
        let s = Scenario::paper();
        let p = Placements::new(&s);
        let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
        let (mut wide, mut narrow) = (Scratch::default(), Scratch::default());
        for i in (0..600).chain((600..p.len()).step_by(211)) {
            let cand = global_candidates(&p, i);
            let w = evaluate_sized::<UAV_CELLS, UAV_LANES>(&ph, &cand, &mut wide);
            let n = evaluate_sized::<{ PAPER_UAVS * SECTORS }, { PAPER_UAVS * UAV_ROW }>(
                &ph,
                &cand,
                &mut narrow,
            );
            assert_eq!(w, n, "placement {i}");
        }
    }

    #[test]
    fn backhauls_are_the_rates_of_the_placement() {
        // The backhaul rates of `backhauls` are the placement's `bh_dl`, `bh_ul` columns bit
        // for bit, and a UAV without users has neither SINR nor rate; the paper's three
        // UAVs and four (the rows sized for `MAX_UAVS`), on one scratch used by both.
        let four =
            "[candidates]\nuavs = 4\n[candidates.uav4]\nx_m = [85.0, 171.0]\ny_m = [171.0]\n";
        let mut idle = 0;
        for s in [Scenario::paper(), Scenario::from_toml(four).unwrap()] {
            let p = Placements::new(&s);
            let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let mut sc = Scratch::default();
            for i in (0..p.len()).step_by(997) {
                let cand = global_candidates(&p, i);
                let k = evaluate(&ph, &cand, &mut sc);
                let bh = backhauls(&ph, &cand, &mut sc);
                assert_eq!(bh.len(), cand.len());
                for (m, b) in bh.iter().enumerate() {
                    assert_eq!(b.rate_dl / 1e6, k.bh_dl[m], "placement {i}, UAV {m}");
                    assert_eq!(b.rate_ul / 1e6, k.bh_ul[m], "placement {i}, UAV {m}");
                    assert_eq!(b.sinr_dl > 0.0, b.rate_dl > 0.0, "placement {i}");
                    idle += (b.sinr_dl == 0.0) as usize;
                }
            }
        }
        // The check of a UAV without users ran at least once.
        assert!(idle > 0);
    }

    #[test]
    fn a_sweep_gives_what_single_evaluations_give() {
        // `Sweep` keeps the first two UAVs' association and DL sums across placements; runs
        // of the third UAV and the jumps between them must give exactly the one-shot numbers. The
        // 60-user case leaves macro cells without users (silent in the access slots) while
        // UAVs serve users, the case `fix_uav_dl` handles.
        let sixty = Scenario::from_toml("[users]\ncount = 60\n").unwrap();
        let mut fixes = 0;
        // Placements after which the first two UAVs stay but one of their sectors goes on
        // or off air: the kept DL sums (`pair_dl`) must be redone there.
        let mut redone = 0;
        for s in [Scenario::paper(), sixty] {
            let p = Placements::new(&s);
            let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let g = &ph.gains;
            let mut sweep = Sweep::new(&ph);
            let mut sc = Scratch::default();
            let picks = (0..400).chain((400..p.len()).step_by(173)).chain([5, 5, 0]);
            let mut last: Option<(Vec<usize>, Vec<bool>)> = None;
            for i in picks {
                let cand = global_candidates(&p, i);
                let one = evaluate(&ph, &cand, &mut Scratch::default());
                assert_eq!(sweep.evaluate(&cand), one, "placement {i}");
                evaluate(&ph, &cand, &mut sc);
                uav_users_of(g.n_macro() as u32, &sc.assoc.now.cell, &mut sc.uav_users);
                let load: Load = cell_load(g, &cand, &sc.assoc.now.cell, &sc.uav_users);
                let q = silent_cells(g, &cand, &load);
                fixes += (q.n_access > 0 && !sc.uav_users.is_empty()) as usize;
                let now = (cand[..2].to_vec(), q.on[..2 * SECTORS].to_vec());
                if let Some((pair, on)) = last.replace(now.clone()) {
                    redone += (pair == now.0 && on != now.1) as usize;
                }
            }
        }
        assert!(fixes > 0, "no placement exercised fix_uav_dl");
        assert!(
            redone > 0,
            "no placement changed the first two UAVs' sectors on air"
        );
    }
}
