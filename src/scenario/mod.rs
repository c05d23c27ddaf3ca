//! The scenario: every parameter of SPEC.md as one TOML document, the built-in `paper`
//! scenario (exactly SPEC.md's defaults) and its validation.
//!
//! A scenario file may be partial: every missing key takes the `paper` value, so a user can
//! start from `skyhaul scenario show` and keep only what they change. Unknown keys are errors.
//! Units are in each field's name (`_m`, `_db`, `_dbm`, `_deg`, `_hz`, `_s`, `_kmh`); every
//! key's unit, range and meaning is in `keys` (docs/SCENARIO.md), and `scenario show` prints
//! them as comments.

use std::path::Path;

pub mod agents;
pub mod agents_ranges;
pub mod keys;
pub mod schema;
mod validate;

use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
pub use agents::AgentSettings;
pub use schema::*;

/// Heights above this are outside the UMa model (TR 36.777 UMa-AV would be needed) [m].
pub const MAX_UAV_HEIGHT_M: f64 = keys::UMA_MAX_UT_HEIGHT_M;

/// Every key a scenario file has: the model's, then `[agents]`.
pub fn all_keys() -> Vec<keys::Key> {
    keys::MODEL_KEYS
        .iter()
        .chain(agents_ranges::AGENT_KEYS)
        .copied()
        .collect()
}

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

    /// Parses and validates a TOML document. A value of the wrong type or shape is an error
    /// naming the key by its dotted path, with its valid values.
    pub fn from_toml(text: &str) -> Result<Self> {
        let merged = agents::with_preset(text);
        let text = merged.as_deref().unwrap_or(text);
        let s: Scenario =
            serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
                let path = e.path().to_string();
                let inner = e.inner().to_string();
                let inner = inner.trim();
                if path == "." {
                    return Error::Scenario(inner.to_string());
                }
                // `a.b[2]` is an item of the list `a.b`.
                let key = path.split('[').next().unwrap_or(&path);
                let problem = match keys::key(&all_keys(), key) {
                    Some(k) => format!("{inner}; valid: {}", k.valid(None)),
                    None => inner.to_string(),
                };
                Error::Field {
                    field: path,
                    problem,
                }
            })?;
        s.validate()?;
        Ok(s)
    }

    /// The resolved scenario as TOML, each key followed by a comment with its unit, valid
    /// values and why (`keys`); it parses back to the same scenario.
    pub fn to_toml(&self) -> String {
        let text = toml::to_string(self).expect("a scenario always serialises");
        let root = toml::Value::try_from(self).expect("a scenario always serialises");
        keys::annotate(&text, &all_keys(), &root)
    }

    /// The reference part of docs/SCENARIO.md, from the key tables and the `paper` defaults.
    pub fn reference_markdown() -> String {
        let defaults = toml::Value::try_from(Scenario::paper()).expect("paper serialises");
        keys::reference_markdown(&all_keys(), &defaults)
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

    /// Radius of the disc the team centres roam, so that members stay in the MC area [m].
    pub fn roam_radius_m(&self) -> f64 {
        self.mc_area.radius_m - self.teams.member_radius_m
    }

    /// Distance a team centre has walked by the time of `phase` (SPEC.md 2) [m].
    pub fn walk_distance_m(&self, phase: usize) -> f64 {
        self.teams.speed_kmh / 3.6 * self.phases.interval_s * phase as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dotted paths of every leaf (a value that is no table) of a TOML document.
    fn leaves(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(v, &p, out);
                }
            }
            _ => out.push(prefix.to_string()),
        }
    }

    #[test]
    fn every_key_has_a_range_and_every_range_a_key() {
        let mut have = Vec::new();
        leaves(
            &toml::Value::try_from(Scenario::paper()).unwrap(),
            "",
            &mut have,
        );
        let mut listed: Vec<String> = all_keys().iter().map(|k| k.path.to_string()).collect();
        let n = listed.len();
        have.sort();
        listed.sort();
        listed.dedup();
        assert_eq!(listed.len(), n, "a key is listed twice");
        assert_eq!(have, listed);
    }

    #[test]
    fn docs_scenario_md_holds_the_generated_reference() {
        // UPDATE_SCENARIO_DOC=1 rewrites the generated part of the file instead of comparing.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/SCENARIO.md");
        let (begin, end) = (
            "<!-- generated from src/scenario/keys.rs: begin -->\n",
            "<!-- generated from src/scenario/keys.rs: end -->",
        );
        let doc = std::fs::read_to_string(path).unwrap();
        let (head, rest) = doc.split_once(begin).expect("begin marker");
        let (_, tail) = rest.split_once(end).expect("end marker");
        let want = format!("{head}{begin}{}{end}{tail}", Scenario::reference_markdown());
        if std::env::var_os("UPDATE_SCENARIO_DOC").is_some() {
            std::fs::write(path, &want).unwrap();
            return;
        }
        assert!(
            doc == want,
            "docs/SCENARIO.md is not what src/scenario/keys.rs makes: rerun this test with \
             UPDATE_SCENARIO_DOC=1"
        );
    }

    #[test]
    fn show_comments_every_key_and_still_round_trips() {
        let mut p = Scenario::paper();
        // Names that look like key lines, hold comment signs and quotes, and span lines.
        for name in [
            "a = b # c\nseed = 7\n\"\"\"",
            "x = 1 '''\ny = 2",
            "p = q # r",
        ] {
            p.name = name.into();
            assert_eq!(Scenario::from_toml(&p.to_toml()).unwrap(), p);
        }
        let text = Scenario::paper().to_toml();
        assert_eq!(Scenario::from_toml(&text).unwrap(), Scenario::paper());
        let commented = text.lines().filter(|l| l.contains(" = ")).count();
        assert!(commented >= all_keys().len(), "{text}");
        for k in all_keys() {
            let leaf = k.path.rsplit('.').next().unwrap();
            assert!(
                text.lines()
                    .any(|l| l.starts_with(&format!("{leaf} = ")) && l.contains("  # ")),
                "no comment for {}",
                k.path
            );
        }
        assert!(text.contains("carrier_ghz = 3.5  # [0.5, 100] GHz (TR 38.901 validity)"));
    }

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
