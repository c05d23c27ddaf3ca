//! The environment over a scenario's cached phase tables (SPEC.md 10): the state is the three
//! UAVs' candidate indices; one step applies every UAV's move and looks up the new
//! placement's row. No re-simulation, no access to anything but the visited row.
//!
//! Move rule (SPEC.md 10: "a move off the grid or onto an excluded candidate keeps that
//! coordinate"): the coordinates are tried one after another, x, then y, then z. Each step
//! of a coordinate is kept only if the grid point it leads to (with the coordinates already
//! decided) is a candidate; otherwise that coordinate keeps its old index. So a diagonal move
//! around an excluded corner still makes the part of it that is allowed.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::placement::Placements;
use crate::scenario::Scenario;
use crate::table::PhaseTable;

/// Number of moves of one UAV: (dx, dy, dz) ∈ {-1, 0, 1}³ (SPEC.md 10).
pub const MOVES: usize = 27;
/// The move (0, 0, 0).
pub const STAY: usize = 13;

/// The grid step (dx, dy, dz) of move `a`, in the paper's list order
/// [(-1,-1,-1), (-1,-1,0), (-1,-1,1), (-1,0,-1), …, (1,1,1)].
pub fn move_vector(a: usize) -> [i32; 3] {
    [
        (a / 9) as i32 - 1,
        ((a / 3) % 3) as i32 - 1,
        (a % 3) as i32 - 1,
    ]
}

/// What an agent sees after a step: the row of the placement it is in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Placement index (SPEC.md 3).
    pub index: usize,
    /// Global reward R (eq. 9) [-]. Used for scoring; agents learn from `m`.
    pub reward: f64,
    /// Local metrics M1..M3 [-].
    pub m: [f64; UAVS],
}

/// Where an `Env`'s tables live: borrowed from the caller (`train`, which holds them for the
/// whole run), or shared by reference count, for an owner that cannot lend a borrow for the
/// environment's lifetime (the Python bindings' environments, each a Python object).
#[derive(Debug, Clone)]
enum Tables<'t> {
    Borrowed(&'t [PhaseTable]),
    Shared(Arc<[PhaseTable]>),
}

impl std::ops::Deref for Tables<'_> {
    type Target = [PhaseTable];
    fn deref(&self) -> &[PhaseTable] {
        match self {
            Tables::Borrowed(t) => t,
            Tables::Shared(t) => t,
        }
    }
}

/// The learners' state and action spaces are the paper's three UAVs': a scenario or table of
/// another UAV count is refused, naming both counts.
fn refuse_other_uav_counts(scenario_uavs: usize, tables: &[PhaseTable]) -> Result<()> {
    let tables_uavs = tables.iter().map(PhaseTable::uavs).find(|&k| k != UAVS);
    match (scenario_uavs, tables_uavs) {
        (UAVS, None) => Ok(()),
        (k, t) => Err(Error::Invalid(format!(
            "the learners are for {UAVS} UAVs; this scenario has {k} (candidates.uavs) and its tables {}",
            t.unwrap_or(k)
        ))),
    }
}

/// Refuses a scenario the learners cannot move in: another UAV count than the paper's three,
/// a downtilt axis or a list of points. `reproduce` asks before it computes any table.
pub fn check_scenario(scenario: &Scenario) -> Result<()> {
    refuse_other_uav_counts(Placements::new(scenario).uavs(), &[])?;
    if scenario.candidates.has_tilts() {
        // The 27 moves step x, y and z; a tilt axis would need moves of its own.
        return Err(Error::Invalid(
            "the learners move the UAVs in x, y and z: a scenario with a downtilt axis (candidates.uavN.downtilt_deg) is for the tables only".into(),
        ));
    }
    if scenario.candidates.has_point_lists() {
        // A move is one grid step; a list of points has no neighbours to step to.
        return Err(Error::Invalid(
            "the learners move the UAVs one grid step at a time: a scenario with a list of points (candidates.uavN.points_m) is for the tables only".into(),
        ));
    }
    Ok(())
}

/// The environment: phase tables, the move graph and the UAVs' current candidates.
#[derive(Debug, Clone)]
pub struct Env<'t> {
    tables: Tables<'t>,
    placements: Placements,
    /// `next[m][c][a]`: UAV m's candidate after move `a` from candidate `c`.
    next: [Vec<[usize; MOVES]>; UAVS],
    phase: usize,
    cand: [usize; UAVS],
    /// Lower corner and extent of the box holding every UAV's candidates [m].
    frame: ([f64; 3], [f64; 3]),
}

impl<'t> Env<'t> {
    /// The environment of `scenario` over `tables` (phase `p` at position `p`), starting in
    /// phase 0 with every UAV at its first candidate. Refuses a table of another scenario
    /// (model hash), of the wrong size, or out of phase order.
    pub fn new(scenario: &Scenario, tables: &'t [PhaseTable]) -> Result<Self> {
        Self::with_tables(scenario, Tables::Borrowed(tables))
    }

    /// `new` over tables shared by reference count: the environment owns its share, so it
    /// borrows nothing (the same checks as `new`).
    pub fn shared(scenario: &Scenario, tables: Arc<[PhaseTable]>) -> Result<Env<'static>> {
        Env::with_tables(scenario, Tables::Shared(tables))
    }

    fn with_tables(scenario: &Scenario, tables: Tables<'t>) -> Result<Self> {
        if tables.is_empty() {
            return Err(Error::Invalid(
                "training needs at least the table of phase 0".into(),
            ));
        }
        let placements = Placements::new(scenario);
        check_scenario(scenario)?;
        refuse_other_uav_counts(placements.uavs(), &tables)?;
        let hash = scenario.model_hash();
        for (p, t) in tables.iter().enumerate() {
            check_table(t, p, &hash, placements.len())?;
        }
        let next = std::array::from_fn(|m| move_graph(&placements, m));
        let frame = common_frame(&placements);
        Ok(Env {
            tables,
            placements,
            next,
            phase: 0,
            cand: [0; UAVS],
            frame,
        })
    }

    /// Number of phases.
    pub fn phases(&self) -> usize {
        self.tables.len()
    }

    /// Current phase.
    pub fn phase(&self) -> usize {
        self.phase
    }

    /// The table of phase `p` (for scoring only: agents never read it).
    pub fn table(&self, p: usize) -> &PhaseTable {
        &self.tables[p]
    }

    /// Switches to phase `p`'s table; the UAVs stay where they are.
    pub fn set_phase(&mut self, p: usize) -> Result<()> {
        if p >= self.tables.len() {
            return Err(Error::NoSuchPhase {
                phase: p,
                last: self.tables.len() - 1,
            });
        }
        self.phase = p;
        Ok(())
    }

    /// The placements.
    pub fn placements(&self) -> &Placements {
        &self.placements
    }

    /// Number of candidates of each UAV.
    pub fn counts(&self) -> [usize; UAVS] {
        let n = self.placements.counts();
        std::array::from_fn(|m| n[m])
    }

    /// Current per-UAV candidate indices.
    pub fn candidates(&self) -> [usize; UAVS] {
        self.cand
    }

    /// Puts the UAVs at `cand` (a start, or a restart of a search baseline) and returns the
    /// row there.
    pub fn place(&mut self, cand: [usize; UAVS]) -> Observation {
        self.cand = cand;
        self.observe()
    }

    /// Uniformly random per-UAV candidates.
    pub fn random_candidates(&self, rng: &mut ChaCha8Rng) -> [usize; UAVS] {
        let n = self.counts();
        std::array::from_fn(|m| rng.random_range(0..n[m]))
    }

    /// The row of the current placement in the current phase.
    pub fn observe(&self) -> Observation {
        self.observe_at(self.phase, self.cand)
    }

    /// The row of per-UAV candidates `cand` in phase `phase` (< `phases()`), whatever the
    /// environment's own state: what a batch of episodes over one environment looks up.
    pub fn observe_at(&self, phase: usize, cand: [usize; UAVS]) -> Observation {
        let index = self.placements.index(cand);
        let row = &self.tables[phase].rows[index];
        Observation {
            index,
            reward: row.reward,
            m: row.m,
        }
    }

    /// The candidates after moves `moves` from `cand` (the move rule above), whatever the
    /// environment's own state. `step` is this applied to the current candidates.
    pub fn successor(&self, cand: [usize; UAVS], moves: [usize; UAVS]) -> [usize; UAVS] {
        std::array::from_fn(|m| self.next[m][cand[m]][moves[m]])
    }

    /// UAV `m`'s candidate after move `a` from candidate `c` (the move rule above).
    pub fn moved(&self, m: usize, c: usize, a: usize) -> usize {
        self.next[m][c][a]
    }

    /// Applies move `moves[m]` to every UAV m at once and returns the new row.
    pub fn step(&mut self, moves: [usize; UAVS]) -> Observation {
        self.cand = self.successor(self.cand, moves);
        self.observe()
    }

    /// UAV `m`'s position (x, y, z) normalised to [0, 1] in the box of all UAVs' candidates
    /// (0 on an axis of one value).
    pub fn normalised(&self, m: usize) -> [f64; 3] {
        self.normalised_of(m, self.cand[m])
    }

    /// `normalised` of UAV `m` at its candidate `c`.
    pub fn normalised_of(&self, m: usize, c: usize) -> [f64; 3] {
        let pos = self.placements.per_uav[m][c].pos.to_array();
        let (lo, span) = self.frame;
        std::array::from_fn(|i| {
            if span[i] > 0.0 {
                (pos[i] - lo[i]) / span[i]
            } else {
                0.0
            }
        })
    }

    /// Agent `m`'s state (Algorithm 3): its own normalised (x, y, z), then — with
    /// `neighbours` — every other UAV's normalised (x, y) in UAV order. 3 + 2·2 = 7 values
    /// with neighbours, 3 without (IRL).
    pub fn agent_state(&self, m: usize, neighbours: bool) -> Vec<f64> {
        let mut s = vec![0.0; agent_state_len(neighbours)];
        self.agent_state_into(self.cand, m, neighbours, &mut s);
        s
    }

    /// `agent_state` of the UAVs at candidates `cand`, whatever the environment's own, into
    /// the first `agent_state_len(neighbours)` values of `out`: the one layout the learners
    /// and the Python environments (a batch of episodes over one environment) observe.
    pub fn agent_state_into(
        &self,
        cand: [usize; UAVS],
        m: usize,
        neighbours: bool,
        out: &mut [f64],
    ) {
        out[..3].copy_from_slice(&self.normalised_of(m, cand[m]));
        if neighbours {
            for (k, c) in (0..UAVS).filter(|c| *c != m).enumerate() {
                out[3 + 2 * k..5 + 2 * k].copy_from_slice(&self.normalised_of(c, cand[c])[..2]);
            }
        }
    }

    /// The joint state of CRL: every UAV's normalised (x, y, z), 9 values.
    pub fn joint_state(&self) -> Vec<f64> {
        let mut s = vec![0.0; JOINT_STATE_LEN];
        self.joint_state_into(self.cand, &mut s);
        s
    }

    /// `joint_state` of the UAVs at candidates `cand`, whatever the environment's own, into
    /// the first `JOINT_STATE_LEN` values of `out`.
    pub fn joint_state_into(&self, cand: [usize; UAVS], out: &mut [f64]) {
        for m in 0..UAVS {
            out[3 * m..3 * m + 3].copy_from_slice(&self.normalised_of(m, cand[m]));
        }
    }
}

/// Values of an agent's state (`Env::agent_state`): its own (x, y, z), and with `neighbours`
/// the other UAVs' (x, y).
pub const fn agent_state_len(neighbours: bool) -> usize {
    if neighbours {
        3 + 2 * (UAVS - 1)
    } else {
        3
    }
}

/// Values of the joint state (`Env::joint_state`): every UAV's (x, y, z).
pub const JOINT_STATE_LEN: usize = 3 * UAVS;

/// The box of all UAVs' candidates (min corner, extent) [m]. States are positions in this one
/// frame rather than per-UAV grid indices: the agents average their weights into one network
/// (Algorithm 3), and with per-UAV indices UAV1 at its first candidate and UAV2 at its first
/// would look alike although they are 700 m apart.
fn common_frame(p: &Placements) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for c in p.per_uav.iter().flatten() {
        for (i, v) in c.pos.to_array().into_iter().enumerate() {
            lo[i] = lo[i].min(v);
            hi[i] = hi[i].max(v);
        }
    }
    (lo, std::array::from_fn(|i| hi[i] - lo[i]))
}

fn check_table(t: &PhaseTable, p: usize, hash: &str, placements: usize) -> Result<()> {
    if t.meta.scenario_hash != hash {
        return Err(Error::Invalid(format!(
            "the table of phase {p} was made from another scenario (hash {} , this scenario has {}); \
             rebuild the tables with `skyhaul table` for this scenario",
            &t.meta.scenario_hash[..t.meta.scenario_hash.len().min(12)],
            &hash[..hash.len().min(12)]
        )));
    }
    if t.meta.phase != p {
        return Err(Error::Invalid(format!(
            "table number {p} holds phase {}; pass phases in order",
            t.meta.phase
        )));
    }
    if t.rows.len() != placements {
        return Err(Error::Invalid(format!(
            "the table of phase {p} has {} rows, the scenario has {placements} placements",
            t.rows.len()
        )));
    }
    Ok(())
}

/// Every candidate's successor under every move, per the coordinate-by-coordinate rule.
fn move_graph(p: &Placements, m: usize) -> Vec<[usize; MOVES]> {
    let dims = p.grid_dims[m];
    p.per_uav[m]
        .iter()
        .enumerate()
        .map(|(ci, c)| {
            std::array::from_fn(|a| {
                let d = move_vector(a);
                let mut g = [c.ix, c.iy, c.iz];
                for axis in 0..3 {
                    let to = g[axis] as i64 + d[axis] as i64;
                    if to < 0 || to >= dims[axis] as i64 {
                        continue;
                    }
                    let mut trial = g;
                    trial[axis] = to as usize;
                    if p.find(m, trial[0], trial[1], trial[2]).is_some() {
                        g = trial;
                    }
                }
                p.find(m, g[0], g[1], g[2]).unwrap_or(ci)
            })
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::kpi::PlacementKpis;
    use crate::reward::Normalisation;
    use crate::table::{ReferenceKpis, References, TableMeta, TableRow};

    /// A synthetic table of `scenario` for phase `phase`: row rewards from `f(index, cand)`
    /// (returning R and M1..M3); dummy KPIs and metadata.
    pub(crate) fn synthetic_table(
        scenario: &Scenario,
        phase: usize,
        f: impl Fn([usize; UAVS]) -> (f64, [f64; UAVS]),
    ) -> PhaseTable {
        let p = Placements::new(scenario);
        let rows: Vec<TableRow> = (0..p.len())
            .map(|index| {
                let c = p.decode(index);
                let (reward, m) = f(std::array::from_fn(|m| c[m]));
                TableRow {
                    index,
                    pos: crate::layout::PerUav::filled(UAVS, [0.0; 3]),
                    kpi: PlacementKpis::default(),
                    reward,
                    m,
                }
            })
            .collect();
        let opt = rows
            .iter()
            .max_by(|a, b| a.reward.total_cmp(&b.reward))
            .cloned()
            .unwrap();
        let reference = ReferenceKpis {
            mc: Default::default(),
            region: Default::default(),
            mean_dl_all: 0.0,
            mean_ul_all: 0.0,
        };
        let meta = TableMeta {
            skyhaul_version: "test".into(),
            scenario_name: scenario.name.clone(),
            scenario_hash: scenario.model_hash(),
            phase,
            placements: rows.len(),
            opt,
            reference: References {
                seven_macro: reference.clone(),
                six_macro: reference,
            },
            normalisation: Normalisation::over(&[PlacementKpis::default()]),
            backend: "cpu".into(),
            adapter: "synthetic".into(),
            eval_seconds: 0.0,
            fallback: None,
            degenerate: Vec::new(),
            traffic_spread: None,
        };
        PhaseTable { meta, rows }
    }

    /// Rewards that identify the placement: R = index, M_m = candidate of UAV m.
    fn identity_tables(s: &Scenario, phases: usize) -> Vec<PhaseTable> {
        (0..phases)
            .map(|ph| {
                let p = Placements::new(s);
                synthetic_table(s, ph, |c| {
                    (p.index(c) as f64 + ph as f64 * 1e6, c.map(|x| x as f64))
                })
            })
            .collect()
    }

    #[test]
    fn moves_follow_the_grid_and_keep_blocked_coordinates() {
        let s = Scenario::paper();
        let tables = identity_tables(&s, 1);
        let env = Env::new(&s, &tables).unwrap();
        let p = env.placements();
        for m in 0..UAVS {
            let dims = p.grid_dims[m];
            for (ci, c) in p.per_uav[m].iter().enumerate() {
                assert_eq!(env.moved(m, ci, STAY), ci);
                for a in 0..MOVES {
                    let d = move_vector(a);
                    let to = &p.per_uav[m][env.moved(m, ci, a)];
                    // Each coordinate either made its step or kept its value.
                    for (axis, (old, new)) in [(c.ix, to.ix), (c.iy, to.iy), (c.iz, to.iz)]
                        .into_iter()
                        .enumerate()
                    {
                        let stepped = old as i64 + d[axis] as i64;
                        assert!(
                            new as i64 == stepped || new == old,
                            "uav {m} cand {ci} move {a}"
                        );
                        assert!(new < dims[axis]);
                    }
                }
            }
        }
        // z is never blocked by the separation rule: the z-only moves always work.
        let c0 = &p.per_uav[0][0];
        assert_eq!(c0.iz, 0);
        assert_eq!(p.per_uav[0][env.moved(0, 0, 14)].iz, 1); // (0, 0, +1)
        assert_eq!(env.moved(0, 0, 12), 0); // (0, 0, -1) off the grid
    }

    #[test]
    fn a_diagonal_into_an_excluded_point_keeps_only_that_coordinate() {
        let s = Scenario::paper();
        let tables = identity_tables(&s, 1);
        let env = Env::new(&s, &tables).unwrap();
        let p = env.placements();
        // Candidates whose +x neighbour on the grid is excluded while +y is allowed: the move
        // (+1, +1, 0) keeps x and makes the y step.
        let mut checked = 0;
        for m in 0..UAVS {
            for (ci, c) in p.per_uav[m].iter().enumerate() {
                let x_ok = p.find(m, c.ix + 1, c.iy, c.iz).is_some();
                let y_ok = p.find(m, c.ix, c.iy + 1, c.iz).is_some();
                if !x_ok && y_ok && c.ix + 1 < p.grid_dims[m][0] {
                    // x is tried first, from the old y: blocked, so x stays; then y steps.
                    let to = &p.per_uav[m][env.moved(m, ci, 9 * 2 + 3 * 2 + 1)];
                    assert_eq!(
                        (to.ix, to.iy, to.iz),
                        (c.ix, c.iy + 1, c.iz),
                        "uav {m} cand {ci}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(
            checked > 0,
            "the paper grid has excluded points next to allowed ones"
        );
    }

    #[test]
    fn steps_look_up_the_moved_placement_and_phases_keep_positions() {
        let s = Scenario::paper();
        let tables = identity_tables(&s, 2);
        let mut env = Env::new(&s, &tables).unwrap();
        let start = [3, 5, 7];
        env.place(start);
        let moves = [14, 12, 22];
        let o = env.step(moves);
        let want: [usize; UAVS] = std::array::from_fn(|m| env.moved(m, start[m], moves[m]));
        assert_eq!(env.candidates(), want);
        assert_eq!(o.index, env.placements().index(want));
        assert_eq!(o.reward, o.index as f64);
        assert_eq!(o.m, want.map(|x| x as f64));
        env.set_phase(1).unwrap();
        assert_eq!(env.candidates(), want);
        assert_eq!(env.observe().reward, o.index as f64 + 1e6);
    }

    #[test]
    fn refuses_a_table_of_another_scenario() {
        let s = Scenario::paper();
        let mut other = Scenario::paper();
        other.seed += 1;
        let tables = identity_tables(&other, 1);
        let e = Env::new(&s, &tables).unwrap_err().to_string();
        assert!(e.contains("another scenario"), "{e}");
    }

    #[test]
    fn agent_states_are_positions_in_one_common_frame() {
        let s = Scenario::paper();
        let tables = identity_tables(&s, 1);
        let mut env = Env::new(&s, &tables).unwrap();
        let n = env.counts();
        env.place([n[0] - 1, 0, n[2] - 1]);
        let p = env.placements();
        // The paper's candidates span x -600..600, y -514..514, z 10..20 m.
        let norm = |v: f64, lo: f64, hi: f64| (v - lo) / (hi - lo);
        let last = p.per_uav[2][n[2] - 1].pos;
        let s0 = env.agent_state(0, true);
        assert_eq!(s0.len(), 7);
        assert_eq!(s0[2], 1.0); // UAV1's last candidate is at the top height
        assert!((s0[5] - norm(last.x, -600.0, 600.0)).abs() < 1e-12);
        assert!((s0[6] - norm(last.y, -514.0, 514.0)).abs() < 1e-12);
        // First candidates of UAV1 and UAV2 are far apart, and their states say so.
        env.place([0, 0, 0]);
        let (a, b) = (env.normalised(0), env.normalised(1));
        assert!((a[0] - b[0]).abs() > 0.5, "{a:?} vs {b:?}");
        assert_eq!(env.agent_state(1, false).len(), 3);
        assert_eq!(env.joint_state().len(), 9);
        assert!(env.joint_state().iter().all(|x| (0.0..=1.0).contains(x)));
        // The `_into` forms read the candidates given, not the environment's own.
        let (here, there) = ([0, 0, 0], [n[0] - 1, 1, n[2] - 1]);
        let mut other = env.clone();
        other.place(there);
        let mut a = [f64::NAN; 8];
        env.agent_state_into(there, 2, true, &mut a);
        assert_eq!(a[..7], other.agent_state(2, true)[..]);
        assert!(a[7].is_nan());
        let mut j = [0.0; JOINT_STATE_LEN];
        env.joint_state_into(there, &mut j);
        assert_eq!(j[..], other.joint_state()[..]);
        assert_eq!(env.candidates(), here);
    }
}
