//! Studies: questions put to a scenario that take several of its exhaustive tables to
//! answer — variants of the scenario, each table made as `skyhaul table` makes it — with the
//! answer in files of their own.
//!
//! - `heights` (`skyhaul study heights`): the best placement at each common UAV height beside
//!   the mixed-height Opt, per access model and phase, with the downtilt as a candidate axis
//!   on the common-height sub-grids, and the paper's claim that the UAVs stay low;
//! - `heights_files`: what that study writes (CSV, figure, report, JSON).

pub mod heights;
pub mod heights_files;

use std::path::PathBuf;

use crate::error::Result;
use crate::io::{check_output_dir, Staging};
use crate::scenario::Scenario;
use heights::{HeightsOptions, HeightsStudy};

/// Every file `heights` writes, relative to its output folder.
pub fn heights_promised_files(opts: &HeightsOptions) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = heights_files::FILES.iter().map(PathBuf::from).collect();
    files.extend(heights::table_files(opts));
    files
}

/// Checks the options of `heights` against `s` and every output path before any work.
pub fn check_heights(s: &Scenario, opts: &HeightsOptions) -> Result<()> {
    heights::check(s, opts)?;
    check_output_dir(&opts.out, "--out", &heights_promised_files(opts))
}

/// The heights study of `s` into `opts.out`, all files or none: checked, computed and
/// written in a staging folder next to the output folder (`io::Staging`), moved in at the
/// end, so a failed or interrupted study leaves the folder as it was.
pub fn heights(s: &Scenario, opts: &HeightsOptions) -> Result<HeightsStudy> {
    check_heights(s, opts)?;
    let staging = Staging::new(&opts.out, "--out")?;
    let (mut study, mut staged) = heights::compute(s, opts, &staging)?;
    staged.extend(heights_files::write(&study, staging.path())?);
    study.files = staging.commit(&staged)?;
    Ok(study)
}
