//! The `[agents]` section of a scenario (SPEC.md 10): every learning hyper-parameter, its
//! presets, the `--set KEY=VALUE` overrides, and its validation against `AGENT_KEYS`
//! (agent_keys.rs, the one table of its ranges). Part of the scenario schema so that a
//! scenario file is one document; the learners (`crate::agents`) read these settings and
//! build their networks from them. Not part of the model hash: changing a learning setting
//! never invalidates a table.

use serde::{Deserialize, Serialize};

use super::agent_keys::AGENT_KEYS;
use super::keys::{check_all, key};
use crate::error::{Error, Result};

/// Every learning hyper-parameter (SPEC.md 10). Values the paper gives are marked "paper";
/// the others are our defaults, justified in the README section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentSettings {
    /// The preset the other values start from (`paper` or `tuned`, docs/AGENTS.md); keys
    /// given beside it override it. Recorded so that a resolved scenario says where its
    /// values came from.
    pub preset: Preset,
    /// The reward each learning agent learns from (`RewardSource`); the searches optimise
    /// the same objective.
    pub reward: RewardSource,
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
    /// Double DQN (van Hasselt et al. 2016): the next state's move is chosen by the online
    /// network and valued by the target network.
    pub double_dqn: bool,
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
    /// Weight averaging of DecRL (Algorithm 3) on or off.
    pub averaging: bool,
    /// Weight-averaging period f of DecRL [iterations] (Algorithm 3).
    pub averaging_period: usize,
    /// AE drop threshold: a fall of the agent's reward by more than this in one step
    /// restarts exploration [reward units, rewards are in [0, 1]].
    pub ae_drop_threshold: f64,
    /// AE upper threshold as a margin below the best reward the agent itself has received so
    /// far [reward units] (no peeking: never the table's maximum).
    pub ae_upper_margin: f64,
    /// What "best" the AE upper threshold is measured from (`AeReference`).
    pub ae_upper_reference: AeReference,
    /// Simulated annealing: start and end temperature of each phase [reward units].
    pub anneal_t_start: f64,
    pub anneal_t_end: f64,
}

/// Where an `[agents]` section's values start from (SPEC.md 10, docs/AGENTS.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The paper's published values; every value it does not publish as documented.
    Paper,
    /// The values chosen by `scripts/sweep-agents.py` and `scripts/compare-presets.py` on other
    /// user drops' training phases.
    Tuned,
}

impl Preset {
    /// Every preset, by name.
    pub const ALL: [(&'static str, Preset); 2] =
        [("paper", Preset::Paper), ("tuned", Preset::Tuned)];

    /// The settings of this preset.
    pub fn settings(self) -> AgentSettings {
        match self {
            Preset::Paper => AgentSettings::default(),
            Preset::Tuned => AgentSettings::tuned(),
        }
    }

    /// The preset's name as the scenario spells it.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Tuned => "tuned",
        }
    }
}

/// The reward a learning agent learns from (SPEC.md 10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardSource {
    /// Eq. 10: the mean of the agent's own and its registered neighbours' local metrics
    /// (IRL: its own M_m); the paper's choice.
    Eq10,
    /// Eq. 9: the global reward R of the placement, the same for every agent.
    Global,
    /// R minus R of the placement where this UAV had stayed and the others moved as they
    /// did (Wolpert & Tumer's difference reward): the part of R this UAV's move made.
    Difference,
}

/// The reference of AE's upper reward threshold (Algorithm 2's "upper reward threshold",
/// which the paper does not define).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AeReference {
    /// The best reward the agent has received since training began.
    BestEver,
    /// The best reward received since exploration was last restarted by a drop (or since
    /// the start): after the environment worsens, the old best is out of reach and the
    /// threshold must follow it down for ε_End ever to be set again.
    SinceRestart,
}

impl AgentSettings {
    /// The `tuned` preset: the paper's values where the sweep kept them, the sweep's choice
    /// elsewhere, and the batch of 64 that the comparison on more chains of other drops chose
    /// (docs/AGENTS.md, "The tuned preset").
    pub fn tuned() -> Self {
        AgentSettings {
            preset: Preset::Tuned,
            gamma: 0.0,
            reward: RewardSource::Difference,
            learning_rate: 1e-3,
            steps_per_iteration: 3,
            gradient_steps: 2,
            batch_size: 64,
            stay_shaping: false,
            epsilon_end: 0.01,
            ae_upper_reference: AeReference::SinceRestart,
            ..AgentSettings::default()
        }
    }
}

impl Default for AgentSettings {
    fn default() -> Self {
        AgentSettings {
            preset: Preset::Paper,
            reward: RewardSource::Eq10,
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
            double_dqn: false,
            scaled_values: true,
            output_gain: 0.0,
            stay_shaping: true,
            averaging: true,
            averaging_period: 25,
            ae_drop_threshold: 0.1,
            ae_upper_margin: 0.02,
            ae_upper_reference: AeReference::BestEver,
            anneal_t_start: 0.05,
            anneal_t_end: 1e-3,
        }
    }
}

/// The scenario text with its `[agents]` section laid over the preset it names, when that
/// preset is not `paper` (whose values are the field defaults); None when there is nothing to
/// lay over, or when the text does not parse (the caller's parse then reports why).
pub fn with_preset(text: &str) -> Option<String> {
    let mut doc: toml::Table = text.parse().ok()?;
    let agents = doc.get_mut("agents")?.as_table_mut()?;
    let name = agents.get("preset")?.as_str()?;
    let preset = Preset::ALL.iter().find(|(n, _)| *n == name)?.1;
    if preset == Preset::Paper {
        return None;
    }
    *agents = overlay(preset.settings(), agents);
    toml::to_string(&doc).ok()
}

/// `base` as a TOML table with the keys of `over` replacing its own.
pub fn overlay(base: AgentSettings, over: &toml::Table) -> toml::Table {
    let mut t = match toml::Value::try_from(base) {
        Ok(toml::Value::Table(t)) => t,
        _ => unreachable!("settings always serialise to a table"),
    };
    for (k, v) in over {
        t.insert(k.clone(), v.clone());
    }
    t
}

/// `base` with the command line's choices: `preset` replaces it entirely, then each
/// `KEY=VALUE` of `sets` (VALUE in TOML syntax; a bare word is a string) replaces one key.
/// Errors name the key as `agents.<key>` with its valid values, as a scenario file's would.
pub fn with_overrides(
    base: &AgentSettings,
    preset: Option<Preset>,
    sets: &[String],
) -> Result<AgentSettings> {
    let start = preset.map_or_else(|| base.clone(), Preset::settings);
    let known = overlay(start.clone(), &toml::Table::new());
    let mut over = toml::Table::new();
    for kv in sets {
        let Some((name, value)) = kv.split_once('=') else {
            return Err(Error::Invalid(format!(
                "--set {kv:?}: expected KEY=VALUE, e.g. --set gamma=0.5"
            )));
        };
        let name = name.trim().trim_start_matches("agents.");
        if !known.contains_key(name) {
            let keys: Vec<&str> = known.keys().map(String::as_str).collect();
            return Err(Error::Invalid(format!(
                "--set {kv:?}: `agents.{name}` is no agents setting; valid keys: {}",
                keys.join(", ")
            )));
        }
        over.insert(name.to_string(), parse_value(value.trim()));
    }
    let table = toml::Value::Table(overlay(start, &over));
    let settings: AgentSettings = serde_path_to_error::deserialize(table).map_err(|e| {
        let field = format!("agents.{}", e.path());
        // `agents.hidden[1]` is an item of the list `agents.hidden`, as in a scenario file.
        let valid = key(AGENT_KEYS, field.split('[').next().unwrap_or(&field))
            .map(|k| format!("; valid: {}", k.valid(None)))
            .unwrap_or_default();
        Error::Field {
            field,
            problem: format!("{}{valid}", e.inner()),
        }
    })?;
    settings.validate()?;
    Ok(settings)
}

/// A command-line value as TOML: a number, boolean, list or quoted string as written, and
/// any other word as a string (`reward=difference`).
fn parse_value(text: &str) -> toml::Value {
    format!("v = {text}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

impl AgentSettings {
    /// Checks every key against its range in `AGENT_KEYS`, among them the settings that would
    /// run but cannot train: `validation_iterations = 0` (a phase with no final reward: "NaN %
    /// of Opt"), `gradient_steps = 0` (no learning), `batch_size` above `replay_capacity` (a
    /// batch the buffer can never fill). Errors name the key as `agents.<name>` and give its
    /// range, the same for a scenario file, `--set` and settings built in code.
    pub fn validate(&self) -> Result<()> {
        let v = toml::Value::try_from(self).map_err(|e| Error::Field {
            field: "agents".into(),
            problem: e.to_string(),
        })?;
        let root = toml::Value::Table(toml::Table::from_iter([("agents".to_string(), v)]));
        check_all(AGENT_KEYS, &root)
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
    fn settings_that_cannot_train_are_refused_with_their_range() {
        let d = AgentSettings::default();
        let err = |a: AgentSettings| a.validate().unwrap_err().to_string();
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
        let full = AgentSettings {
            batch_size: d.replay_capacity,
            ..d
        };
        assert!(full.validate().is_ok());
    }

    #[test]
    fn command_line_overrides_name_the_key() {
        let d = AgentSettings::default();
        let sets = [
            "gamma=0.5",
            "reward=difference",
            "hidden=[8, 8]",
            "double_dqn=true",
        ]
        .map(String::from);
        let s = with_overrides(&d, None, &sets).unwrap();
        assert_eq!(
            (s.gamma, s.reward, s.hidden.clone(), s.double_dqn),
            (0.5, RewardSource::Difference, vec![8, 8], true)
        );
        let s = with_overrides(&d, Some(Preset::Tuned), &[]).unwrap();
        assert_eq!(s, AgentSettings::tuned());
        let e = with_overrides(&d, None, &["gamma=1.5".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("agents.gamma"), "{e}");
        let e = with_overrides(&d, None, &["reward=best".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("agents.reward") && e.contains("difference"),
            "{e}"
        );
        let e = with_overrides(&d, None, &["gama=0.5".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("agents.gama") && e.contains("gamma"), "{e}");
    }

    #[test]
    fn partial_toml_takes_defaults() {
        let s: AgentSettings = toml::from_str("averaging_period = 7").unwrap();
        assert_eq!(s.averaging_period, 7);
        assert_eq!(s.learning_rate, 5e-5);
    }
}
