//! Validation of a scenario: every key against its range in `model_keys::MODEL_KEYS`, the
//! rules between keys (`model_keys::RULES`), then `[agents]` against
//! `agent_keys::AGENT_KEYS` (`AgentSettings::validate`). Errors name the field and give the
//! valid range or the rule (`Error::Field`).

use toml::Value;

use super::keys::{check_all, fmt_num, key, rule};
use super::model_keys::{
    MAX_ARRIVALS, MAX_WALK_RADII, MODEL_KEYS, RULES, UAV_POINTS, UAV_TILT, UAV_X, UAV_Y,
};
use super::schema::{Profile, Scenario};
use crate::error::{Error, Result};
use crate::layout::{ground_points, in_layout};

impl Scenario {
    /// Checks every field and every rule between fields; the error names the field, the
    /// problem and the valid range.
    pub fn validate(&self) -> Result<()> {
        let root = Value::try_from(self).map_err(|e| field("seed", &e.to_string()))?;
        check_all(MODEL_KEYS, &root)?;
        self.validate_teams()?;
        self.validate_candidates()?;
        self.validate_options()?;
        self.validate_sums()?;
        self.validate_traffic()?;
        self.agents.validate()
    }

    /// Team sizes against the user count, the member disc against the MC disc, and the
    /// length of the team walks (which bounds the work of `mobility::team_centre`).
    fn validate_teams(&self) -> Result<()> {
        let t = &self.teams;
        match t.count.checked_mul(t.size) {
            Some(n) if n <= self.users.count => {}
            _ => {
                let got = format!(
                    "teams.count × teams.size = {} × {} exceeds users.count = {}",
                    t.count, t.size, self.users.count
                );
                return Err(broken("teams.count", &got));
            }
        }
        if t.count == 0 {
            return Ok(());
        }
        if t.member_radius_m >= self.mc_area.radius_m {
            let got = format!(
                "{} m is not below mc_area.radius_m = {} m",
                fmt_num(t.member_radius_m),
                fmt_num(self.mc_area.radius_m)
            );
            return Err(broken("teams.member_radius_m", &got));
        }
        let last = self.phases.count - 1;
        let radii = self.walk_distance_m(last) / self.roam_radius_m();
        if radii.is_nan() || radii > MAX_WALK_RADII {
            let got = format!(
                "by phase {last} a team centre walks {} m, {} roaming radii of {} m",
                fmt_num(self.walk_distance_m(last)),
                fmt_num(radii),
                fmt_num(self.roam_radius_m())
            );
            return Err(broken("teams.speed_kmh", &got));
        }
        Ok(())
    }

    fn validate_candidates(&self) -> Result<()> {
        let c = &self.candidates;
        for z in &c.z_m {
            // The UAV is the aerial end of its access links (SPEC.md 4.1).
            if *z <= self.users.height_m {
                let got = format!(
                    "{} m is not above users.height_m = {} m",
                    fmt_num(*z),
                    fmt_num(self.users.height_m),
                );
                return Err(broken("candidates.z_m", &got));
            }
        }
        self.validate_uav_count()?;
        for m in 0..c.uavs() {
            self.validate_grid(m)?;
        }
        for m in 0..c.uavs() {
            if ground_points(self, m).is_empty() {
                let got = format!("it leaves UAV{} no candidate", m + 1);
                return Err(broken("candidates.min_site_separation_m", &got));
            }
        }
        Ok(())
    }

    /// A grid for each UAV up to `candidates.uavs` (its range is checked with the keys),
    /// none beyond.
    fn validate_uav_count(&self) -> Result<()> {
        let c = &self.candidates;
        if c.uavs() > c.count {
            let got = format!(
                "[candidates.uav{}] is given but candidates.uavs = {}",
                c.uavs(),
                c.count
            );
            return Err(field(&format!("candidates.uav{}", c.uavs()), &got));
        }
        Ok(())
    }

    /// UAV m's axes (or its point list) against the grid keys, and every point of its grid
    /// inside the layout.
    fn validate_grid(&self, m: usize) -> Result<()> {
        let g = self.candidates.grid(m);
        let root = Value::try_from(self).map_err(|e| field("seed", &e.to_string()))?;
        let name = |axis: &str| format!("candidates.uav{}.{axis}", m + 1);
        let tilts = g
            .downtilt_deg
            .as_ref()
            .map(|t| ("downtilt_deg", t, UAV_TILT));
        let axes = match &g.points_m {
            Some(pts) => {
                if !(g.x_m.is_empty() && g.y_m.is_empty()) {
                    let got = "it is given together with x_m/y_m";
                    return Err(field(
                        &name("points_m"),
                        &format!(
                            "{got}; valid: a grid (x_m and y_m) or a list of points, not both"
                        ),
                    ));
                }
                let k = key(MODEL_KEYS, UAV_POINTS).expect("the point key is in the table");
                let v =
                    Value::try_from(pts).map_err(|e| field(&name("points_m"), &e.to_string()))?;
                k.check(&v, &root)
                    .map_err(|e| renamed(e, &name("points_m")))?;
                Vec::new()
            }
            None => vec![("x_m", &g.x_m, UAV_X), ("y_m", &g.y_m, UAV_Y)],
        };
        for (axis, v, path) in axes.into_iter().chain(tilts) {
            let k = key(MODEL_KEYS, path).expect("the grid keys are in the table");
            let v = Value::try_from(v).map_err(|e| field(&name(axis), &e.to_string()))?;
            k.check(&v, &root).map_err(|e| renamed(e, &name(axis)))?;
        }
        for (_, _, p) in g.ground() {
            if !in_layout(self, p) {
                let got = format!(
                    "point ({}, {}) m lies outside the layout",
                    fmt_num(p.x),
                    fmt_num(p.y)
                );
                let e = broken("candidates.uavN", &got);
                return Err(renamed(e, &format!("candidates.uav{}", m + 1)));
            }
        }
        Ok(())
    }

    /// Options that exist for profile `38901` only.
    fn validate_options(&self) -> Result<()> {
        let tr = self.propagation.profile == Profile::Tr38901;
        if self.propagation.shadow_fading && !tr {
            return Err(broken("propagation.shadow_fading", "it is on"));
        }
        if self.antenna.mechanical_tilt && !tr {
            return Err(broken("antenna.mechanical_tilt", "it is on"));
        }
        Ok(())
    }

    /// The TDD fractions and the reward weights each sum to 1.
    fn validate_sums(&self) -> Result<()> {
        let t = &self.tdd;
        let sum = t.dl1 + t.dl2 + t.ul1 + t.ul2;
        if (sum - 1.0).abs() > 1e-9 {
            return Err(broken("tdd", &format!("the four sum to {sum:.6}")));
        }
        let w = &self.reward;
        let sum = w.drop + w.p5 + w.p50;
        if (sum - 1.0).abs() > 1e-9 {
            return Err(broken("reward", &format!("the three sum to {sum:.6}")));
        }
        Ok(())
    }
}

impl Scenario {
    /// The dynamic traffic model's ties to other keys: the DDUD fractions, and an arrival
    /// list that fits in memory.
    fn validate_traffic(&self) -> Result<()> {
        let t = &self.traffic;
        if !t.is_dynamic() {
            return Ok(());
        }
        let d = &self.tdd;
        let want = [3.0 / 8.0, 3.0 / 8.0, 1.0 / 8.0, 1.0 / 8.0];
        let got = [d.dl1, d.dl2, d.ul1, d.ul2];
        if got.iter().zip(want).any(|(g, w)| (g - w).abs() > 1e-9) {
            let got = format!(
                "[tdd] is {}, {}, {}, {}",
                fmt_num(d.dl1),
                fmt_num(d.dl2),
                fmt_num(d.ul1),
                fmt_num(d.ul2)
            );
            return Err(broken("traffic.model", &got));
        }
        let expected = t.seeds as f64 * t.expected_arrivals(self.users.count);
        if expected.is_nan() || expected > MAX_ARRIVALS {
            let got = format!("it gives {} arrivals per phase", fmt_num(expected.round()));
            return Err(broken("traffic.arrival_rate_per_s", &got));
        }
        Ok(())
    }
}

fn field(name: &str, problem: &str) -> Error {
    Error::Field {
        field: name.to_string(),
        problem: problem.to_string(),
    }
}

/// A broken rule between keys: what was found, then the rule (`model_keys::RULES`).
fn broken(name: &str, got: &str) -> Error {
    field(name, &format!("{got}; the rule: {}", rule(RULES, name)))
}

/// The error with another field name (one rule for the three UAV grids).
fn renamed(e: Error, name: &str) -> Error {
    match e {
        Error::Field { problem, .. } => field(name, &problem),
        e => e,
    }
}
