//! The claims of the paper's evaluation (section V), each checked against this run: how
//! fast DecRL-AE&VAS converges, its gap to Opt in the validation phases, the methods'
//! ranking, the UAVs' gain over 6 macro cells, the gap to the 7 macro cells before the
//! disaster, and DecRL-AE&VAS against Opt; on a scenario with heights above the paper's, the
//! claim that the UAVs stay low (`heights`). Each claim says how it is measured and the rule
//! of its verdict.

use std::collections::BTreeMap;

use super::context::Context;
use super::heights;
use super::report::{fmt_number, interval_text};
use super::summary::{Claim, Measured, Verdict};
use crate::agents::curves::{iterations_to, SeedRun};
use crate::agents::Method;
use crate::kpi::Kpis;
use crate::stats::finite_range;

/// Every claim, in the report's order; the claim on heights (`heights`) only where the
/// scenario's heights reach above the paper's.
pub fn claims(ctx: &Context<'_>) -> Vec<Claim> {
    let mut v = vec![
        convergence(ctx),
        validation_gap(ctx),
        ranking(ctx),
        uav_gain(ctx),
        seven_macro_gap(ctx),
        rl_vs_opt(ctx),
    ];
    let z = &ctx.scenario.candidates.z_m;
    if heights::applies(z) {
        let access = heights::scenario_access(ctx.scenario);
        v.push(heights::claim(&heights::cases_of(ctx.tables, &access), z));
    }
    v
}

/// Per seed, the first iteration (1-based) at which R reaches 95 % of Opt in phase 0.
fn reach_95(seeds: &[SeedRun], opt: f64) -> Vec<Option<usize>> {
    seeds
        .iter()
        .map(|s| iterations_to(&s.rewards(0), 0.95 * opt))
        .collect()
}

fn convergence(ctx: &Context<'_>) -> Claim {
    let report = &ctx.training.report;
    let opt = report.opt_reward[0];
    let mut numbers = Vec::new();
    let mut verdict = Verdict::NotMeasured;
    let mut headline = "DecRL-AE&VAS not trained".to_string();
    for m in [Method::DecrlAeVas, Method::Crl, Method::Irl] {
        let Some(runs) = ctx.training.runs(m) else {
            continue;
        };
        let reach = reach_95(&runs.seeds, opt);
        let hit: Vec<f64> = reach.iter().flatten().map(|i| *i as f64).collect();
        let never = reach.iter().filter(|r| r.is_none()).count();
        let it = Measured::over_seeds(
            format!(
                "{}: iterations to 95 % of Opt (seeds that reached it)",
                m.name()
            ),
            &hit,
            "iterations",
        );
        if m == Method::DecrlAeVas {
            verdict = if never == 0 && it.hi < 400.0 {
                Verdict::Holds
            } else if never < reach.len() && it.value < 400.0 {
                Verdict::Partly
            } else {
                Verdict::DoesNotHold
            };
            headline = format!(
                "{} iterations {} ({} of {} seeds reached 95 % of Opt)",
                fmt_number(it.value),
                interval_text(&it),
                reach.len() - never,
                reach.len()
            );
        }
        numbers.push(it);
        numbers.push(Measured::exact(
            format!("{}: seeds that never reached 95 % of Opt", m.name()),
            never as f64,
            "seeds",
        ));
    }
    let finals: Vec<f64> = ctx
        .training
        .runs(Method::DecrlAeVas)
        .map(|runs| {
            runs.seeds
                .iter()
                .map(|s| s.last(0).map_or(f64::NAN, |r| r.record.obs.reward) / opt)
                .collect()
        })
        .unwrap_or_default();
    numbers.push(Measured::over_seeds(
        "decrl-ae-vas: final reward / Opt, phase 0",
        &finals.iter().map(|x| x * 100.0).collect::<Vec<_>>(),
        "%",
    ));
    Claim {
        id: "convergence".into(),
        paper: "DecRL-AE&VAS converges and reaches a high reward value before 400 training iterations (Fig. 7); IRL does not converge within 1500.".into(),
        method: format!(
            "Phase 0 ({} iterations). Convergence = the first iteration whose global reward R reaches 95 % of Opt ({}); mean over the seeds that reached it, 95 % Student-t interval. \
             Holds if every seed reached it and the interval ends below 400; partly if some seeds did and the mean is below 400.",
            report.iterations[0],
            fmt_number(opt)
        ),
        verdict,
        headline,
        numbers,
    }
}

fn validation_gap(ctx: &Context<'_>) -> Claim {
    let mut numbers = Vec::new();
    let mut verdict = Verdict::NotMeasured;
    let mut gaps = Vec::new();
    if let Some(m) = ctx.training.report.method(Method::DecrlAeVas) {
        let mut within = 0;
        let phases: Vec<_> = m.phases.iter().skip(1).collect();
        for s in &phases {
            let gap = |r: f64| 100.0 * (1.0 - r / s.opt_reward);
            numbers.push(Measured {
                name: format!("phase {}: gap of the average reward to Opt", s.phase),
                value: gap(s.average_mean),
                lo: gap(s.average_hi),
                hi: gap(s.average_lo),
                unit: "%".into(),
            });
            numbers.push(Measured {
                name: format!("phase {}: gap of the final reward to Opt", s.phase),
                value: gap(s.final_mean),
                lo: gap(s.final_hi),
                hi: gap(s.final_lo),
                unit: "%".into(),
            });
            numbers.push(Measured::exact(
                format!("phase {}: seeds ending within 6 % of Opt", s.phase),
                s.near_opt_seeds as f64,
                &format!("of {}", s.seeds),
            ));
            if gap(s.average_mean) <= 6.0 {
                within += 1;
            }
            gaps.push(gap(s.average_mean));
        }
        verdict = match within {
            _ if phases.is_empty() => Verdict::NotMeasured,
            w if w == phases.len() => Verdict::Holds,
            0 => Verdict::DoesNotHold,
            _ => Verdict::Partly,
        };
    }
    Claim {
        id: "validation-gap".into(),
        paper: "DecRL-AE&VAS gives a reward only about 5 % to 6 % less than the global best solution in each validation phase (Fig. 8).".into(),
        method: "Per validation phase: 1 − (DecRL-AE&VAS reward) / (Opt reward), for the reward averaged over the phase's iterations (Fig. 8) and at its last iteration; mean over seeds with 95 % interval. \
                 Holds if the average-reward gap is at most 6 % in every validation phase, partly if in some."
            .into(),
        verdict,
        headline: match finite_range(gaps.iter().copied()) {
            Some((lo, hi)) => format!(
                "average-reward gap to Opt {} % to {} % over the {} validation phases",
                fmt_number(lo),
                fmt_number(hi),
                gaps.len()
            ),
            None => "no validation phase".into(),
        },
        numbers,
    }
}

/// The paper's methods in decreasing order of `avg`, e.g. "crl > decrl-ae-vas > irl".
fn order(avg: &BTreeMap<&str, f64>) -> String {
    let paper = [
        Method::DecrlAeVas,
        Method::Crl,
        Method::Irl,
        Method::DecrlRetrained,
    ];
    let mut v: Vec<(&str, f64)> = avg
        .iter()
        .filter(|(m, _)| paper.iter().any(|p| p.name() == **m))
        .map(|(m, a)| (*m, *a))
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    let names: Vec<&str> = v.iter().map(|x| x.0).collect();
    if names.is_empty() {
        "n/a".into()
    } else {
        names.join(" > ")
    }
}

/// Per seed, the mean of R over `phases`, all their iterations pooled.
fn seed_averages(seeds: &[SeedRun], phases: std::ops::Range<usize>) -> Vec<f64> {
    seeds
        .iter()
        .map(|s| {
            let v: Vec<f64> = phases.clone().flat_map(|p| s.rewards(p)).collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        })
        .collect()
}

/// Per validation phase, DecRL-AE&VAS's average reward minus each learning baseline's,
/// paired by seed (the same seed number starts every method at the same placement): by how
/// much it beats each, or does not, with the interval of the mean difference.
fn per_phase_margins(ctx: &Context<'_>) -> Vec<Measured> {
    let Some(ours) = ctx.training.runs(Method::DecrlAeVas) else {
        return Vec::new();
    };
    let mut numbers = Vec::new();
    for p in 1..ctx.tables.len() {
        let mine = seed_averages(&ours.seeds, p..p + 1);
        for other in [Method::Crl, Method::Irl, Method::DecrlRetrained] {
            let Some(theirs) = ctx.training.runs(other) else {
                continue;
            };
            let diff: Vec<f64> = seed_averages(&theirs.seeds, p..p + 1)
                .iter()
                .zip(&mine)
                .map(|(t, m)| m - t)
                .collect();
            numbers.push(Measured::over_seeds(
                format!(
                    "phase {p}: decrl-ae-vas minus {}, average reward",
                    other.name()
                ),
                &diff,
                "-",
            ));
        }
    }
    numbers
}

fn ranking(ctx: &Context<'_>) -> Claim {
    let phases = ctx.tables.len();
    let mut numbers = Vec::new();
    let mut train_avg = BTreeMap::new();
    let mut val_avg = BTreeMap::new();
    for t in &ctx.training.runs {
        let a = seed_averages(&t.seeds, 0..1);
        let m = Measured::over_seeds(
            format!("{}: average reward, training phase", t.method.name()),
            &a,
            "-",
        );
        train_avg.insert(t.method.name(), m.value);
        numbers.push(m);
        if phases > 1 {
            let v = seed_averages(&t.seeds, 1..phases);
            let m = Measured::over_seeds(
                format!("{}: average reward, validation phases", t.method.name()),
                &v,
                "-",
            );
            val_avg.insert(t.method.name(), m.value);
            numbers.push(m);
        }
    }
    numbers.extend(per_phase_margins(ctx));
    let g = |map: &BTreeMap<&str, f64>, m: Method| map.get(m.name()).copied();
    let training_order = match (
        g(&train_avg, Method::DecrlAeVas),
        g(&train_avg, Method::Crl),
        g(&train_avg, Method::Irl),
    ) {
        (Some(d), Some(c), Some(i)) => Some(d > c && c > i),
        _ => None,
    };
    let validation_best = match (
        g(&val_avg, Method::DecrlAeVas),
        g(&val_avg, Method::Crl),
        g(&val_avg, Method::DecrlRetrained),
    ) {
        (Some(d), Some(c), Some(r)) => Some(d > c && d > r),
        _ => None,
    };
    let verdict = match (training_order, validation_best) {
        (Some(true), Some(true)) => Verdict::Holds,
        (Some(false), Some(false)) => Verdict::DoesNotHold,
        (None, _) | (_, None) => Verdict::NotMeasured,
        _ => Verdict::Partly,
    };
    Claim {
        id: "ranking".into(),
        paper: "Training phase: DecRL-AE&VAS above baseline CRL above baseline IRL (IRL performs poorly throughout). Validation phases: DecRL-AE&VAS best, above retrained DecRL and baseline CRL (Figs. 6-8).".into(),
        method: "Reward averaged over all iterations of the training phase, and over all iterations of the validation phases, per seed; mean over seeds with 95 % interval; and per validation phase DecRL-AE&VAS's average minus each learning baseline's, paired by seed. \
                 Holds if both orders hold, partly if one does. Hill climbing and annealing are beyond the paper and do not enter the verdict."
            .into(),
        verdict,
        headline: format!(
            "training: {}; validation: {}",
            order(&train_avg),
            order(&val_avg)
        ),
        numbers,
    }
}

/// Relative change of each MC KPI from `base` to `x`, signed so that positive is better
/// (throughput up, drop down) [%]; NaN where the base is 0.
fn improvement(base: &Kpis, x: &Kpis) -> [f64; 6] {
    let (b, v) = (base.to_array(), x.to_array());
    std::array::from_fn(|k| {
        let better = if k < 2 { b[k] - v[k] } else { v[k] - b[k] };
        if b[k] == 0.0 {
            f64::NAN
        } else {
            100.0 * better / b[k]
        }
    })
}

fn kpi_label(k: usize) -> &'static str {
    [
        "DL drop rate",
        "UL drop rate",
        "DL 5 % throughput",
        "UL 5 % throughput",
        "DL 50 % throughput",
        "UL 50 % throughput",
    ][k]
}

fn uav_gain(ctx: &Context<'_>) -> Claim {
    let six = &ctx.t0().meta.reference.six_macro.mc;
    let per_seed: Vec<[f64; 6]> = ctx.rl.iter().map(|k| improvement(six, k)).collect();
    let mut numbers = Vec::new();
    let mut improved = 0;
    let mut means = Vec::new();
    for k in 0..6 {
        let v: Vec<f64> = per_seed
            .iter()
            .map(|a| a[k])
            .filter(|x| x.is_finite())
            .collect();
        let m = Measured::over_seeds(
            format!("{}: improvement over 6 macro", kpi_label(k)),
            &v,
            "%",
        );
        if m.value > 0.0 {
            improved += 1;
        }
        if m.value.is_finite() {
            means.push(m.value);
        }
        numbers.push(m);
    }
    // The paper's "system performance" gain read as the mean of the six relative gains, per seed.
    let overall: Vec<f64> = per_seed
        .iter()
        .map(|a| {
            a.iter().filter(|x| x.is_finite()).sum::<f64>()
                / a.iter().filter(|x| x.is_finite()).count().max(1) as f64
        })
        .collect();
    let o = Measured::over_seeds("mean of the six relative improvements", &overall, "%");
    let about_80 = (60.0..=100.0).contains(&o.value);
    let verdict = if means.is_empty() {
        Verdict::NotMeasured
    } else if improved == 6 && about_80 {
        Verdict::Holds
    } else if improved == 6 || about_80 {
        Verdict::Partly
    } else {
        Verdict::DoesNotHold
    };
    let headline = format!(
        "mean improvement {} % {}; {} of 6 KPIs improve",
        fmt_number(o.value),
        interval_text(&o),
        improved
    );
    numbers.push(o);
    Claim {
        id: "uav-gain".into(),
        paper: "Compared with 6 macro-BSs without UAV-BS, deploying 3 UAV-BSs with RL improves about 80 % system performance (5 %, 50 % throughput and drop rate) for MC users in both DL and UL (Fig. 9).".into(),
        method: "Phase 0, MC users, DecRL-AE&VAS's final placement per seed vs the 6-macro case: relative change of each KPI, signed so that positive is better (drop rates: relative reduction), \
                 mean over seeds with 95 % interval (n/a where the 6-macro value is 0). Holds if all six KPIs improve and their mean improvement is 80 % ± 20 pp; partly if only one of the two."
            .into(),
        verdict,
        headline,
        numbers,
    }
}

/// Difference of each MC KPI of `x` from `base`, signed so that positive is better:
/// throughputs in Mbps, drop rates in percentage points. Unlike `improvement` it stays
/// meaningful when the base is (near) 0, as the 7-macro drop rates are.
fn difference(base: &Kpis, x: &Kpis) -> [f64; 6] {
    let (b, v) = (base.to_array(), x.to_array());
    std::array::from_fn(|k| {
        if k < 2 {
            100.0 * (b[k] - v[k])
        } else {
            v[k] - b[k]
        }
    })
}

fn seven_macro_gap(ctx: &Context<'_>) -> Claim {
    let seven = &ctx.t0().meta.reference.seven_macro.mc;
    let per_seed: Vec<[f64; 6]> = ctx.rl.iter().map(|k| difference(seven, k)).collect();
    let mut numbers = Vec::new();
    let mut matches = 0;
    for k in 0..6 {
        let v: Vec<f64> = per_seed.iter().map(|a| a[k]).collect();
        let unit = if k < 2 { "pp" } else { "Mbps" };
        let m = Measured::over_seeds(
            format!(
                "{}: DecRL-AE&VAS vs 7 macro (positive = better)",
                kpi_label(k)
            ),
            &v,
            unit,
        );
        // The paper: worse than 7 macros on every KPI except the UL 5 % throughput (k = 3).
        let expected_better = k == 3;
        if m.value.is_finite() && (m.value > 0.0) == expected_better {
            matches += 1;
        }
        numbers.push(m);
    }
    let verdict = match matches {
        6 => Verdict::Holds,
        0 => Verdict::DoesNotHold,
        _ => Verdict::Partly,
    };
    Claim {
        id: "seven-macro-gap".into(),
        paper: "3 UAV-BSs cannot give MC users the performance of the 7 macro-BSs before the disaster; the only exception is the UL 5 % throughput, which is better with 3 UAV-BSs (Fig. 9).".into(),
        method: "Phase 0, MC users, DecRL-AE&VAS's final placement per seed vs the 7-macro case: difference of each KPI (throughputs in Mbps, drop rates in percentage points), signed so that positive = better than 7 macro. \
                 Holds if the UL 5 % throughput is better and the five other KPIs are worse; partly if some of the six match."
            .into(),
        verdict,
        headline: format!(
            "{matches} of 6 KPIs as the paper says; UL 5 % throughput {} Mbps vs 7 macro",
            fmt_number(numbers[3].value)
        ),
        numbers,
    }
}

fn rl_vs_opt(ctx: &Context<'_>) -> Claim {
    let opt = ctx.t0().meta.opt.kpi.mc.to_array();
    let mut numbers = Vec::new();
    let mut ok = 0;
    for (k, &o) in opt.iter().enumerate() {
        // Throughput gap in Mbps (Opt − RL); drop gap in percentage points (RL − Opt).
        let v: Vec<f64> = ctx
            .rl
            .iter()
            .map(|x| x.to_array()[k])
            .map(|x| if k < 2 { 100.0 * (x - o) } else { o - x })
            .collect();
        let (unit, limit, what) = if k < 2 {
            ("pp", 3.0, "DecRL-AE&VAS minus Opt")
        } else {
            ("Mbps", 10.0, "Opt minus DecRL-AE&VAS")
        };
        let m = Measured::over_seeds(format!("{}: {what}", kpi_label(k)), &v, unit);
        if m.value <= limit {
            ok += 1;
        }
        numbers.push(m);
    }
    // Relative throughput gaps, after the six absolute ones so that the headline's slices hold.
    for (k, &o) in opt.iter().enumerate().skip(2) {
        let v: Vec<f64> = ctx
            .rl
            .iter()
            .map(|x| 100.0 * (o - x.to_array()[k]) / o)
            .filter(|x| x.is_finite())
            .collect();
        numbers.push(Measured::over_seeds(
            format!("{}: (Opt minus DecRL-AE&VAS) / Opt", kpi_label(k)),
            &v,
            "%",
        ));
    }
    let verdict = match ok {
        6 => Verdict::Holds,
        0 => Verdict::DoesNotHold,
        _ => Verdict::Partly,
    };
    Claim {
        id: "rl-vs-opt".into(),
        paper: "DecRL-AE&VAS gives a throughput of about 10 Mbps and a drop rate only about 2 % to 3 % less than the global best solution (\"6 Macro-BSs with 3 UAV-BSs Opt\", Fig. 9).".into(),
        method: "Phase 0, MC users: Opt's KPI minus DecRL-AE&VAS's (final placement per seed) for the four throughputs [Mbps], and DecRL-AE&VAS's drop rate minus Opt's [percentage points]; \
                 mean over seeds with 95 % interval. Holds if every throughput gap is at most 10 Mbps and every drop gap at most 3 pp; partly if some are. \
                 The text of the paper does not give its absolute throughputs; where ours are far below 10 Mbps the absolute rule is weak, so the relative gaps are listed too (not in the verdict)."
            .into(),
        verdict,
        headline: format!(
            "throughput gaps up to {} Mbps, drop-rate gaps up to {} pp",
            fmt_number(worst(&numbers[2..6])),
            fmt_number(worst(&numbers[..2]))
        ),
        numbers,
    }
}

/// The largest mean among `numbers` (NaN if none is finite).
fn worst(numbers: &[Measured]) -> f64 {
    numbers
        .iter()
        .map(|m| m.value)
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn improvement_is_positive_when_better() {
        let base = Kpis::from_array([0.5, 0.4, 1.0, 2.0, 10.0, 0.0]);
        let x = Kpis::from_array([0.25, 0.4, 1.5, 1.0, 20.0, 3.0]);
        let v = improvement(&base, &x);
        assert_eq!(v[0], 50.0);
        assert_eq!(v[1], 0.0);
        assert_eq!(v[2], 50.0);
        assert_eq!(v[3], -50.0);
        assert_eq!(v[4], 100.0);
        assert!(v[5].is_nan());
    }
}
