//! Learning agents against cached tables (SPEC.md 10). Their settings are the scenario's
//! `[agents]` section (`crate::scenario::agents`); docs/AGENTS.md says why each default.
//! This file only declares the modules and re-exports what the rest of the crate calls; the
//! modules import one another, never this file. From the bottom up:
//!
//! - `schedule`: the paper's phase schedule (iterations per phase), for `train` and
//!   `episodes` alike.
//! - `env`: the environment over a scenario's phase tables (one step = one table lookup).
//! - `episodes`: a batch of episodes over one `env` through a phase schedule (what the Python
//!   environments step).
//! - `rewards`: the reward each agent learns from and the objective of the searches.
//! - `runner`: the `Runner` trait every method implements and the `Record` it reports.
//! - `mlp`: the ReLU MLP (its one-sample passes) and Adam.
//! - `minibatch`: the `mlp` passes over a mini-batch, the batch as vector lanes (bit for bit
//!   the one-sample passes).
//! - `dqn`: the DQN — replay buffer, target network, ε-greedy, its configuration from the
//!   settings — trained with `mlp` and `minibatch`.
//! - `decrl`: DecRL-AE&VAS and the retrained DecRL baseline (Algorithms 1-4).
//! - `baselines`: CRL, IRL, hill climbing with restarts, simulated annealing.
//! - `methods`: the `Method` registry (names, which learn) and how to build each one's runner.
//! - `climb`: where the steepest ascent of R in the agents' moves ends, from every placement
//!   (scoring only).
//! - `curves`: a seed's trajectory and a method's mean curve with its band.
//! - `scoring`: per method and phase, the summary over seeds against the tables' yardsticks
//!   (Opt, the ceiling ratio, the climbs); the report types.
//! - `train`: methods × seeds × phases, run and scored (`Training`).
//! - `output`: writing a `Training` (curves and summary CSVs, `train-report.json`).

pub mod baselines;
pub mod climb;
pub mod curves;
pub mod decrl;
pub mod dqn;
pub mod env;
pub mod episodes;
pub mod methods;
pub mod minibatch;
pub mod mlp;
pub mod output;
pub mod rewards;
pub mod runner;
pub mod schedule;
pub mod scoring;
pub mod train;

pub use crate::scenario::agents::AgentSettings;

pub use methods::Method;
pub use output::write_training;
pub use scoring::{MethodReport, PhaseSummary, TrainReport};
pub use train::{train, MethodRuns, Training};
