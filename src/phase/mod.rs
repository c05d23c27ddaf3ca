//! What one phase holds that does not depend on the placement (SPEC.md 4-7), computed once
//! so that the per-placement work (`link`) is only association and short sums:
//! - `gains`: every channel gain between users, macro cells and UAV candidates, each user's
//!   best macro cell, power-control powers, donors and backhaul gains;
//! - `cand_sums`: each candidate's users and UL sums as if it were the only UAV on air, and
//!   pairs' overlaps, built from the finished gains;
//! - `arrivals`: with dynamic traffic, the phase's arrival sequence (docs/TRAFFIC.md), the
//!   same for every placement.

pub mod arrivals;
pub mod cand_sums;
pub mod gains;

pub use arrivals::PhaseTraffic;
pub use cand_sums::CandidateSums;
pub use gains::PhaseGains;

use crate::error::Result;
use crate::mobility::User;
use crate::placement::Placements;
use crate::scenario::Scenario;

/// A phase's gains, the candidates' sums built from them and, with dynamic traffic, its
/// arrivals.
#[derive(Debug, Clone)]
pub struct Phase {
    pub gains: PhaseGains,
    pub sums: CandidateSums,
    /// None: full buffer (SPEC.md 6-8); Some: the dynamic model (docs/TRAFFIC.md), its
    /// first arrival sequence (`traffic.arrival_stream`).
    pub traffic: Option<PhaseTraffic>,
    /// With `traffic.seeds` = N > 1, sequences 2..N (docs/TRAFFIC.md §T9); empty otherwise.
    pub more_traffic: Vec<PhaseTraffic>,
}

impl Phase {
    /// The phase of `users` with the macro cells on air (`centre_on` for the "7 macro" case)
    /// and, if given, the UAV candidates of `placements`.
    /// Panics where `try_new` would fail (tests and small cases).
    pub fn new(
        s: &Scenario,
        phase: usize,
        users: &[User],
        centre_on: bool,
        placements: Option<&Placements>,
    ) -> Self {
        Phase::try_new(s, phase, users, centre_on, placements).unwrap_or_else(|e| panic!("{e}"))
    }

    /// `new`, with an allocation the machine refuses as `Error::OutOfMemory`.
    pub fn try_new(
        s: &Scenario,
        phase: usize,
        users: &[User],
        centre_on: bool,
        placements: Option<&Placements>,
    ) -> Result<Self> {
        let gains = PhaseGains::try_new(s, phase, users, centre_on, placements)?;
        let ph = Phase::from_gains(gains);
        let mut seqs = PhaseTraffic::sequences(s, phase, users.len()).into_iter();
        Ok(Phase {
            traffic: seqs.next(),
            more_traffic: seqs.collect(),
            ..ph
        })
    }

    /// Every arrival sequence of the phase, the first one first; none for full buffer.
    pub fn traffic_sequences(&self) -> impl Iterator<Item = &PhaseTraffic> {
        self.traffic.iter().chain(&self.more_traffic)
    }

    /// The sums of finished gains (also for gains built by hand), full buffer.
    pub fn from_gains(gains: PhaseGains) -> Self {
        let sums = CandidateSums::new(&gains);
        Phase {
            gains,
            sums,
            traffic: None,
            more_traffic: Vec::new(),
        }
    }
}
