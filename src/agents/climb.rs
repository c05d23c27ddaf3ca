//! What climbing alone would hold (docs/AGENTS.md, "Where a phase starts, and where climbing
//! leads"): the steepest unilateral ascent of the global reward R (eq. 9) over one phase
//! table, in the learners' own moves.
//!
//! From a placement, each step goes to the placement of highest R among the 3 × 26 that one
//! UAV's move reaches (`Env::successor`, the agents' move rule), while that R is higher than
//! here. The climb ends at a placement that no single UAV's move improves: a local maximum of
//! R, where no move has a positive difference reward. A team that made, one UAV at a time,
//! the move of largest true difference reward and never explored would end there. So a
//! learner that ends a phase
//! below where the climb from its starting placement ends has lost ground that the landscape
//! did not take from it; one that ends above it has escaped a basin by exploring.
//!
//! Computed from the table after training, for scoring only: no agent reads it.

use rayon::prelude::*;

use super::env::{Env, MOVES, STAY};
use crate::layout::PAPER_UAVS as UAVS;

/// "Within 6 % of Opt": the final reward the learners' target asks for (docs/AGENTS.md).
pub const NEAR_OPT: f64 = 0.94;

/// Where the climb from every placement of one phase ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Climb {
    /// R of every placement [-], by placement index.
    rewards: Vec<f64>,
    /// `ends[i]`: the placement index where the climb from placement `i` ends.
    ends: Vec<usize>,
    /// The phase's Opt reward [-].
    opt: f64,
}

impl Climb {
    /// The climbs over phase `phase`'s table of `env` (`phase` < `env.phases()`).
    pub fn of(env: &Env, phase: usize) -> Climb {
        let table = env.table(phase);
        let rewards: Vec<f64> = table.rows.iter().map(|r| r.reward).collect();
        let uphill: Vec<usize> = (0..rewards.len())
            .into_par_iter()
            .map(|i| steepest_move(env, &rewards, i))
            .collect();
        Climb {
            ends: follow(&uphill),
            rewards,
            opt: table.meta.opt.reward,
        }
    }

    /// The placement index where the climb from placement `index` ends.
    pub fn end(&self, index: usize) -> usize {
        self.ends[index]
    }

    /// Whether the climb from placement `index` ends within 6 % of Opt.
    pub fn ends_near_opt(&self, index: usize) -> bool {
        self.rewards[self.ends[index]] >= NEAR_OPT * self.opt
    }

    /// The share of all placements whose climb ends within 6 % of Opt: how much of the
    /// table drains into a good basin.
    pub fn share_near_opt(&self) -> f64 {
        let near = (0..self.ends.len())
            .filter(|&i| self.ends_near_opt(i))
            .count();
        near as f64 / self.ends.len() as f64
    }

    /// The number of local maxima (placements no single UAV's move improves).
    pub fn local_maxima(&self) -> usize {
        self.ends
            .iter()
            .enumerate()
            .filter(|(i, e)| i == *e)
            .count()
    }
}

/// One step of the climb from placement `index`: the index of the highest R that one UAV's
/// move reaches, if higher than here (the first in UAV, then move order, on a tie); else
/// `index` itself.
fn steepest_move(env: &Env, rewards: &[f64], index: usize) -> usize {
    let p = env.placements();
    let here = p.decode(index);
    let cand: [usize; UAVS] = std::array::from_fn(|m| here[m]);
    let mut best = index;
    for m in 0..UAVS {
        for a in (0..MOVES).filter(|&a| a != STAY) {
            let mut moves = [STAY; UAVS];
            moves[m] = a;
            let next = p.index(env.successor(cand, moves));
            if rewards[next] > rewards[best] {
                best = next;
            }
        }
    }
    best
}

/// Every climb's end, given each placement's next step (`uphill[i] == i` at a local maximum).
/// R rises strictly along a climb, so every path ends; each placement is resolved once.
fn follow(uphill: &[usize]) -> Vec<usize> {
    const UNKNOWN: usize = usize::MAX;
    let mut ends = vec![UNKNOWN; uphill.len()];
    let mut path = Vec::new();
    for start in 0..uphill.len() {
        let mut i = start;
        while ends[i] == UNKNOWN && uphill[i] != i {
            path.push(i);
            i = uphill[i];
        }
        let end = if ends[i] == UNKNOWN { i } else { ends[i] };
        ends[i] = end;
        for j in path.drain(..) {
            ends[j] = end;
        }
    }
    ends
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::env::tests::synthetic_table;
    use crate::placement::Placements;
    use crate::scenario::Scenario;

    /// R depends on UAV1's grid position (ix, iy) alone: a low peak at (0, 0) and the high
    /// one (Opt) towards the far corner, a valley between them; the upper height a little better.
    fn landscape(p: &Placements) -> impl Fn(usize) -> f64 + '_ {
        let (nx, ny) = (p.grid_dims[0][0] - 1, p.grid_dims[0][1] - 1);
        move |c| {
            let k = &p.per_uav[0][c];
            let s = k.ix as f64 / nx as f64 + k.iy as f64 / ny as f64;
            (0.5 - 0.4 * s).max(0.5 * s) + 0.001 * k.iz as f64
        }
    }

    /// UAV1's climb written out on its own: the best of its 27 moves while it is better.
    fn climb_by_hand(env: &Env, r: &impl Fn(usize) -> f64, mut c: usize) -> usize {
        loop {
            let next =
                (0..MOVES)
                    .map(|a| env.moved(0, c, a))
                    .fold(c, |b, n| if r(n) > r(b) { n } else { b });
            if next == c {
                return c;
            }
            c = next;
        }
    }

    #[test]
    fn a_climb_ends_at_the_peak_of_its_basin() {
        let s = Scenario::paper();
        let p = Placements::new(&s);
        let r = landscape(&p);
        let tables = [synthetic_table(&s, 0, |c| (r(c[0]), [0.0; UAVS]))];
        let env = Env::new(&s, &tables).unwrap();
        let climb = Climb::of(&env, 0);
        let n = p.counts();
        let mut near = 0;
        let mut peaks = std::collections::BTreeSet::new();
        for c in 0..n[0] {
            let end = p.decode(climb.end(p.index([c, 3, 5])));
            // UAV2 and UAV3 never move (no move of theirs changes R); UAV1 goes where its
            // own climb goes.
            assert_eq!((end[1], end[2]), (3, 5), "from UAV1 at {c}");
            assert_eq!(end[0], climb_by_hand(&env, &r, c), "from UAV1 at {c}");
            if r(end[0]) >= NEAR_OPT * tables[0].meta.opt.reward {
                near += 1;
            }
            peaks.insert(end[0]);
        }
        // More than one basin (the candidates are a hexagon's points, so the low corner
        // may be cut into several peaks); a maximum is its own climb's end, so the
        // maxima are these peaks with every (c2, c3).
        assert!(peaks.len() >= 2, "{peaks:?}");
        assert_eq!(climb.local_maxima(), peaks.len() * n[1] * n[2]);
        // The same share for every (c2, c3), so the table-wide share is UAV1's.
        assert_eq!(climb.share_near_opt(), near as f64 / n[0] as f64);
        assert!(near > 0 && near < n[0], "{near} of {}", n[0]);
    }

    #[test]
    fn following_resolves_chains_and_fixed_points() {
        // 0 → 1 → 2 (a peak), 3 → 2, 4 is a peak, 5 → 4.
        assert_eq!(follow(&[1, 2, 2, 2, 4, 4]), vec![2, 2, 2, 2, 4, 4]);
    }
}
