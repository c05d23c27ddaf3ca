//! The scores of a training (SPEC.md 10): per method and phase, the summary over seeds
//! (`PhaseSummary`) and the mean curve, read against yardsticks taken from the tables alone
//! (Opt, the ceiling of the agents' own objective, where climbing leads). Opt and the table
//! maximum enter only here and in `climb`, after the runs, to score them; no agent sees them.

use serde::Serialize;

use super::climb::{Climb, NEAR_OPT};
use super::curves::{iterations_to, PhaseCurve, SeedRun};
use super::env::Env;
use super::methods::Method;
use super::rewards::team_reward;
use crate::stats::{interval, mean};
use crate::table::PhaseTable;

/// Summary of one method in one phase over the seeds. Intervals are 95 % Student-t
/// intervals of the mean over seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseSummary {
    pub phase: usize,
    /// Opt reward of the phase's table (global R).
    pub opt_reward: f64,
    /// Global R at the last iteration of the phase.
    pub final_mean: f64,
    pub final_lo: f64,
    pub final_hi: f64,
    /// `final_mean / opt_reward`.
    pub final_ratio: f64,
    /// Mean of R over the phase's iterations.
    pub average_mean: f64,
    pub average_lo: f64,
    pub average_hi: f64,
    /// Iterations until R first reaches 95 % of Opt (counting the first iteration as 1),
    /// mean over the seeds that reached it; NaN if none did.
    pub iterations_to_95_mean: f64,
    /// Seeds that never reached 95 % of Opt in the phase.
    pub never_reached_95: usize,
    pub seeds: usize,
    /// Global R of the best placement held so far (`CurveRow::best`) at the phase's last
    /// iteration, mean over seeds, and its ratio to Opt.
    pub best_final_mean: f64,
    pub best_final_ratio: f64,
    /// R / Opt at the placement that maximises the team objective mean(M1..M3) (eq. 10 with
    /// every UAV a neighbour) over the whole table: what a perfect optimiser of the agents'
    /// own objective would score. Computed from the table after training, for scoring only.
    pub ceiling_ratio: f64,
    /// Seeds whose final R is within 6 % of Opt (R ≥ `climb::NEAR_OPT` × Opt).
    pub near_opt_seeds: usize,
    /// Seeds whose placement at the phase's start (the run's start in phase 0, else where
    /// the previous phase ended) lies where the steepest ascent of R in single moves ends
    /// within 6 % of Opt (`climb`): the seeds that climbing alone would have brought there.
    pub climb_seeds: usize,
    /// The share of all placements whose climb ends within 6 % of Opt (`Climb::share_near_opt`).
    pub climb_share: f64,
}

/// The scores of one method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodReport {
    pub method: Method,
    pub phases: Vec<PhaseSummary>,
    pub curves: Vec<PhaseCurve>,
    /// Wall time of all this method's seeds [s] (they ran in parallel with other methods').
    pub seconds: f64,
}

/// The scores of a training: what `train-report.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainReport {
    pub scenario_name: String,
    pub seeds: usize,
    /// Iterations of each phase.
    pub iterations: Vec<usize>,
    pub opt_reward: Vec<f64>,
    /// Per phase: see `PhaseSummary::ceiling_ratio`.
    pub ceiling_ratio: Vec<f64>,
    /// Per phase: see `PhaseSummary::climb_share`.
    pub climb_share: Vec<f64>,
    pub methods: Vec<MethodReport>,
    /// Wall time of the whole training [s].
    pub wall_seconds: f64,
}

impl TrainReport {
    /// The scores of `method`, if it was trained.
    pub fn method(&self, method: Method) -> Option<&MethodReport> {
        self.methods.iter().find(|m| m.method == method)
    }
}

/// What every method's phase scores are read against, per phase, from the tables alone.
pub(super) struct Yardsticks {
    pub(super) opt: Vec<f64>,
    /// `ceiling_ratio` of each phase.
    pub(super) ceiling: Vec<f64>,
    climbs: Vec<Climb>,
    /// `Climb::share_near_opt` of each phase, counted once for every method.
    pub(super) climb_share: Vec<f64>,
    /// Each seed's starting placement index (`train::start_of`).
    starts: Vec<usize>,
}

impl Yardsticks {
    /// The yardsticks of `env`'s phases, whose tables are `tables` (phase p at position p),
    /// for seeds that start at the placement indices `starts` (seed s at position s).
    pub(super) fn of(env: &Env, tables: &[PhaseTable], starts: Vec<usize>) -> Self {
        let climbs: Vec<Climb> = (0..tables.len()).map(|p| Climb::of(env, p)).collect();
        Yardsticks {
            opt: tables.iter().map(|t| t.meta.opt.reward).collect(),
            ceiling: tables.iter().map(ceiling_ratio).collect(),
            climb_share: climbs.iter().map(Climb::share_near_opt).collect(),
            climbs,
            starts,
        }
    }

    /// How many of `seeds` start phase `p` where the climb ends within 6 % of Opt.
    fn climb_seeds(&self, seeds: &[SeedRun], p: usize) -> usize {
        let start = |r: &SeedRun| match p {
            0 => Some(self.starts[r.seed]),
            _ => r.last(p - 1).map(|c| c.record.obs.index),
        };
        seeds
            .iter()
            .filter_map(start)
            .filter(|&i| self.climbs[p].ends_near_opt(i))
            .count()
    }
}

/// The per-phase scores and mean curves of `method`, whose runs are `seeds` and took
/// `seconds` of wall time.
pub(super) fn summarise(
    method: Method,
    seeds: &[SeedRun],
    y: &Yardsticks,
    seconds: f64,
) -> MethodReport {
    let phases = (0..y.opt.len())
        .map(|p| phase_summary(seeds, y, p))
        .collect();
    let curves = (0..y.opt.len())
        .map(|p| PhaseCurve::over(seeds, p, method.learns()))
        .collect();
    MethodReport {
        method,
        phases,
        curves,
        seconds,
    }
}

/// The summary of `seeds` in phase `p`.
fn phase_summary(seeds: &[SeedRun], y: &Yardsticks, p: usize) -> PhaseSummary {
    let opt_p = y.opt[p];
    let per_seed: Vec<Vec<f64>> = seeds.iter().map(|r| r.rewards(p)).collect();
    let finals: Vec<f64> = per_seed.iter().filter_map(|v| v.last().copied()).collect();
    let best_finals: Vec<f64> = seeds
        .iter()
        .filter_map(|r| r.last(p).map(|c| c.best.reward))
        .collect();
    let averages: Vec<f64> = per_seed.iter().map(|v| mean(v)).collect();
    let reach: Vec<Option<usize>> = per_seed
        .iter()
        .map(|v| iterations_to(v, 0.95 * opt_p))
        .collect();
    let reached: Vec<f64> = reach.iter().flatten().map(|i| *i as f64).collect();
    let (f_lo, f_hi) = interval(&finals);
    let (a_lo, a_hi) = interval(&averages);
    PhaseSummary {
        phase: p,
        opt_reward: opt_p,
        final_mean: mean(&finals),
        final_lo: f_lo,
        final_hi: f_hi,
        final_ratio: mean(&finals) / opt_p,
        average_mean: mean(&averages),
        average_lo: a_lo,
        average_hi: a_hi,
        iterations_to_95_mean: if reached.is_empty() {
            f64::NAN
        } else {
            mean(&reached)
        },
        never_reached_95: reach.iter().filter(|r| r.is_none()).count(),
        seeds: seeds.len(),
        best_final_mean: mean(&best_finals),
        best_final_ratio: mean(&best_finals) / opt_p,
        ceiling_ratio: y.ceiling[p],
        near_opt_seeds: finals.iter().filter(|&&f| f >= NEAR_OPT * opt_p).count(),
        climb_seeds: y.climb_seeds(seeds, p),
        climb_share: y.climb_share[p],
    }
}

/// R / Opt of the row that maximises the team objective mean(M1..M3) (the first such row
/// on ties). Scoring only: called after the runs, never by an agent.
pub fn ceiling_ratio(table: &PhaseTable) -> f64 {
    let best = table
        .rows
        .iter()
        .fold(None::<&crate::table::TableRow>, |b, r| match b {
            Some(b) if team_reward(&b.m) >= team_reward(&r.m) => Some(b),
            _ => Some(r),
        });
    best.map_or(f64::NAN, |r| r.reward / table.meta.opt.reward)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::agents::env::tests::synthetic_table;
    // The learners, figures and reports are for the paper's three UAVs.
    use crate::layout::PAPER_UAVS as UAVS;
    use crate::placement::Placements;
    use crate::scenario::Scenario;

    /// Two smooth synthetic phase tables of `s` whose peak moves along x between phases.
    pub(crate) fn moving_peak(s: &Scenario) -> Vec<PhaseTable> {
        let p = Placements::new(s);
        (0..2)
            .map(|ph| {
                synthetic_table(s, ph, |c| {
                    let m: [f64; UAVS] = std::array::from_fn(|u| {
                        let k = &p.per_uav[u][c[u]];
                        let target = (2 + ph) as f64;
                        1.0 / (1.0
                            + (k.ix as f64 - target).abs()
                            + (k.iy as f64 - 1.0).abs()
                            + k.iz as f64)
                    });
                    (0.5 * m[0] + 0.3 * m[1] + 0.2 * m[2], m)
                })
            })
            .collect()
    }

    #[test]
    fn ceiling_is_r_over_opt_at_the_team_objectives_argmax() {
        let tables = moving_peak(&Scenario::paper());
        for t in &tables {
            let arg = t
                .rows
                .iter()
                .max_by(|a, b| team_reward(&a.m).total_cmp(&team_reward(&b.m)))
                .unwrap();
            let c = ceiling_ratio(t);
            assert!((c - arg.reward / t.meta.opt.reward).abs() < 1e-12);
            assert!(c <= 1.0 + 1e-12);
        }
        // A table whose R penalises what the team objective rewards (UAV2 at its peak):
        // the objectives disagree and the ceiling falls below 1.
        let s = Scenario::paper();
        let p = Placements::new(&s);
        let t = synthetic_table(&s, 0, |c| {
            let m: [f64; UAVS] = std::array::from_fn(|u| {
                let k = &p.per_uav[u][c[u]];
                1.0 / (1.0 + k.ix as f64 + k.iy as f64 + k.iz as f64)
            });
            (1.0 + m[0] - 0.5 * m[1], m)
        });
        let at = t.rows[p.index([0, 0, 0])].reward; // every UAV at its first candidate
        assert!((ceiling_ratio(&t) - at / t.meta.opt.reward).abs() < 1e-12);
        assert!(ceiling_ratio(&t) < 0.9);
    }
}
