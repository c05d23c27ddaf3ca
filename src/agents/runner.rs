//! What the training loop (`train`) and the methods (`decrl`, `baselines`) share: the
//! `Runner` a method implements and the `Record` it reports after each iteration.

use super::env::{Env, Observation};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;

/// What a method reports after one iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// The placement the method holds after the iteration: where the UAVs are (the last
    /// placement looked up), for every method — what a deployed system delivers.
    pub obs: Observation,
    /// The reward each agent learned from (eq. 10, or M_m for IRL).
    pub agent_rewards: [f64; UAVS],
    /// Mean ε over the agents; NaN for the non-learning baselines.
    pub epsilon: f64,
}

/// A method driven phase by phase.
pub trait Runner: Send {
    /// Called after the environment switched to `phase` (phase 0 included), which will last
    /// `iterations` iterations. Only the retrained baseline and the searches use it; the
    /// DecRL-AE&VAS agents are not told of the change.
    fn start_phase(&mut self, env: &mut Env, phase: usize, iterations: usize);
    /// One iteration.
    fn iterate(&mut self, env: &mut Env) -> Record;
}
