//! The two shapes a training curve takes: one seed's trajectory (`SeedRun`, a `CurveRow` per
//! iteration) and a method's mean over seeds with its 95 % band (`PhaseCurve`, one per
//! phase). Everything downstream (the summaries, the figures, the claims) reads these two.

use serde::Serialize;

use super::env::Observation;
use super::runner::Record;
use crate::stats::{interval, mean};

/// One iteration of one seed's run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveRow {
    pub seed: usize,
    pub phase: usize,
    /// Iteration within the phase, from 0.
    pub iteration: usize,
    pub record: Record,
    /// Of the placements held at the end of this phase's iterations so far, the one with the
    /// best team objective (mean of M1..M3, what the methods can observe; never R): the
    /// answer a method would give if asked for the best placement it has stood on.
    pub best: Observation,
}

/// One seed's run of one method: a row per iteration, phase after phase.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRun {
    pub seed: usize,
    /// In phase order, and in iteration order within a phase.
    pub rows: Vec<CurveRow>,
}

impl SeedRun {
    /// The rows of phase `p`, in iteration order (empty if the run has no such phase).
    pub fn phase(&self, p: usize) -> &[CurveRow] {
        let start = self.rows.partition_point(|r| r.phase < p);
        let end = self.rows.partition_point(|r| r.phase <= p);
        &self.rows[start..end]
    }

    /// Global R of each iteration of phase `p`.
    pub fn rewards(&self, p: usize) -> Vec<f64> {
        self.phase(p).iter().map(|r| r.record.obs.reward).collect()
    }

    /// The row of the last iteration of phase `p`: where the method stands when it ends.
    pub fn last(&self, p: usize) -> Option<&CurveRow> {
        self.phase(p).last()
    }
}

/// Iterations until `rewards` first reaches `target`, counting the first iteration as 1;
/// None if it never does.
pub fn iterations_to(rewards: &[f64], target: f64) -> Option<usize> {
    rewards.iter().position(|r| *r >= target).map(|i| i + 1)
}

/// A method's mean curve of one phase across seeds, with its 95 % Student-t band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseCurve {
    pub phase: usize,
    /// Mean R per iteration [-].
    pub mean: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// Mean ε per iteration; NaN for the non-learning baselines.
    pub epsilon: Vec<f64>,
}

impl PhaseCurve {
    /// The curve of phase `p` over `seeds`; `learns` says whether the method has an ε.
    pub fn over(seeds: &[SeedRun], p: usize, learns: bool) -> PhaseCurve {
        let phases: Vec<&[CurveRow]> = seeds.iter().map(|s| s.phase(p)).collect();
        let n = phases.iter().map(|r| r.len()).max().unwrap_or(0);
        let mut c = PhaseCurve {
            phase: p,
            mean: Vec::with_capacity(n),
            lo: Vec::with_capacity(n),
            hi: Vec::with_capacity(n),
            epsilon: Vec::with_capacity(n),
        };
        for i in 0..n {
            let recs: Vec<&Record> = phases
                .iter()
                .filter_map(|r| r.get(i))
                .map(|c| &c.record)
                .collect();
            let v: Vec<f64> = recs.iter().map(|r| r.obs.reward).collect();
            let (lo, hi) = interval(&v);
            c.mean.push(mean(&v));
            c.lo.push(lo);
            c.hi.push(hi);
            let eps: Vec<f64> = recs.iter().map(|r| r.epsilon).collect();
            c.epsilon.push(if learns { mean(&eps) } else { f64::NAN });
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seed: usize, phase: usize, iteration: usize, reward: f64) -> CurveRow {
        let obs = Observation {
            index: iteration,
            reward,
            m: [0.0; 3],
        };
        CurveRow {
            seed,
            phase,
            iteration,
            record: Record {
                obs,
                agent_rewards: [0.0; 3],
                epsilon: 0.5,
            },
            best: obs,
        }
    }

    fn seed_run(seed: usize, rewards: &[&[f64]]) -> SeedRun {
        let rows = rewards
            .iter()
            .enumerate()
            .flat_map(|(p, v)| v.iter().enumerate().map(move |(i, r)| row(seed, p, i, *r)))
            .collect();
        SeedRun { seed, rows }
    }

    #[test]
    fn a_phase_is_its_own_rows_in_order() {
        let s = seed_run(0, &[&[0.1, 0.2, 0.3], &[0.4], &[0.5, 0.6]]);
        assert_eq!(s.rewards(0), vec![0.1, 0.2, 0.3]);
        assert_eq!(s.rewards(1), vec![0.4]);
        assert_eq!(s.last(2).unwrap().record.obs.reward, 0.6);
        assert!(s.phase(3).is_empty());
    }

    #[test]
    fn the_mean_curve_is_the_mean_over_seeds_per_iteration() {
        let seeds = [
            seed_run(0, &[&[0.0], &[0.2, 0.4]]),
            seed_run(1, &[&[1.0], &[0.6, 0.8]]),
        ];
        let c = PhaseCurve::over(&seeds, 1, true);
        assert_eq!(c.phase, 1);
        assert_eq!(c.mean.len(), 2);
        assert!((c.mean[0] - 0.4).abs() < 1e-12 && (c.mean[1] - 0.6).abs() < 1e-12);
        // Two values x ± d: sample sd d·√2, half width t(0.975, 1)·d.
        assert!((c.hi[0] - c.mean[0] - 12.706 * 0.2).abs() < 1e-9);
        assert_eq!(c.epsilon, vec![0.5, 0.5]);
        assert!(PhaseCurve::over(&seeds, 1, false).epsilon[0].is_nan());
    }

    #[test]
    fn iterations_count_from_one() {
        assert_eq!(iterations_to(&[0.1, 0.5, 0.9], 0.5), Some(2));
        assert_eq!(iterations_to(&[0.1], 0.5), None);
    }
}
