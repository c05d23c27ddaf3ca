//! The paper's claim on the UAVs' heights (after its Table I: "the UAV-BSs tend to stay at a
//! lower height to maintain good backhaul links to on-ground donor-BS and also provide better
//! access links"), checked on tables whose heights reach above the paper's 10-20 m: whether
//! each table's Opt keeps every UAV at 20 m or below, and what the best placement with a UAV
//! higher up gives. `skyhaul study heights` checks it per access model, `reproduce` on the
//! scenario's own tables.

use super::report::fmt_number;
use super::summary::{Claim, Measured, Verdict};
use crate::scenario::{A2gEnvironment, Scenario, UavAccess};
use crate::table::{PhaseTable, TableRow};

/// The paper's highest UAV height (Table I: 10 and 20 m) [m]: a placement is "low" when
/// every UAV is at or below it.
pub const LOW_MAX_M: f64 = 20.0;

/// One table of the claim: an access model's phase, its Opt, and its best placement with a
/// UAV above `LOW_MAX_M` (None when the table has none).
#[derive(Debug, Clone, PartialEq)]
pub struct HeightsCase {
    /// The access model (`access_name`).
    pub access: String,
    pub phase: usize,
    pub opt: TableRow,
    pub best_high: Option<TableRow>,
}

/// The highest UAV of a placement [m].
pub fn top_height(r: &TableRow) -> f64 {
    r.pos.iter().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max)
}

/// Whether every UAV of `r` is at or below `LOW_MAX_M`.
pub fn is_low(r: &TableRow) -> bool {
    top_height(r) <= LOW_MAX_M
}

/// Whether heights `z_m` [m] can test the claim: one at or below `LOW_MAX_M` and one above.
pub fn applies(z_m: &[f64]) -> bool {
    z_m.iter().any(|z| *z <= LOW_MAX_M) && z_m.iter().any(|z| *z > LOW_MAX_M)
}

/// The name of an access model (SPEC.md 4.1) as files and reports spell it: "36777", or
/// "a2g-" and the environment ("a2g-urban").
pub fn access_name(access: UavAccess, env: A2gEnvironment) -> String {
    match access {
        UavAccess::Tr36777 => "36777".into(),
        UavAccess::A2g => {
            let v = serde_json::to_value(env).expect("an enum serialises");
            format!("a2g-{}", v.as_str().unwrap_or("?"))
        }
    }
}

/// The access model of scenario `s`.
pub fn scenario_access(s: &Scenario) -> String {
    access_name(s.propagation.uav_access, s.propagation.a2g_environment)
}

/// The cases of phase tables held in memory (`reproduce`), access model `access`: each
/// table's Opt, and its first row of highest reward with a UAV above `LOW_MAX_M`.
pub fn cases_of(tables: &[PhaseTable], access: &str) -> Vec<HeightsCase> {
    tables
        .iter()
        .map(|t| {
            let high = t.rows.iter().filter(|r| !is_low(r)).fold(None, best_of);
            HeightsCase {
                access: access.to_string(),
                phase: t.meta.phase,
                opt: t.meta.opt.clone(),
                best_high: high.cloned(),
            }
        })
        .collect()
}

/// The better of `best` and `r`: `r` only when its reward is higher (the first row of
/// highest reward wins, as a table's Opt).
fn best_of<'a>(best: Option<&'a TableRow>, r: &'a TableRow) -> Option<&'a TableRow> {
    match best {
        Some(b) if r.reward <= b.reward => Some(b),
        _ => Some(r),
    }
}

/// Mean of the rates `v` of the UAVs with users (rate > 0) [Mbps]; NaN when none has any.
fn mean_served(v: &[f64]) -> f64 {
    let served: Vec<f64> = v.iter().copied().filter(|x| *x > 0.0).collect();
    crate::stats::mean(&served)
}

/// The numbers of one placement of a case, each named `"{what}: {label}"`.
fn placement_numbers(what: &str, r: &TableRow) -> Vec<Measured> {
    let mc = &r.kpi.mc;
    let n = |label: &str, v: f64, unit: &str| Measured::exact(format!("{what}: {label}"), v, unit);
    vec![
        n("highest UAV", top_height(r), "m"),
        n("R (eq. 9)", r.reward, "-"),
        n(
            "mean DL backhaul, UAVs with users",
            mean_served(&r.kpi.bh_dl),
            "Mbps",
        ),
        n(
            "mean UL backhaul, UAVs with users",
            mean_served(&r.kpi.bh_ul),
            "Mbps",
        ),
        n("MC users' DL 50 % throughput", mc.dl_p50, "Mbps"),
        n("MC users' UL 50 % throughput", mc.ul_p50, "Mbps"),
    ]
}

/// The numbers of one case: its Opt's, then its best higher placement's.
fn case_numbers(c: &HeightsCase) -> Vec<Measured> {
    let at = format!("phase {}, {}", c.phase, c.access);
    let mut v = placement_numbers(&format!("{at}, Opt"), &c.opt);
    if let Some(h) = &c.best_high {
        let what = format!("{at}, best with a UAV above {} m", fmt_number(LOW_MAX_M));
        v.extend(placement_numbers(&what, h));
    }
    v
}

/// The verdict over `cases`: holds when every Opt is low, partly when some are.
fn verdict(cases: &[HeightsCase], z_m: &[f64]) -> Verdict {
    let low = cases.iter().filter(|c| is_low(&c.opt)).count();
    match low {
        _ if cases.is_empty() || !applies(z_m) => Verdict::NotMeasured,
        l if l == cases.len() => Verdict::Holds,
        0 => Verdict::DoesNotHold,
        _ => Verdict::Partly,
    }
}

/// The headline: in how many tables the Opt is low, and the best higher placement's R as a
/// share of the Opt's.
fn headline(cases: &[HeightsCase], z_m: &[f64]) -> String {
    if !applies(z_m) {
        return format!(
            "no test: the heights {z_m:?} m are not on both sides of {} m",
            fmt_number(LOW_MAX_M)
        );
    }
    let low = cases.iter().filter(|c| is_low(&c.opt)).count();
    let shares = cases.iter().filter_map(|c| {
        c.best_high
            .as_ref()
            .map(|h| 100.0 * h.reward / c.opt.reward)
    });
    let range = match crate::stats::finite_range(shares) {
        Some((lo, hi)) if fmt_number(lo) == fmt_number(hi) => format!("{} %", fmt_number(lo)),
        Some((lo, hi)) => format!("{} % to {} %", fmt_number(lo), fmt_number(hi)),
        None => "n/a".into(),
    };
    format!(
        "Opt at or below {} m in {low} of {} tables; the best placement with a UAV higher up reaches {range} of the Opt's R",
        fmt_number(LOW_MAX_M),
        cases.len()
    )
}

/// The claim over `cases` (one per table: phase × access model) of tables over heights
/// `z_m` [m].
pub fn claim(cases: &[HeightsCase], z_m: &[f64]) -> Claim {
    let heights: Vec<String> = z_m.iter().map(|z| fmt_number(*z)).collect();
    Claim {
        id: "low-heights".into(),
        paper: "The UAV-BSs tend to stay at a lower height to maintain good backhaul links to on-ground donor-BS and also provide better access links (after Table I, whose heights are 10 and 20 m).".into(),
        method: format!(
            "Every phase table over the heights {} m (each UAV at any of them; one table per access model): whether its Opt (highest R, eq. 9) has every UAV at or below {} m, the paper's heights; and the table's best placement with a UAV above {} m, its R under the same table's bounds, its mean backhaul rates (over the UAVs with users) and its MC users' median throughputs, beside the Opt's. \
             Holds if the Opt stays at or below {} m in every table, partly if in some.",
            heights.join(", "),
            fmt_number(LOW_MAX_M),
            fmt_number(LOW_MAX_M),
            fmt_number(LOW_MAX_M)
        ),
        verdict: verdict(cases, z_m),
        headline: headline(cases, z_m),
        numbers: cases.iter().flat_map(case_numbers).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::PerUav;

    fn row(index: usize, z: [f64; 3], reward: f64) -> TableRow {
        TableRow {
            index,
            pos: PerUav::from_fn(3, |m| [0.0, 0.0, z[m]]),
            kpi: Default::default(),
            reward,
            m: [0.0; 3],
        }
    }

    fn case(opt: TableRow, high: Option<TableRow>) -> HeightsCase {
        HeightsCase {
            access: "36777".into(),
            phase: 0,
            opt,
            best_high: high,
        }
    }

    #[test]
    fn the_verdict_counts_the_low_opts() {
        let z = [10.0, 20.0, 30.0];
        let low = case(
            row(0, [10.0, 20.0, 20.0], 0.8),
            Some(row(1, [30.0, 10.0, 10.0], 0.4)),
        );
        let high = case(
            row(2, [20.0, 30.0, 10.0], 0.9),
            Some(row(2, [20.0, 30.0, 10.0], 0.9)),
        );
        assert_eq!(verdict(&[low.clone(), low.clone()], &z), Verdict::Holds);
        assert_eq!(verdict(&[low.clone(), high.clone()], &z), Verdict::Partly);
        assert_eq!(
            verdict(std::slice::from_ref(&high), &z),
            Verdict::DoesNotHold
        );
        assert_eq!(
            verdict(std::slice::from_ref(&low), &[10.0, 20.0]),
            Verdict::NotMeasured
        );
        let c = claim(&[low, high], &z);
        assert!(c.headline.contains("in 1 of 2 tables"), "{}", c.headline);
        assert!(c.headline.contains("50 % to 100 %"), "{}", c.headline);
        // Two placements of six numbers each per case.
        assert_eq!(c.numbers.len(), 24);
    }

    #[test]
    fn the_best_higher_row_is_the_first_of_highest_reward() {
        let rows = [
            row(0, [10.0, 10.0, 10.0], 0.9),
            row(1, [30.0, 10.0, 10.0], 0.5),
            row(2, [10.0, 30.0, 10.0], 0.7),
            row(3, [10.0, 10.0, 30.0], 0.7),
        ];
        let best = rows.iter().filter(|r| !is_low(r)).fold(None, best_of);
        assert_eq!(best.map(|r| r.index), Some(2));
        assert_eq!(
            access_name(UavAccess::A2g, A2gEnvironment::DenseUrban),
            "a2g-dense_urban"
        );
    }
}
