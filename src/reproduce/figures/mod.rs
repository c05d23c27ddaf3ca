//! The figures of a reproduction, as a table of jobs: each figure's file stem, what it
//! shows, and the function that computes its drawing and its CSV from the run's `Context`.
//! Every figure is written as `figures/<stem>.svg|png|csv`; the CSV holds the numbers the
//! figure draws. One file per figure family computes the data:
//! - `map`: the scenario map; `backhaul`: Fig. 5 (both from the phase-0 table);
//! - `training`: Figs. 6, 7 and 8 and the regret (from the training);
//! - `kpis`: Fig. 9 (reference cases, Opt and DecRL-AE&VAS's final placements).

mod backhaul;
mod kpis;
mod map;
mod output;
mod training;

use std::path::{Path, PathBuf};

pub use map::map_at;
use output::FigureOutput;

use super::context::Context;
use crate::error::Result;

/// One figure of the table.
#[derive(Clone, Copy)]
pub struct FigureJob {
    /// File stem under `figures/`.
    pub stem: &'static str,
    /// What the figure shows, as the report lists it.
    pub shows: &'static str,
    make: fn(&Context<'_>) -> Result<FigureOutput>,
}

/// Every figure, in the order they are made and listed.
pub const FIGURES: [FigureJob; 7] = [
    FigureJob {
        stem: "map",
        shows: "scenario map: sites and sectors, failed site, MC area and regions, users, UAV candidates, phase-0 Opt and its donor links",
        make: map::make,
    },
    FigureJob {
        stem: "fig5-backhaul",
        shows: "paper Fig. 5: range of the three UAVs' mean DL backhaul rate per candidate ground point (phase 0)",
        make: backhaul::make,
    },
    FigureJob {
        stem: "fig7-training",
        shows: "paper Fig. 7: reward vs iteration in the training phase, mean and 95 % band over seeds, Opt",
        make: training::training_curves,
    },
    FigureJob {
        stem: "fig6-validation",
        shows: "paper Fig. 6: reward vs iteration over the validation phases",
        make: training::validation_curves,
    },
    FigureJob {
        stem: "fig8-validation-average",
        shows: "paper Fig. 8: average reward per validation phase per method, Opt",
        make: training::validation_average,
    },
    FigureJob {
        stem: "regret",
        shows: "beyond the paper: regret 1 − R/Opt vs iteration over all phases, per method, mean and 95 % band over seeds",
        make: training::regret_curves,
    },
    FigureJob {
        stem: "fig9-kpis",
        shows: "paper Fig. 9: DL and UL MC-user KPIs of 7 macro, 6 macro, 6 macro + 3 UAV DecRL-AE&VAS and Opt (phase 0)",
        make: kpis::make,
    },
];

/// Makes every figure of `FIGURES` into `dir`: its CSV, then its SVG and PNG. Returns the
/// paths, each figure's as SVG, PNG, CSV.
pub fn write_figures(ctx: &Context<'_>, dir: &Path) -> Result<Vec<PathBuf>> {
    let pb = crate::progress::bar(FIGURES.len() as u64, "figures");
    let mut files = Vec::new();
    for job in &FIGURES {
        crate::interrupt::check()?;
        let out = (job.make)(ctx)?;
        let csv = dir.join(format!("{}.csv", job.stem));
        out.csv.write(&csv)?;
        files.extend(out.figure.render(&dir.join(job.stem))?);
        files.push(csv);
        pb.inc(1);
    }
    pb.finish_and_clear();
    Ok(files)
}
