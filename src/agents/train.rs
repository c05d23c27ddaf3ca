//! Training runs (SPEC.md 10): every method (`methods`) × seeds × phases against the cached
//! tables, seeds in parallel, each run deterministic. `train` returns the runs and their
//! scores (`scoring`) in memory as a `Training`; `output::write_training` writes them.

use std::time::Instant;

use rayon::prelude::*;

use super::curves::{CurveRow, SeedRun};
use super::env::{Env, Observation};
use super::methods::Method;
use super::rewards::objective;
use super::schedule::phase_iterations;
use super::scoring::{summarise, TrainReport, Yardsticks};
use crate::error::{Error, Result};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::rng::stream;
use crate::scenario::Scenario;
use crate::table::PhaseTable;

/// Every seed's run of one method, in seed order.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodRuns {
    pub method: Method,
    pub seeds: Vec<SeedRun>,
}

/// What `train` returns: the scores and every run behind them, methods in the order asked.
#[derive(Debug, Clone, PartialEq)]
pub struct Training {
    pub report: TrainReport,
    /// In the order of `report.methods`.
    pub runs: Vec<MethodRuns>,
}

impl Training {
    /// The runs of `method`, if it was trained.
    pub fn runs(&self, method: Method) -> Option<&MethodRuns> {
        self.runs.iter().find(|r| r.method == method)
    }
}

/// The starting placement of seed `seed`: uniform, and the same for every method so that
/// they are compared from the same start.
pub fn start_of(env: &Env, scenario: &Scenario, seed: usize) -> [usize; UAVS] {
    env.random_candidates(&mut stream(scenario.seed, "agents/start", &[seed as u64]))
}

/// Runs `method` with seed number `seed` through every phase of `env`.
pub fn run(env: &Env, scenario: &Scenario, method: Method, seed: usize) -> Vec<CurveRow> {
    let mut env = env.clone();
    let mut runner = method.runner(scenario, seed);
    env.place(start_of(&env, scenario, seed));
    let mut rows = Vec::new();
    for phase in 0..env.phases() {
        // `phase` < `phases()`, so switching cannot fail.
        let _ = env.set_phase(phase);
        let n = phase_iterations(scenario, phase);
        runner.start_phase(&mut env, phase, n);
        let mut best: Option<Observation> = None;
        for iteration in 0..n {
            if crate::interrupt::requested() {
                return rows;
            }
            let record = runner.iterate(&mut env);
            let source = scenario.agents.reward;
            let better = |b: &Observation| objective(source, &record.obs) > objective(source, b);
            if best.as_ref().is_none_or(better) {
                best = Some(record.obs);
            }
            rows.push(CurveRow {
                seed,
                phase,
                iteration,
                record,
                best: best.unwrap_or(record.obs),
            });
        }
    }
    rows
}

/// Trains `methods` for `seeds` seeds (0..seeds) on `tables` (phase p at position p) and
/// scores every phase. Seeds run in parallel; each is deterministic, so the same scenario
/// seed and seed number give the same curve. Nothing is written (see `write_training`).
pub fn train(
    scenario: &Scenario,
    tables: &[PhaseTable],
    methods: &[Method],
    seeds: usize,
) -> Result<Training> {
    if seeds == 0 {
        return Err(Error::Invalid("--seeds must be at least 1".into()));
    }
    if methods.is_empty() {
        return Err(Error::Invalid("no method to train".into()));
    }
    scenario.agents.validate()?;
    let env = Env::new(scenario, tables)?;
    let started = Instant::now();
    let runs = run_all(&env, scenario, methods, seeds);
    crate::interrupt::check()?;
    let starts = (0..seeds)
        .map(|s| env.placements().index(start_of(&env, scenario, s)))
        .collect();
    let y = Yardsticks::of(&env, tables, starts);
    let reports = runs
        .iter()
        .map(|(r, seconds)| summarise(r.method, &r.seeds, &y, *seconds))
        .collect();
    let report = TrainReport {
        scenario_name: scenario.name.clone(),
        seeds,
        iterations: (0..tables.len())
            .map(|p| phase_iterations(scenario, p))
            .collect(),
        opt_reward: y.opt,
        climb_share: y.climb_share,
        ceiling_ratio: y.ceiling,
        methods: reports,
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    let runs = runs.into_iter().map(|(r, _)| r).collect();
    Ok(Training { report, runs })
}

/// Every seed (0..seeds) of every one of `methods`, all in parallel: per method, in the
/// order given, its runs and the sum of its seeds' wall times [s].
fn run_all(
    env: &Env,
    scenario: &Scenario,
    methods: &[Method],
    seeds: usize,
) -> Vec<(MethodRuns, f64)> {
    let jobs: Vec<(Method, usize)> = methods
        .iter()
        .flat_map(|m| (0..seeds).map(move |s| (*m, s)))
        .collect();
    let done: Vec<(SeedRun, f64)> = jobs
        .par_iter()
        .map(|(m, s)| {
            let t = Instant::now();
            let rows = run(env, scenario, *m, *s);
            (SeedRun { seed: *s, rows }, t.elapsed().as_secs_f64())
        })
        .collect();
    // `done` is in job order: each method's seeds together, in seed order.
    let mut done = done.into_iter();
    let per_method = |m: &Method| {
        let (seeds, times): (Vec<SeedRun>, Vec<f64>) = done.by_ref().take(seeds).unzip();
        (MethodRuns { method: *m, seeds }, times.iter().sum())
    };
    methods.iter().map(per_method).collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::agents::climb::Climb;
    use crate::agents::env::tests::synthetic_table;
    use crate::agents::rewards::team_reward;
    use crate::agents::scoring::tests::moving_peak;
    use crate::placement::Placements;

    /// A short schedule on smooth synthetic tables whose peak moves between phases.
    pub(crate) fn setup() -> (Scenario, Vec<PhaseTable>) {
        let mut s = Scenario::paper();
        s.agents.train_iterations = 60;
        s.agents.validation_iterations = 20;
        let tables = moving_peak(&s);
        (s, tables)
    }

    /// A phase's climb and near-Opt counts, against the runs read directly: the start of
    /// phase 0 is `start_of`, of phase 1 where phase 0 ended.
    #[test]
    fn the_climb_counts_follow_each_seeds_start_of_the_phase() {
        let (s, _) = setup();
        // Two peaks per UAV along x: a low one at ix = 0 and the high one at ix = 3 + phase.
        let p = Placements::new(&s);
        let tables: Vec<PhaseTable> = (0..2)
            .map(|ph| {
                synthetic_table(&s, ph, |c| {
                    let m: [f64; UAVS] = std::array::from_fn(|u| {
                        let k = &p.per_uav[u][c[u]];
                        let peak = |x: f64, h: f64| h / (1.0 + (k.ix as f64 - x).abs());
                        peak(0.0, 0.6).max(peak((3 + ph) as f64, 1.0))
                    });
                    (0.5 * m[0] + 0.3 * m[1] + 0.2 * m[2], m)
                })
            })
            .collect();
        let t = train(&s, &tables, &[Method::DecrlAeVas, Method::HillClimb], 4).unwrap();
        let env = Env::new(&s, &tables).unwrap();
        let climbs: Vec<Climb> = (0..2).map(|p| Climb::of(&env, p)).collect();
        for (runs, m) in t.runs.iter().zip(&t.report.methods) {
            for p in 0..2 {
                let near = |i: usize| tables[p].rows[i].reward >= 0.94 * tables[p].meta.opt.reward;
                let starts = runs.seeds.iter().map(|r| match p {
                    0 => env.placements().index(start_of(&env, &s, r.seed)),
                    _ => r.phase(0).last().unwrap().record.obs.index,
                });
                let climbing = starts.filter(|&i| near(climbs[p].end(i))).count();
                let ending = runs
                    .seeds
                    .iter()
                    .filter(|r| near(r.phase(p).last().unwrap().record.obs.index))
                    .count();
                let summary = &m.phases[p];
                assert_eq!(summary.climb_seeds, climbing, "{} phase {p}", m.method);
                assert_eq!(summary.near_opt_seeds, ending, "{} phase {p}", m.method);
                assert_eq!(summary.climb_share, t.report.climb_share[p]);
            }
        }
        // Some starts lie in a low basin and some not, so the counts can tell them apart.
        for share in &t.report.climb_share {
            assert!(*share > 0.0 && *share < 1.0, "{share}");
        }
    }

    #[test]
    fn same_seed_gives_the_same_curve() {
        let (s, tables) = setup();
        let env = Env::new(&s, &tables).unwrap();
        for m in Method::all() {
            let a = run(&env, &s, m, 3);
            let b = run(&env, &s, m, 3);
            assert_eq!(a.len(), 80);
            let same = a.iter().zip(&b).all(|(x, y)| {
                x.record.obs == y.record.obs
                    && (x.record.epsilon == y.record.epsilon || x.record.epsilon.is_nan())
            });
            assert!(same, "{m}");
            let c = run(&env, &s, m, 4);
            assert!(
                a.iter().zip(&c).any(|(x, y)| x.record.obs != y.record.obs),
                "{m}: seeds 3 and 4 agree"
            );
        }
    }

    /// Agents see only the rows they visit: rewriting every other row (which also moves
    /// Opt) must not change a learner's trajectory.
    #[test]
    fn learners_do_not_peek_at_unvisited_rows() {
        let (s, tables) = setup();
        let env = Env::new(&s, &tables).unwrap();
        for m in [
            Method::DecrlAeVas,
            Method::Crl,
            Method::Irl,
            Method::DecrlRetrained,
        ] {
            let a = run(&env, &s, m, 1);
            let mut changed = tables.clone();
            for (ph, t) in changed.iter_mut().enumerate() {
                let start = start_of(&env, &s, 1);
                let mut seen: Vec<usize> = a
                    .iter()
                    .filter(|r| r.phase == ph)
                    .map(|r| r.record.obs.index)
                    .collect();
                seen.push(env.placements().index(start));
                // The last placement of the previous phase is looked up first in this one.
                for row in t.rows.iter_mut().filter(|r| !seen.contains(&r.index)) {
                    row.reward = 1.0;
                    row.m = [1.0; UAVS];
                }
            }
            let env2 = Env::new(&s, &changed).unwrap();
            let b = run(&env2, &s, m, 1);
            let same = a
                .iter()
                .zip(&b)
                .all(|(x, y)| x.record.obs.index == y.record.obs.index);
            assert!(same, "{m} changed its path when unvisited rows changed");
        }
    }

    /// Every method's curve is the R of the placement it holds (the searches included), and
    /// the best-visited column is the held placement with the best team objective so far.
    #[test]
    fn curves_score_the_held_placement_and_track_the_best_held() {
        let (s, tables) = setup();
        let env = Env::new(&s, &tables).unwrap();
        for m in Method::all() {
            let rows = run(&env, &s, m, 2);
            let mut best: Option<(f64, usize)> = None;
            for r in &rows {
                let row = &tables[r.phase].rows[r.record.obs.index];
                assert_eq!(r.record.obs.reward, row.reward, "{m}");
                if r.iteration == 0 {
                    best = None;
                }
                let v = team_reward(&row.m);
                if best.is_none_or(|(b, _)| v > b) {
                    best = Some((v, r.record.obs.index));
                }
                assert_eq!(Some(r.best.index), best.map(|b| b.1), "{m}");
                assert_eq!(r.best.reward, tables[r.phase].rows[r.best.index].reward);
            }
        }
    }
}
