//! Baselines (SPEC.md 10): CRL and IRL from the paper, and two non-learning searches on the
//! same step budget (one table lookup per step): hill climbing with random restarts and
//! simulated annealing.
//!
//! CRL's action encoding: one central network over the joint state (9 inputs: every UAV's
//! normalised x, y, z) with a *factored* output of 3 × 27 Q-values, one branch per UAV
//! (action branching, Tavakoli et al. 2018); the joint move is the per-branch argmax, and each
//! branch learns against its own max over the next state. A joint head of 27³ = 19 683 outputs
//! would need 16·19 683 ≈ 315 000 output weights, each action seen about never within 1500
//! iterations; the factored head has 81 outputs (the paper's own output width) and learns
//! every UAV's move from every step. What it gives up is the joint action's interaction,
//! which the shared hidden layers and the joint state carry only partly.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::decrl::{DecRl, Variant};
use super::dqn::{Dqn, DqnConfig, Transition};
use super::env::{Env, Observation, MOVES, STAY};
use super::rewards::{lookups_per_step, objective};
use super::runner::{Record, Runner};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::scenario::agents::{AgentSettings, RewardSource};

/// IRL: independent agents with their own local reward, no exchange, no AE/VAS.
pub fn irl(settings: &AgentSettings, rng: ChaCha8Rng) -> DecRl {
    DecRl::new(Variant::IRL, settings, rng)
}

/// CRL: one central DQN over the joint state, plain ε-greedy (module docs for the encoding).
#[derive(Debug, Clone)]
pub struct Crl {
    dqn: Dqn,
    epsilon: f64,
    /// Team reward received on arriving at the current placement (None before the start).
    r_now: Option<f64>,
    settings: AgentSettings,
    rng: ChaCha8Rng,
}

impl Crl {
    /// A fresh central agent.
    pub fn new(settings: &AgentSettings, mut rng: ChaCha8Rng) -> Self {
        let dqn = Dqn::new(DqnConfig::from_settings(settings, 3 * UAVS, UAVS), &mut rng);
        Crl {
            dqn,
            epsilon: 1.0,
            r_now: None,
            settings: settings.clone(),
            rng,
        }
    }

    fn step(&mut self, env: &mut Env) -> Observation {
        let s = env.joint_state();
        let source = self.settings.reward;
        let r_s = *self
            .r_now
            .get_or_insert_with(|| objective(source, &env.observe()));
        // One coin per step: the whole joint move is random or the whole move is greedy.
        let moves: Vec<usize> = if self.rng.random::<f64>() < self.epsilon {
            (0..UAVS).map(|_| self.rng.random_range(0..MOVES)).collect()
        } else {
            self.dqn.greedy(&s, &mut self.rng)
        };
        let obs = env.step(std::array::from_fn(|m| moves[m]));
        let r = objective(source, &obs);
        self.r_now = Some(r);
        self.dqn.remember(Transition {
            s,
            a: moves,
            r,
            r_s,
            s2: env.joint_state(),
        });
        for _ in 0..self.settings.gradient_steps {
            self.dqn.learn(&mut self.rng);
        }
        obs
    }
}

impl Runner for Crl {
    fn start_phase(&mut self, _env: &mut Env, _phase: usize, _iterations: usize) {}

    fn iterate(&mut self, env: &mut Env) -> Record {
        let mut obs = env.observe();
        for _ in 0..self.settings.steps_per_iteration {
            obs = self.step(env);
        }
        self.epsilon =
            (self.epsilon * self.settings.epsilon_decay).max(self.settings.epsilon_floor);
        Record {
            obs,
            agent_rewards: [objective(self.settings.reward, &obs); UAVS],
            epsilon: self.epsilon,
        }
    }
}

/// What a search reports after an iteration: the placement where the UAVs are now (the
/// last one looked up), like the learners — what a deployed system delivers, probes
/// included. The best placement visited is tracked for every method alike in `train::run`.
fn held(env: &Env, source: RewardSource) -> Record {
    let obs = env.observe();
    Record {
        obs,
        agent_rewards: [objective(source, &obs); UAVS],
        epsilon: f64::NAN,
    }
}

/// A search's lookups per iteration: as many as the learners make in one (T steps, each of
/// `lookups_per_step`).
fn search_steps(settings: &AgentSettings) -> usize {
    settings.steps_per_iteration * lookups_per_step(settings.reward)
}

/// A neighbour of a placement: one UAV makes one of its 26 non-stay moves (3 · 26 = 78).
fn neighbour(env: &Env, at: [usize; UAVS], uav: usize, mv: usize) -> [usize; UAVS] {
    let mut to = at;
    to[uav] = env.moved(uav, at[uav], mv);
    to
}

fn all_single_moves() -> Vec<(usize, usize)> {
    (0..UAVS)
        .flat_map(|m| (0..MOVES).filter(|a| *a != STAY).map(move |a| (m, a)))
        .collect()
}

/// First-improvement hill climbing: the 78 single-UAV moves of the incumbent are tried in a
/// random order, the first better one is taken; when none is better (a local optimum) the
/// UAVs restart at a uniformly random placement. Each lookup costs one step; a move that
/// leaves the placement unchanged (blocked) is skipped at no cost. At a phase start the
/// first step re-evaluates the incumbent in the new table.
#[derive(Debug, Clone)]
pub struct HillClimb {
    rng: ChaCha8Rng,
    steps: usize,
    source: RewardSource,
    incumbent: [usize; UAVS],
    value: f64,
    untried: Vec<(usize, usize)>,
    stale: bool,
}

impl HillClimb {
    /// A climber starting where the UAVs are when the first phase starts.
    pub fn new(settings: &AgentSettings, rng: ChaCha8Rng) -> Self {
        HillClimb {
            rng,
            steps: search_steps(settings),
            source: settings.reward,
            incumbent: [0; UAVS],
            value: f64::NEG_INFINITY,
            untried: Vec::new(),
            stale: true,
        }
    }

    fn accept(&mut self, obs: Observation, at: [usize; UAVS]) {
        self.incumbent = at;
        self.value = objective(self.source, &obs);
        self.untried = all_single_moves();
        self.untried.shuffle(&mut self.rng);
    }

    fn step(&mut self, env: &mut Env) {
        if self.stale {
            self.stale = false;
            let obs = env.place(self.incumbent);
            self.accept(obs, self.incumbent);
            return;
        }
        let next = loop {
            match self.untried.pop() {
                Some((m, a)) => {
                    let to = neighbour(env, self.incumbent, m, a);
                    if to != self.incumbent {
                        break Some(to);
                    }
                }
                None => break None,
            }
        };
        let to = next.unwrap_or_else(|| env.random_candidates(&mut self.rng));
        let obs = env.place(to);
        if next.is_none() || objective(self.source, &obs) > self.value {
            self.accept(obs, to);
        }
    }
}

impl Runner for HillClimb {
    fn start_phase(&mut self, env: &mut Env, _phase: usize, _iterations: usize) {
        if self.value == f64::NEG_INFINITY {
            self.incumbent = env.candidates();
        }
        self.stale = true;
    }

    fn iterate(&mut self, env: &mut Env) -> Record {
        for _ in 0..self.steps {
            self.step(env);
        }
        held(env, self.source)
    }
}

/// Simulated annealing over the same 78 single-UAV moves: a random move is proposed and
/// accepted with probability min(1, exp(Δ/T)); T falls geometrically from `anneal_t_start`
/// to `anneal_t_end` over each phase (re-heated at each phase, which is how a search would
/// adapt to a changed table). The first step of a phase re-evaluates the current placement.
#[derive(Debug, Clone)]
pub struct Annealing {
    rng: ChaCha8Rng,
    steps: usize,
    source: RewardSource,
    t_start: f64,
    t_end: f64,
    current: [usize; UAVS],
    value: f64,
    step_in_phase: usize,
    phase_steps: usize,
    started: bool,
}

impl Annealing {
    /// An annealer starting where the UAVs are when the first phase starts.
    pub fn new(settings: &AgentSettings, rng: ChaCha8Rng) -> Self {
        Annealing {
            rng,
            steps: search_steps(settings),
            source: settings.reward,
            t_start: settings.anneal_t_start,
            t_end: settings.anneal_t_end,
            current: [0; UAVS],
            value: 0.0,
            step_in_phase: 0,
            phase_steps: 1,
            started: false,
        }
    }

    fn temperature(&self) -> f64 {
        let frac = self.step_in_phase as f64 / (self.phase_steps.max(2) - 1) as f64;
        self.t_start * (self.t_end / self.t_start).powf(frac.min(1.0))
    }

    fn step(&mut self, env: &mut Env) {
        if self.step_in_phase == 0 {
            let obs = env.place(self.current);
            self.value = objective(self.source, &obs);
            self.step_in_phase += 1;
            return;
        }
        let moves = all_single_moves();
        // A blocked move proposes the same placement; draw again (bounded, as every
        // candidate has at least one open move: z is never blocked).
        let mut to = self.current;
        for _ in 0..64 {
            let (m, a) = moves[self.rng.random_range(0..moves.len())];
            to = neighbour(env, self.current, m, a);
            if to != self.current {
                break;
            }
        }
        let obs = env.place(to);
        let delta = objective(self.source, &obs) - self.value;
        let t = self.temperature();
        if delta >= 0.0 || self.rng.random::<f64>() < (delta / t).exp() {
            self.current = to;
            self.value += delta;
        }
        self.step_in_phase += 1;
    }
}

impl Runner for Annealing {
    fn start_phase(&mut self, env: &mut Env, _phase: usize, iterations: usize) {
        if !self.started {
            self.current = env.candidates();
            self.started = true;
        }
        self.step_in_phase = 0;
        self.phase_steps = iterations * self.steps;
    }

    fn iterate(&mut self, env: &mut Env) -> Record {
        for _ in 0..self.steps {
            self.step(env);
        }
        held(env, self.source)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::env::tests::synthetic_table;
    use crate::placement::Placements;
    use crate::rng::stream;
    use crate::scenario::Scenario;

    /// A unimodal table: every M_m is highest at one candidate per UAV, so a local optimum is
    /// global and hill climbing must find the exact argmax.
    #[test]
    fn hill_climbing_finds_the_peak_of_a_unimodal_table() {
        let s = Scenario::paper();
        let p = Placements::new(&s);
        let peak = [5, 9, 11];
        let table = synthetic_table(&s, 0, |c| {
            let m: [f64; UAVS] = std::array::from_fn(|u| {
                let (a, b) = (&p.per_uav[u][c[u]], &p.per_uav[u][peak[u]]);
                let d = a.ix.abs_diff(b.ix) + a.iy.abs_diff(b.iy) + a.iz.abs_diff(b.iz);
                1.0 / (1.0 + d as f64)
            });
            (m.iter().sum::<f64>() / 3.0, m)
        });
        let tables = [table];
        let mut env = Env::new(&s, &tables).unwrap();
        env.place([0, 0, 0]);
        let mut hc = HillClimb::new(&AgentSettings::default(), stream(1, "test-hc", &[]));
        hc.start_phase(&mut env, 0, 300);
        // The record is the placement held (the last probe), so the climber must have stood
        // on the peak at some iteration.
        let held: Vec<usize> = (0..300).map(|_| hc.iterate(&mut env).obs.index).collect();
        assert!(held.contains(&p.index(peak)));
    }
}
