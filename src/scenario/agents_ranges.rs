//! The ranges of the `[agents]` keys (SPEC.md 10), in the form of `keys::MODEL_KEYS`, so
//! that `scenario show` and docs/SCENARIO.md list them and `check_agent_ranges` refuses a
//! setting that cannot train. Why each default is what it is: docs/AGENTS.md.
//!
//! The keys are read by name from the settings serialised as TOML, so this file compiles
//! whatever fields `AgentSettings` has; the test `every_key_has_a_range` (scenario/mod.rs)
//! fails when a field has no row here or a row no field.

use toml::Value;

use super::agents::AgentSettings;
use super::keys::{
    above, at_least, check_all, closed, closed_open, number, open_closed, up_to, End, Key, Kind,
};
use crate::error::{Error, Result};

const PROB: Kind = Kind::Real(closed(0.0, 1.0));
const COUNT: Kind = Kind::Int(at_least(1.0));
const REWARD_STEP: Kind = Kind::Real(closed(0.0, 1.0));

/// Every key of `[agents]`, in `scenario show` order.
pub const AGENT_KEYS: &[Key] = &[
    Key {
        path: "agents.preset",
        unit: "",
        kind: Kind::Choice(&["paper", "tuned"]),
        why: "the values the other keys start from",
        meaning: "Preset of every key not given here (docs/AGENTS.md).",
    },
    Key {
        path: "agents.reward",
        unit: "",
        kind: Kind::Choice(&["eq10", "global", "difference"]),
        why: "",
        meaning: "Reward each agent learns from: eq. 10 (paper), eq. 9's R, or R minus R with this UAV held still.",
    },
    Key {
        path: "agents.learning_rate",
        unit: "",
        kind: Kind::Real(open_closed(0.0, 1.0)),
        why: "an Adam step size",
        meaning: "Adam learning rate (paper: 5e-5).",
    },
    Key {
        path: "agents.gamma",
        unit: "",
        kind: Kind::Real(closed_open(0.0, 1.0)),
        why: "γ = 1 leaves the Q-values unbounded",
        meaning: "Discount γ (paper: 0.99).",
    },
    Key {
        path: "agents.epsilon_decay",
        unit: "",
        kind: Kind::Real(open_closed(0.0, 1.0)),
        why: "a factor per iteration",
        meaning: "ε decay per iteration (paper: 0.995).",
    },
    Key {
        path: "agents.epsilon_restart",
        unit: "",
        kind: PROB,
        why: "a probability",
        meaning: "ε after a reward drop, AE (paper, Algorithm 2: 0.1).",
    },
    Key {
        path: "agents.epsilon_end",
        unit: "",
        kind: PROB,
        why: "a probability",
        meaning: "ε once the upper reward threshold is passed, AE (paper: 1e-4).",
    },
    Key {
        path: "agents.epsilon_floor",
        unit: "",
        kind: PROB,
        why: "a probability",
        meaning: "Floor of the plain ε decay of the methods without AE.",
    },
    Key {
        path: "agents.train_iterations",
        unit: "",
        kind: COUNT,
        why: "the upper end is the memory limit",
        meaning: "Iterations of phase 0 (paper: 1500).",
    },
    Key {
        path: "agents.validation_iterations",
        unit: "",
        kind: COUNT,
        why: "a phase without iterations has no final reward",
        meaning: "Iterations of each validation phase (paper: 500).",
    },
    Key {
        path: "agents.steps_per_iteration",
        unit: "",
        kind: COUNT,
        why: "",
        meaning: "Environment steps (moves, table lookups) per iteration (T of Algorithm 1).",
    },
    Key {
        path: "agents.hidden",
        unit: "",
        kind: Kind::Ints(at_least(1.0)),
        why: "widths of the hidden layers",
        meaning: "Hidden layer widths of every Q-network (paper: 16, 16).",
    },
    Key {
        path: "agents.replay_capacity",
        unit: "transitions",
        kind: COUNT,
        why: "",
        meaning: "Replay buffer capacity N.",
    },
    Key {
        path: "agents.batch_size",
        unit: "transitions",
        kind: Kind::Int(up_to(
            1.0,
            true,
            End::Of("agents.replay_capacity", |v| {
                number(v, "agents.replay_capacity")
            }),
            true,
        )),
        why: "a batch drawn from the replay buffer",
        meaning: "Mini-batch size.",
    },
    Key {
        path: "agents.gradient_steps",
        unit: "",
        kind: COUNT,
        why: "no gradient step learns nothing",
        meaning: "Gradient steps per environment step.",
    },
    Key {
        path: "agents.target_sync",
        unit: "",
        kind: COUNT,
        why: "",
        meaning: "Gradient steps between target-network copies.",
    },
    Key {
        path: "agents.huber_delta",
        unit: "reward units",
        kind: Kind::Real(above(0.0)),
        why: "",
        meaning: "Huber threshold on the TD error.",
    },
    Key {
        path: "agents.double_dqn",
        unit: "",
        kind: Kind::Bool,
        why: "",
        meaning: "Double DQN: the online network picks the next move, the target network values it.",
    },
    Key {
        path: "agents.scaled_values",
        unit: "",
        kind: Kind::Bool,
        why: "",
        meaning: "Learn the (1 − γ)-scaled action value (docs/AGENTS.md).",
    },
    Key {
        path: "agents.output_gain",
        unit: "",
        kind: Kind::Real(at_least(0.0)),
        why: "a variance gain",
        meaning:
            "Variance gain of the output layer's initial weights (0: every Q-value starts at 0).",
    },
    Key {
        path: "agents.stay_shaping",
        unit: "",
        kind: Kind::Bool,
        why: "",
        meaning: "Potential-based shaping by the value of staying (docs/AGENTS.md).",
    },
    Key {
        path: "agents.averaging",
        unit: "",
        kind: Kind::Bool,
        why: "",
        meaning: "Weight averaging of DecRL (Algorithm 3) on or off.",
    },
    Key {
        path: "agents.averaging_period",
        unit: "iterations",
        kind: COUNT,
        why: "",
        meaning: "Weight-averaging period f of DecRL (Algorithm 3).",
    },
    Key {
        path: "agents.ae_drop_threshold",
        unit: "reward units",
        kind: REWARD_STEP,
        why: "rewards lie in [0, 1]",
        meaning:
            "AE: a fall of the agent's reward by more than this in one step restarts exploration.",
    },
    Key {
        path: "agents.ae_upper_margin",
        unit: "reward units",
        kind: REWARD_STEP,
        why: "rewards lie in [0, 1]",
        meaning: "AE: upper threshold as a margin below the best reward the agent has received.",
    },
    Key {
        path: "agents.ae_upper_reference",
        unit: "",
        kind: Kind::Choice(&["best_ever", "since_restart"]),
        why: "",
        meaning: "AE: the best reward the upper threshold is measured from: ever, or since the last restart.",
    },
    Key {
        path: "agents.anneal_t_start",
        unit: "reward units",
        kind: Kind::Real(above(0.0)),
        why: "",
        meaning: "Simulated annealing: temperature at the start of each phase.",
    },
    Key {
        path: "agents.anneal_t_end",
        unit: "reward units",
        kind: Kind::Real(above(0.0)),
        why: "",
        meaning: "Simulated annealing: temperature at the end of each phase.",
    },
];

/// Checks every `[agents]` key against `AGENT_KEYS`: among them the settings that would run
/// but cannot train — `validation_iterations = 0` (a phase with no final reward: "NaN % of
/// Opt"), `gradient_steps = 0` (no learning), `batch_size` above `replay_capacity` (a batch
/// the buffer can never fill). Errors name the key as `agents.<name>` and give its range.
pub fn check_agent_ranges(a: &AgentSettings) -> Result<()> {
    let v = Value::try_from(a).map_err(|e| Error::Field {
        field: "agents".into(),
        problem: e.to_string(),
    })?;
    let mut root = toml::Table::new();
    root.insert("agents".into(), v);
    check_all(AGENT_KEYS, &Value::Table(root))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(a: AgentSettings) -> String {
        check_agent_ranges(&a).unwrap_err().to_string()
    }

    #[test]
    fn settings_that_cannot_train_are_refused_with_their_range() {
        let d = AgentSettings::default();
        assert!(check_agent_ranges(&d).is_ok());
        let e = err(AgentSettings {
            validation_iterations: 0,
            ..d.clone()
        });
        assert!(
            e.contains("agents.validation_iterations") && e.contains("≥ 1"),
            "{e}"
        );
        let e = err(AgentSettings {
            gradient_steps: 0,
            ..d.clone()
        });
        assert!(e.contains("agents.gradient_steps"), "{e}");
        let e = err(AgentSettings {
            batch_size: d.replay_capacity + 1,
            ..d.clone()
        });
        assert!(
            e.contains("agents.batch_size") && e.contains("agents.replay_capacity = 1000"),
            "{e}"
        );
        // The largest batch the buffer holds is fine.
        assert!(check_agent_ranges(&AgentSettings {
            batch_size: d.replay_capacity,
            ..d
        })
        .is_ok());
    }
}
