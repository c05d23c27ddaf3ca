//! The training methods (SPEC.md 10): the `Method` registry — names as the CLI and the files
//! spell them, which of them learn — and how to build each one's `Runner`.

use std::fmt;
use std::str::FromStr;

use serde::{Serialize, Serializer};

use super::baselines::{irl, Annealing, Crl, HillClimb};
use super::decrl::{DecRl, Variant};
use super::runner::Runner;
use crate::error::{Error, Result};
use crate::rng::stream;
use crate::scenario::Scenario;

/// A training method (SPEC.md 10; the last two are beyond the paper).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// The paper's DecRL with adaptive exploration and value-based action selection.
    DecrlAeVas,
    /// One central DQN over the joint state.
    Crl,
    /// Independent per-UAV DQNs, own local reward.
    Irl,
    /// DecRL without AE/VAS, reset at every phase.
    DecrlRetrained,
    /// Hill climbing with random restarts.
    HillClimb,
    /// Simulated annealing.
    Annealing,
}

impl Method {
    /// Every method, in report order.
    pub fn all() -> [Method; 6] {
        use Method::*;
        [DecrlAeVas, Crl, Irl, DecrlRetrained, HillClimb, Annealing]
    }

    /// The CLI name (`--method`), also the file prefix.
    pub fn name(&self) -> &'static str {
        match self {
            Method::DecrlAeVas => "decrl-ae-vas",
            Method::Crl => "crl",
            Method::Irl => "irl",
            Method::DecrlRetrained => "decrl-retrained",
            Method::HillClimb => "hill-climb",
            Method::Annealing => "annealing",
        }
    }

    /// Whether the method learns (has an ε).
    pub fn learns(&self) -> bool {
        !matches!(self, Method::HillClimb | Method::Annealing)
    }

    /// Parses a `--method` value: one method name or `all`.
    pub fn parse_list(s: &str) -> Result<Vec<Method>> {
        if s == "all" {
            Ok(Method::all().to_vec())
        } else {
            Ok(vec![s.parse()?])
        }
    }

    /// A fresh runner of this method for seed number `seed`: its random draws come from its
    /// own stream of the scenario's seed, so methods and seeds never share one.
    pub fn runner(&self, scenario: &Scenario, seed: usize) -> Box<dyn Runner> {
        let rng = stream(
            scenario.seed,
            &format!("agents/{}", self.name()),
            &[seed as u64],
        );
        let s = &scenario.agents;
        match self {
            Method::DecrlAeVas => Box::new(DecRl::new(Variant::DECRL_AE_VAS, s, rng)),
            Method::DecrlRetrained => Box::new(DecRl::new(Variant::DECRL_RETRAINED, s, rng)),
            Method::Irl => Box::new(irl(s, rng)),
            Method::Crl => Box::new(Crl::new(s, rng)),
            Method::HillClimb => Box::new(HillClimb::new(s, rng)),
            Method::Annealing => Box::new(Annealing::new(s, rng)),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// Serialised as its CLI name, as the reports and file names spell it.
impl Serialize for Method {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        Method::all()
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Method::all().iter().map(Method::name).collect();
                Error::Invalid(format!(
                    "unknown method {s:?}: expected one of {} or all",
                    names.join(", ")
                ))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip() {
        for m in Method::all() {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
        }
        assert_eq!(Method::parse_list("all").unwrap().len(), 6);
        assert!("dqn"
            .parse::<Method>()
            .unwrap_err()
            .to_string()
            .contains("decrl-ae-vas"));
    }
}
