//! What a reproduction measured and wrote: the claims with their numbers and the run's
//! facts, written as `summary.json` and printed as `report.md` (see `report`).

use std::fmt;
use std::path::PathBuf;

use serde::Serialize;

use crate::stats::{interval, mean};

/// Wall time of one stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageTime {
    pub stage: String,
    /// [s]
    pub seconds: f64,
}

/// One measured number with its 95 % interval (lo = hi = value when there is none).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    pub name: String,
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
    /// Unit as printed ("iterations", "%", "Mbps", "pp", "-").
    pub unit: String,
}

impl Measured {
    /// The mean of `v` over seeds with its 95 % Student-t interval; NaN for no value.
    pub fn over_seeds(name: impl Into<String>, v: &[f64], unit: &str) -> Self {
        let (lo, hi) = interval(v);
        Measured {
            name: name.into(),
            value: mean(v),
            lo,
            hi,
            unit: unit.into(),
        }
    }

    /// A number without an interval (a count, a value of the table).
    pub fn exact(name: impl Into<String>, v: f64, unit: &str) -> Self {
        Measured {
            name: name.into(),
            value: v,
            lo: v,
            hi: v,
            unit: unit.into(),
        }
    }
}

/// Whether a claim holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Holds,
    Partly,
    DoesNotHold,
    /// The run cannot decide it (e.g. a method was not trained).
    NotMeasured,
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Holds => "yes",
            Verdict::Partly => "partly",
            Verdict::DoesNotHold => "no",
            Verdict::NotMeasured => "not measured",
        })
    }
}

/// One claim of the paper's evaluation, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short stable id ("convergence", "validation-gap", …).
    pub id: String,
    /// The paper's statement, quoted or closely paraphrased.
    pub paper: String,
    /// How we measure it and the rule for the verdict.
    pub method: String,
    pub verdict: Verdict,
    /// One line of the measured result for the report's overview table.
    pub headline: String,
    pub numbers: Vec<Measured>,
}

/// The claims of a second agent preset's training.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PresetClaims {
    pub preset: String,
    /// Its folder in the output, holding `train/`, `figures/` and `final-placements.csv`.
    pub folder: PathBuf,
    pub claims: Vec<Claim>,
}

/// What a reproduction did and wrote; also written as `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReproduceSummary {
    pub command: String,
    pub git_commit: String,
    pub scenario_name: String,
    pub scenario_hash: String,
    pub placements: usize,
    pub phases: usize,
    pub seeds: usize,
    /// Iterations of each phase.
    pub iterations: Vec<usize>,
    /// Backend and adapter that built the tables ("cpu", "rayon (2 threads, AVX-512)").
    pub backend: String,
    pub adapter: String,
    /// GPU failures that were finished on the CPU, per phase.
    pub fallbacks: Vec<String>,
    /// Why a phase's table has little or nothing to optimise, one line per reason
    /// (`degenerate::degeneracy`); absent when every table has something.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub degenerate: Vec<String>,
    pub stages: Vec<StageTime>,
    /// The preset of the scenario's own `[agents]` section, whose training is `train/`,
    /// `figures/` and `claims`.
    pub agents_preset: String,
    pub claims: Vec<Claim>,
    /// The same claims for the `tuned` preset (`tuned/`), when it was trained too.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuned: Option<PresetClaims>,
    /// With dynamic traffic: the claims of the scenario's own preset with full-buffer
    /// traffic, for the report's comparison (docs/TRAFFIC.md "Reproduce").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub full_buffer_claims: Option<Vec<Claim>>,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}
