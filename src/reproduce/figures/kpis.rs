//! Fig. 9: the MC users' DL and UL KPIs in phase 0 of four cases: 7 macro cells (before the
//! disaster), 6 macro cells without UAV, 6 macro cells with DecRL-AE&VAS's final placements
//! (mean over seeds, 95 % interval) and with Opt.

use super::output::{Csv, FigureOutput};
use crate::error::Result;
use crate::kpi::Kpis;
use crate::plots::bars::{Bar, BarGrid, GroupedBars};
use crate::reproduce::context::Context;
use crate::stats::{interval, mean};
use crate::table::PhaseTable;

/// Fig. 9 and its CSV.
pub fn make(ctx: &Context<'_>) -> Result<FigureOutput> {
    let cases = kpi_cases(ctx.t0(), &ctx.rl);
    let seeds = ctx.rl.len();
    Ok(FigureOutput {
        figure: Box::new(kpi_figure(&cases, seeds)),
        csv: kpi_csv(&cases, ctx.t0(), seeds),
    })
}

/// Mean over seeds of KPI `k` (index into `Kpis::NAMES`) with its 95 % interval.
fn over_seeds(per_seed: &[Kpis], k: usize) -> Bar {
    let v: Vec<f64> = per_seed.iter().map(|x| x.to_array()[k]).collect();
    let (lo, hi) = interval(&v);
    Bar {
        value: mean(&v),
        lo,
        hi,
    }
}

/// The four cases of Fig. 9 as (CSV name, label, per-KPI bars in `Kpis::NAMES` order).
type KpiCase = (&'static str, &'static str, [Bar; 6]);

/// The cases, in the order of the bars.
fn kpi_cases(t0: &PhaseTable, rl: &[Kpis]) -> Vec<KpiCase> {
    let exact = |k: &Kpis| k.to_array().map(Bar::exact);
    let r = &t0.meta.reference;
    vec![
        ("seven_macro", "7 macro", exact(&r.seven_macro.mc)),
        ("six_macro", "6 macro, no UAV", exact(&r.six_macro.mc)),
        (
            "six_macro_3uav_decrl_ae_vas",
            "6 macro + 3 UAV DecRL-AE&VAS",
            std::array::from_fn(|k| over_seeds(rl, k)),
        ),
        (
            "six_macro_3uav_opt",
            "6 macro + 3 UAV Opt",
            exact(&t0.meta.opt.kpi.mc),
        ),
    ]
}

/// The six panels of Fig. 9, one per KPI, each with a bar per case.
fn kpi_figure(cases: &[KpiCase], seeds: usize) -> BarGrid {
    // (KPI index in Kpis::NAMES, title, unit scale); drop rates are shown in %.
    let panels = [
        (2, "DL 5 % throughput", "Mbps", 1.0),
        (4, "DL 50 % throughput", "Mbps", 1.0),
        (0, "DL drop rate", "%", 100.0),
        (3, "UL 5 % throughput", "Mbps", 1.0),
        (5, "UL 50 % throughput", "Mbps", 1.0),
        (1, "UL drop rate", "%", 100.0),
    ];
    let panels = panels
        .iter()
        .map(|(k, title, unit, scale)| GroupedBars {
            title: (*title).into(),
            y_label: (*unit).into(),
            groups: vec![String::new()],
            series: cases
                .iter()
                .map(|c| {
                    (
                        c.1.to_string(),
                        vec![Bar {
                            value: c.2[*k].value * scale,
                            lo: c.2[*k].lo * scale,
                            hi: c.2[*k].hi * scale,
                        }],
                    )
                })
                .collect(),
            reference: None,
            zoom: false,
            values: true,
        })
        .collect();
    BarGrid {
        title: format!("MC-user KPIs, phase 0 (DecRL-AE&VAS: mean of {seeds} seeds' final placements, 95 % interval)"),
        rows: 2,
        cols: 3,
        panels,
    }
}

/// One row per case: each KPI with its interval, the seeds behind it and Opt's placement.
fn kpi_csv(cases: &[KpiCase], t0: &PhaseTable, seeds: usize) -> Csv {
    let mut header = vec!["case".to_string()];
    for n in Kpis::NAMES {
        header.extend([n.to_string(), format!("{n}_lo"), format!("{n}_hi")]);
    }
    header.extend(["seeds".to_string(), "placement".to_string()]);
    let rows = cases
        .iter()
        .map(|(name, _, bars)| {
            let mut r = vec![name.to_string()];
            for b in bars {
                r.extend([b.value.to_string(), b.lo.to_string(), b.hi.to_string()]);
            }
            let (n, idx) = match *name {
                "six_macro_3uav_decrl_ae_vas" => (seeds.to_string(), String::new()),
                "six_macro_3uav_opt" => ("1".to_string(), t0.meta.opt.index.to_string()),
                _ => ("1".to_string(), String::new()),
            };
            r.extend([n, idx]);
            r
        })
        .collect();
    Csv { header, rows }
}
