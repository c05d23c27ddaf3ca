//! Users of each phase (SPEC.md 1-2): static users dropped uniformly once, and first
//! responders in teams moving with the reference-point group mobility model — a team centre
//! on a random waypoint path inside the MC disc, members around it.

use glam::{DVec2, DVec3};
use rand::Rng;

use crate::layout::{clear_of_sites, mc_region, uniform_in_disc, uniform_user_point, REGIONS};
use crate::rng::stream;
use crate::scenario::schema::Scenario;

/// One user in one phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct User {
    /// Stable id across phases (static users first, then team members).
    pub id: usize,
    /// Position [m].
    pub pos: DVec3,
    /// MC region: 0 = not an MC user, 1..3 = R1..R3 (SPEC.md 1).
    pub region: u32,
    /// Team of a first responder.
    pub team: Option<usize>,
}

impl User {
    /// Whether the user is inside the MC area.
    pub fn is_mc(&self) -> bool {
        self.region != 0
    }
}

/// The users of `phase` (0 = training).
pub fn phase_users(s: &Scenario, phase: usize) -> Vec<User> {
    let h = s.users.height_m;
    let n_static = s.users.count - s.team_users();
    let mut rng = stream(s.seed, "static-users", &[]);
    let mut users: Vec<User> = (0..n_static)
        .map(|id| {
            let p = uniform_user_point(s, &mut rng);
            User {
                id,
                pos: p.extend(h),
                region: mc_region(s, p),
                team: None,
            }
        })
        .collect();
    for team in 0..s.teams.count {
        let centre = team_centre(s, team, phase);
        let mut rng = stream(s.seed, "team-members", &[team as u64, phase as u64]);
        for _ in 0..s.teams.size {
            let p = member_point(s, &mut rng, centre);
            let id = users.len();
            users.push(User {
                id,
                pos: p.extend(h),
                region: mc_region(s, p),
                team: Some(team),
            });
        }
    }
    users
}

/// Most waypoint legs `team_centre` walks: the bound on its work whatever the numbers. A
/// validated scenario walks at most `model_keys::MAX_WALK_RADII` roaming radii, about 1 100
/// legs of 0.905 radii on average, so it never comes near; a scenario built in code past
/// that stops at the waypoint it reached.
pub const MAX_WAYPOINT_LEGS: usize = 100_000;

/// A team centre at the time of `phase` [m]: a random waypoint walk at the team speed.
pub fn team_centre(s: &Scenario, team: usize, phase: usize) -> DVec2 {
    walk(s, team, phase).0
}

/// The walk of `team_centre`: where it ends and how many waypoints it reached.
fn walk(s: &Scenario, team: usize, phase: usize) -> (DVec2, usize) {
    let mut rng = stream(s.seed, "team-waypoints", &[team as u64]);
    let r = s.roam_radius_m();
    let mut pos = uniform_in_disc(&mut rng, DVec2::ZERO, r);
    let mut target = uniform_in_disc(&mut rng, DVec2::ZERO, r);
    let mut left = s.walk_distance_m(phase);
    let mut legs = 0;
    // `left > 0.0` is false for NaN too: a walk of unknown length goes nowhere.
    while legs < MAX_WAYPOINT_LEGS && left > 0.0 {
        let d = pos.distance(target);
        if d > left {
            pos += (target - pos) * (left / d);
            break;
        }
        left -= d;
        pos = target;
        target = uniform_in_disc(&mut rng, DVec2::ZERO, r);
        legs += 1;
    }
    (pos, legs)
}

/// A member around its team centre, redrawn until it keeps the minimum site distance; after
/// many misses (a tiny member disc on top of a site) pushed radially out to that distance.
fn member_point(s: &Scenario, rng: &mut impl Rng, centre: DVec2) -> DVec2 {
    let mut p = centre;
    for _ in 0..1000 {
        p = uniform_in_disc(rng, centre, s.teams.member_radius_m);
        if clear_of_sites(s, p) {
            return p;
        }
    }
    let min = s.users.min_site_distance_m;
    for q in crate::layout::site_positions(s) {
        let d = p - q;
        if d.length() < min {
            let dir = if d.length() > 0.0 {
                d.normalize()
            } else {
                DVec2::X
            };
            p = q + dir * min;
        }
    }
    p
}

/// The MC users grouped by region (SPEC.md 8): R1's, then R2's, then R3's, ascending
/// within each, so that the KPIs read only them and never test a region.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct McGroups {
    pub users: Vec<u32>,
    /// Region r + 1 is `users[start[r]..start[r + 1]]`.
    pub start: [usize; 1 + REGIONS],
}

impl McGroups {
    /// From each user's MC region (0 = not MC).
    pub fn new(region: &[u32]) -> Self {
        let mut g = McGroups::default();
        for r in 1..=REGIONS as u32 {
            g.users
                .extend((0..region.len() as u32).filter(|&u| region[u as usize] == r));
            g.start[r as usize] = g.users.len();
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::model_keys::MAX_WALK_RADII;

    #[test]
    fn the_longest_valid_walk_takes_the_expected_legs_far_below_the_cap() {
        // A leg joins two uniform points of a disc of radius r: mean 128·r/(45π) = 0.9054·r.
        let mut s = Scenario::default();
        let r = s.roam_radius_m();
        s.phases.count = 11;
        s.phases.interval_s = 0.999 * MAX_WALK_RADII * r / (s.teams.speed_kmh / 3.6 * 10.0);
        assert!(s.validate().is_ok(), "{:?}", s.validate());
        let want = MAX_WALK_RADII / (128.0 / (45.0 * std::f64::consts::PI));
        for team in 0..s.teams.count {
            let (pos, legs) = walk(&s, team, 10);
            assert!(pos.length() <= r + 1e-9);
            let ratio = legs as f64 / want;
            assert!(
                (0.9..1.1).contains(&ratio),
                "{legs} legs, expected about {want:.0}"
            );
            assert!(legs < MAX_WAYPOINT_LEGS / 50);
        }
    }

    #[test]
    fn an_endless_walk_stops_at_the_cap_and_a_nan_walk_goes_nowhere() {
        // Unvalidated numbers, as library code could build them: the walk is bounded.
        let mut s = Scenario::default();
        s.teams.speed_kmh = 1e12;
        s.phases.interval_s = 1e15;
        let (pos, legs) = walk(&s, 0, 1);
        assert_eq!(legs, MAX_WAYPOINT_LEGS);
        assert!(pos.length() <= s.roam_radius_m() + 1e-9);
        s.teams.speed_kmh = f64::INFINITY;
        assert_eq!(walk(&s, 0, 1).1, MAX_WAYPOINT_LEGS);
        s.teams.speed_kmh = f64::NAN;
        let (start, legs) = walk(&s, 0, 1);
        assert_eq!(legs, 0);
        assert_eq!(start, walk(&s, 0, 0).0);
    }
}
