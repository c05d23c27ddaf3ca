//! Users of each phase (SPEC.md 1-2): static users dropped uniformly once, and first
//! responders in teams moving with the reference-point group mobility model — a team centre
//! on a random waypoint path inside the MC disc, members around it.

use glam::{DVec2, DVec3};
use rand::Rng;

use crate::layout::{clear_of_sites, mc_region, uniform_in_disc, uniform_user_point, UAVS};
use crate::rng::stream;
use crate::scenario::Scenario;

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

/// Radius of the disc the team centres roam, so that members stay in the MC area [m].
fn roam_radius(s: &Scenario) -> f64 {
    s.mc_area.radius_m - s.teams.member_radius_m
}

/// A team centre at the time of `phase` [m]: a random waypoint walk at the team speed.
pub fn team_centre(s: &Scenario, team: usize, phase: usize) -> DVec2 {
    let mut rng = stream(s.seed, "team-waypoints", &[team as u64]);
    let r = roam_radius(s);
    let mut pos = uniform_in_disc(&mut rng, DVec2::ZERO, r);
    let mut target = uniform_in_disc(&mut rng, DVec2::ZERO, r);
    let mut left = s.teams.speed_kmh / 3.6 * s.phases.interval_s * phase as f64;
    while left > 0.0 {
        let d = pos.distance(target);
        if d > left {
            pos += (target - pos) * (left / d);
            break;
        }
        left -= d;
        pos = target;
        target = uniform_in_disc(&mut rng, DVec2::ZERO, r);
    }
    pos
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
    pub start: [usize; 1 + UAVS],
}

impl McGroups {
    /// From each user's MC region (0 = not MC).
    pub fn new(region: &[u32]) -> Self {
        let mut g = McGroups::default();
        for r in 1..=UAVS as u32 {
            g.users
                .extend((0..region.len() as u32).filter(|&u| region[u as usize] == r));
            g.start[r as usize] = g.users.len();
        }
        g
    }
}
