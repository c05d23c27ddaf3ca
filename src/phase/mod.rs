//! What one phase holds that does not depend on the placement (SPEC.md 4-7), computed once
//! so that the per-placement work (`link`) is only association and short sums:
//! - `gains`: every channel gain between users, macro cells and UAV candidates, each user's
//!   best macro cell, power-control powers, donors and backhaul gains;
//! - `cand_sums`: each candidate's users and UL sums as if it were the only UAV on air, and
//!   pairs' overlaps, built from the finished gains.

pub mod cand_sums;
pub mod gains;

pub use cand_sums::CandidateSums;
pub use gains::PhaseGains;

use crate::mobility::User;
use crate::placement::Placements;
use crate::scenario::Scenario;

/// A phase's gains and the candidates' sums built from them.
#[derive(Debug, Clone)]
pub struct Phase {
    pub gains: PhaseGains,
    pub sums: CandidateSums,
}

impl Phase {
    /// The phase of `users` with the macro cells on air (`centre_on` for the "7 macro" case)
    /// and, if given, the UAV candidates of `placements`.
    pub fn new(
        s: &Scenario,
        phase: usize,
        users: &[User],
        centre_on: bool,
        placements: Option<&Placements>,
    ) -> Self {
        Phase::from_gains(PhaseGains::new(s, phase, users, centre_on, placements))
    }

    /// The sums of finished gains (also for gains built by hand).
    pub fn from_gains(gains: PhaseGains) -> Self {
        let sums = CandidateSums::new(&gains);
        Phase { gains, sums }
    }
}
