//! The table of every scenario key: unit, valid range, why that range, meaning. This one
//! table drives the per-key validation (`Scenario::validate`), the comment next to each key
//! of `skyhaul scenario show`, and the reference docs/SCENARIO.md (a test checks that file
//! against `reference_markdown`, so the three cannot drift apart). Rules that tie several
//! keys together are in `RULES` (checked in `validate.rs`).
//!
//! Keys are looked up by their dotted TOML path in the scenario serialised as a
//! `toml::Value`, so the table names exactly what a file writes.

use toml::Value;

use super::schema::MAX_UAVS;
use crate::error::{Error, Result};

/// Lowest UT height of the UMa model [m] (TR 38.901 Table 7.4.1-1: 1.5 ≤ h_UT ≤ 22.5 m).
pub const UMA_MIN_UT_HEIGHT_M: f64 = 1.5;
/// Highest UT height of the UMa model [m]; above it TR 36.777's UMa-AV would be needed.
pub const UMA_MAX_UT_HEIGHT_M: f64 = 22.5;
/// Largest 2-D distance of the UMa model [m] (TR 38.901 Table 7.4.1-1: d2D ≤ 5 km).
pub const UMA_MAX_D2D_M: f64 = 5000.0;
/// Largest ISD [m]: the layout's farthest point lies √(19/3)·ISD from the opposite outer
/// site (an outer vertex of one outer hexagon seen from the site across the layout), so
/// ISD ≤ 5 km / √(19/3) = 1986.8 m keeps every link within the UMa model; rounded down.
pub const MAX_ISD_M: f64 = 1980.0;

/// One end of a numeric range.
#[derive(Debug, Clone, Copy)]
pub enum End {
    /// A fixed number.
    Num(f64),
    /// A value derived from other keys: the formula as the documentation writes it, and its
    /// value on a serialised scenario (None when the keys it reads are absent).
    Of(&'static str, fn(&Value) -> Option<f64>),
}

/// One end of a range and whether it belongs to it.
#[derive(Debug, Clone, Copy)]
pub struct Bound {
    pub end: End,
    pub closed: bool,
}

/// A range of numbers; a missing end is unbounded (beyond being finite).
#[derive(Debug, Clone, Copy)]
pub struct Range {
    pub lo: Option<Bound>,
    pub hi: Option<Bound>,
}

/// What a key holds.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// A finite float in the range.
    Real(Range),
    /// An integer in the range.
    Int(Range),
    /// Exactly `n` floats, each in the range.
    Fixed(usize, Range),
    /// At least one float, strictly ascending, each in the range.
    Ascending(Range),
    /// At least one integer, each in the range.
    Ints(Range),
    /// At least one point [x, y], each coordinate in the range, no point twice.
    Points(Range),
    Bool,
    /// One of these strings.
    Choice(&'static [&'static str]),
    /// Any text.
    Text,
}

/// One key of a scenario file.
#[derive(Debug, Clone, Copy)]
pub struct Key {
    /// Dotted TOML path, e.g. `layout.carrier_ghz`.
    pub path: &'static str,
    /// Unit ("" for a number without one).
    pub unit: &'static str,
    pub kind: Kind,
    /// Why the range is what it is (short: it goes into `scenario show`'s comments and into
    /// the error message).
    pub why: &'static str,
    /// What the key means (docs/SCENARIO.md).
    pub meaning: &'static str,
}

/// A rule between keys, checked in `validate.rs`; `field` is the key its error names.
#[derive(Debug, Clone, Copy)]
pub struct Rule {
    pub field: &'static str,
    pub rule: &'static str,
}

/// `[lo, hi]`.
pub const fn closed(lo: f64, hi: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: true,
        }),
        hi: Some(Bound {
            end: End::Num(hi),
            closed: true,
        }),
    }
}

/// `(lo, hi]`.
pub const fn open_closed(lo: f64, hi: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: false,
        }),
        hi: Some(Bound {
            end: End::Num(hi),
            closed: true,
        }),
    }
}

/// `[lo, hi)`.
pub const fn closed_open(lo: f64, hi: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: true,
        }),
        hi: Some(Bound {
            end: End::Num(hi),
            closed: false,
        }),
    }
}

/// `≥ lo`.
pub const fn at_least(lo: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: true,
        }),
        hi: None,
    }
}

/// `> lo`.
pub const fn above(lo: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: false,
        }),
        hi: None,
    }
}

/// `[lo, derived]` or `[lo, derived)`.
pub const fn up_to(lo: f64, lo_closed: bool, hi: End, hi_closed: bool) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: lo_closed,
        }),
        hi: Some(Bound {
            end: hi,
            closed: hi_closed,
        }),
    }
}

/// The value at a dotted path.
pub fn lookup<'a>(root: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(root, |v, k| v.get(k))
}

/// The number at a dotted path (integers as f64).
pub fn number(root: &Value, path: &str) -> Option<f64> {
    as_num(lookup(root, path)?)
}

impl End {
    /// The number, on the scenario `root` for a derived end.
    pub fn value(&self, root: &Value) -> Option<f64> {
        match self {
            End::Num(x) => Some(*x),
            End::Of(_, f) => f(root),
        }
    }

    /// As text: the number, or the formula with its value on `root` when there is one.
    fn text(&self, root: Option<&Value>) -> String {
        match self {
            End::Num(x) => fmt_num(*x),
            End::Of(formula, f) => match root.and_then(f) {
                Some(v) => format!("{formula} = {}", fmt_num(v)),
                None => formula.to_string(),
            },
        }
    }
}

/// A number as short as it reads well: integers without a fraction (from 10⁵ on as `2e9`),
/// others to 4 decimals at most.
pub fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() >= 1e5 {
        format!("{x:e}")
    } else if x == x.trunc() {
        format!("{x}")
    } else if x.abs() >= 1e-3 {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:e}")
    }
}

impl Range {
    /// Whether `x` lies in the range (None: a derived end could not be evaluated, which
    /// only happens on a document that lacks the keys it reads; then that end is skipped).
    pub fn contains(&self, x: f64, root: &Value) -> bool {
        if !x.is_finite() {
            return false;
        }
        let lo_ok = self.lo.is_none_or(|b| match b.end.value(root) {
            Some(v) if b.closed => x >= v,
            Some(v) => x > v,
            None => true,
        });
        let hi_ok = self.hi.is_none_or(|b| match b.end.value(root) {
            Some(v) if b.closed => x <= v,
            Some(v) => x < v,
            None => true,
        });
        lo_ok && hi_ok
    }

    /// As text: `[0.5, 100]`, `(0, 1]`, `≥ 1`, `> 0`; derived ends with their value on
    /// `root` when given.
    pub fn text(&self, root: Option<&Value>) -> String {
        match (self.lo, self.hi) {
            (Some(lo), Some(hi)) => format!(
                "{}{}, {}{}",
                if lo.closed { "[" } else { "(" },
                lo.end.text(root),
                hi.end.text(root),
                if hi.closed { "]" } else { ")" }
            ),
            (Some(lo), None) => format!(
                "{} {}",
                if lo.closed { "≥" } else { ">" },
                lo.end.text(root)
            ),
            (None, Some(hi)) => format!(
                "{} {}",
                if hi.closed { "≤" } else { "<" },
                hi.end.text(root)
            ),
            (None, None) => "finite".to_string(),
        }
    }
}

impl Kind {
    /// The valid values as text (without the unit).
    pub fn text(&self, root: Option<&Value>) -> String {
        match self {
            Kind::Real(r) => r.text(root),
            Kind::Int(r) => format!("integer {}", r.text(root)),
            Kind::Fixed(n, r) => format!("exactly {n} values, each {}", r.text(root)),
            Kind::Ascending(r) => format!("≥ 1 values, ascending, each {}", r.text(root)),
            Kind::Ints(r) => format!("≥ 1 integers, each {}", r.text(root)),
            Kind::Points(r) => format!(
                "≥ 1 points [x, y] without repeats, each coordinate {}",
                r.text(root)
            ),
            Kind::Bool => "true or false".to_string(),
            Kind::Choice(c) => c
                .iter()
                .map(|s| format!("\"{s}\""))
                .collect::<Vec<_>>()
                .join(" or "),
            Kind::Text => "any text".to_string(),
        }
    }
}

impl Key {
    /// The valid values with the unit and the reason, as an error message or a comment
    /// gives them, derived ends evaluated on `root`.
    pub fn valid(&self, root: Option<&Value>) -> String {
        let mut s = self.kind.text(root);
        if !self.unit.is_empty() {
            s = format!("{s} {}", self.unit);
        }
        if !self.why.is_empty() {
            s = format!("{s} ({})", self.why);
        }
        s
    }

    fn refuse(&self, got: String, root: &Value) -> Error {
        Error::Field {
            field: self.path.to_string(),
            problem: format!("{got}; valid: {}", self.valid(Some(root))),
        }
    }

    fn check_number(&self, x: f64, r: &Range, what: &str, root: &Value) -> Result<()> {
        if r.contains(x, root) {
            Ok(())
        } else if x.is_finite() {
            Err(self.refuse(format!("{what}{x} is out of range"), root))
        } else {
            Err(self.refuse(format!("{what}{x} is not a finite number"), root))
        }
    }

    /// Checks the value `v` of this key, other keys' values read from `root`.
    pub fn check(&self, v: &Value, root: &Value) -> Result<()> {
        match self.kind {
            Kind::Real(r) | Kind::Int(r) => match as_num(v) {
                Some(x) => self.check_number(x, &r, "", root),
                None => Err(self.refuse(format!("got {v}"), root)),
            },
            Kind::Fixed(n, r) => {
                let xs = self.items(v, root)?;
                if xs.len() != n {
                    return Err(self.refuse(format!("got {} values", xs.len()), root));
                }
                self.check_items(&xs, &r, false, root)
            }
            Kind::Ascending(r) | Kind::Ints(r) => {
                let xs = self.items(v, root)?;
                if xs.is_empty() {
                    return Err(self.refuse("got an empty list".to_string(), root));
                }
                self.check_items(&xs, &r, matches!(self.kind, Kind::Ascending(_)), root)
            }
            Kind::Points(r) => self.check_points(v, &r, root),
            Kind::Bool | Kind::Choice(_) | Kind::Text => Ok(()),
        }
    }

    /// A list of [x, y] points: each a pair in the range, none repeated.
    fn check_points(&self, v: &Value, r: &Range, root: &Value) -> Result<()> {
        let Some(a) = v.as_array().filter(|a| !a.is_empty()) else {
            return Err(self.refuse(format!("got {v}"), root));
        };
        let mut seen: Vec<[f64; 2]> = Vec::with_capacity(a.len());
        for (i, p) in a.iter().enumerate() {
            let xy = self.items(p, root)?;
            let &[x, y] = xy.as_slice() else {
                let got = format!("point {} has {} values, not 2", i + 1, xy.len());
                return Err(self.refuse(got, root));
            };
            self.check_items(&xy, r, false, root)?;
            if let Some(j) = seen.iter().position(|q| *q == [x, y]) {
                let got = format!("point {} repeats point {}", i + 1, j + 1);
                return Err(self.refuse(got, root));
            }
            seen.push([x, y]);
        }
        Ok(())
    }

    /// The numbers of a list value.
    fn items(&self, v: &Value, root: &Value) -> Result<Vec<f64>> {
        let Some(a) = v.as_array() else {
            return Err(self.refuse(format!("got {v}"), root));
        };
        a.iter()
            .enumerate()
            .map(|(i, x)| {
                as_num(x).ok_or_else(|| self.refuse(format!("item {} is {x}", i + 1), root))
            })
            .collect()
    }

    fn check_items(&self, xs: &[f64], r: &Range, ascending: bool, root: &Value) -> Result<()> {
        for (i, x) in xs.iter().enumerate() {
            self.check_number(*x, r, &format!("item {} = ", i + 1), root)?;
            if ascending && i > 0 && *x <= xs[i - 1] {
                let got = format!("item {} = {x} is not above the one before", i + 1);
                return Err(self.refuse(got, root));
            }
        }
        Ok(())
    }
}

/// A TOML number as f64 (integers too).
fn as_num(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Checks every key of `keys` that `root` holds.
pub fn check_all(keys: &[Key], root: &Value) -> Result<()> {
    for k in keys {
        if let Some(v) = lookup(root, k.path) {
            k.check(v, root)?;
        }
    }
    Ok(())
}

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
        meaning: "Antenna height of the macro sites; must also exceed every UAV height (the macro is the BS end of the backhaul).",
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
        kind: Kind::Ascending(HEIGHT),
        why: "UMa h_UT: the UAV is the UT of its backhaul",
        meaning: "Candidate heights of every UAV; each above `users.height_m` and below `macro_bs.height_m`.",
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

/// The rules between keys, in the order `validate.rs` checks them.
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
        rule: "users.height_m < every candidates.z_m < macro_bs.height_m (SPEC.md 4: the higher end of a link is its BS end)",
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
    Rule {
        field: "agents.batch_size",
        rule: "agents.batch_size ≤ agents.replay_capacity",
    },
];

/// The rule whose error names `field`.
pub fn rule(field: &str) -> &'static str {
    RULES
        .iter()
        .find(|r| r.field == field)
        .map_or("", |r| r.rule)
}

/// The keys of every UAV's grid: `candidates.uav1.x_m` and the others are this key with
/// `N` replaced (`uav_key`).
pub const UAV_X: &str = "candidates.uavN.x_m";
pub const UAV_Y: &str = "candidates.uavN.y_m";
pub const UAV_TILT: &str = "candidates.uavN.downtilt_deg";
pub const UAV_POINTS: &str = "candidates.uavN.points_m";

/// The table's path of a file's path: `candidates.uav<digits>.` read as `candidates.uavN.`.
pub fn uav_key(path: &str) -> std::borrow::Cow<'_, str> {
    let Some(rest) = path.strip_prefix("candidates.uav") else {
        return path.into();
    };
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    match rest[digits..].strip_prefix('.') {
        Some(tail) if digits > 0 => format!("candidates.uavN.{tail}").into(),
        _ => path.into(),
    }
}

/// The key at `path` in `keys` (a UAV's grid axis by `uav_key`).
pub fn key<'a>(keys: &'a [Key], path: &str) -> Option<&'a Key> {
    let path = uav_key(path);
    keys.iter().find(|k| k.path == path)
}

/// `text` (a TOML document from `toml::to_string`) with a comment after every key `keys`
/// describes: its unit, valid values (derived ends evaluated on `root`) and why. A line
/// inside a multi-line string is never touched, so the text still parses to the same
/// document.
pub fn annotate(text: &str, keys: &[Key], root: &Value) -> String {
    let mut out = String::with_capacity(text.len() * 2);
    let mut table = String::new();
    let mut in_multiline = false;
    for line in text.lines() {
        out.push_str(line);
        let quotes = line.matches("\"\"\"").count() + line.matches("'''").count();
        if in_multiline {
            in_multiline = quotes % 2 == 0;
        } else if let Some(h) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            table = h.trim().to_string();
        } else if let Some((k, _)) = line.split_once(" = ") {
            in_multiline = quotes % 2 == 1;
            let path = if table.is_empty() {
                k.trim().to_string()
            } else {
                format!("{table}.{}", k.trim())
            };
            if let Some(key) = key(keys, &path).filter(|_| !in_multiline) {
                out.push_str("  # ");
                out.push_str(&key.valid(Some(root)));
            }
        }
        out.push('\n');
    }
    out
}

/// Markdown cell text: pipes escaped.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The generated part of docs/SCENARIO.md: one table per section (key, unit, default,
/// valid values, why, meaning), defaults and derived ends taken from `defaults`, then the
/// rules between keys.
pub fn reference_markdown(keys: &[Key], defaults: &Value) -> String {
    let mut out = String::new();
    let mut section: Option<String> = None;
    for k in keys {
        let sec = match k.path.rsplit_once('.') {
            Some((s, _)) => s.split('.').next().unwrap_or(s).to_string(),
            None => String::new(),
        };
        if section.as_deref() != Some(&sec) {
            let title = if sec.is_empty() {
                "top level".to_string()
            } else {
                format!("`[{sec}]`")
            };
            out.push_str(&format!(
                "\n### {title}\n\n| key | unit | default | valid | why | meaning |\n|---|---|---|---|---|---|\n"
            ));
            section = Some(sec);
        }
        let default = lookup(defaults, k.path).map_or(String::new(), |v| format!("`{v}`"));
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} |\n",
            k.path,
            if k.unit.is_empty() { "–" } else { k.unit },
            cell(&default),
            cell(&k.kind.text(Some(defaults))),
            cell(k.why),
            cell(k.meaning)
        ));
    }
    out.push_str("\n### Rules between keys\n\n| error names | rule |\n|---|---|\n");
    for r in RULES {
        out.push_str(&format!("| `{}` | {} |\n", r.field, cell(r.rule)));
    }
    out
}
