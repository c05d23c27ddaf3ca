//! The scenario: every parameter of SPEC.md as one TOML document, the built-in `paper`
//! scenario (exactly SPEC.md's defaults) and its validation.
//!
//! A scenario file may be partial: every missing key takes the `paper` value, so a user can
//! start from `skyhaul scenario show` and keep only what they change. Unknown keys are errors.
//! Units are in each field's name (`_m`, `_db`, `_dbm`, `_deg`, `_hz`, `_s`, `_kmh`); every
//! key's unit, range and meaning is in the tables `model_keys` and `agent_keys`, which the
//! engine `keys` checks, prints as `scenario show`'s comments and writes into
//! docs/SCENARIO.md.
//!
//! Imports within `scenario` run one way, down this list: this file, `validate`, `schema`,
//! `agents`, then the tables `agent_keys` and `model_keys`, then `keys` (the engine), which
//! imports none of them.

use std::path::Path;

pub mod agent_keys;
pub mod agents;
pub mod keys;
pub mod model_keys;
pub mod schema;
mod validate;

#[cfg(test)]
mod ranges_agree;

use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
pub use agents::AgentSettings;
pub use schema::*;

/// Highest UAV height, TR 36.777 UMa-AV's upper end [m] (SPEC.md 4.1).
pub const MAX_UAV_HEIGHT_M: f64 = model_keys::MAX_UAV_HEIGHT_M;

/// Every key a scenario file has: the model's, then `[agents]`.
pub fn all_keys() -> Vec<keys::Key> {
    model_keys::MODEL_KEYS
        .iter()
        .chain(agent_keys::AGENT_KEYS)
        .copied()
        .collect()
}

/// Every rule between keys: the model's, then `[agents]`'.
pub fn all_rules() -> Vec<keys::Rule> {
    model_keys::RULES
        .iter()
        .chain(agent_keys::AGENT_RULES)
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
        let text = crate::io::read_regular_to_string(path, "scenario")?;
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
        let mut defaults = toml::Value::try_from(Scenario::paper()).expect("paper serialises");
        // The paper's text leaves out its UAV count (`Candidates`' serialisation); the
        // reference gives it.
        if let Some(c) = defaults
            .get_mut("candidates")
            .and_then(|c| c.as_table_mut())
        {
            c.insert(
                "uavs".into(),
                toml::Value::Integer(schema::PAPER_UAVS as i64),
            );
        }
        // Nor its traffic section, the default full buffer.
        if let Some(t) = defaults.as_table_mut() {
            let traffic = toml::Value::try_from(Traffic::default()).expect("traffic serialises");
            t.insert("traffic".into(), traffic);
        }
        // Nor its UAV access model (SPEC.md 4.1).
        if let Some(p) = defaults
            .get_mut("propagation")
            .and_then(|p| p.as_table_mut())
        {
            let d = Propagation::default();
            let access = toml::Value::try_from(d.uav_access).expect("an enum serialises");
            let env = toml::Value::try_from(d.a2g_environment).expect("an enum serialises");
            p.insert("uav_access".into(), access);
            p.insert("a2g_environment".into(), env);
        }
        keys::reference_markdown(&all_keys(), &all_rules(), &defaults)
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
        // `candidates.uavs` is written only where it is not the paper's 3, a downtilt axis
        // only where a UAV has one, a point list only where a UAV has one, `[traffic]` only
        // where it is not the full buffer, `traffic.seeds` only where it is not 1; the grids'
        // keys are one per axis for every UAV (`candidates.uavN.x_m` in the table).
        let tilted = Scenario::from_toml("[candidates.uav1]\ndowntilt_deg = [5.0]\n").unwrap();
        let mut have = Vec::new();
        for s in [
            Scenario::paper(),
            two_uavs(),
            tilted,
            listed(),
            dynamic(),
            aerial(),
        ] {
            leaves(&toml::Value::try_from(s).unwrap(), "", &mut have);
        }
        let table = all_keys();
        let table_path = |k: &String| keys::key(&table, k).map_or(k.clone(), |k| k.path.into());
        let mut have: Vec<String> = have.iter().map(table_path).collect();
        let mut listed: Vec<String> = table.iter().map(|k| k.path.to_string()).collect();
        let n = listed.len();
        have.sort();
        have.dedup();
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
        // The traffic section and the access model are written only where not the default.
        let unwritten = all_keys()
            .iter()
            .filter(|k| {
                k.path.starts_with("traffic.")
                    || k.path.contains("access")
                    || k.path.contains("a2g")
            })
            .count();
        assert!(commented >= all_keys().len() - 1 - unwritten, "{text}");
        // The UAV count is written where it is not the paper's, a point list where a UAV
        // has one, the traffic section where it is not the full buffer.
        let (two, listed, dynamic) = (two_uavs(), listed(), dynamic());
        let text = format!(
            "{text}{}{}{}{}",
            two.to_toml(),
            listed.to_toml(),
            dynamic.to_toml(),
            aerial().to_toml()
        );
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
    fn a_preset_fills_the_keys_not_given() {
        let text = "[agents]\npreset = \"tuned\"\nlearning_rate = 0.01\n";
        let s = Scenario::from_toml(text).unwrap();
        let tuned = AgentSettings::tuned();
        assert_eq!(s.agents.learning_rate, 0.01);
        assert_eq!(s.agents.preset, agents::Preset::Tuned);
        assert_eq!(
            AgentSettings {
                learning_rate: tuned.learning_rate,
                ..s.agents.clone()
            },
            tuned
        );
        // An explicit `paper` is the defaults.
        let s = Scenario::from_toml("[agents]\npreset = \"paper\"\n").unwrap();
        assert_eq!(s.agents, AgentSettings::default());
        // An unknown preset is an error naming the key.
        let e = Scenario::from_toml("[agents]\npreset = \"best\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("agents.preset"), "{e}");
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
        assert_eq!(s.candidates.grid(0).x_m, vec![85.0, 257.0]);
        assert_eq!(s.candidates.grid(0).y_m, paper.grid(0).y_m);
        assert_eq!(s.candidates.grid(1), paper.grid(1));
        assert_eq!(s.candidates.uavs(), 3);
        assert_eq!(s.candidates.z_m, paper.z_m);
        let e = Scenario::from_toml("[candidates.uav1]\nx = [1.0]\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `x`"), "{e}");
    }

    fn two_uavs() -> Scenario {
        Scenario::from_toml("[candidates]\nuavs = 2\n").unwrap()
    }

    fn listed() -> Scenario {
        Scenario::from_toml("[candidates.uav2]\npoints_m = [[-257.0, -171.0]]\n").unwrap()
    }

    /// Dynamic traffic with two arrival sequences (`seeds` is written only where it is not 1).
    fn dynamic() -> Scenario {
        Scenario::from_toml("[traffic]\nmodel = \"dynamic\"\nseeds = 2\n").unwrap()
    }

    /// The access model keys are written only where they are not the defaults.
    fn aerial() -> Scenario {
        let toml = "[propagation]\nuav_access = \"a2g\"\na2g_environment = \"suburban\"\n";
        Scenario::from_toml(toml).unwrap()
    }

    #[test]
    fn the_uav_count_takes_its_grids_and_round_trips() {
        let four = "[candidates]\nuavs = 4\n[candidates.uav4]\nx_m = [0.0]\ny_m = [-300.0]\n";
        let s = Scenario::from_toml(four).unwrap();
        assert_eq!(s.candidates.uavs(), 4);
        assert_eq!(s.candidates.grid(2), Candidates::default().grid(2));
        assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
        let one = Scenario::from_toml("[candidates]\nuavs = 1\n").unwrap();
        assert_eq!(one.candidates.grids, Candidates::default().grids[..1]);
        assert_eq!(Scenario::from_toml(&one.to_toml()).unwrap(), one);
        // The paper's text has no `uavs` key: its model hash is the one of its tables.
        assert!(!Scenario::paper().to_toml().contains("uavs"));
    }

    #[test]
    fn a_uav_count_outside_one_to_eight_is_refused_naming_the_field() {
        for (toml, field) in [
            ("[candidates]\nuavs = 0\n", "candidates.uavs"),
            ("[candidates]\nuavs = 9\n", "candidates.uavs"),
            (
                "[candidates]\nuavs = 2\n[candidates.uav3]\nx_m = [0.0]\n",
                "candidates.uav3",
            ),
            ("[candidates]\nuavs = 4\n", "candidates.uav4.x_m"),
        ] {
            let e = Scenario::from_toml(toml).unwrap_err().to_string();
            assert!(e.contains(field), "{toml:?}: {e}");
        }
        let e = Scenario::from_toml("[candidates]\nuavs = 9\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("1") && e.contains("8"), "{e}");
        let e = Scenario::from_toml("[candidates.uav9]\nx_m = [0.0]\n").unwrap_err();
        assert!(e.to_string().contains("uav9"), "{e}");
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
