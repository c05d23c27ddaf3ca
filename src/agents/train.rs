//! Training runs: methods × seeds × phases against the cached tables (SPEC.md 10), scored
//! per phase after the runs. Opt and the table maximum enter only here, after the runs, to
//! score them; no agent sees them.
//!
//! `train` returns the runs and their scores in memory (`Training`); `write_training` writes
//! them (each file atomically):
//! - `<method>-curves.csv`: seed, phase, iteration, reward (R of the placement held, for
//!   every method), agent1_reward..agent3_reward, epsilon (empty for the non-learning
//!   baselines), placement, best_reward, best_placement (`CurveRow::best`);
//! - `<method>-summary.csv`: one row per phase (see `PhaseSummary`);
//! - `train-report.json`: the `TrainReport`.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Serialize, Serializer};

use super::baselines::{irl, Annealing, Crl, HillClimb};
use super::climb::{Climb, NEAR_OPT};
use super::curves::{iterations_to, CurveRow, PhaseCurve, SeedRun};
use super::decrl::{DecRl, Variant};
use super::env::{Env, Observation};
use super::rewards::{objective, team_reward};
use super::runner::Runner;
use crate::error::{Error, Result};
use crate::io::write_atomic;
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::rng::stream;
use crate::scenario::Scenario;
use crate::stats::{interval, mean};
use crate::table::PhaseTable;

/// A training method (SPEC.md 10; the last two are beyond the paper).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// The paper's DecRL with adaptive exploration and value-based action selection.
    DecrlAeVas,
    /// One central DQN over the joint state.
    Crl,
    /// Independent per-UAV DQNs, own local reward.
    Irl,
    /// DecRL without AE/VAS, reset at every phase.
    DecrlRetrained,
    /// Hill climbing with random restarts.
    HillClimb,
    /// Simulated annealing.
    Annealing,
}

impl Method {
    /// Every method, in report order.
    pub fn all() -> [Method; 6] {
        use Method::*;
        [DecrlAeVas, Crl, Irl, DecrlRetrained, HillClimb, Annealing]
    }

    /// The CLI name (`--method`), also the file prefix.
    pub fn name(&self) -> &'static str {
        match self {
            Method::DecrlAeVas => "decrl-ae-vas",
            Method::Crl => "crl",
            Method::Irl => "irl",
            Method::DecrlRetrained => "decrl-retrained",
            Method::HillClimb => "hill-climb",
            Method::Annealing => "annealing",
        }
    }

    /// Whether the method learns (has an ε).
    pub fn learns(&self) -> bool {
        !matches!(self, Method::HillClimb | Method::Annealing)
    }

    /// Parses a `--method` value: one method name or `all`.
    pub fn parse_list(s: &str) -> Result<Vec<Method>> {
        if s == "all" {
            Ok(Method::all().to_vec())
        } else {
            Ok(vec![s.parse()?])
        }
    }

    fn runner(&self, scenario: &Scenario, seed: usize) -> Box<dyn Runner> {
        let rng = stream(
            scenario.seed,
            &format!("agents/{}", self.name()),
            &[seed as u64],
        );
        let s = &scenario.agents;
        match self {
            Method::DecrlAeVas => Box::new(DecRl::new(Variant::DECRL_AE_VAS, s, rng)),
            Method::DecrlRetrained => Box::new(DecRl::new(Variant::DECRL_RETRAINED, s, rng)),
            Method::Irl => Box::new(irl(s, rng)),
            Method::Crl => Box::new(Crl::new(s, rng)),
            Method::HillClimb => Box::new(HillClimb::new(s, rng)),
            Method::Annealing => Box::new(Annealing::new(s, rng)),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// Serialised as its CLI name, as the reports and file names spell it.
impl Serialize for Method {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        Method::all()
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Method::all().iter().map(Method::name).collect();
                Error::Invalid(format!(
                    "unknown method {s:?}: expected one of {} or all",
                    names.join(", ")
                ))
            })
    }
}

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

/// Iterations of phase `p` (SPEC.md 10: 1500 in phase 0, 500 in each validation phase).
pub fn phase_iterations(scenario: &Scenario, p: usize) -> usize {
    if p == 0 {
        scenario.agents.train_iterations
    } else {
        scenario.agents.validation_iterations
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
    let jobs: Vec<(Method, usize)> = methods
        .iter()
        .flat_map(|m| (0..seeds).map(move |s| (*m, s)))
        .collect();
    let done: Vec<(Method, SeedRun, f64)> = jobs
        .par_iter()
        .map(|(m, s)| {
            let t = Instant::now();
            let rows = run(&env, scenario, *m, *s);
            (*m, SeedRun { seed: *s, rows }, t.elapsed().as_secs_f64())
        })
        .collect();
    crate::interrupt::check()?;
    let iterations: Vec<usize> = (0..tables.len())
        .map(|p| phase_iterations(scenario, p))
        .collect();
    let opt: Vec<f64> = tables.iter().map(|t| t.meta.opt.reward).collect();
    let climbs: Vec<Climb> = (0..tables.len()).map(|p| Climb::of(&env, p)).collect();
    let yardsticks = Yardsticks {
        opt: opt.clone(),
        ceiling: tables.iter().map(ceiling_ratio).collect(),
        climb_share: climbs.iter().map(Climb::share_near_opt).collect(),
        climbs,
        starts: (0..seeds)
            .map(|s| env.placements().index(start_of(&env, scenario, s)))
            .collect(),
    };
    let mut reports = Vec::new();
    let mut runs = Vec::new();
    // `done` is in job order: each method's seeds together, in seed order.
    let mut done = done.into_iter();
    for m in methods {
        let (seeds, times): (Vec<SeedRun>, Vec<f64>) =
            done.by_ref().take(seeds).map(|d| (d.1, d.2)).unzip();
        let mine = MethodRuns { method: *m, seeds };
        let seconds = times.iter().sum();
        reports.push(summarise(&mine, &yardsticks, seconds));
        runs.push(mine);
    }
    let report = TrainReport {
        scenario_name: scenario.name.clone(),
        seeds,
        iterations,
        opt_reward: opt,
        climb_share: yardsticks.climb_share,
        ceiling_ratio: yardsticks.ceiling,
        methods: reports,
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    Ok(Training { report, runs })
}

/// Writes `training` into `dir`: every method's curves and summary, then
/// `train-report.json`, each atomically. Returns the paths in the order written.
pub fn write_training(dir: &Path, training: &Training) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (runs, report) in training.runs.iter().zip(&training.report.methods) {
        let curves = dir.join(format!("{}-curves.csv", runs.method.name()));
        write_curves(&curves, &runs.seeds)?;
        files.push(curves);
        let summary = dir.join(format!("{}-summary.csv", runs.method.name()));
        write_summary(&summary, &report.phases)?;
        files.push(summary);
    }
    let json = dir.join("train-report.json");
    write_atomic(&json, |w| {
        serde_json::to_writer(&mut *w, &training.report)?;
        writeln!(w)
    })?;
    files.push(json);
    Ok(files)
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

/// What every method's phase scores are read against, per phase, from the tables alone.
struct Yardsticks {
    opt: Vec<f64>,
    /// `ceiling_ratio` of each phase.
    ceiling: Vec<f64>,
    climbs: Vec<Climb>,
    /// `Climb::share_near_opt` of each phase, counted once for every method.
    climb_share: Vec<f64>,
    /// Each seed's starting placement index (`start_of`).
    starts: Vec<usize>,
}

impl Yardsticks {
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

/// The per-phase scores and mean curves of one method.
fn summarise(runs: &MethodRuns, y: &Yardsticks, seconds: f64) -> MethodReport {
    let seeds = &runs.seeds;
    let mut phases = Vec::new();
    let mut curves = Vec::new();
    for (p, &opt_p) in y.opt.iter().enumerate() {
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
        phases.push(PhaseSummary {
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
        });
        curves.push(PhaseCurve::over(seeds, p, runs.method.learns()));
    }
    MethodReport {
        method: runs.method,
        phases,
        curves,
        seconds,
    }
}

fn fmt_opt(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        x.to_string()
    }
}

fn write_curves(path: &Path, seeds: &[SeedRun]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "seed",
            "phase",
            "iteration",
            "reward",
            "agent1_reward",
            "agent2_reward",
            "agent3_reward",
            "epsilon",
            "placement",
            "best_reward",
            "best_placement",
        ])?;
        for row in seeds.iter().flat_map(|r| &r.rows) {
            let r = &row.record;
            let mut rec = vec![
                row.seed.to_string(),
                row.phase.to_string(),
                row.iteration.to_string(),
            ];
            rec.push(r.obs.reward.to_string());
            rec.extend(r.agent_rewards.iter().map(|x| x.to_string()));
            rec.push(fmt_opt(r.epsilon));
            rec.push(r.obs.index.to_string());
            rec.push(row.best.reward.to_string());
            rec.push(row.best.index.to_string());
            c.write_record(rec)?;
        }
        c.flush()
    })
}

fn write_summary(path: &Path, phases: &[PhaseSummary]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "phase",
            "opt_reward",
            "final_mean",
            "final_lo",
            "final_hi",
            "final_ratio",
            "average_mean",
            "average_lo",
            "average_hi",
            "iterations_to_95_mean",
            "never_reached_95",
            "seeds",
            "best_final_mean",
            "best_final_ratio",
            "ceiling_ratio",
            "near_opt_seeds",
            "climb_seeds",
            "climb_share",
        ])?;
        for s in phases {
            let mut rec = vec![s.phase.to_string()];
            rec.extend(
                [
                    s.opt_reward,
                    s.final_mean,
                    s.final_lo,
                    s.final_hi,
                    s.final_ratio,
                    s.average_mean,
                    s.average_lo,
                    s.average_hi,
                    s.iterations_to_95_mean,
                ]
                .iter()
                .map(|x| fmt_opt(*x)),
            );
            rec.push(s.never_reached_95.to_string());
            rec.push(s.seeds.to_string());
            rec.extend(
                [s.best_final_mean, s.best_final_ratio, s.ceiling_ratio]
                    .iter()
                    .map(|x| fmt_opt(*x)),
            );
            rec.push(s.near_opt_seeds.to_string());
            rec.push(s.climb_seeds.to_string());
            rec.push(fmt_opt(s.climb_share));
            c.write_record(rec)?;
        }
        c.flush()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::env::tests::synthetic_table;
    use crate::placement::Placements;

    /// A short schedule on smooth synthetic tables whose peak moves between phases.
    fn setup() -> (Scenario, Vec<PhaseTable>) {
        let mut s = Scenario::paper();
        s.agents.train_iterations = 60;
        s.agents.validation_iterations = 20;
        let p = Placements::new(&s);
        let tables = (0..2)
            .map(|ph| {
                synthetic_table(&s, ph, |c| {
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
            .collect();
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

    #[test]
    fn method_names_round_trip() {
        for m in Method::all() {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
        }
        assert_eq!(Method::parse_list("all").unwrap().len(), 6);
        assert!("dqn"
            .parse::<Method>()
            .unwrap_err()
            .to_string()
            .contains("decrl-ae-vas"));
    }

    #[test]
    fn train_writes_curves_and_summaries_that_agree() {
        let (s, tables) = setup();
        let dir = tempfile::tempdir().unwrap();
        let training = train(&s, &tables, &[Method::Irl, Method::HillClimb], 3).unwrap();
        let files = write_training(dir.path(), &training).unwrap();
        let report = &training.report;
        assert_eq!(report.methods.len(), 2);
        let names: Vec<String> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "irl-curves.csv",
                "irl-summary.csv",
                "hill-climb-curves.csv",
                "hill-climb-summary.csv",
                "train-report.json"
            ]
        );
        for (mr, runs) in report.methods.iter().zip(&training.runs) {
            assert_eq!(mr.method, runs.method);
            let mut rd =
                csv::Reader::from_path(dir.path().join(format!("{}-curves.csv", mr.method)))
                    .unwrap();
            let hdr: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
            assert_eq!(hdr[3], "reward");
            assert_eq!(hdr[8], "placement");
            assert_eq!(hdr[9], "best_reward");
            let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
            assert_eq!(rows.len(), 3 * 80);
            // The file is the runs held in memory, row for row.
            let held: Vec<&CurveRow> = runs.seeds.iter().flat_map(|r| &r.rows).collect();
            assert_eq!(held.len(), rows.len());
            for (h, r) in held.iter().zip(&rows) {
                assert_eq!(r[0].parse::<usize>().unwrap(), h.seed);
                assert_eq!(r[3].parse::<f64>().unwrap(), h.record.obs.reward);
                assert_eq!(r[8].parse::<usize>().unwrap(), h.record.obs.index);
            }
            for (ph, last_it) in [(0usize, 59usize), (1, 19)] {
                // Final reward and first 95 % crossing recomputed from the file.
                let opt = tables[ph].meta.opt.reward;
                let finals: Vec<f64> = rows
                    .iter()
                    .filter(|r| r[1] == *ph.to_string() && r[2] == *last_it.to_string())
                    .map(|r| r[3].parse().unwrap())
                    .collect();
                let sum = &mr.phases[ph];
                assert!((sum.final_mean - finals.iter().sum::<f64>() / 3.0).abs() < 1e-12);
                assert!((sum.final_ratio - sum.final_mean / opt).abs() < 1e-12);
                let mut never = 0;
                for seed in 0..3 {
                    let hit = rows
                        .iter()
                        .filter(|r| r[0] == *seed.to_string() && r[1] == *ph.to_string())
                        .position(|r| r[3].parse::<f64>().unwrap() >= 0.95 * opt);
                    never += hit.is_none() as usize;
                }
                assert_eq!(sum.never_reached_95, never);
            }
            let eps_blank = rows.iter().all(|r| r[7].is_empty());
            assert_eq!(eps_blank, mr.method == Method::HillClimb);
            let summary =
                std::fs::read_to_string(dir.path().join(format!("{}-summary.csv", mr.method)))
                    .unwrap();
            assert_eq!(summary.lines().count(), 3);
        }
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("train-report.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(json["methods"][0]["method"], "irl");
        assert_eq!(json["methods"][1]["method"], "hill-climb");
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

    #[test]
    fn ceiling_is_r_over_opt_at_the_team_objectives_argmax() {
        let (_, tables) = setup();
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
