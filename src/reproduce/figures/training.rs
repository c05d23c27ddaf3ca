//! Figs. 6, 7 and 8, from the training: each method's mean reward curve with its 95 % band
//! (the training phase; the validation phases back to back) and its average reward per
//! validation phase, each against Opt.

use std::ops::Range;

use super::output::{Csv, FigureOutput};
use crate::agents::curves::PhaseCurve;
use crate::agents::TrainReport;
use crate::error::Result;
use crate::plots::bars::{Bar, GroupedBars};
use crate::plots::curves::{CurveSeries, RewardCurves};
use crate::reproduce::context::{paper_name, Context};

/// Fig. 7: the training phase.
pub fn training_curves(ctx: &Context<'_>) -> Result<FigureOutput> {
    let report = &ctx.training.report;
    let figure = curves(
        report,
        0..1,
        "Reward in the training phase (phase 0)",
        "iteration",
    );
    Ok(FigureOutput {
        figure: Box::new(figure),
        csv: curves_csv(report, 0..1),
    })
}

/// Fig. 6: the validation phases, back to back.
pub fn validation_curves(ctx: &Context<'_>) -> Result<FigureOutput> {
    let report = &ctx.training.report;
    let phases = 1..ctx.tables.len();
    let figure = curves(
        report,
        phases.clone(),
        "Reward in the validation phases",
        "iteration (validation phases back to back)",
    );
    Ok(FigureOutput {
        figure: Box::new(figure),
        csv: curves_csv(report, phases),
    })
}

/// Fig. 8: the average reward of each validation phase.
pub fn validation_average(ctx: &Context<'_>) -> Result<FigureOutput> {
    let report = &ctx.training.report;
    Ok(FigureOutput {
        figure: Box::new(average_bars(report)),
        csv: average_csv(report),
    })
}

/// Curves of `phases` laid back to back along x (iteration 1 = first of the first phase).
fn curves(report: &TrainReport, phases: Range<usize>, title: &str, x_label: &str) -> RewardCurves {
    let offsets: Vec<usize> = phases
        .clone()
        .map(|p| report.iterations[phases.start..p].iter().sum())
        .collect();
    let series = report
        .methods
        .iter()
        .map(|m| {
            let mut s = CurveSeries {
                name: paper_name(m.method).to_string(),
                x: Vec::new(),
                mean: Vec::new(),
                lo: Vec::new(),
                hi: Vec::new(),
            };
            for (k, p) in phases.clone().enumerate() {
                let c = &m.curves[p];
                s.x.extend((0..c.mean.len()).map(|i| (offsets[k] + i + 1) as f64));
                s.mean.extend(&c.mean);
                s.lo.extend(&c.lo);
                s.hi.extend(&c.hi);
            }
            s
        })
        .collect();
    let opt = phases
        .clone()
        .enumerate()
        .map(|(k, p)| {
            (
                offsets[k] as f64 + 1.0,
                (offsets[k] + report.iterations[p]) as f64,
                report.opt_reward[p],
            )
        })
        .collect();
    let phase_starts = if phases.len() > 1 {
        phases
            .clone()
            .enumerate()
            .map(|(k, p)| (offsets[k] as f64 + 1.0, format!("phase {p}")))
            .collect()
    } else {
        Vec::new()
    };
    RewardCurves {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "reward R".into(),
        series,
        opt,
        phase_starts,
    }
}

/// The regret 1 − R/Opt over every phase back to back, per method: mean and 95 % band over
/// the seeds. Opt is fixed within a phase, so the band is the reward band's image under
/// the same map (1 − hi/Opt to 1 − lo/Opt): the interval of the mean regret. Exact regret
/// needs the oracle, which the paper did not have.
pub fn regret_curves(ctx: &Context<'_>) -> Result<FigureOutput> {
    let report = &ctx.training.report;
    let phases = 0..ctx.tables.len();
    let mut figure = curves(
        report,
        phases.clone(),
        "Regret 1 − R/Opt over all phases",
        "iteration (phases back to back)",
    );
    figure.y_label = "regret 1 − R/Opt".into();
    let opt_of = |x: f64| {
        figure
            .opt
            .iter()
            .find(|o| x >= o.0 && x <= o.1)
            .map_or(f64::NAN, |o| o.2)
    };
    let regret: Vec<CurveSeries> = figure
        .series
        .iter()
        .map(|s| {
            let opt: Vec<f64> = s.x.iter().map(|x| opt_of(*x)).collect();
            let map =
                |v: &[f64]| -> Vec<f64> { v.iter().zip(&opt).map(|(r, o)| 1.0 - r / o).collect() };
            CurveSeries {
                name: s.name.clone(),
                x: s.x.clone(),
                mean: map(&s.mean),
                lo: map(&s.hi),
                hi: map(&s.lo),
            }
        })
        .collect();
    figure.series = regret;
    for o in &mut figure.opt {
        o.2 = 0.0;
    }
    let rows = curve_rows(report, phases, |c, i, opt| {
        vec![
            reward6(1.0 - c.mean[i] / opt),
            reward6(1.0 - c.hi[i] / opt),
            reward6(1.0 - c.lo[i] / opt),
        ]
    });
    let csv = Csv::new(
        &["method", "phase", "iteration", "x", "regret", "lo", "hi"],
        rows,
    );
    Ok(FigureOutput {
        figure: Box::new(figure),
        csv,
    })
}

/// One row per method and iteration of `phases`: the mean curve, its band and Opt.
fn curves_csv(report: &TrainReport, phases: Range<usize>) -> Csv {
    let rows = curve_rows(report, phases, |c, i, opt| {
        vec![
            reward6(c.mean[i]),
            reward6(c.lo[i]),
            reward6(c.hi[i]),
            opt.to_string(),
        ]
    });
    Csv::new(
        &[
            "method",
            "phase",
            "iteration",
            "x",
            "mean",
            "lo",
            "hi",
            "opt_reward",
        ],
        rows,
    )
}

/// The rows `method, phase, iteration, x` (x counts the iterations of `phases` back to back)
/// followed by `values(curve, iteration, Opt)`, for every method and iteration of `phases`.
fn curve_rows(
    report: &TrainReport,
    phases: Range<usize>,
    values: impl Fn(&PhaseCurve, usize, f64) -> Vec<String>,
) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for m in &report.methods {
        let mut x = 0;
        for p in phases.clone() {
            let (c, opt) = (&m.curves[p], report.opt_reward[p]);
            for i in 0..c.mean.len() {
                x += 1;
                let mut row = vec![
                    m.method.to_string(),
                    p.to_string(),
                    i.to_string(),
                    x.to_string(),
                ];
                row.extend(values(c, i, opt));
                rows.push(row);
            }
        }
    }
    rows
}

/// A reward in [0, 1] with 6 decimals: the curves files would double in size at full
/// precision without a visible difference; `train/train-report.json` keeps every digit.
fn reward6(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.6}")
    } else {
        String::new()
    }
}

fn average_bars(report: &TrainReport) -> GroupedBars {
    let phases: Vec<usize> = (1..report.opt_reward.len()).collect();
    GroupedBars {
        title: "Average reward in each validation phase (mean over seeds, 95 % interval)".into(),
        y_label: "average reward R".into(),
        groups: phases.iter().map(|p| format!("phase {p}")).collect(),
        series: report
            .methods
            .iter()
            .map(|m| {
                (
                    paper_name(m.method).to_string(),
                    phases
                        .iter()
                        .map(|&p| Bar {
                            value: m.phases[p].average_mean,
                            lo: m.phases[p].average_lo,
                            hi: m.phases[p].average_hi,
                        })
                        .collect(),
                )
            })
            .collect(),
        reference: Some((
            "Opt".into(),
            phases.iter().map(|&p| report.opt_reward[p]).collect(),
        )),
        zoom: false,
        values: false,
    }
}

/// One row per validation phase and method: the average reward, its interval, Opt and the
/// gap to Opt.
fn average_csv(report: &TrainReport) -> Csv {
    let mut rows = Vec::new();
    for p in 1..report.opt_reward.len() {
        for m in &report.methods {
            let s = &m.phases[p];
            rows.push(vec![
                p.to_string(),
                m.method.to_string(),
                s.average_mean.to_string(),
                s.average_lo.to_string(),
                s.average_hi.to_string(),
                s.opt_reward.to_string(),
                (1.0 - s.average_mean / s.opt_reward).to_string(),
            ]);
        }
    }
    Csv::new(
        &[
            "phase",
            "method",
            "average_mean",
            "average_lo",
            "average_hi",
            "opt_reward",
            "gap_to_opt",
        ],
        rows,
    )
}
