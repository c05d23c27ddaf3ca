//! Geometry of SPEC.md section 1 and 3: the seven hexagonal sites and their sectors, the UAV
//! candidate ground points under the separation rule, the MC area and its regions, and the
//! uniform user drop.

use glam::{DVec2, DVec3};
use rand::Rng;

use crate::scenario::schema::Scenario;

/// Number of macro sites; site 0 is the failed centre site (SPEC.md 1).
pub const SITES: usize = 7;
/// Sectors per site, macro and UAV alike (SPEC.md 1).
pub const SECTORS: usize = 3;
pub use crate::scenario::schema::{MAX_UAVS, PAPER_UAVS};
/// MC regions R1..R3 (SPEC.md 1) and their local metrics M1..M3: a property of the MC
/// area, the same whatever the UAV count (docs/DESIGN.md, "Any number of UAVs").
pub const REGIONS: usize = 3;
/// Most macro cells a scenario can have on air: every site, the failed one included.
pub const MAX_MACRO: usize = SITES * SECTORS;
/// UAV cells: every UAV's sectors, at most.
pub const UAV_CELLS: usize = MAX_UAVS * SECTORS;

/// One value per UAV of a placement, UAV1 first, in a fixed-capacity array: the first
/// `len()` entries are the UAVs', the rest stay `T::default()` (so equality compares only
/// what was set). Serialised as a list of its UAVs' values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PerUav<T> {
    v: [T; MAX_UAVS],
    k: u8,
}

impl<T: Copy + Default> PerUav<T> {
    /// `k` UAVs, each `x`.
    pub fn filled(k: usize, x: T) -> Self {
        Self::from_fn(k, |_| x)
    }

    /// `k` UAVs, UAV m's value `f(m)`.
    pub fn from_fn(k: usize, mut f: impl FnMut(usize) -> T) -> Self {
        assert!(k <= MAX_UAVS, "{k} UAVs, at most {MAX_UAVS}");
        let mut v = [T::default(); MAX_UAVS];
        for (m, x) in v.iter_mut().enumerate().take(k) {
            *x = f(m);
        }
        PerUav { v, k: k as u8 }
    }

    /// The values of a slice (at most `MAX_UAVS`).
    pub fn from_slice(s: &[T]) -> Self {
        Self::from_fn(s.len(), |m| s[m])
    }
}

impl<T> std::ops::Deref for PerUav<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.v[..self.k as usize]
    }
}

impl<T> std::ops::DerefMut for PerUav<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.v[..self.k as usize]
    }
}

impl<T> AsRef<[T]> for PerUav<T> {
    fn as_ref(&self) -> &[T] {
        self
    }
}

impl<T: Copy> IntoIterator for PerUav<T> {
    type Item = T;
    type IntoIter = std::iter::Take<std::array::IntoIter<T, MAX_UAVS>>;
    fn into_iter(self) -> Self::IntoIter {
        self.v.into_iter().take(self.k as usize)
    }
}

impl<T: PartialEq, const N: usize> PartialEq<[T; N]> for PerUav<T> {
    fn eq(&self, other: &[T; N]) -> bool {
        **self == other[..]
    }
}

impl<T: serde::Serialize> serde::Serialize for PerUav<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl<'de, T: serde::Deserialize<'de> + Copy + Default> serde::Deserialize<'de> for PerUav<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<T>::deserialize(d)?;
        if v.len() > MAX_UAVS {
            let e = format!("{} UAVs, at most {MAX_UAVS}", v.len());
            return Err(serde::de::Error::custom(e));
        }
        Ok(Self::from_slice(&v))
    }
}

/// 2-D positions of the seven sites [m]: the centre, then ISD·(cos 60k°, sin 60k°).
pub fn site_positions(s: &Scenario) -> [DVec2; SITES] {
    let mut p = [DVec2::ZERO; SITES];
    for (k, site) in p.iter_mut().enumerate().skip(1) {
        let a = (60.0 * (k - 1) as f64).to_radians();
        *site = s.layout.isd_m * DVec2::new(a.cos(), a.sin());
    }
    p
}

/// Kind of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CellKind {
    Macro,
    Uav,
}

/// One sector (cell) of a macro site (SPEC.md 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MacroCell {
    /// Global cell id: site·3 + sector (0..21); ids 0-2 belong to the failed centre site.
    pub id: u32,
    /// Site index (0 = centre).
    pub site: usize,
    /// Antenna position [m].
    pub pos: DVec3,
    /// Boresight azimuth [deg].
    pub azimuth_deg: f64,
}

/// The macro cells on air: 18 in the disaster case, 21 with the centre site on.
pub fn macro_cells(s: &Scenario, centre_on: bool) -> Vec<MacroCell> {
    let sites = site_positions(s);
    let first = if centre_on { 0 } else { 1 };
    let mut cells = Vec::with_capacity(SITES * SECTORS);
    for (site, p) in sites.iter().enumerate().skip(first) {
        for (sector, az) in s.layout.sector_azimuths_deg.iter().enumerate() {
            cells.push(MacroCell {
                id: (site * SECTORS + sector) as u32,
                site,
                pos: p.extend(s.macro_bs.height_m),
                azimuth_deg: *az,
            });
        }
    }
    cells
}

/// Ground points (x, y) [m] of UAV `m` that survive the separation rule, x slowest then y
/// (SPEC.md 3) or in the order of its point list, each with its grid indices (ix, iy).
pub fn ground_points(s: &Scenario, m: usize) -> Vec<(usize, usize, DVec2)> {
    let sites = site_positions(s);
    let sep = s.candidates.min_site_separation_m;
    let mut points = s.candidates.grid(m).ground();
    // Surviving sites only: the centre site is the failed one.
    points.retain(|(_, _, p)| sites[1..].iter().all(|q| p.distance(*q) >= sep));
    points
}

/// Whether a 2-D point lies in the union of the seven hexagonal cells (SPEC.md 1): hexagons of
/// inradius ISD/2 with vertices at 30° + 60k°, i.e. edge normals at 60k°. A point on the edge
/// two cells share belongs to both; the site positions carry rounding (750·cos 300° is
/// 375.00000000000006), so each edge is given 1e-9 of the inradius, lest such a point fall
/// out of both.
pub fn in_layout(s: &Scenario, p: DVec2) -> bool {
    let r = s.layout.isd_m / 2.0 * (1.0 + 1e-9);
    site_positions(s).iter().any(|c| {
        let d = p - *c;
        (0..6).all(|k| {
            let a = (60.0 * k as f64).to_radians();
            d.dot(DVec2::new(a.cos(), a.sin())) <= r
        })
    })
}

/// MC region of a 2-D point (SPEC.md 1): 0 outside the MC disc, else 1, 2 or 3.
/// R1 = {x >= 0, y <= 0}, R2 = {x < 0, y <= 0}, R3 = {y > 0}; the measure-zero half-line
/// x = 0, y <= 0 that the spec leaves out goes to R1.
pub fn mc_region(s: &Scenario, p: DVec2) -> u32 {
    if p.length() > s.mc_area.radius_m {
        0
    } else if p.y > 0.0 {
        3
    } else if p.x >= 0.0 {
        1
    } else {
        2
    }
}

/// Whether a point keeps the minimum 2-D distance to all seven macro sites.
pub fn clear_of_sites(s: &Scenario, p: DVec2) -> bool {
    site_positions(s)
        .iter()
        .all(|q| p.distance(*q) >= s.users.min_site_distance_m)
}

/// Most draws of `uniform_user_point`: the bound on its work whatever the numbers. With
/// `users.min_site_distance_m` below ISD/2 (validated) at least 5 % of the draws land
/// (the layout is 59 % of the square drawn from, and at least 9 % of each cell is clear of
/// its site), so this cap is never reached but for a scenario built in code with nonsense.
pub const MAX_USER_DRAWS: usize = 1_000_000;

/// One uniform draw over the layout, clear of the sites (rejection sampling); the last draw
/// after `MAX_USER_DRAWS` misses.
pub fn uniform_user_point(s: &Scenario, rng: &mut impl Rng) -> DVec2 {
    let half = s.layout.isd_m * 1.6;
    let mut p = DVec2::ZERO;
    for _ in 0..MAX_USER_DRAWS {
        p = DVec2::new(rng.random_range(-half..half), rng.random_range(-half..half));
        if in_layout(s, p) && clear_of_sites(s, p) {
            return p;
        }
    }
    p
}

/// A uniform point in a disc of `radius` around `centre` [m].
pub fn uniform_in_disc(rng: &mut impl Rng, centre: DVec2, radius: f64) -> DVec2 {
    let r = radius * rng.random::<f64>().sqrt();
    let a = rng.random::<f64>() * std::f64::consts::TAU;
    centre + r * DVec2::new(a.cos(), a.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_ground_points_are_13_13_14() {
        let s = Scenario::paper();
        let n: Vec<usize> = (0..3).map(|m| ground_points(&s, m).len()).collect();
        assert_eq!(n, vec![13, 13, 14]);
    }

    #[test]
    fn hexagon_union_contains_centre_and_excludes_far_points() {
        let s = Scenario::paper();
        assert!(in_layout(&s, DVec2::ZERO));
        // Vertex of the centre hexagon at 30° lies at circumradius ISD/√3 = 433 m.
        assert!(in_layout(&s, DVec2::new(0.0, 420.0)));
        assert!(!in_layout(&s, DVec2::new(0.0, 2000.0)));
        // Outer edge of site 1 (at 750, 0) is at x = 750 + 375.
        assert!(in_layout(&s, DVec2::new(1120.0, 0.0)));
        assert!(!in_layout(&s, DVec2::new(1130.0, 0.0)));
    }

    #[test]
    fn points_on_the_edge_two_cells_share_are_inside() {
        let s = Scenario::paper();
        // x = 0 below the centre cell's vertex at (0, −433) is the edge between the sites at
        // 240° and 300°, up to their common vertex at (0, −866).
        for y in [-450.0, -550.0, -700.0, -860.0] {
            assert!(in_layout(&s, DVec2::new(0.0, y)), "(0, {y})");
        }
        assert!(!in_layout(&s, DVec2::new(0.0, -870.0)));
    }
}
