//! Enumeration of placements and the stable placement index (SPEC.md 3).
//!
//! Each UAV has a list of candidates: its surviving ground points × heights (× its
//! downtilts, where its grid gives some), ordered x slowest, then y, then z, then the tilt
//! fastest. A placement picks one candidate per UAV; its index
//! enumerates UAV1 slowest and the last UAV fastest (mixed radix, UAV m's digit its
//! candidate). The index is the table's key.

use glam::DVec3;

use crate::layout::{ground_points, PerUav};
use crate::scenario::Scenario;

/// One candidate position of one UAV (SPEC.md 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// UAV (0-based).
    pub uav: usize,
    /// Grid indices into the UAV's x, y and the shared z axis, and into its downtilts.
    pub ix: usize,
    pub iy: usize,
    pub iz: usize,
    pub it: usize,
    /// Position [m].
    pub pos: DVec3,
    /// Downtilt of its three sectors [deg].
    pub tilt_deg: f64,
}

/// All placements of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Placements {
    /// Candidates of each UAV, in index order.
    pub per_uav: Vec<Vec<Candidate>>,
    /// Axis lengths (nx, ny, nz) of each UAV's full grid, before the separation rule (a
    /// point list: (points, 1, nz)).
    pub grid_dims: Vec<[usize; 3]>,
}

impl Placements {
    /// The placements of a scenario.
    pub fn new(s: &Scenario) -> Self {
        let k = s.candidates.uavs();
        let per_uav = (0..k).map(|m| {
            let mut v = Vec::new();
            let tilts = s.candidates.tilts(m, s.uav.downtilt_deg);
            for (ix, iy, p) in ground_points(s, m) {
                for (iz, z) in s.candidates.z_m.iter().enumerate() {
                    for (it, &tilt_deg) in tilts.iter().enumerate() {
                        let pos = p.extend(*z);
                        v.push(Candidate {
                            uav: m,
                            ix,
                            iy,
                            iz,
                            it,
                            pos,
                            tilt_deg,
                        });
                    }
                }
            }
            v
        });
        let grid_dims = (0..k).map(|m| {
            let g = s.candidates.grid(m);
            let xy = match g.points_m {
                Some(ref pts) => [pts.len(), 1],
                None => [g.x_m.len(), g.y_m.len()],
            };
            [xy[0], xy[1], s.candidates.z_m.len()]
        });
        let (per_uav, grid_dims) = (per_uav.collect(), grid_dims.collect());
        Placements { per_uav, grid_dims }
    }

    /// Number of UAVs.
    pub fn uavs(&self) -> usize {
        self.per_uav.len()
    }

    /// Number of candidates of each UAV.
    pub fn counts(&self) -> PerUav<usize> {
        PerUav::from_fn(self.uavs(), |m| self.per_uav[m].len())
    }

    /// Total number of placements (`usize::MAX` where the product overflows: more than any
    /// table can hold, refused by the memory estimate before any work).
    pub fn len(&self) -> usize {
        let n = self.counts();
        n.iter()
            .try_fold(1usize, |a, &n| a.checked_mul(n))
            .unwrap_or(usize::MAX)
    }

    /// Whether there is no placement (never for a validated scenario).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Placement index of per-UAV candidate indices.
    pub fn index(&self, c: impl AsRef<[usize]>) -> usize {
        let (c, n) = (c.as_ref(), self.counts());
        c.iter().zip(n.iter()).fold(0, |i, (c, n)| i * n + c)
    }

    /// Per-UAV candidate indices of a placement index.
    pub fn decode(&self, index: usize) -> PerUav<usize> {
        let n = self.counts();
        let mut c = PerUav::filled(n.len(), 0);
        let mut i = index;
        for m in (0..n.len()).rev() {
            c[m] = i % n[m];
            i /= n[m];
        }
        c
    }

    /// Offset of UAV `m`'s candidates in the concatenated candidate list (UAV1's first).
    pub fn offset(&self, m: usize) -> usize {
        self.per_uav[..m].iter().map(Vec::len).sum()
    }

    /// All candidates, UAV1's first; `offset(m) + c` is the global candidate index.
    pub fn all(&self) -> Vec<Candidate> {
        self.per_uav.iter().flatten().copied().collect()
    }

    /// Candidate index of UAV `m` at grid indices, or None if excluded or off the grid.
    pub fn find(&self, m: usize, ix: usize, iy: usize, iz: usize) -> Option<usize> {
        self.per_uav[m]
            .iter()
            .position(|c| c.ix == ix && c.iy == iy && c.iz == iz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_orders_uav3_fastest_and_z_fastest() {
        let p = Placements::new(&Scenario::paper());
        assert_eq!(p.decode(1), [0, 0, 1]);
        assert_eq!(p.per_uav[2][1].iz, 1);
        assert_eq!(p.per_uav[2][0].iz, 0);
        assert_eq!(p.decode(p.counts()[2]), [0, 1, 0]);
    }
}
