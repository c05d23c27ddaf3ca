//! The table of every model key (everything of a scenario but `[agents]`): unit, valid
//! range, why that range, meaning (`MODEL_KEYS`), the rules between keys (`RULES`, checked
//! in `validate.rs`) and the limits the ranges are made of. `keys` turns the table into the
//! per-key validation, the comments of `skyhaul scenario show` and docs/SCENARIO.md (a test
//! checks that file against `Scenario::reference_markdown`), so the three cannot drift apart.
//!
//! It imports only the engine (`keys`): the schema (`schema.rs`) takes `MAX_UAVS` from here.

use toml::Value;

use super::keys::{at_least, closed, number, open_closed, up_to, End, Key, Kind, Range, Rule};

/// Most UAV base stations a scenario can have (`candidates.uavs`). Per-UAV rows of a
/// placement are fixed-capacity arrays of this length (`layout::PerUav`), so that a
/// placement allocates nothing whatever its UAV count.
pub const MAX_UAVS: usize = 8;
/// Lowest UT height of the UMa model [m] (TR 38.901 Table 7.4.1-1: 1.5 ≤ h_UT ≤ 22.5 m).
pub const UMA_MIN_UT_HEIGHT_M: f64 = 1.5;
/// Highest UT height of the UMa model [m]; a UAV above it takes TR 36.777's UMa-AV
/// (SPEC.md 4.1).
pub const UMA_MAX_UT_HEIGHT_M: f64 = 22.5;
/// Highest UAV height [m]: the upper end of TR 36.777's UMa-AV (Table B-1) and of the
/// paper's Table II.
pub const MAX_UAV_HEIGHT_M: f64 = 300.0;
/// Largest 2-D distance of the UMa model [m] (TR 38.901 Table 7.4.1-1: d2D ≤ 5 km).
pub const UMA_MAX_D2D_M: f64 = 5000.0;
/// Largest ISD [m]: the layout's farthest point lies √(19/3)·ISD from the opposite outer
/// site (an outer vertex of one outer hexagon seen from the site across the layout), so
/// ISD ≤ 5 km / √(19/3) = 1986.8 m keeps every link within the UMa model; rounded down.
pub const MAX_ISD_M: f64 = 1980.0;

fn isd(v: &Value) -> Option<f64> {
    number(v, "layout.isd_m")
}

/// Inradius of a hexagonal cell: the users' distance to their site stays below it.
const HALF_ISD: End = End::Of("layout.isd_m/2", |v| isd(v).map(|d| d / 2.0));
/// Radius of the largest disc around the failed site inside the layout (its concave corners
/// lie 2·ISD/√3 from the centre).
const INSCRIBED: End = End::Of("2·layout.isd_m/√3", |v| {
    isd(v).map(|d| 2.0 * d / 3f64.sqrt())
});
const ISD: End = End::Of("layout.isd_m", isd);
const HEIGHT: Range = closed(UMA_MIN_UT_HEIGHT_M, UMA_MAX_UT_HEIGHT_M);
const UAV_HEIGHT: Range = open_closed(UMA_MIN_UT_HEIGHT_M, MAX_UAV_HEIGHT_M);
const BS_POWER: Range = closed(0.0, 60.0);
const TILT: Range = closed(-90.0, 90.0);
const FRACTION: Range = closed(0.0, 1.0);
const ANY: Range = Range { lo: None, hi: None };
/// One TDD frame of the dynamic traffic model: two 2 ms DDUD periods (SPEC.md 6) [s].
pub const TRAFFIC_FRAME_S: f64 = 4e-3;
/// Most arrivals a dynamic-traffic phase may draw (expected count), what its arrival list
/// holds in memory (8 bytes each).
pub const MAX_ARRIVALS: f64 = 1e7;

/// Every key of the model sections, in `scenario show` order.
pub const MODEL_KEYS: &[Key] = &[
    Key {
        path: "name",
        unit: "",
        kind: Kind::Text,
        why: "",
        meaning: "Free-form name, carried into the tables' metadata (not part of the model hash).",
    },
    Key {
        path: "seed",
        unit: "",
        kind: Kind::Int(at_least(0.0)),
        why: "",
        meaning: "Seed of every random draw: static users, team walks and members, shadow fading, agents.",
    },
    Key {
        path: "layout.isd_m",
        unit: "m",
        kind: Kind::Real(closed(200.0, MAX_ISD_M)),
        why: "38.901's smallest ISD; every link within UMa's 5 km",
        meaning: "Inter-site distance of the seven hexagonal sites.",
    },
    Key {
        path: "layout.sector_azimuths_deg",
        unit: "deg",
        kind: Kind::Fixed(3, closed(-360.0, 360.0)),
        why: "one per sector",
        meaning: "Boresight azimuths of the three sectors of every site, macro and UAV.",
    },
    Key {
        path: "layout.carrier_ghz",
        unit: "GHz",
        kind: Kind::Real(closed(0.5, 100.0)),
        why: "TR 38.901 validity",
        meaning: "Carrier frequency fc.",
    },
    Key {
        path: "layout.bandwidth_hz",
        unit: "Hz",
        kind: Kind::Real(closed(180e3, 2e9)),
        why: "one resource block to NR's widest channel",
        meaning: "System bandwidth W (reuse 1, every cell on the whole band).",
    },
    Key {
        path: "layout.noise_psd_dbm_hz",
        unit: "dBm/Hz",
        kind: Kind::Real(closed(-200.0, -150.0)),
        why: "thermal noise kT from 1 K to 10⁴ K",
        meaning: "Thermal noise density (−174 dBm/Hz at 290 K).",
    },
    Key {
        path: "layout.noise_figure_db",
        unit: "dB",
        kind: Kind::Real(closed(0.0, 30.0)),
        why: "a receiver adds noise, never removes it",
        meaning: "Noise figure of every receiver.",
    },
    Key {
        path: "macro_bs.height_m",
        unit: "m",
        kind: Kind::Real(closed(10.0, 50.0)),
        why: "UMa: 25 m nominal; its NLOS fit has no h_BS term",
        meaning: "Antenna height of the macro sites.",
    },
    Key {
        path: "macro_bs.power_dbm",
        unit: "dBm",
        kind: Kind::Real(BS_POWER),
        why: "1 mW to 1 kW per sector",
        meaning: "Transmit power per macro sector.",
    },
    Key {
        path: "macro_bs.downtilt_deg",
        unit: "deg",
        kind: Kind::Real(TILT),
        why: "zenith tilt 0° to 180°",
        meaning: "Electrical downtilt of the macro sectors (negative: uptilt).",
    },
    Key {
        path: "uav.power_dbm",
        unit: "dBm",
        kind: Kind::Real(BS_POWER),
        why: "1 mW to 1 kW per sector",
        meaning: "Access transmit power per UAV sector.",
    },
    Key {
        path: "uav.downtilt_deg",
        unit: "deg",
        kind: Kind::Real(TILT),
        why: "zenith tilt 0° to 180°",
        meaning: "Electrical downtilt of every UAV sector (90: straight down).",
    },
    Key {
        path: "uav.backhaul_max_power_dbm",
        unit: "dBm",
        kind: Kind::Real(BS_POWER),
        why: "1 mW to 1 kW",
        meaning: "Maximum UL backhaul transmit power of a UAV (fractional power control below it).",
    },
    Key {
        path: "uav.range_expansion_bias_db",
        unit: "dB",
        kind: Kind::Real(closed(-24.0, 24.0)),
        why: "TS 38.331 Q-OffsetRange",
        meaning: "Bias added to UAV cells' RSRP for association (cell range expansion).",
    },
    Key {
        path: "antenna.max_gain_dbi",
        unit: "dBi",
        kind: Kind::Real(closed(0.0, 30.0)),
        why: "element to large panel",
        meaning: "Maximum directional gain of a BS sector (38.901 Table 7.3-1: 8 dBi).",
    },
    Key {
        path: "antenna.beamwidth_deg",
        unit: "deg",
        kind: Kind::Real(open_closed(0.0, 360.0)),
        why: "a beam narrower than a full turn",
        meaning: "Vertical and horizontal 3 dB beamwidth (38.901: 65°).",
    },
    Key {
        path: "antenna.max_attenuation_db",
        unit: "dB",
        kind: Kind::Real(closed(0.0, 60.0)),
        why: "real front-to-back ratios",
        meaning: "Side-lobe level and front-to-back limit of the pattern (38.901: 30 dB).",
    },
    Key {
        path: "antenna.mechanical_tilt",
        unit: "",
        kind: Kind::Bool,
        why: "",
        meaning: "Profile `38901` only: tilt by mechanical rotation (38.901 eq. 7.1-7/8) instead of the electrical-tilt form.",
    },
    Key {
        path: "users.count",
        unit: "",
        kind: Kind::Int(at_least(1.0)),
        why: "the upper end is the memory limit",
        meaning: "Users in total, first responders included.",
    },
    Key {
        path: "users.height_m",
        unit: "m",
        kind: Kind::Real(HEIGHT),
        why: "UMa h_UT, TR 38.901 Table 7.4.1-1",
        meaning: "Antenna height of every user; below every UAV height (the UAV is the BS end of its access links).",
    },
    Key {
        path: "users.max_power_dbm",
        unit: "dBm",
        kind: Kind::Real(closed(-40.0, 33.0)),
        why: "NR UE minimum output to above power class 1",
        meaning: "Maximum UL transmit power of a user.",
    },
    Key {
        path: "users.min_site_distance_m",
        unit: "m",
        kind: Kind::Real(up_to(0.0, true, HALF_ISD, false)),
        why: "every cell keeps room for users",
        meaning: "Minimum 2-D distance of every user from every one of the seven macro sites.",
    },
    Key {
        path: "mc_area.radius_m",
        unit: "m",
        kind: Kind::Real(up_to(0.0, false, INSCRIBED, true)),
        why: "the MC disc inside the layout",
        meaning: "Radius of the mission-critical disc around the failed site.",
    },
    Key {
        path: "teams.count",
        unit: "",
        kind: Kind::Int(at_least(0.0)),
        why: "",
        meaning: "Number of first-responder teams (their members count in `users.count`).",
    },
    Key {
        path: "teams.size",
        unit: "",
        kind: Kind::Int(at_least(1.0)),
        why: "",
        meaning: "Members per team.",
    },
    Key {
        path: "teams.speed_kmh",
        unit: "km/h",
        kind: Kind::Real(closed(0.0, 200.0)),
        why: "standing to a road vehicle",
        meaning: "Speed of a team centre along its random waypoints (paper: 3).",
    },
    Key {
        path: "teams.member_radius_m",
        unit: "m",
        kind: Kind::Real(at_least(0.0)),
        why: "below mc_area.radius_m when there are teams",
        meaning: "Members stay within this distance of their team centre.",
    },
    Key {
        path: "phases.count",
        unit: "",
        kind: Kind::Int(closed(1.0, 1000.0)),
        why: "a table and a training stage each",
        meaning: "Number of phases: phase 0 trains, the others validate.",
    },
    Key {
        path: "phases.interval_s",
        unit: "s",
        kind: Kind::Real(closed(0.0, 86400.0)),
        why: "up to a day between snapshots",
        meaning: "Time between consecutive phases.",
    },
    Key {
        path: "candidates.z_m",
        unit: "m",
        kind: Kind::Ascending(UAV_HEIGHT),
        why: "UMa up to 22.5 m, TR 36.777 UMa-AV above",
        meaning: "Candidate heights of every UAV, each above `users.height_m`; above 22.5 m the UAV's links take TR 36.777's aerial model (SPEC.md 4.1).",
    },
    Key {
        path: "candidates.min_site_separation_m",
        unit: "m",
        kind: Kind::Real(up_to(0.0, true, ISD, true)),
        why: "farther excludes every point of the layout",
        meaning: "A ground point closer than this (2-D) to a surviving macro site is no candidate; 0 turns the rule off.",
    },
    Key {
        path: "candidates.uavs",
        unit: "",
        kind: Kind::Int(closed(1.0, MAX_UAVS as f64)),
        why: "one grid per UAV, `[candidates.uav1]` to `[candidates.uav8]`",
        meaning: "Number of UAVs; UAV N's grid is `[candidates.uavN]`.",
    },
    Key {
        path: UAV_X,
        unit: "m",
        kind: Kind::Ascending(ANY),
        why: "every point inside the layout",
        meaning: "UAV N's candidate x values (N = 1..`uavs`); UAV1..UAV3 default to the paper's grids (unless `points_m` is given), UAV4..UAV8 have none.",
    },
    Key {
        path: UAV_Y,
        unit: "m",
        kind: Kind::Ascending(ANY),
        why: "every point inside the layout",
        meaning: "UAV N's candidate y values.",
    },
    Key {
        path: UAV_POINTS,
        unit: "m",
        kind: Kind::Points(ANY),
        why: "every point inside the layout; instead of x_m and y_m",
        meaning: "Optional: UAV N's ground points as an explicit list, in index order, instead of the grid `x_m` × `y_m` (then neither is given); crossed with `z_m` and the downtilts like a grid.",
    },
    Key {
        path: UAV_TILT,
        unit: "deg",
        kind: Kind::Ascending(TILT),
        why: "zenith tilt 0° to 180°",
        meaning: "Optional: the sector downtilts UAV N tries at every point and height, a candidate axis (fastest); absent, `uav.downtilt_deg` only.",
    },
    Key {
        path: "propagation.profile",
        unit: "",
        kind: Kind::Choice(&["paper", "38901"]),
        why: "",
        meaning: "Path-loss profile: the paper's eqs. 1-5, or TR 38.901 UMa in full (SPEC.md 4).",
    },
    Key {
        path: "propagation.shadow_fading",
        unit: "",
        kind: Kind::Bool,
        why: "",
        meaning: "Log-normal shadow fading, one draw per link and phase (profile `38901` only).",
    },
    Key {
        path: "propagation.sigma_los_db",
        unit: "dB",
        kind: Kind::Real(closed(0.0, 20.0)),
        why: "38.901's σ_SF are 4 to 8.2 dB",
        meaning: "Shadow-fading standard deviation in LOS (UMa: 4 dB).",
    },
    Key {
        path: "propagation.sigma_nlos_db",
        unit: "dB",
        kind: Kind::Real(closed(0.0, 20.0)),
        why: "38.901's σ_SF are 4 to 8.2 dB",
        meaning: "Shadow-fading standard deviation in NLOS (UMa: 6 dB).",
    },
    Key {
        path: "propagation.uav_access",
        unit: "",
        kind: Kind::Choice(&["36777", "a2g"]),
        why: "",
        meaning: "Model of the UAV ↔ user links: the profile's up to 22.5 m and TR 36.777 UMa-AV above, or Al-Hourani's air-to-ground model at every height (SPEC.md 4.1).",
    },
    Key {
        path: "propagation.a2g_environment",
        unit: "",
        kind: Kind::Choice(&["suburban", "urban", "dense_urban", "highrise_urban"]),
        why: "",
        meaning: "Environment of the `a2g` access model: its S-curve (a, b) and excess losses η_LOS, η_NLOS.",
    },
    Key {
        path: "tdd.dl1",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "a time fraction; the four sum to 1",
        meaning: "Time fraction of case DL1 (macros → users and UAV backhaul).",
    },
    Key {
        path: "tdd.dl2",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "a time fraction; the four sum to 1",
        meaning: "Time fraction of case DL2 (macros and UAVs → users).",
    },
    Key {
        path: "tdd.ul1",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "a time fraction; the four sum to 1",
        meaning: "Time fraction of case UL1 (macro users → macros, UAVs → donors).",
    },
    Key {
        path: "tdd.ul2",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "a time fraction; the four sum to 1",
        meaning: "Time fraction of case UL2 (every user → its own cell).",
    },
    Key {
        path: "power_control.p0_dbm",
        unit: "dBm",
        kind: Kind::Real(closed(-202.0, 24.0)),
        why: "TS 38.331 p0-NominalPUSCH",
        meaning: "Target received power P0 of open-loop fractional UL power control.",
    },
    Key {
        path: "power_control.alpha",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "TS 38.213: no to full compensation",
        meaning: "Path-loss compensation factor α.",
    },
    Key {
        path: "link.drop_threshold_db",
        unit: "dB",
        kind: Kind::Real(closed(-30.0, 30.0)),
        why: "past NR's lowest and highest MCS",
        meaning: "Υmin: a user whose access or backhaul SINR is below it is dropped.",
    },
    Key {
        path: "link.rate",
        unit: "",
        kind: Kind::Choice(&["shannon", "truncated"]),
        why: "",
        meaning: "Spectral efficiency: log2(1 + SINR) (eq. 7), or truncated Shannon (TR 36.942 A.2).",
    },
    Key {
        path: "link.truncated_attenuation",
        unit: "",
        kind: Kind::Fixed(2, open_closed(0.0, 1.0)),
        why: "DL, UL; a share of Shannon",
        meaning: "Truncated Shannon: attenuation α (36.942: 0.6 DL, 0.4 UL).",
    },
    Key {
        path: "link.truncated_sinr_min_db",
        unit: "dB",
        kind: Kind::Fixed(2, closed(-30.0, 30.0)),
        why: "DL, UL; as link.drop_threshold_db",
        meaning: "Truncated Shannon: SINR below which the rate is 0 (36.942: −10 dB).",
    },
    Key {
        path: "link.truncated_max_bps_hz",
        unit: "bit/s/Hz",
        kind: Kind::Fixed(2, open_closed(0.0, 10.0)),
        why: "DL, UL; 1024QAM's 9.26 per layer",
        meaning: "Truncated Shannon: maximum efficiency (36.942: 4.4 DL, 2.0 UL).",
    },
    Key {
        path: "reward.drop",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "a weight; the three sum to 1",
        meaning: "ω1 of eq. 9, on the drop rates.",
    },
    Key {
        path: "reward.p5",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "a weight; the three sum to 1",
        meaning: "ω2 of eq. 9, on the 5th-percentile throughputs.",
    },
    Key {
        path: "reward.p50",
        unit: "",
        kind: Kind::Real(FRACTION),
        why: "a weight; the three sum to 1",
        meaning: "ω3 of eq. 9, on the median throughputs.",
    },
    Key {
        path: "traffic.model",
        unit: "",
        kind: Kind::Choice(&["full_buffer", "dynamic"]),
        why: "",
        meaning: "Traffic of the tables: every user transmitting all the time (SPEC.md 6-8), or the paper's arrivals of finite files simulated slot by slot on either backend (docs/TRAFFIC.md). The other `traffic` keys are read only with `dynamic`.",
    },
    Key {
        path: "traffic.arrival_rate_per_s",
        unit: "1/s",
        kind: Kind::Real(open_closed(0.0, 1e12)),
        why: "any positive rate; per user and slot it is a probability 1 − e^(−rate·slot/users)",
        meaning: "Session arrivals over the whole area (the paper's 270 users/s); each arrival brings one DL and one UL file.",
    },
    Key {
        path: "traffic.file_dl_bytes",
        unit: "bytes",
        kind: Kind::Int(closed(1.0, 1e10)),
        why: "one byte to 10 GB",
        meaning: "File each arrival downloads (the paper gives none: 3GPP FTP model 1, TR 36.814 Table A.2.1.3.1-1, 0.5 MB).",
    },
    Key {
        path: "traffic.file_ul_bytes",
        unit: "bytes",
        kind: Kind::Int(closed(1.0, 1e10)),
        why: "one byte to 10 GB",
        meaning: "File each arrival uploads (FTP model 1's 0.5 MB, as DL).",
    },
    Key {
        path: "traffic.duration_s",
        unit: "s",
        kind: Kind::Real(closed(TRAFFIC_FRAME_S, 60.0)),
        why: "at least one 8-slot TDD frame (4 ms), at most a minute of slots per placement",
        meaning: "Simulated time per placement and phase (the paper's 2 s): ⌈duration / 0.5 ms⌉ slots.",
    },
    Key {
        path: "traffic.arrival_stream",
        unit: "",
        kind: Kind::Int(closed(0.0, 4294967295.0)),
        why: "a 32-bit stream number",
        meaning: "Which arrival sequence of the scenario's seed the tables use (named stream `arrivals` with the phase and this number); every placement of a phase sees the same one.",
    },
    Key {
        path: "traffic.seeds",
        unit: "",
        kind: Kind::Int(closed(1.0, 64.0)),
        why: "1 to 64 arrival sequences; each one multiplies the table's work",
        meaning: "Arrival sequences per phase, streams `arrival_stream` to `arrival_stream` + seeds − 1: every placement is simulated under each, its KPIs are their mean, and each phase's JSON gives the Opt's reward under every sequence (docs/TRAFFIC.md §T9). `skyhaul table --traffic-seeds N` sets it.",
    },
];

/// Most roaming-disc radii a team centre walks by the last phase: a waypoint leg is 0.905
/// radii on average, so this keeps the walk near 1 100 legs, far below the step cap of
/// `mobility::team_centre`; past a few legs the position is already independent of the
/// start, so a longer walk adds nothing but work.
pub const MAX_WALK_RADII: f64 = 1000.0;

/// The rules between the model's keys, in the order `validate.rs` checks them.
pub const RULES: &[Rule] = &[
    Rule {
        field: "teams.count",
        rule: "teams.count × teams.size ≤ users.count",
    },
    Rule {
        field: "teams.member_radius_m",
        rule: "teams.member_radius_m < mc_area.radius_m when teams.count > 0 (members stay in the MC disc)",
    },
    Rule {
        field: "teams.speed_kmh",
        rule: "a team centre walks at most 1000 roaming radii by the last phase: teams.speed_kmh / 3.6 × phases.interval_s × (phases.count − 1) ≤ 1000 × (mc_area.radius_m − teams.member_radius_m) when teams.count > 0",
    },
    Rule {
        field: "candidates.z_m",
        rule: "users.height_m < every candidates.z_m (SPEC.md 4.1: the UAV is the aerial end of its access links)",
    },
    Rule {
        field: "candidates.uavN",
        rule: "every grid point (x, y) of candidates.uavN lies inside the layout (the seven hexagons of inradius layout.isd_m/2)",
    },
    Rule {
        field: "candidates.min_site_separation_m",
        rule: "the separation rule leaves every UAV at least one candidate",
    },
    Rule {
        field: "propagation.shadow_fading",
        rule: "shadow fading only with profile \"38901\"",
    },
    Rule {
        field: "antenna.mechanical_tilt",
        rule: "mechanical tilt only with profile \"38901\"",
    },
    Rule {
        field: "tdd",
        rule: "tdd.dl1 + tdd.dl2 + tdd.ul1 + tdd.ul2 = 1 (within 1e-9)",
    },
    Rule {
        field: "reward",
        rule: "reward.drop + reward.p5 + reward.p50 = 1 (within 1e-9)",
    },
    Rule {
        field: "traffic.model",
        rule: "`dynamic` simulates the DDUD slots of SPEC.md 6, so [tdd] must be their fractions 3/8, 3/8, 1/8, 1/8",
    },
    Rule {
        field: "traffic.arrival_rate_per_s",
        rule: "with `dynamic`, the expected arrivals traffic.seeds × users.count × slots × (1 − e^(−rate·0.5 ms/users.count)) ≤ 10^7 per phase",
    },
];

/// The keys of every UAV's grid: `candidates.uav1.x_m` and the others are this key with
/// `N` replaced by the UAV's number (`keys::key`).
pub const UAV_X: &str = "candidates.uavN.x_m";
pub const UAV_Y: &str = "candidates.uavN.y_m";
pub const UAV_TILT: &str = "candidates.uavN.downtilt_deg";
pub const UAV_POINTS: &str = "candidates.uavN.points_m";
