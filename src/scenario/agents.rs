//! The `[agents]` section of a scenario (SPEC.md 10): every learning hyper-parameter, with
//! its validation. Part of the scenario schema so that a scenario file is one document; the
//! learners (`crate::agents`) read these settings and build their networks from them. Not
//! part of the model hash: changing a learning setting never invalidates a table.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Every learning hyper-parameter (SPEC.md 10). Values the paper gives are marked "paper";
/// the others are our defaults, justified in the README section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentSettings {
    /// Adam learning rate [-] (paper: 5e-5).
    pub learning_rate: f64,
    /// Discount γ [-] (paper: 0.99).
    pub gamma: f64,
    /// ε decay per iteration [-] (paper: 0.995).
    pub epsilon_decay: f64,
    /// ε after a reward drop, AE (paper, Algorithm 2: 0.1).
    pub epsilon_restart: f64,
    /// ε once the upper reward threshold is passed, AE (paper, Algorithm 2: 1e-4).
    pub epsilon_end: f64,
    /// Floor of the plain ε decay of the methods without AE [-].
    pub epsilon_floor: f64,
    /// Iterations of phase 0 (paper: 1500).
    pub train_iterations: usize,
    /// Iterations of each validation phase (paper: 500).
    pub validation_iterations: usize,
    /// Environment steps (moves, table lookups) per iteration (T of Algorithm 1).
    pub steps_per_iteration: usize,
    /// Hidden layer widths of every Q-network (paper: 16, 16).
    pub hidden: Vec<usize>,
    /// Replay buffer capacity N [transitions].
    pub replay_capacity: usize,
    /// Mini-batch size [transitions].
    pub batch_size: usize,
    /// Gradient steps per environment step.
    pub gradient_steps: usize,
    /// Gradient steps between target-network copies.
    pub target_sync: usize,
    /// Huber threshold on the TD error [reward units].
    pub huber_delta: f64,
    /// Learn the (1 − γ)-scaled action value: TD target (1 − γ)·r + γ·max Q' instead of
    /// r + γ·max Q'. A reparametrisation, not a new objective: its fixed point is (1 − γ)·Q*,
    /// so every greedy choice is the same, but the values live in the rewards' [0, 1] range
    /// instead of up to 1/(1 − γ) = 100 (README-section.md).
    pub scaled_values: bool,
    /// Variance gain of the output layer's initial weights (0: every Q-value starts at 0).
    pub output_gain: f64,
    /// Potential-based shaping with Φ(s) = the value of staying at s forever (see
    /// `dqn::td_target`); leaves the greedy policy of the fixed point unchanged.
    pub stay_shaping: bool,
    /// Weight-averaging period f of DecRL [iterations] (Algorithm 3).
    pub averaging_period: usize,
    /// AE drop threshold: a fall of the agent's reward by more than this in one step
    /// restarts exploration [reward units, rewards are in [0, 1]].
    pub ae_drop_threshold: f64,
    /// AE upper threshold as a margin below the best reward the agent itself has received so
    /// far [reward units] (no peeking: never the table's maximum).
    pub ae_upper_margin: f64,
    /// Simulated annealing: start and end temperature of each phase [reward units].
    pub anneal_t_start: f64,
    pub anneal_t_end: f64,
}

impl Default for AgentSettings {
    fn default() -> Self {
        AgentSettings {
            learning_rate: 5e-5,
            gamma: 0.99,
            epsilon_decay: 0.995,
            epsilon_restart: 0.1,
            epsilon_end: 1e-4,
            epsilon_floor: 0.01,
            train_iterations: 1500,
            validation_iterations: 500,
            steps_per_iteration: 1,
            hidden: vec![16, 16],
            replay_capacity: 1000,
            batch_size: 32,
            gradient_steps: 1,
            target_sync: 100,
            huber_delta: 1.0,
            scaled_values: true,
            output_gain: 0.0,
            stay_shaping: true,
            averaging_period: 25,
            ae_drop_threshold: 0.1,
            ae_upper_margin: 0.02,
            anneal_t_start: 0.05,
            anneal_t_end: 1e-3,
        }
    }
}

impl AgentSettings {
    /// Checks every field; errors name the field as `agents.<name>`.
    pub fn validate(&self) -> Result<()> {
        let bad = |f: &str, p: &str| {
            Err(Error::Field {
                field: format!("agents.{f}"),
                problem: p.into(),
            })
        };
        let prob = |x: f64| (0.0..=1.0).contains(&x);
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return bad("learning_rate", "must be > 0");
        }
        if !(0.0..1.0).contains(&self.gamma) {
            // γ = 1 would make the Q-values of a never-ending task unbounded.
            return bad("gamma", "must be in [0, 1)");
        }
        if !(self.epsilon_decay > 0.0 && self.epsilon_decay <= 1.0) {
            return bad("epsilon_decay", "must be in (0, 1]");
        }
        for (f, v) in [
            ("epsilon_restart", self.epsilon_restart),
            ("epsilon_end", self.epsilon_end),
            ("epsilon_floor", self.epsilon_floor),
        ] {
            if !prob(v) {
                return bad(f, "must be in [0, 1]");
            }
        }
        for (f, v) in [
            ("train_iterations", self.train_iterations),
            ("steps_per_iteration", self.steps_per_iteration),
            ("replay_capacity", self.replay_capacity),
            ("batch_size", self.batch_size),
            ("target_sync", self.target_sync),
            ("averaging_period", self.averaging_period),
        ] {
            if v == 0 {
                return bad(f, "must be at least 1");
            }
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return bad("hidden", "must list at least one layer, each of width >= 1");
        }
        for (f, v) in [
            ("huber_delta", self.huber_delta),
            ("anneal_t_start", self.anneal_t_start),
            ("anneal_t_end", self.anneal_t_end),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(f, "must be > 0");
            }
        }
        if !(self.output_gain >= 0.0 && self.output_gain.is_finite()) {
            return bad("output_gain", "must be >= 0");
        }
        for (f, v) in [
            ("ae_drop_threshold", self.ae_drop_threshold),
            ("ae_upper_margin", self.ae_upper_margin),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(f, "must be >= 0");
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_errors_name_the_field() {
        assert!(AgentSettings::default().validate().is_ok());
        let s = AgentSettings {
            batch_size: 0,
            ..AgentSettings::default()
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("agents.batch_size"), "{e}");
        let s = AgentSettings {
            gamma: 1.0,
            ..AgentSettings::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("agents.gamma"));
    }

    #[test]
    fn partial_toml_takes_defaults() {
        let s: AgentSettings = toml::from_str("averaging_period = 7").unwrap();
        assert_eq!(s.averaging_period, 7);
        assert_eq!(s.learning_rate, 5e-5);
    }
}
