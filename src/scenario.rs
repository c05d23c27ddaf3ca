//! The scenario: every parameter of SPEC.md as one TOML document, the built-in `paper`
//! scenario (exactly SPEC.md's defaults) and its validation.
//!
//! A scenario file may be partial: every missing key takes the `paper` value, so a user can
//! start from `skyhaul scenario show` and keep only what they change. Unknown keys are errors.
//! Units are in each field's name (`_m`, `_db`, `_dbm`, `_deg`, `_hz`, `_s`, `_kmh`).

use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::agents::AgentSettings;
use crate::error::{Error, Result};

/// A whole scenario (SPEC.md sections 1-10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Free-form name, carried into table metadata.
    pub name: String,
    /// Seed of every random draw (users, teams, shadow fading, agents).
    pub seed: u64,
    pub layout: Layout,
    pub macro_bs: MacroBs,
    pub uav: Uav,
    pub antenna: Antenna,
    pub users: Users,
    pub mc_area: McArea,
    pub teams: Teams,
    pub phases: Phases,
    pub candidates: Candidates,
    pub propagation: Propagation,
    pub tdd: Tdd,
    pub power_control: PowerControl,
    pub link: Link,
    pub reward: RewardWeights,
    /// Learning settings (SPEC.md 10). Not part of the model hash: changing them never
    /// invalidates a table.
    pub agents: AgentSettings,
}

/// Network layout and radio constants (SPEC.md 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Layout {
    /// Inter-site distance [m].
    pub isd_m: f64,
    /// Boresight azimuths of the three sectors of every site (macro and UAV) [deg].
    pub sector_azimuths_deg: [f64; 3],
    /// Carrier frequency [GHz].
    pub carrier_ghz: f64,
    /// System bandwidth W [Hz].
    pub bandwidth_hz: f64,
    /// Thermal noise density [dBm/Hz].
    pub noise_psd_dbm_hz: f64,
    /// Receiver noise figure at every receiver [dB].
    pub noise_figure_db: f64,
}

/// Macro base stations (SPEC.md 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MacroBs {
    /// Antenna height [m].
    pub height_m: f64,
    /// Transmit power per sector [dBm].
    pub power_dbm: f64,
    /// Electrical downtilt [deg].
    pub downtilt_deg: f64,
}

/// UAV base stations (SPEC.md 1, 6, 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Uav {
    /// Access transmit power per sector [dBm].
    pub power_dbm: f64,
    /// Electrical downtilt of every UAV sector [deg].
    pub downtilt_deg: f64,
    /// Maximum UL backhaul transmit power [dBm].
    pub backhaul_max_power_dbm: f64,
    /// Range-expansion bias added to UAV cells' RSRP for association [dB].
    pub range_expansion_bias_db: f64,
}

/// BS sector element pattern, 38.901 Table 7.3-1 (SPEC.md 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Antenna {
    /// Maximum directional gain of an element [dBi].
    pub max_gain_dbi: f64,
    /// Vertical and horizontal 3 dB beamwidth [deg].
    pub beamwidth_deg: f64,
    /// Side-lobe level / front-back limit [dB].
    pub max_attenuation_db: f64,
    /// Profile `38901` only: tilt by mechanical rotation (38.901 eq. 7.1-7/8) instead of the
    /// electrical-tilt form.
    pub mechanical_tilt: bool,
}

/// Users (SPEC.md 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Users {
    /// Total number of users, first responders included.
    pub count: usize,
    /// Antenna height [m].
    pub height_m: f64,
    /// Maximum UL transmit power [dBm].
    pub max_power_dbm: f64,
    /// Minimum 2-D distance from every one of the seven macro sites [m].
    pub min_site_distance_m: f64,
}

/// The mission-critical area (SPEC.md 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct McArea {
    /// Radius of the MC disc around the failed site [m].
    pub radius_m: f64,
}

/// First-responder teams, reference-point group mobility (SPEC.md 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Teams {
    /// Number of teams.
    pub count: usize,
    /// Members per team (counted in `users.count`).
    pub size: usize,
    /// Team-centre speed along its random waypoints [km/h].
    pub speed_kmh: f64,
    /// Members stay within this distance of their team centre [m].
    pub member_radius_m: f64,
}

/// Phase snapshots (SPEC.md 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Phases {
    /// Number of phases: phase 0 trains, the rest validate.
    pub count: usize,
    /// Time between consecutive phases [s].
    pub interval_s: f64,
}

/// One UAV's candidate grid (SPEC.md 3, Table I).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CandidateGrid {
    /// Candidate x values [m], ascending.
    pub x_m: Vec<f64>,
    /// Candidate y values [m], ascending.
    pub y_m: Vec<f64>,
}

/// UAV candidate positions (SPEC.md 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Candidates {
    pub uav1: CandidateGrid,
    pub uav2: CandidateGrid,
    pub uav3: CandidateGrid,
    /// Candidate heights of every UAV [m], ascending.
    pub z_m: Vec<f64>,
    /// A ground point closer than this (2-D) to a surviving macro site is excluded [m];
    /// 0 turns the rule off.
    pub min_site_separation_m: f64,
}

/// Path-loss profile (SPEC.md 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Profile {
    /// Eqs. 1-5 of the paper: 38.901 UMa without breakpoint.
    #[serde(rename = "paper")]
    Paper,
    /// 38.901 Table 7.4.1-1 UMa in full.
    #[serde(rename = "38901")]
    Tr38901,
}

/// Propagation settings (SPEC.md 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Propagation {
    pub profile: Profile,
    /// Log-normal shadow fading (profile `38901` only).
    pub shadow_fading: bool,
    /// Shadow-fading standard deviation in LOS [dB].
    pub sigma_los_db: f64,
    /// Shadow-fading standard deviation in NLOS [dB].
    pub sigma_nlos_db: f64,
}

/// Time fractions of the four IAB interference cases (SPEC.md 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tdd {
    pub dl1: f64,
    pub dl2: f64,
    pub ul1: f64,
    pub ul2: f64,
}

/// Open-loop fractional UL power control (SPEC.md 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerControl {
    /// Target received power P0 [dBm].
    pub p0_dbm: f64,
    /// Path-loss compensation factor α [-].
    pub alpha: f64,
}

/// Spectral-efficiency mapping (SPEC.md 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RateModel {
    /// log2(1 + SINR), eq. 7.
    #[serde(rename = "shannon")]
    Shannon,
    /// Attenuated and capped Shannon, TR 36.942 A.2.
    #[serde(rename = "truncated")]
    Truncated,
}

/// Link-level settings (SPEC.md 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Link {
    /// Υmin: a user below this SINR is dropped [dB].
    pub drop_threshold_db: f64,
    pub rate: RateModel,
    /// Truncated Shannon: attenuation α (DL, UL) [-].
    pub truncated_attenuation: [f64; 2],
    /// Truncated Shannon: SINR below which the rate is 0 (DL, UL) [dB].
    pub truncated_sinr_min_db: [f64; 2],
    /// Truncated Shannon: maximum efficiency (DL, UL) [bit/s/Hz].
    pub truncated_max_bps_hz: [f64; 2],
}

/// Weights of eq. 9 (SPEC.md 8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardWeights {
    /// ω1, on the drop rates.
    pub drop: f64,
    /// ω2, on the 5th-percentile throughputs.
    pub p5: f64,
    /// ω3, on the median throughputs.
    pub p50: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "paper".into(),
            seed: 1,
            layout: Layout::default(),
            macro_bs: MacroBs::default(),
            uav: Uav::default(),
            antenna: Antenna::default(),
            users: Users::default(),
            mc_area: McArea::default(),
            teams: Teams::default(),
            phases: Phases::default(),
            candidates: Candidates::default(),
            propagation: Propagation::default(),
            tdd: Tdd::default(),
            power_control: PowerControl::default(),
            link: Link::default(),
            reward: RewardWeights::default(),
            agents: AgentSettings::default(),
        }
    }
}

impl Default for Layout {
    fn default() -> Self {
        Layout {
            isd_m: 750.0,
            sector_azimuths_deg: [30.0, 150.0, 270.0],
            carrier_ghz: 3.5,
            bandwidth_hz: 100e6,
            noise_psd_dbm_hz: -174.0,
            noise_figure_db: 7.0,
        }
    }
}

impl Default for MacroBs {
    fn default() -> Self {
        MacroBs {
            height_m: 32.0,
            power_dbm: 46.0,
            downtilt_deg: 10.0,
        }
    }
}

impl Default for Uav {
    fn default() -> Self {
        Uav {
            power_dbm: 40.0,
            downtilt_deg: 5.0,
            backhaul_max_power_dbm: 40.0,
            range_expansion_bias_db: 0.0,
        }
    }
}

impl Default for Antenna {
    fn default() -> Self {
        Antenna {
            max_gain_dbi: 8.0,
            beamwidth_deg: 65.0,
            max_attenuation_db: 30.0,
            mechanical_tilt: false,
        }
    }
}

impl Default for Users {
    fn default() -> Self {
        Users {
            count: 500,
            height_m: 1.5,
            max_power_dbm: 23.0,
            min_site_distance_m: 30.0,
        }
    }
}

impl Default for McArea {
    fn default() -> Self {
        McArea { radius_m: 350.0 }
    }
}

impl Default for Teams {
    fn default() -> Self {
        Teams {
            count: 4,
            size: 15,
            speed_kmh: 3.0,
            member_radius_m: 50.0,
        }
    }
}

impl Default for Phases {
    fn default() -> Self {
        Phases {
            count: 6,
            interval_s: 120.0,
        }
    }
}

impl Default for Candidates {
    fn default() -> Self {
        Candidates {
            uav1: CandidateGrid {
                x_m: vec![85.0, 257.0, 428.0, 600.0],
                y_m: vec![-514.0, -342.0, -171.0, 0.0],
            },
            uav2: CandidateGrid {
                x_m: vec![-600.0, -428.0, -257.0, -85.0],
                y_m: vec![-514.0, -342.0, -171.0, 0.0],
            },
            uav3: CandidateGrid {
                x_m: vec![-428.0, -257.0, -85.0, 85.0, 257.0, 428.0],
                y_m: vec![171.0, 342.0, 514.0],
            },
            z_m: vec![10.0, 20.0],
            min_site_separation_m: 200.0,
        }
    }
}

impl Default for Propagation {
    fn default() -> Self {
        Propagation {
            profile: Profile::Paper,
            shadow_fading: false,
            sigma_los_db: 4.0,
            sigma_nlos_db: 6.0,
        }
    }
}

impl Default for Tdd {
    fn default() -> Self {
        Tdd {
            dl1: 3.0 / 8.0,
            dl2: 3.0 / 8.0,
            ul1: 1.0 / 8.0,
            ul2: 1.0 / 8.0,
        }
    }
}

impl Default for PowerControl {
    fn default() -> Self {
        PowerControl {
            p0_dbm: -60.0,
            alpha: 0.8,
        }
    }
}

impl Default for Link {
    fn default() -> Self {
        Link {
            drop_threshold_db: -5.0,
            rate: RateModel::Shannon,
            truncated_attenuation: [0.6, 0.4],
            truncated_sinr_min_db: [-10.0, -10.0],
            truncated_max_bps_hz: [4.4, 2.0],
        }
    }
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            drop: 0.5,
            p5: 0.3,
            p50: 0.2,
        }
    }
}

impl Candidates {
    /// The grid of UAV `m` (0-based).
    pub fn grid(&self, m: usize) -> &CandidateGrid {
        [&self.uav1, &self.uav2, &self.uav3][m]
    }
}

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

    /// Number of teams' members in total.
    pub fn team_users(&self) -> usize {
        self.teams.count * self.teams.size
    }

    /// Checks every field; the error names the field and the problem.
    pub fn validate(&self) -> Result<()> {
        let l = &self.layout;
        positive("layout.isd_m", l.isd_m)?;
        positive("layout.carrier_ghz", l.carrier_ghz)?;
        positive("layout.bandwidth_hz", l.bandwidth_hz)?;
        finite("layout.noise_psd_dbm_hz", l.noise_psd_dbm_hz)?;
        non_negative("layout.noise_figure_db", l.noise_figure_db)?;
        for (i, a) in l.sector_azimuths_deg.iter().enumerate() {
            finite(&format!("layout.sector_azimuths_deg[{i}]"), *a)?;
        }
        positive("macro_bs.height_m", self.macro_bs.height_m)?;
        finite("macro_bs.power_dbm", self.macro_bs.power_dbm)?;
        in_range(
            "macro_bs.downtilt_deg",
            self.macro_bs.downtilt_deg,
            -90.0,
            90.0,
        )?;
        finite("uav.power_dbm", self.uav.power_dbm)?;
        in_range("uav.downtilt_deg", self.uav.downtilt_deg, -90.0, 90.0)?;
        finite(
            "uav.backhaul_max_power_dbm",
            self.uav.backhaul_max_power_dbm,
        )?;
        finite(
            "uav.range_expansion_bias_db",
            self.uav.range_expansion_bias_db,
        )?;
        finite("antenna.max_gain_dbi", self.antenna.max_gain_dbi)?;
        positive("antenna.beamwidth_deg", self.antenna.beamwidth_deg)?;
        non_negative(
            "antenna.max_attenuation_db",
            self.antenna.max_attenuation_db,
        )?;
        self.validate_users()?;
        self.validate_candidates()?;
        self.validate_propagation()?;
        self.validate_link()?;
        self.agents.validate()?;
        Ok(())
    }

    fn validate_users(&self) -> Result<()> {
        let u = &self.users;
        if u.count == 0 {
            return Err(field("users.count", "must be at least 1"));
        }
        positive("users.height_m", u.height_m)?;
        finite("users.max_power_dbm", u.max_power_dbm)?;
        non_negative("users.min_site_distance_m", u.min_site_distance_m)?;
        if u.min_site_distance_m >= self.layout.isd_m / 2.0 {
            return Err(field(
                "users.min_site_distance_m",
                "must be below half the ISD",
            ));
        }
        positive("mc_area.radius_m", self.mc_area.radius_m)?;
        if self.team_users() > u.count {
            return Err(field(
                "teams.count",
                &format!(
                    "teams.count × teams.size = {} exceeds users.count = {}",
                    self.team_users(),
                    u.count
                ),
            ));
        }
        non_negative("teams.speed_kmh", self.teams.speed_kmh)?;
        non_negative("teams.member_radius_m", self.teams.member_radius_m)?;
        if self.teams.count > 0 && self.teams.member_radius_m >= self.mc_area.radius_m {
            return Err(field(
                "teams.member_radius_m",
                "must be below mc_area.radius_m",
            ));
        }
        if self.phases.count == 0 {
            return Err(field("phases.count", "must be at least 1"));
        }
        non_negative("phases.interval_s", self.phases.interval_s)?;
        Ok(())
    }

    fn validate_candidates(&self) -> Result<()> {
        let c = &self.candidates;
        for m in 0..3 {
            let g = c.grid(m);
            axis(&format!("candidates.uav{}.x_m", m + 1), &g.x_m)?;
            axis(&format!("candidates.uav{}.y_m", m + 1), &g.y_m)?;
        }
        axis("candidates.z_m", &c.z_m)?;
        for z in &c.z_m {
            if *z <= self.users.height_m {
                return Err(field(
                    "candidates.z_m",
                    "every height must exceed users.height_m",
                ));
            }
            if *z > MAX_UAV_HEIGHT_M {
                return Err(field(
                    "candidates.z_m",
                    &format!(
                        "height {z} m is above {MAX_UAV_HEIGHT_M} m, outside the UMa model \
                         (TR 36.777 UMa-AV is not implemented)"
                    ),
                ));
            }
        }
        non_negative("candidates.min_site_separation_m", c.min_site_separation_m)?;
        for m in 0..3 {
            if crate::layout::ground_points(self, m).is_empty() {
                return Err(field(
                    "candidates.min_site_separation_m",
                    &format!("the separation rule leaves UAV{} no candidate", m + 1),
                ));
            }
        }
        Ok(())
    }

    fn validate_propagation(&self) -> Result<()> {
        let p = &self.propagation;
        non_negative("propagation.sigma_los_db", p.sigma_los_db)?;
        non_negative("propagation.sigma_nlos_db", p.sigma_nlos_db)?;
        if p.shadow_fading && p.profile != Profile::Tr38901 {
            return Err(field(
                "propagation.shadow_fading",
                "shadow fading is part of profile \"38901\" only",
            ));
        }
        if self.antenna.mechanical_tilt && p.profile != Profile::Tr38901 {
            return Err(field(
                "antenna.mechanical_tilt",
                "mechanical tilt is an option of profile \"38901\" only",
            ));
        }
        Ok(())
    }

    fn validate_link(&self) -> Result<()> {
        let t = &self.tdd;
        for (name, v) in [
            ("tdd.dl1", t.dl1),
            ("tdd.dl2", t.dl2),
            ("tdd.ul1", t.ul1),
            ("tdd.ul2", t.ul2),
        ] {
            in_range(name, v, 0.0, 1.0)?;
        }
        let sum = t.dl1 + t.dl2 + t.ul1 + t.ul2;
        if (sum - 1.0).abs() > 1e-9 {
            return Err(field(
                "tdd",
                &format!("the four time fractions sum to {sum:.6}, not 1"),
            ));
        }
        finite("power_control.p0_dbm", self.power_control.p0_dbm)?;
        in_range("power_control.alpha", self.power_control.alpha, 0.0, 1.0)?;
        finite("link.drop_threshold_db", self.link.drop_threshold_db)?;
        for i in 0..2 {
            positive(
                &format!("link.truncated_attenuation[{i}]"),
                self.link.truncated_attenuation[i],
            )?;
            finite(
                &format!("link.truncated_sinr_min_db[{i}]"),
                self.link.truncated_sinr_min_db[i],
            )?;
            positive(
                &format!("link.truncated_max_bps_hz[{i}]"),
                self.link.truncated_max_bps_hz[i],
            )?;
        }
        let w = &self.reward;
        for (name, v) in [
            ("reward.drop", w.drop),
            ("reward.p5", w.p5),
            ("reward.p50", w.p50),
        ] {
            in_range(name, v, 0.0, 1.0)?;
        }
        let sum = w.drop + w.p5 + w.p50;
        if (sum - 1.0).abs() > 1e-9 {
            return Err(field(
                "reward",
                &format!("the weights sum to {sum:.6}, not 1"),
            ));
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

fn finite(name: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(field(name, &format!("must be a finite number, got {v}")))
    }
}

fn positive(name: &str, v: f64) -> Result<()> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(field(name, &format!("must be > 0, got {v}")))
    }
}

fn non_negative(name: &str, v: f64) -> Result<()> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(field(name, &format!("must be >= 0, got {v}")))
    }
}

fn in_range(name: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    finite(name, v)?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(field(name, &format!("must be in [{lo}, {hi}], got {v}")))
    }
}

fn axis(name: &str, values: &[f64]) -> Result<()> {
    if values.is_empty() {
        return Err(field(name, "must list at least one value"));
    }
    for v in values {
        finite(name, *v)?;
    }
    if values.windows(2).any(|w| w[1] <= w[0]) {
        return Err(field(name, "values must be strictly ascending"));
    }
    Ok(())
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
    fn hash_ignores_agents_but_not_model() {
        let p = Scenario::paper();
        let mut q = p.clone();
        q.agents.learning_rate *= 2.0;
        assert_eq!(p.model_hash(), q.model_hash());
        q.users.count += 1;
        assert_ne!(p.model_hash(), q.model_hash());
    }
}
