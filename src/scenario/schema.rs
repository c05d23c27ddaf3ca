//! The scenario's schema: every section of SPEC.md as a struct, and its `Default`, which is
//! the built-in `paper` scenario (exactly SPEC.md's defaults). Pure data: loading, hashing
//! and validation live in `scenario` (mod.rs) and `scenario::validate`; every key's unit and
//! valid range in `scenario::model_keys` and `scenario::agent_keys` (docs/SCENARIO.md).

use glam::DVec2;
use serde::{de::Error as _, Deserialize, Deserializer, Serialize};

use super::agents::AgentSettings;
/// Most UAV base stations a scenario can have, defined with the range of `candidates.uavs`
/// that it bounds.
pub use super::model_keys::MAX_UAVS;

/// The paper's UAV count (SPEC.md 1), the default of `candidates.uavs`.
pub const PAPER_UAVS: usize = 3;

/// A fixed-length list as a file gives it: exactly `N` values, else an error naming the
/// expected length (serde's own arrays would drop extra items without a word).
fn exactly<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| D::Error::invalid_length(n, &format!("exactly {N} values").as_str()))
}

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
    /// Traffic model (docs/TRAFFIC.md). Written only when it is not the default full
    /// buffer, so that every full-buffer scenario keeps its serialised text and model hash.
    #[serde(skip_serializing_if = "Traffic::is_default")]
    pub traffic: Traffic,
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
    #[serde(deserialize_with = "exactly")]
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

/// One UAV's candidate ground points (SPEC.md 3, Table I): a grid (`x_m` × `y_m`) or an
/// explicit list (`points_m`), never both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CandidateGrid {
    /// Candidate x values [m], ascending (empty where `points_m` gives the points; not
    /// written then).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub x_m: Vec<f64>,
    /// Candidate y values [m], ascending (empty like `x_m`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub y_m: Vec<f64>,
    /// An explicit list of ground points (x, y) [m] instead of the grid, in index order.
    /// None: the grid (and no key written, so a grid scenario keeps its model hash).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points_m: Option<Vec<[f64; 2]>>,
    /// The sector downtilts this UAV tries at every point and height [deg], ascending: a
    /// candidate axis (fastest). None: `uav.downtilt_deg` only, no axis (and no key written,
    /// so a scenario without it keeps its model hash).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub downtilt_deg: Option<Vec<f64>>,
}

/// UAV candidate positions (SPEC.md 3): `uavs` UAVs (1..=8, the paper's 3 by default),
/// UAV N's grid in `[candidates.uavN]`. A file may give any part of it: UAV1..UAV3's axes
/// default one by one to the `paper` grid of that UAV; UAV4..UAV8 have no default.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, from = "PartialCandidates")]
pub struct Candidates {
    /// The UAV count as the file gives it (`validate` checks it against 1..=8 and `grids`).
    pub count: usize,
    /// Each UAV's grid, UAV1 first: one per UAV the file sets up (`count`, or more when the
    /// file names a UAV beyond it, which `validate` refuses).
    pub grids: Vec<CandidateGrid>,
    /// Candidate heights of every UAV [m], ascending.
    pub z_m: Vec<f64>,
    /// A ground point closer than this (2-D) to a surviving macro site is excluded [m];
    /// 0 turns the rule off.
    pub min_site_separation_m: f64,
}

/// `[candidates]` as written: `uavs` only when it is not the paper's count, so that the
/// paper's serialised text (and the model hash of every three-UAV scenario) does not depend
/// on the key's existence; then `uav1..uavN`, the heights and the separation.
impl Serialize for Candidates {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(None)?;
        if self.count != PAPER_UAVS {
            map.serialize_entry("uavs", &self.count)?;
        }
        for (m, g) in self.grids.iter().enumerate() {
            map.serialize_entry(&format!("uav{}", m + 1), g)?;
        }
        map.serialize_entry("z_m", &self.z_m)?;
        map.serialize_entry("min_site_separation_m", &self.min_site_separation_m)?;
        map.end()
    }
}

/// `Candidates` as a file gives it: every key optional; `uav1..uav8` are the keys a file
/// may name (`uav9` is an unknown field).
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct PartialCandidates {
    uavs: Option<usize>,
    uav1: Option<PartialGrid>,
    uav2: Option<PartialGrid>,
    uav3: Option<PartialGrid>,
    uav4: Option<PartialGrid>,
    uav5: Option<PartialGrid>,
    uav6: Option<PartialGrid>,
    uav7: Option<PartialGrid>,
    uav8: Option<PartialGrid>,
    z_m: Option<Vec<f64>>,
    min_site_separation_m: Option<f64>,
}

/// `CandidateGrid` as a file gives it.
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct PartialGrid {
    x_m: Option<Vec<f64>>,
    y_m: Option<Vec<f64>>,
    #[serde(deserialize_with = "pairs")]
    points_m: Option<Vec<[f64; 2]>>,
    downtilt_deg: Option<Vec<f64>>,
}

/// A list of [x, y] points, each exactly two numbers (a longer list is refused, not cut).
fn pairs<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<Vec<[f64; 2]>>, D::Error> {
    let lists = Vec::<Vec<f64>>::deserialize(d)?;
    let pair = |(i, p): (usize, Vec<f64>)| match p.as_slice() {
        &[x, y] => Ok([x, y]),
        _ => Err(D::Error::custom(format!(
            "point {} has {} values, not 2",
            i + 1,
            p.len()
        ))),
    };
    lists
        .into_iter()
        .enumerate()
        .map(pair)
        .collect::<Result<_, _>>()
        .map(Some)
}

impl From<PartialCandidates> for Candidates {
    fn from(p: PartialCandidates) -> Self {
        let d = Candidates::default();
        let given = [
            p.uav1, p.uav2, p.uav3, p.uav4, p.uav5, p.uav6, p.uav7, p.uav8,
        ];
        let count = p.uavs.unwrap_or(PAPER_UAVS);
        // Every UAV up to the count and any the file names beyond it (refused by
        // `validate`, naming it); a count beyond the eight keys is refused there too.
        let last_given = given.iter().rposition(Option::is_some).map_or(0, |m| m + 1);
        let n = count.min(given.len()).max(last_given);
        let grids = given
            .into_iter()
            .take(n)
            .enumerate()
            .map(|(m, g)| {
                let g = g.unwrap_or_default();
                // A point list replaces the paper's grid: its axes are not defaulted (an
                // axis given beside the list is refused by `validate`).
                let d = match (&g.points_m, d.grids.get(m)) {
                    (None, Some(d)) => d.clone(),
                    _ => CandidateGrid::empty(),
                };
                CandidateGrid {
                    x_m: g.x_m.unwrap_or(d.x_m),
                    y_m: g.y_m.unwrap_or(d.y_m),
                    points_m: g.points_m,
                    downtilt_deg: g.downtilt_deg,
                }
            })
            .collect();
        Candidates {
            count,
            grids,
            z_m: p.z_m.unwrap_or(d.z_m),
            min_site_separation_m: p.min_site_separation_m.unwrap_or(d.min_site_separation_m),
        }
    }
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
    /// Path-loss model of the UAV ↔ user links (SPEC.md 4.1). Not written when it is the
    /// default, so that every scenario without it keeps its text and model hash.
    #[serde(skip_serializing_if = "UavAccess::is_default")]
    pub uav_access: UavAccess,
    /// Environment of the `a2g` access model (SPEC.md 4.1); not written when default.
    #[serde(skip_serializing_if = "A2gEnvironment::is_default")]
    pub a2g_environment: A2gEnvironment,
}

/// Path-loss model of the UAV ↔ user links (SPEC.md 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum UavAccess {
    /// The profile's model up to 22.5 m, TR 36.777 Annex B UMa-AV above.
    #[default]
    #[serde(rename = "36777")]
    Tr36777,
    /// Al-Hourani et al. 2014's air-to-ground model at every height.
    #[serde(rename = "a2g")]
    A2g,
}

impl UavAccess {
    pub fn is_default(&self) -> bool {
        *self == UavAccess::default()
    }
}

/// Environment of the `a2g` model: the (a, b, η_LOS, η_NLOS) of Al-Hourani et al. 2014.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum A2gEnvironment {
    Suburban,
    #[default]
    Urban,
    DenseUrban,
    HighriseUrban,
}

impl A2gEnvironment {
    pub fn is_default(&self) -> bool {
        *self == A2gEnvironment::default()
    }

    /// The environment's S-curve parameters a, b [-] and excess losses η_LOS, η_NLOS [dB]
    /// (SPEC.md 4.1).
    pub fn params(self) -> [f64; 4] {
        match self {
            A2gEnvironment::Suburban => [4.88, 0.43, 0.1, 21.0],
            A2gEnvironment::Urban => [9.61, 0.16, 1.0, 20.0],
            A2gEnvironment::DenseUrban => [12.08, 0.11, 1.6, 23.0],
            A2gEnvironment::HighriseUrban => [27.23, 0.08, 2.3, 34.0],
        }
    }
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
    #[serde(deserialize_with = "exactly")]
    pub truncated_attenuation: [f64; 2],
    /// Truncated Shannon: SINR below which the rate is 0 (DL, UL) [dB].
    #[serde(deserialize_with = "exactly")]
    pub truncated_sinr_min_db: [f64; 2],
    /// Truncated Shannon: maximum efficiency (DL, UL) [bit/s/Hz].
    #[serde(deserialize_with = "exactly")]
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

/// Which traffic a table assumes (docs/TRAFFIC.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrafficModel {
    /// Every user transmits all the time (SPEC.md 6-8).
    #[serde(rename = "full_buffer")]
    FullBuffer,
    /// Arrivals, finite files and load-dependent interference, slot by slot
    /// (docs/TRAFFIC.md).
    #[serde(rename = "dynamic")]
    Dynamic,
}

/// The traffic model and the dynamic model's settings (docs/TRAFFIC.md); the settings are
/// read only with `model = "dynamic"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Traffic {
    pub model: TrafficModel,
    /// Session arrivals over the whole area [1/s] (the paper's 270 users/s).
    pub arrival_rate_per_s: f64,
    /// File each arrival downloads [bytes] (3GPP FTP model 1: 0.5 MB).
    pub file_dl_bytes: u64,
    /// File each arrival uploads [bytes].
    pub file_ul_bytes: u64,
    /// Simulated time per placement [s] (the paper's 2 s).
    pub duration_s: f64,
    /// Which arrival sequence of the scenario's seed: stream `arrivals` with the phase and
    /// this number as its words.
    pub arrival_stream: u64,
    /// Arrival sequences per phase (docs/TRAFFIC.md §T9): sequence i from stream
    /// `arrival_stream` + i; each placement's KPIs are their mean. Not written when 1, so a
    /// one-sequence scenario keeps its text and hash.
    #[serde(skip_serializing_if = "is_one")]
    pub seeds: u64,
}

fn is_one(n: &u64) -> bool {
    *n == 1
}

/// Length of one TDD slot [s]: SPEC.md 6's DDUD pattern has a 2 ms period of four slots.
pub const TDD_SLOT_S: f64 = 2e-3 / 4.0;

impl Traffic {
    /// Slots the dynamic model simulates per placement: ⌈duration_s / TDD_SLOT_S⌉ (a
    /// hair's rounding below a whole slot is not a slot more).
    pub fn slots(&self) -> usize {
        (self.duration_s / TDD_SLOT_S - 1e-9).ceil().max(1.0) as usize
    }

    /// A user's arrival probability per slot: 1 − e^(−λ·T/N) for rate λ over `users` users
    /// (each user's Poisson process of rate λ/N, discretised to slots).
    pub fn arrival_probability(&self, users: usize) -> f64 {
        -(-self.arrival_rate_per_s * TDD_SLOT_S / users.max(1) as f64).exp_m1()
    }

    /// Expected arrivals per phase and sequence with `users` users: users × slots ×
    /// probability.
    pub fn expected_arrivals(&self, users: usize) -> f64 {
        users as f64 * self.slots() as f64 * self.arrival_probability(users)
    }

    /// Whether this is the default section (full buffer, default settings): then it is
    /// not written.
    pub fn is_default(&self) -> bool {
        *self == Traffic::default()
    }

    /// Whether tables simulate the dynamic model.
    pub fn is_dynamic(&self) -> bool {
        self.model == TrafficModel::Dynamic
    }
}

impl Default for Traffic {
    fn default() -> Self {
        Traffic {
            model: TrafficModel::FullBuffer,
            arrival_rate_per_s: 270.0,
            file_dl_bytes: 500_000,
            file_ul_bytes: 500_000,
            duration_s: 2.0,
            arrival_stream: 0,
            seeds: 1,
        }
    }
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
            traffic: Traffic::default(),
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
        let grid = |x_m: &[f64], y_m: &[f64]| CandidateGrid {
            x_m: x_m.to_vec(),
            y_m: y_m.to_vec(),
            points_m: None,
            downtilt_deg: None,
        };
        Candidates {
            count: PAPER_UAVS,
            grids: vec![
                grid(&[85.0, 257.0, 428.0, 600.0], &[-514.0, -342.0, -171.0, 0.0]),
                grid(
                    &[-600.0, -428.0, -257.0, -85.0],
                    &[-514.0, -342.0, -171.0, 0.0],
                ),
                grid(
                    &[-428.0, -257.0, -85.0, 85.0, 257.0, 428.0],
                    &[171.0, 342.0, 514.0],
                ),
            ],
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
            uav_access: UavAccess::Tr36777,
            a2g_environment: A2gEnvironment::Urban,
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

impl CandidateGrid {
    /// No points at all (UAV4..UAV8 before a file gives them some).
    pub fn empty() -> Self {
        CandidateGrid {
            x_m: Vec::new(),
            y_m: Vec::new(),
            points_m: None,
            downtilt_deg: None,
        }
    }

    /// Every ground point before the separation rule, in index order, each with its grid
    /// indices (ix, iy): x slowest then y for a grid; (i, 0) for the i-th listed point.
    pub fn ground(&self) -> Vec<(usize, usize, DVec2)> {
        match &self.points_m {
            Some(pts) => pts
                .iter()
                .enumerate()
                .map(|(i, &[x, y])| (i, 0, DVec2::new(x, y)))
                .collect(),
            None => (self.x_m.iter().enumerate())
                .flat_map(|(ix, &x)| {
                    let row = self.y_m.iter().enumerate();
                    row.map(move |(iy, &y)| (ix, iy, DVec2::new(x, y)))
                })
                .collect(),
        }
    }

    /// Number of ground points before the separation rule.
    pub fn ground_len(&self) -> usize {
        self.points_m
            .as_ref()
            .map_or(self.x_m.len() * self.y_m.len(), Vec::len)
    }
}

impl Candidates {
    /// Whether some UAV's ground points are an explicit list.
    pub fn has_point_lists(&self) -> bool {
        self.grids.iter().any(|g| g.points_m.is_some())
    }

    /// The grid of UAV `m` (0-based).
    pub fn grid(&self, m: usize) -> &CandidateGrid {
        &self.grids[m]
    }

    /// The downtilts UAV `m` tries [deg]: its grid's, else the one of `uav.downtilt_deg`.
    pub fn tilts(&self, m: usize, uav_downtilt_deg: f64) -> Vec<f64> {
        self.grids[m]
            .downtilt_deg
            .clone()
            .unwrap_or_else(|| vec![uav_downtilt_deg])
    }

    /// Whether some UAV has a downtilt axis.
    pub fn has_tilts(&self) -> bool {
        self.grids.iter().any(|g| g.downtilt_deg.is_some())
    }

    /// Number of UAVs (validated: 1..=`MAX_UAVS`, one grid each).
    pub fn uavs(&self) -> usize {
        self.grids.len()
    }
}
