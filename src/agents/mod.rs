//! Learning agents against cached tables (SPEC.md 10). Owned by the agents work; see
//! `AgentSettings` for every hyper-parameter.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Every learning hyper-parameter (SPEC.md 10). Values the paper gives are marked; the others
/// are our defaults, justified in the README.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentSettings {
    /// Adam learning rate [-] (paper: 5e-5).
    pub learning_rate: f64,
    /// Discount γ [-] (paper: 0.99).
    pub gamma: f64,
    /// ε decay per iteration [-] (paper: 0.995).
    pub epsilon_decay: f64,
    /// Iterations of phase 0 (paper: 1500).
    pub train_iterations: usize,
    /// Iterations of each validation phase (paper: 500).
    pub validation_iterations: usize,
}

impl Default for AgentSettings {
    fn default() -> Self {
        AgentSettings {
            learning_rate: 5e-5,
            gamma: 0.99,
            epsilon_decay: 0.995,
            train_iterations: 1500,
            validation_iterations: 500,
        }
    }
}

impl AgentSettings {
    /// Checks every field; errors name the field as `agents.<name>`.
    pub fn validate(&self) -> Result<()> {
        let bad = |f: &str, p: &str| Err(Error::Field { field: format!("agents.{f}"), problem: p.into() });
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return bad("learning_rate", "must be > 0");
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad("gamma", "must be in [0, 1]");
        }
        if !(self.epsilon_decay > 0.0 && self.epsilon_decay <= 1.0) {
            return bad("epsilon_decay", "must be in (0, 1]");
        }
        if self.train_iterations == 0 {
            return bad("train_iterations", "must be at least 1");
        }
        Ok(())
    }
}
