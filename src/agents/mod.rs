//! Learning agents against cached tables (SPEC.md 10). Their settings are the scenario's
//! `[agents]` section (`crate::scenario::agents`); docs/AGENTS.md says why each default.
//!
//! - `dqn`: MLP, Adam, replay buffer, target network, ε-greedy.
//! - `minibatch`: `dqn`'s mini-batch passes, the batch as vector lanes (bit for bit the
//!   one-sample passes).
//! - `env`: the environment over a scenario's phase tables (one step = one table lookup).
//! - `episodes`: a batch of episodes over one `env` through a phase schedule (what the Python
//!   environments step).
//! - `decrl`: DecRL-AE&VAS and the retrained DecRL baseline (Algorithms 1-4).
//! - `baselines`: CRL, IRL, hill climbing with restarts, simulated annealing.
//! - `rewards`: the reward each agent learns from and the objective of the searches.
//! - `runner`: the `Runner` trait every method implements and the `Record` it reports.
//! - `climb`: where the steepest ascent of R in the agents' moves ends, from every placement
//!   (scoring only).
//! - `curves`: a seed's trajectory and a method's mean curve with its band.
//! - `train`: methods × seeds × phases, scored per phase; writing the runs is its own step.

pub mod baselines;
pub mod climb;
pub mod curves;
pub mod decrl;
pub mod dqn;
pub mod env;
pub mod episodes;
pub mod minibatch;
pub mod rewards;
pub mod runner;
pub mod train;

pub use crate::scenario::agents::AgentSettings;

pub use train::{train, write_training, Method, TrainReport, Training};

/// The DQN configuration of `settings` for `inputs` state features and `branches` heads of
/// 27 moves.
pub fn dqn_config(settings: &AgentSettings, inputs: usize, branches: usize) -> dqn::DqnConfig {
    let s = settings;
    let mut sizes = vec![inputs];
    sizes.extend(&s.hidden);
    sizes.push(branches * env::MOVES);
    dqn::DqnConfig {
        sizes,
        branches,
        actions: env::MOVES,
        learning_rate: s.learning_rate,
        gamma: s.gamma,
        replay_capacity: s.replay_capacity,
        batch_size: s.batch_size,
        target_sync: s.target_sync,
        huber_delta: s.huber_delta,
        reward_scale: if s.scaled_values { 1.0 - s.gamma } else { 1.0 },
        output_gain: s.output_gain,
        stay_shaping: s.stay_shaping,
        double_dqn: s.double_dqn,
    }
}
