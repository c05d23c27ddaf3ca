//! The table of the `[agents]` keys (SPEC.md 10), in the form of `model_keys::MODEL_KEYS`:
//! unit, valid range, why, meaning (`AGENT_KEYS`), and their rule between keys
//! (`AGENT_RULES`). It is the one definition of these ranges: `AgentSettings::validate`
//! checks them, whether the settings come from a scenario file, `--set` or code, and
//! `scenario show` and docs/SCENARIO.md list them. Why each default is what it is:
//! docs/AGENTS.md.
//!
//! It imports only the engine (`keys`): the keys are read by name from the settings
//! serialised as TOML, so this file needs no `AgentSettings`; the test
//! `every_key_has_a_range_and_every_range_a_key` (scenario/mod.rs) fails when a field has
//! no row here or a row no field.

use super::keys::{
    above, at_least, closed, closed_open, number, open_closed, up_to, End, Key, Kind, Rule,
};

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

/// The rule between `[agents]` keys, listed after the model's (`model_keys::RULES`). Its
/// check is the derived upper end of `agents.batch_size`'s range above; this row is what the
/// rules table of docs/SCENARIO.md says of it (the test
/// `every_agent_rule_is_a_derived_end_of_the_key_it_names`
/// in ranges_agree.rs holds the two together).
pub const AGENT_RULES: &[Rule] = &[Rule {
    field: "agents.batch_size",
    rule: "agents.batch_size ≤ agents.replay_capacity",
}];
