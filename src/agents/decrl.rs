//! Per-UAV DQN agents (SPEC.md 10; paper sec. III, Algorithms 1-4): DecRL-AE&VAS, the
//! retrained DecRL baseline, and — with exchange switched off — IRL.
//!
//! One iteration = `steps_per_iteration` steps (T of Algorithm 1); in each step every agent
//! picks a move from its own state, the environment applies the three moves at once (one
//! table lookup), each agent computes its reward (`rewards`), stores the transition and
//! takes `gradient_steps` gradient steps. AE updates ε after every step, where Algorithm 1
//! places it; the plain decay of the variants without AE is per iteration (SPEC.md 10:
//! "decay 0.995 per iteration"). With T = 1 the two coincide. DecRL averages the weights
//! every `averaging_period` iterations (when `averaging` is on).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::dqn::{epsilon_greedy, Dqn, DqnConfig, Transition};
use super::env::{move_vector, Env, MOVES, STAY};
use super::rewards::{step_rewards, StepRewards};
use super::runner::{Record, Runner};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::scenario::agents::{AeReference, AgentSettings};

/// Which parts of DecRL a runner uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant {
    /// Adaptive exploration (Algorithm 2) and value-based action selection (Algorithm 4);
    /// without it, plain ε-greedy with ε ← max(ε·decay, epsilon_floor).
    pub ae_vas: bool,
    /// Exchange (Algorithm 3): neighbours' (x, y) in the state, eq. 10 reward over all
    /// neighbours and weight averaging. Without it (IRL): own (x, y, z), own M_m, no averaging.
    pub exchange: bool,
    /// Fresh weights, buffer and ε = 1 at every phase start (retrained DecRL).
    pub retrain: bool,
}

impl Variant {
    /// DecRL-AE&VAS, the paper's method.
    pub const DECRL_AE_VAS: Variant = Variant {
        ae_vas: true,
        exchange: true,
        retrain: false,
    };
    /// Retrained DecRL: no AE/VAS, reset at each phase.
    pub const DECRL_RETRAINED: Variant = Variant {
        ae_vas: false,
        exchange: true,
        retrain: true,
    };
    /// IRL: independent agents, own reward, no exchange, no AE/VAS.
    pub const IRL: Variant = Variant {
        ae_vas: false,
        exchange: false,
        retrain: false,
    };
}

/// The per-agent learning state.
#[derive(Debug, Clone)]
struct Agent {
    dqn: Dqn,
    epsilon: f64,
    /// Reward level (`StepRewards::level`) before the last step (r_p) and after it (r_t);
    /// r_p starts at 0 (Algorithm 1).
    r_prev: f64,
    r_now: f64,
    /// The learned reward of the last step (the potential of the state it reached, for
    /// `stay_shaping`).
    learned_now: f64,
    /// The move that led from r_p to r_t (VAS compares new moves with it).
    last_move: usize,
    /// Best reward level the agent has received so far (or since the last restart, see
    /// `AeReference`), for the AE upper threshold.
    best_seen: f64,
}

/// A team of per-UAV DQN agents.
#[derive(Debug, Clone)]
pub struct DecRl {
    variant: Variant,
    settings: AgentSettings,
    agents: Vec<Agent>,
    rng: ChaCha8Rng,
    iterations: usize,
}

impl DecRl {
    /// Fresh agents; every random draw comes from `rng`.
    pub fn new(variant: Variant, settings: &AgentSettings, mut rng: ChaCha8Rng) -> Self {
        let inputs = if variant.exchange {
            3 + 2 * (UAVS - 1)
        } else {
            3
        };
        let cfg = DqnConfig::from_settings(settings, inputs, 1);
        let agents = (0..UAVS)
            .map(|_| Agent {
                dqn: Dqn::new(cfg.clone(), &mut rng),
                epsilon: 1.0,
                r_prev: 0.0,
                r_now: 0.0,
                learned_now: 0.0,
                last_move: STAY,
                best_seen: f64::NEG_INFINITY,
            })
            .collect();
        DecRl {
            variant,
            settings: settings.clone(),
            agents,
            rng,
            iterations: 0,
        }
    }

    fn choose(&mut self, m: usize, state: &[f64]) -> usize {
        let greedy = self.agents[m].dqn.greedy(state, &mut self.rng)[0];
        let a = &self.agents[m];
        if !self.variant.ae_vas {
            return epsilon_greedy(greedy, MOVES, a.epsilon, &mut self.rng);
        }
        if self.rng.random::<f64>() >= a.epsilon {
            return greedy;
        }
        let pool = vas_pool(a.last_move, a.r_now >= a.r_prev);
        if pool.is_empty() {
            self.rng.random_range(0..MOVES)
        } else {
            pool[self.rng.random_range(0..pool.len())]
        }
    }

    fn step(&mut self, env: &mut Env) -> [f64; UAVS] {
        let ex = self.variant.exchange;
        let states: Vec<Vec<f64>> = (0..UAVS).map(|m| env.agent_state(m, ex)).collect();
        let moves: [usize; UAVS] = std::array::from_fn(|m| self.choose(m, &states[m]));
        let before = env.candidates();
        let obs = env.step(moves);
        let StepRewards { learn, level } =
            step_rewards(env, self.settings.reward, ex, before, moves, &obs);
        for m in 0..UAVS {
            let s2 = env.agent_state(m, ex);
            let a = &mut self.agents[m];
            a.dqn.remember(Transition {
                s: states[m].clone(),
                a: vec![moves[m]],
                r: learn[m],
                r_s: a.learned_now,
                s2,
            });
            for _ in 0..self.settings.gradient_steps {
                a.dqn.learn(&mut self.rng);
            }
            a.r_prev = a.r_now;
            a.r_now = level[m];
            a.learned_now = learn[m];
            a.last_move = moves[m];
        }
        if self.variant.ae_vas {
            self.adapt_exploration();
        }
        learn
    }

    /// Algorithm 2 after a step, with the no-peeking upper threshold (see
    /// `AgentSettings::ae_upper_margin` and `ae_upper_reference`).
    fn adapt_exploration(&mut self) {
        let s = &self.settings;
        for a in &mut self.agents {
            let restart = a.r_prev - a.r_now > s.ae_drop_threshold;
            if restart && s.ae_upper_reference == AeReference::SinceRestart {
                a.best_seen = a.r_now;
            }
            a.best_seen = a.best_seen.max(a.r_now);
            a.epsilon = adaptive_exploration(a.epsilon, a.r_prev, a.r_now, a.best_seen, s);
        }
    }

    /// The plain ε decay of the variants without AE, once per iteration.
    fn decay_epsilon(&mut self) {
        let s = &self.settings;
        for a in &mut self.agents {
            a.epsilon = (a.epsilon * s.epsilon_decay).max(s.epsilon_floor);
        }
    }

    /// Algorithm 3: every agent takes the mean of its own and its neighbours' weights (with all
    /// UAVs neighbours, one common mean), online and target networks alike.
    fn average_weights(&mut self) {
        let n = self.agents.len() as f64;
        let len = self.agents[0].dqn.online.params().len();
        let mut mean_online = vec![0.0; len];
        let mut mean_target = vec![0.0; len];
        for a in &self.agents {
            for (acc, p) in mean_online.iter_mut().zip(a.dqn.online.params()) {
                *acc += p / n;
            }
            for (acc, p) in mean_target.iter_mut().zip(a.dqn.target.params()) {
                *acc += p / n;
            }
        }
        for a in &mut self.agents {
            a.dqn.online.params_mut().copy_from_slice(&mean_online);
            a.dqn.target.params_mut().copy_from_slice(&mean_target);
        }
    }

    /// Mean ε over the agents (what the curves show).
    pub fn epsilon(&self) -> f64 {
        self.agents.iter().map(|a| a.epsilon).sum::<f64>() / self.agents.len() as f64
    }
}

impl Runner for DecRl {
    fn start_phase(&mut self, env: &mut Env, _phase: usize, _iterations: usize) {
        if self.variant.retrain {
            for a in &mut self.agents {
                a.dqn.reset(&mut self.rng);
                a.epsilon = 1.0;
                a.best_seen = f64::NEG_INFINITY;
            }
        }
        // Before the very first move the agents observe where they start (r_t of
        // Algorithm 1). Later phases are not announced: AE has to notice the change.
        if self.iterations == 0 {
            let here = env.candidates();
            let obs = env.observe();
            let ex = self.variant.exchange;
            let start = step_rewards(env, self.settings.reward, ex, here, [STAY; UAVS], &obs);
            for m in 0..UAVS {
                self.agents[m].r_now = start.level[m];
                self.agents[m].learned_now = start.learn[m];
            }
        }
    }

    fn iterate(&mut self, env: &mut Env) -> Record {
        let mut rewards = [0.0; UAVS];
        for _ in 0..self.settings.steps_per_iteration {
            rewards = self.step(env);
        }
        if !self.variant.ae_vas {
            self.decay_epsilon();
        }
        self.iterations += 1;
        if self.variant.exchange
            && self.settings.averaging
            && self
                .iterations
                .is_multiple_of(self.settings.averaging_period)
        {
            self.average_weights();
        }
        Record {
            obs: env.observe(),
            agent_rewards: rewards,
            epsilon: self.epsilon(),
        }
    }
}

/// Algorithm 2. `best` is the best reward the agent has received so far (its own experience,
/// never the table's maximum): the upper threshold is `best - ae_upper_margin`, armed only once ε has decayed below `epsilon_restart` (else the
/// first steps, each a new best, would end exploration at once). A drop restarts exploration
/// at `epsilon_restart` but never lowers a larger ε (the paper: "increased to 0.1").
pub fn adaptive_exploration(
    epsilon: f64,
    r_prev: f64,
    r_now: f64,
    best: f64,
    s: &AgentSettings,
) -> f64 {
    if r_prev - r_now > s.ae_drop_threshold {
        epsilon.max(s.epsilon_restart)
    } else if epsilon < s.epsilon_restart && r_now >= best - s.ae_upper_margin {
        s.epsilon_end
    } else {
        epsilon * s.epsilon_decay
    }
}

/// Algorithm 4's exploration pool: after an improvement (r_t >= r_p) the moves whose dot
/// product with the last move is > 0 ("same consequence"), else those with dot product <= 0.
/// Empty when the last move was "stay" and the reward improved (caller then draws uniformly).
pub fn vas_pool(last_move: usize, improved: bool) -> Vec<usize> {
    let p = move_vector(last_move);
    (0..MOVES)
        .filter(|a| {
            let q = move_vector(*a);
            let d: i32 = (0..3).map(|i| p[i] * q[i]).sum();
            if improved {
                d > 0
            } else {
                d <= 0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::env::tests::synthetic_table;
    use crate::rng::stream;
    use crate::scenario::Scenario;

    /// Algorithm 1's inner loop: an iteration is T steps, each one move of every UAV, one
    /// stored transition per agent and `gradient_steps` updates per transition.
    #[test]
    fn an_iteration_is_t_steps_each_with_its_updates() {
        let s = Scenario::paper();
        let tables = [synthetic_table(&s, 0, |c| {
            let r = (c[0] + c[1] + c[2]) as f64 / 100.0;
            (r, [r; UAVS])
        })];
        let mut env = Env::new(&s, &tables).unwrap();
        env.place([0, 0, 0]);
        let settings = AgentSettings {
            steps_per_iteration: 3,
            gradient_steps: 2,
            batch_size: 1,
            ..AgentSettings::default()
        };
        let mut team = DecRl::new(Variant::DECRL_AE_VAS, &settings, stream(5, "test-t", &[]));
        team.start_phase(&mut env, 0, 4);
        for _ in 0..4 {
            team.iterate(&mut env);
        }
        for a in &team.agents {
            assert_eq!(a.dqn.replay.len(), 4 * 3);
            assert_eq!(a.dqn.updates(), 4 * 3 * 2);
        }
        assert_eq!(team.iterations, 4);
    }

    #[test]
    fn vas_pools_split_by_dot_product() {
        // Last move (+1, 0, 0): "same" = the 9 moves with dx = +1; "opposite" = the other 18.
        let same = vas_pool(22, true);
        assert_eq!(same.len(), 9);
        assert!(same.iter().all(|a| move_vector(*a)[0] == 1));
        let opposite = vas_pool(22, false);
        assert_eq!(opposite.len(), 18);
        assert!(opposite.iter().all(|a| move_vector(*a)[0] <= 0));
        // After "stay" every dot product is 0: nothing is "same", everything "opposite".
        assert!(vas_pool(STAY, true).is_empty());
        assert_eq!(vas_pool(STAY, false).len(), 27);
        // (1, 1, 1): same = moves with dx + dy + dz > 0 (= 9 + 3 + 1 - … counted directly).
        let direct = (0..MOVES)
            .filter(|a| move_vector(*a).iter().sum::<i32>() > 0)
            .count();
        assert_eq!(vas_pool(26, true).len(), direct);
    }

    #[test]
    fn adaptive_exploration_follows_algorithm_2() {
        let s = AgentSettings::default();
        // A big drop restarts at 0.1, and does not lower a larger ε.
        assert_eq!(adaptive_exploration(0.01, 0.8, 0.6, 0.8, &s), 0.1);
        assert_eq!(adaptive_exploration(0.5, 0.8, 0.6, 0.8, &s), 0.5);
        // Near the best seen, once ε is below the restart value: converge.
        assert_eq!(adaptive_exploration(0.05, 0.7, 0.79, 0.8, &s), 1e-4);
        // Not armed while still exploring from the start.
        assert_eq!(adaptive_exploration(0.5, 0.7, 0.8, 0.8, &s), 0.5 * 0.995);
        // Otherwise plain decay.
        assert_eq!(adaptive_exploration(0.05, 0.7, 0.6, 0.8, &s), 0.05 * 0.995);
    }
}
