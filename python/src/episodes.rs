//! The environments' Rust side: `_Episodes` steps `skyhaul::agents::episodes::Episodes` (one
//! episode for `PlacementEnv` and `parallel_env`, N for `VectorPlacementEnv`) and builds the
//! observations, rewards and infos; `_RustEnv` is `skyhaul::agents::env::Env` itself, as
//! `skyhaul train` drives it, for the replay tests; `paper_schedule` is the schedule
//! `skyhaul train` runs through.
//!
//! Observations are the learners' states (`Env::agent_state_into`, `Env::joint_state_into`,
//! SPEC.md 10): the joint view is every UAV's normalised (x, y, z) (9 values), an agent's view
//! its own (x, y, z) and the other UAVs' (x, y) in UAV order (7 values); with
//! `observe_phase`, the phase index is appended as a float. Rewards are the learners'
//! (`Episodes::rewards`, `rewards::step_rewards`; the joint view's `rewards::objective`, what
//! CRL learns from).

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use skyhaul::agents::env::{agent_state_len, Env, Observation, JOINT_STATE_LEN, MOVES, STAY};
use skyhaul::agents::episodes::{Episodes, Start, Step};
use skyhaul::agents::rewards::objective;
use skyhaul::agents::schedule::paper_schedule as schedule_of;
// The environments are the paper's three UAVs' (`Env` refuses other counts).
use skyhaul::layout::PAPER_UAVS as UAVS;
use skyhaul::scenario::agents::RewardSource;
use skyhaul::table::PhaseTable;
use skyhaul::Scenario;

use crate::errors::{guard, to_py};
use crate::table::PyTable;
use crate::{check_candidates, PyScenario};

/// The `[agents] reward` sources, as the scenario spells them.
pub(crate) const REWARD_SOURCES: [RewardSource; 3] = [
    RewardSource::Eq10,
    RewardSource::Global,
    RewardSource::Difference,
];

/// The spelling of `source` in a scenario file (its serde name).
pub(crate) fn source_name(source: RewardSource) -> String {
    serde_json::to_value(source)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn parse_source(s: &str) -> PyResult<RewardSource> {
    REWARD_SOURCES
        .into_iter()
        .find(|r| source_name(*r) == s)
        .ok_or_else(|| {
            let names: Vec<String> = REWARD_SOURCES
                .iter()
                .map(|r| format!("{:?}", source_name(*r)))
                .collect();
            PyValueError::new_err(format!(
                "reward {s:?}: expected one of {} (the scenario's [agents] reward)",
                names.join(", ")
            ))
        })
}

/// Agents' state values with every other UAV a neighbour (the Python agents' view).
const AGENT_LEN: usize = agent_state_len(true);

/// Tables from Python `Table`s, phase p at position p (the `Env`'s checks follow).
fn shared_tables(tables: &[PyRef<'_, PyTable>]) -> Arc<[PhaseTable]> {
    tables.iter().map(|t| (*t.inner).clone()).collect()
}

/// Three moves from an action: an integer NumPy array, a list or a tuple of 3 values in
/// 0..=26.
fn moves_of(a: &Bound<'_, PyAny>) -> PyResult<[usize; UAVS]> {
    let v: Vec<i64> = if let Ok(arr) = a.downcast::<PyArray1<i64>>() {
        arr.readonly().as_slice()?.to_vec()
    } else if let Ok(arr) = a.downcast::<numpy::PyUntypedArray>() {
        if arr.ndim() != 1 {
            return Err(PyValueError::new_err(format!(
                "action: an array of shape {:?}, one move per UAV ({UAVS}) expected",
                arr.shape()
            )));
        }
        arr.call_method0("tolist")?.extract()?
    } else {
        a.extract()?
    };
    check_moves(&v, "action")
}

fn check_moves(v: &[i64], what: &str) -> PyResult<[usize; UAVS]> {
    if v.len() != UAVS {
        return Err(PyValueError::new_err(format!(
            "{what}: {} values, one move per UAV ({UAVS}) expected",
            v.len()
        )));
    }
    let mut out = [0usize; UAVS];
    for m in 0..UAVS {
        if v[m] < 0 || v[m] >= MOVES as i64 {
            return Err(PyValueError::new_err(format!(
                "{what}: UAV{} move {} is out of range; valid: 0..={}",
                m + 1,
                v[m],
                MOVES - 1
            )));
        }
        out[m] = v[m] as usize;
    }
    Ok(out)
}

/// A batch of episodes and how its observations and rewards are made.
#[pyclass(name = "_Episodes", module = "skyhaul")]
pub struct PyEpisodes {
    e: Episodes<'static>,
    scenario: Arc<Scenario>,
    source: RewardSource,
    /// Whether the agents exchange metrics (eq. 10 over every UAV; without: the own M_m).
    exchange: bool,
    observe_phase: bool,
    /// Opt's reward of each phase.
    opt: Vec<f64>,
    /// `Step`s of the last batched call, reused.
    out: Vec<Step>,
}

impl PyEpisodes {
    fn joint_obs(&self, cand: [usize; UAVS], phase: usize, out: &mut [f64]) {
        self.e.env().joint_state_into(cand, out);
        if self.observe_phase {
            out[JOINT_STATE_LEN] = phase as f64;
        }
    }

    fn agent_obs(&self, cand: [usize; UAVS], phase: usize, m: usize, out: &mut [f64]) {
        self.e.env().agent_state_into(cand, m, true, out);
        if self.observe_phase {
            out[AGENT_LEN] = phase as f64;
        }
    }

    fn jdim(&self) -> usize {
        JOINT_STATE_LEN + self.observe_phase as usize
    }

    fn adim(&self) -> usize {
        AGENT_LEN + self.observe_phase as usize
    }

    /// Each agent's reward for step `s`: what the learners learn from.
    fn per_agent(&self, s: &Step) -> [f64; UAVS] {
        self.e.rewards(s, self.source, self.exchange).learn
    }

    /// The centralised view's reward: CRL's, the team objective of the placement reached.
    fn joint(&self, s: &Step) -> f64 {
        objective(self.source, &s.obs)
    }

    fn check_env(&self, i: i64) -> PyResult<usize> {
        if i < 0 || i as u64 >= self.e.len() as u64 {
            return Err(PyIndexError::new_err(format!(
                "environment {i} is out of range; valid: 0..={}",
                self.e.len() - 1
            )));
        }
        Ok(i as usize)
    }

    /// The info of one step: placement, candidates, phase, step, R, M1..M3, Opt and the
    /// ratio to it, the MC users' KPIs and the all-user means of the placement.
    fn info<'py>(&self, py: Python<'py>, s: &Step) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let row = &self.e.env().table(s.phase).rows[s.obs.index];
        let opt = self.opt[s.phase];
        d.set_item("placement", s.obs.index)?;
        d.set_item("candidates", (s.cand[0], s.cand[1], s.cand[2]))?;
        d.set_item("phase", s.phase)?;
        d.set_item("step", s.t)?;
        d.set_item("reward_global", s.obs.reward)?;
        d.set_item("local_metrics", (s.obs.m[0], s.obs.m[1], s.obs.m[2]))?;
        d.set_item("opt_reward", opt)?;
        d.set_item("ratio_to_opt", s.obs.reward / opt)?;
        let k = &row.kpi.mc;
        d.set_item("drop_dl", k.drop_dl)?;
        d.set_item("drop_ul", k.drop_ul)?;
        d.set_item("dl_p5", k.dl_p5)?;
        d.set_item("ul_p5", k.ul_p5)?;
        d.set_item("dl_p50", k.dl_p50)?;
        d.set_item("ul_p50", k.ul_p50)?;
        d.set_item("mean_dl_all", row.kpi.mean_dl_all)?;
        d.set_item("mean_ul_all", row.kpi.mean_ul_all)?;
        Ok(d)
    }

    fn joint_result<'py>(
        &self,
        py: Python<'py>,
        s: &Step,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let mut o = vec![0.0; self.jdim()];
        self.joint_obs(s.cand, s.phase, &mut o);
        Ok((PyArray1::from_vec(py, o), self.info(py, s)?))
    }

    fn agents_result<'py>(
        &self,
        py: Python<'py>,
        s: &Step,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
        let d = self.adim();
        let mut o = vec![0.0; UAVS * d];
        for m in 0..UAVS {
            self.agent_obs(s.cand, s.phase, m, &mut o[m * d..(m + 1) * d]);
        }
        let arr = PyArray1::from_vec(py, o).reshape([UAVS, d])?;
        Ok((arr, self.info(py, s)?))
    }
}

#[pymethods]
impl PyEpisodes {
    /// `num_envs` episodes of `scenario` over `tables` (the Tables of phases 0, 1, … in
    /// order) through `schedule` ((phase, steps) pairs), from `start` (3 candidate indices,
    /// or None for uniformly random starts), rewards from `reward` (an `[agents] reward`
    /// source) with or without the agents' `exchange` of metrics.
    #[new]
    #[pyo3(signature = (scenario, tables, schedule, start, num_envs, seed, reward, exchange, observe_phase))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario: PyRef<'_, PyScenario>,
        tables: Vec<PyRef<'_, PyTable>>,
        schedule: Vec<(i64, i64)>,
        start: Option<Vec<i64>>,
        num_envs: i64,
        seed: u64,
        reward: &str,
        exchange: bool,
        observe_phase: bool,
    ) -> PyResult<Self> {
        let source = parse_source(reward)?;
        if !(1..=1 << 24).contains(&num_envs) {
            return Err(PyValueError::new_err(format!(
                "num_envs {num_envs} is out of range; valid: 1..={}",
                1 << 24
            )));
        }
        let mut sch = Vec::with_capacity(schedule.len());
        for (i, (p, n)) in schedule.iter().enumerate() {
            if *p < 0 || *n < 1 {
                return Err(PyValueError::new_err(format!(
                    "schedule entry {i} ({p}, {n}): the phase must be ≥ 0 and the steps ≥ 1"
                )));
            }
            sch.push((*p as usize, *n as usize));
        }
        let start = match start {
            None => Start::Random,
            Some(c) => {
                let c = check_candidates(&scenario.placements, &c)?;
                Start::Fixed(std::array::from_fn(|m| c.get(m).copied().unwrap_or(0)))
            }
        };
        let s = scenario.inner.clone();
        let t = shared_tables(&tables);
        guard(|| {
            let env = Env::shared(&s, t).map_err(to_py)?;
            let opt = (0..env.phases())
                .map(|p| env.table(p).meta.opt.reward)
                .collect();
            let e = Episodes::new(env, sch, start, num_envs as usize, seed).map_err(to_py)?;
            Ok(PyEpisodes {
                e,
                scenario: s,
                source,
                exchange,
                observe_phase,
                opt,
                out: Vec::new(),
            })
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.e.len()
    }

    /// Steps of one episode (the schedule's total).
    #[getter]
    fn episode_steps(&self) -> usize {
        self.e.episode_steps()
    }

    /// Number of phase tables the environment holds.
    #[getter]
    fn phases(&self) -> usize {
        self.e.env().phases()
    }

    #[getter]
    fn joint_dim(&self) -> usize {
        self.jdim()
    }

    #[getter]
    fn agent_dim(&self) -> usize {
        self.adim()
    }

    /// Opt's reward of each phase.
    #[getter]
    fn opt_rewards(&self) -> Vec<f64> {
        self.opt.clone()
    }

    /// Per-UAV candidates of episode `i`.
    fn candidates(&self, i: i64) -> PyResult<(usize, usize, usize)> {
        let c = self.e.candidates(self.check_env(i)?);
        Ok((c[0], c[1], c[2]))
    }

    /// Episode `i`'s joint observation now (its phase: the last lookup's).
    fn state<'py>(&self, py: Python<'py>, i: i64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let i = self.check_env(i)?;
        let mut o = vec![0.0; self.jdim()];
        self.joint_obs(self.e.candidates(i), self.e.phase(i), &mut o);
        Ok(PyArray1::from_vec(py, o))
    }

    /// Resets episode `i` (reseeding its random stream with `seed`): (joint obs, info).
    #[pyo3(signature = (i, seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        i: i64,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let i = self.check_env(i)?;
        let s = guard(|| Ok(self.e.reset(i, seed)))?;
        self.joint_result(py, &s)
    }

    /// One step of episode 0 with `action` (3 moves): (joint obs, reward, terminated,
    /// truncated, info), Gymnasium's step.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let moves = moves_of(action)?;
        let s = guard(|| self.e.step(0, moves).map_err(to_py))?;
        let (o, info) = self.joint_result(py, &s)?;
        Ok((o, self.joint(&s), false, s.truncated, info))
    }

    /// Resets episode 0 for the agents' view: (obs (3, D), info).
    #[pyo3(signature = (seed = None))]
    fn reset_agents<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
        let s = guard(|| Ok(self.e.reset(0, seed)))?;
        self.agents_result(py, &s)
    }

    /// One step of episode 0 with one move per agent: (obs (3, D), rewards (3), truncated,
    /// info).
    #[allow(clippy::type_complexity)]
    fn step_agents<'py>(
        &mut self,
        py: Python<'py>,
        moves: Vec<i64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        (f64, f64, f64),
        bool,
        Bound<'py, PyDict>,
    )> {
        let moves = check_moves(&moves, "actions")?;
        let s = guard(|| self.e.step(0, moves).map_err(to_py))?;
        let r = self.per_agent(&s);
        let (o, info) = self.agents_result(py, &s)?;
        Ok((o, (r[0], r[1], r[2]), s.truncated, info))
    }

    /// Resets every episode (episode i's stream seeded with `seed + i`, or kept with None):
    /// (obs (N, D), info of arrays).
    #[pyo3(signature = (seed = None))]
    fn reset_all<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
        let n = self.e.len();
        let out: Vec<Step> = guard(|| {
            Ok((0..n)
                .map(|i| self.e.reset(i, seed.map(|s| s.wrapping_add(i as u64))))
                .collect())
        })?;
        self.out = out;
        let (obs, _, _, info) = self.batch_arrays(py)?;
        Ok((obs, info))
    }

    /// Steps every episode with `actions` ((N, 3) int64): (obs (N, D), rewards (N),
    /// terminated (N), truncated (N), info of arrays). An episode that was over is reset
    /// instead (reward 0; Gymnasium's next-step autoreset).
    #[allow(clippy::type_complexity)]
    fn step_all<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, i64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = self.e.len();
        let a = actions.as_array();
        if a.shape() != [n, UAVS] {
            return Err(PyValueError::new_err(format!(
                "actions: shape {:?}, ({n}, {UAVS}) expected",
                a.shape()
            )));
        }
        let mut moves = Vec::with_capacity(n);
        for (i, row) in a.outer_iter().enumerate() {
            let mut mv = [0usize; UAVS];
            for m in 0..UAVS {
                let v = row[m];
                if !(0..MOVES as i64).contains(&v) {
                    return Err(PyValueError::new_err(format!(
                        "actions: environment {i}, UAV{} move {v} is out of range; valid: 0..={}",
                        m + 1,
                        MOVES - 1
                    )));
                }
                mv[m] = v as usize;
            }
            moves.push(mv);
        }
        if self.out.len() != n {
            // Overwritten by `step_all` before it is read.
            let blank = Step {
                obs: Observation {
                    index: 0,
                    reward: 0.0,
                    m: [0.0; UAVS],
                },
                cand: [0; UAVS],
                before: [0; UAVS],
                moves: [STAY; UAVS],
                phase: 0,
                t: 0,
                truncated: false,
                reset: false,
            };
            self.out = vec![blank; n];
        }
        let mut out = std::mem::take(&mut self.out);
        let r = guard(|| self.e.step_all(&moves, &mut out).map_err(to_py));
        self.out = out;
        r?;
        let (obs, rew, trunc, info) = self.batch_arrays(py)?;
        let term = PyArray1::from_vec(py, vec![false; n]);
        Ok((obs, rew, term, trunc, info))
    }

    /// The scenario map of episode `i`'s phase with its UAVs where they stand, their donor
    /// links dashed: an (H, W, 3) uint8 RGB array.
    fn render<'py>(&self, py: Python<'py>, i: i64) -> PyResult<Bound<'py, PyAny>> {
        let i = self.check_env(i)?;
        let cand = self.e.candidates(i);
        let env = self.e.env();
        let index = env.placements().index(cand);
        let phase = self.e.phase(i);
        let row = &env.table(phase).rows[index];
        let title = format!(
            "Scenario {}: phase {phase}, placement #{index}, reward {:.4} ({:.1} % of Opt)",
            self.scenario.name,
            row.reward,
            100.0 * row.reward / self.opt[phase]
        );
        let s = self.scenario.clone();
        let row = row.clone();
        let (rgb, w, h) = py.allow_threads(move || {
            guard(|| {
                let map = skyhaul::reproduce::map_at(&s, phase, &row, title);
                skyhaul::plots::rgb(&map, std::path::Path::new("render()")).map_err(to_py)
            })
        })?;
        Ok(PyArray1::from_vec(py, rgb)
            .reshape([h as usize, w as usize, 3])?
            .into_any())
    }
}

impl PyEpisodes {
    /// The arrays of the last batched call (`self.out`).
    #[allow(clippy::type_complexity)]
    fn batch_arrays<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = self.out.len();
        let d = self.jdim();
        let mut obs = vec![0.0; n * d];
        let mut rew = Vec::with_capacity(n);
        let mut trunc = Vec::with_capacity(n);
        let mut placement = Vec::with_capacity(n);
        let mut phase = Vec::with_capacity(n);
        let mut rg = Vec::with_capacity(n);
        let mut ratio = Vec::with_capacity(n);
        for (i, s) in self.out.iter().enumerate() {
            self.joint_obs(s.cand, s.phase, &mut obs[i * d..(i + 1) * d]);
            rew.push(if s.reset { 0.0 } else { self.joint(s) });
            trunc.push(s.truncated);
            placement.push(s.obs.index as i64);
            phase.push(s.phase as i64);
            rg.push(s.obs.reward);
            ratio.push(s.obs.reward / self.opt[s.phase]);
        }
        let info = PyDict::new(py);
        let all = PyArray1::from_vec(py, vec![true; n]);
        for (k, v) in [
            ("placement", PyArray1::from_vec(py, placement).into_any()),
            ("phase", PyArray1::from_vec(py, phase).into_any()),
            ("reward_global", PyArray1::from_vec(py, rg).into_any()),
            ("ratio_to_opt", PyArray1::from_vec(py, ratio).into_any()),
        ] {
            info.set_item(k, v)?;
            info.set_item(format!("_{k}"), &all)?;
        }
        Ok((
            PyArray1::from_vec(py, obs).reshape([n, d])?,
            PyArray1::from_vec(py, rew),
            PyArray1::from_vec(py, trunc),
            info,
        ))
    }
}

/// `skyhaul::agents::env::Env` itself, as `skyhaul train` drives it: place, set the phase,
/// step. For tests that replay moves through it and through the Python environments.
#[pyclass(name = "_RustEnv", module = "skyhaul", unsendable)]
pub struct PyRustEnv {
    env: Env<'static>,
}

#[pymethods]
impl PyRustEnv {
    #[new]
    fn new(scenario: PyRef<'_, PyScenario>, tables: Vec<PyRef<'_, PyTable>>) -> PyResult<Self> {
        let s = scenario.inner.clone();
        let t = shared_tables(&tables);
        guard(|| {
            Ok(PyRustEnv {
                env: Env::shared(&s, t).map_err(to_py)?,
            })
        })
    }

    /// Puts the UAVs at `candidates`: (index, R, (M1, M2, M3)) there.
    fn place(&mut self, candidates: Vec<i64>) -> PyResult<(usize, f64, (f64, f64, f64))> {
        let c = check_candidates(self.env.placements(), &candidates)?;
        Ok(obs_tuple(self.env.place(std::array::from_fn(|m| c[m]))))
    }

    fn set_phase(&mut self, phase: usize) -> PyResult<()> {
        self.env.set_phase(phase).map_err(to_py)
    }

    /// Applies one move per UAV: (index, R, (M1, M2, M3)).
    fn step(&mut self, moves: Vec<i64>) -> PyResult<(usize, f64, (f64, f64, f64))> {
        let mv = check_moves(&moves, "moves")?;
        Ok(obs_tuple(self.env.step(mv)))
    }

    fn candidates(&self) -> (usize, usize, usize) {
        let c = self.env.candidates();
        (c[0], c[1], c[2])
    }

    /// Agent `m`'s state (`Env::agent_state`, with neighbours).
    fn agent_state(&self, m: usize) -> PyResult<Vec<f64>> {
        if m >= UAVS {
            return Err(PyValueError::new_err("agent is 0..=2"));
        }
        Ok(self.env.agent_state(m, true))
    }

    /// The joint state (`Env::joint_state`).
    fn joint_state(&self) -> Vec<f64> {
        self.env.joint_state()
    }
}

fn obs_tuple(o: Observation) -> (usize, f64, (f64, f64, f64)) {
    (o.index, o.reward, (o.m[0], o.m[1], o.m[2]))
}

/// The schedule `skyhaul train` runs its learners through: (phase, environment steps) of
/// every phase of `scenario`, from its `[agents]` iterations and steps per iteration.
#[pyfunction]
pub fn paper_schedule(scenario: PyRef<'_, PyScenario>) -> Vec<(usize, usize)> {
    schedule_of(&scenario.inner)
}
