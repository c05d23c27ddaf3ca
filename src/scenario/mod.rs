//! The scenario: every parameter of SPEC.md as one TOML document, the built-in `paper`
//! scenario (exactly SPEC.md's defaults) and its validation.
//!
//! A scenario file may be partial: every missing key takes the `paper` value, so a user can
//! start from `skyhaul scenario show` and keep only what they change. Unknown keys are errors.
//! Units are in each field's name (`_m`, `_db`, `_dbm`, `_deg`, `_hz`, `_s`, `_kmh`).

use std::path::Path;

pub mod agents;
pub mod schema;
mod validate;

use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
pub use agents::AgentSettings;
pub use schema::*;

/// Heights above this are outside the UMa model (TR 36.777 UMa-AV would be needed) [m].
pub const MAX_UAV_HEIGHT_M: f64 = 22.5;

impl Scenario {
    /// The built-in `paper` scenario: SPEC.md's defaults.
    pub fn paper() -> Self {
        Scenario::default()
    }

    /// `paper` for the name "paper", else a TOML file; validated either way.
    pub fn resolve(spec: &str) -> Result<Self> {
        if spec == "paper" {
            return Ok(Scenario::paper());
        }
        Scenario::from_file(Path::new(spec))
    }

    /// Reads and validates a TOML scenario file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io(format!("reading scenario {}", path.display()), e))?;
        Scenario::from_toml(&text).map_err(|e| e.in_file(path))
    }

    /// Parses and validates a TOML document.
    pub fn from_toml(text: &str) -> Result<Self> {
        let s: Scenario =
            toml::from_str(text).map_err(|e| Error::Scenario(e.to_string().trim().to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// The resolved scenario as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scenario always serialises")
    }

    /// SHA-256 of the model part of the scenario (everything but `agents`), hex.
    /// Tables carry it so a reader can refuse a table made from another scenario.
    pub fn model_hash(&self) -> String {
        // Drop the keys rather than resetting them, so that new agent settings (or new
        // defaults) never change the hash of the model.
        let mut v = toml::Value::try_from(self).expect("a scenario always serialises");
        if let Some(t) = v.as_table_mut() {
            t.remove("agents");
            t.remove("name");
        }
        let text = toml::to_string(&v).expect("a TOML value always serialises");
        let digest = Sha256::digest(text.as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Whether BS sectors tilt by mechanical rotation (38.901 eq. 7.1-7/8): an option of
    /// profile `38901` only; every other case uses the electrical-tilt form (SPEC.md 5).
    pub fn mechanical_tilt(&self) -> bool {
        self.antenna.mechanical_tilt && self.propagation.profile == Profile::Tr38901
    }

    /// Number of teams' members in total.
    pub fn team_users(&self) -> usize {
        self.teams.count * self.teams.size
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_round_trips_through_toml() {
        let p = Scenario::paper();
        let back = Scenario::from_toml(&p.to_toml()).unwrap();
        assert_eq!(p, back);
        assert_eq!(p.model_hash(), back.model_hash());
    }

    #[test]
    fn partial_file_takes_paper_defaults() {
        let s = Scenario::from_toml("seed = 7\n[users]\ncount = 100\n").unwrap();
        assert_eq!(s.seed, 7);
        assert_eq!(s.users.count, 100);
        assert_eq!(s.macro_bs, MacroBs::default());
    }

    #[test]
    fn a_partial_candidate_grid_keeps_the_paper_values_it_does_not_give() {
        let s = Scenario::from_toml("[candidates.uav1]\nx_m = [85.0, 257.0]\n").unwrap();
        let paper = Candidates::default();
        assert_eq!(s.candidates.uav1.x_m, vec![85.0, 257.0]);
        assert_eq!(s.candidates.uav1.y_m, paper.uav1.y_m);
        assert_eq!(s.candidates.uav2, paper.uav2);
        assert_eq!(s.candidates.z_m, paper.z_m);
        let e = Scenario::from_toml("[candidates.uav1]\nx = [1.0]\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `x`"), "{e}");
    }

    #[test]
    fn hash_ignores_agents_but_not_model() {
        let p = Scenario::paper();
        let mut q = p.clone();
        q.agents.learning_rate *= 2.0;
        assert_eq!(p.model_hash(), q.model_hash());
        q.users.count += 1;
        assert_ne!(p.model_hash(), q.model_hash());
    }
}
