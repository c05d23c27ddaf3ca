//! `skyhaul._skyhaul`: the Python bindings of the skyhaul library. Every model computation
//! and every environment step runs in the Rust library; this crate only converts. The
//! pure-Python package `skyhaul` (python/skyhaul/) builds the public API on these classes.
//!
//! Errors: every `skyhaul::Error` becomes a Python exception (`errors::to_py`), and every
//! entry point runs under `guard`, so a panic becomes a `RuntimeError` instead of unwinding
//! into the interpreter.

mod episodes;
mod errors;
mod table;

use std::path::PathBuf;
use std::sync::Arc;

use numpy::PyArray2;
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

// The learners' environments are the paper's three UAVs'; the placements any count's.
use skyhaul::layout::{PerUav, PAPER_UAVS as UAVS};
use skyhaul::placement::Placements;
use skyhaul::Scenario;

use errors::{guard, to_py};

/// A resolved, validated scenario (SPEC.md 2-9 and its `[agents]` section).
#[pyclass(name = "Scenario", module = "skyhaul", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: Arc<Scenario>,
    pub(crate) placements: Arc<Placements>,
}

impl PyScenario {
    pub(crate) fn new(s: Scenario) -> Self {
        let placements = Arc::new(Placements::new(&s));
        PyScenario {
            inner: Arc::new(s),
            placements,
        }
    }
}

/// A TOML document rather than a path: it holds a line break, a `=` or a `[`.
fn looks_like_toml(s: &str) -> bool {
    s.contains(['\n', '=', '['])
}

#[pymethods]
impl PyScenario {
    /// The paper scenario (built in).
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        guard(|| Ok(PyScenario::new(Scenario::paper())))
    }

    /// A scenario from a TOML file (a `str` or `os.PathLike` naming one) or from TOML text
    /// (a `str` holding a line break, `=` or `[`); `"paper"` is the built-in scenario. Keys
    /// left out take the paper's values. Raises `ValueError` naming the field and its valid
    /// range for a bad value, `FileNotFoundError` / `OSError` for a file that cannot be read.
    #[staticmethod]
    fn from_toml(source: &Bound<'_, PyAny>) -> PyResult<Self> {
        if source.is_instance_of::<PyString>() {
            let text: String = source.extract()?;
            if looks_like_toml(&text) {
                return guard(|| {
                    Scenario::from_toml(&text)
                        .map(PyScenario::new)
                        .map_err(to_py)
                });
            }
            if text == "paper" {
                return Self::paper();
            }
        }
        let path: PathBuf = source.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "Scenario.from_toml takes TOML text, a path (str or os.PathLike) or \"paper\", not {}",
                source.get_type().name().map(|n| n.to_string()).unwrap_or_default()
            ))
        })?;
        guard(|| {
            Scenario::from_file(&path)
                .map(PyScenario::new)
                .map_err(to_py)
        })
    }

    /// The resolved scenario as TOML: every key, with its valid range as a comment.
    fn to_toml(&self) -> PyResult<String> {
        guard(|| Ok(self.inner.to_toml()))
    }

    /// The model hash (hex SHA-256 of everything but `name` and `[agents]`): what a table
    /// records and `read_table` checks.
    #[getter]
    fn hash(&self) -> String {
        self.inner.model_hash()
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Number of phases.
    #[getter]
    fn phases(&self) -> usize {
        self.inner.phases.count
    }

    /// The placements: count, per-UAV candidates, index ↔ candidates.
    #[getter]
    fn placements(&self) -> PyPlacements {
        PyPlacements {
            inner: self.placements.clone(),
        }
    }

    /// The `[agents]` settings as a dict (iterations per phase, steps per iteration, …).
    #[getter]
    fn agents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner.agents)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        json_loads(py, &text)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, hash={:?}, placements={}, phases={})",
            self.inner.name,
            &self.inner.model_hash()[..12],
            self.placements.len(),
            self.inner.phases.count
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<PyScenario>>()
            .map(|o| o.inner == self.inner)
            .unwrap_or(false)
    }

    fn __hash__(&self) -> u64 {
        u64::from_str_radix(&self.inner.model_hash()[..15], 16).unwrap_or(0)
    }
}

pub(crate) fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// The placements of a scenario (SPEC.md 3): each UAV's candidates (x slowest, z fastest),
/// and the placement index, UAV1 slowest and UAV3 fastest.
#[pyclass(name = "Placements", module = "skyhaul", frozen)]
pub struct PyPlacements {
    inner: Arc<Placements>,
}

impl PyPlacements {
    fn check_index(&self, index: i64) -> PyResult<usize> {
        let n = self.inner.len();
        if index < 0 || index as u64 >= n as u64 {
            return Err(PyIndexError::new_err(format!(
                "placement index {index} is out of range; valid: 0..={}",
                n - 1
            )));
        }
        Ok(index as usize)
    }
}

#[pymethods]
impl PyPlacements {
    /// Number of placements.
    #[getter]
    fn count(&self) -> usize {
        self.inner.len()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// Number of candidates of each UAV, UAV1 first: a tuple of one per UAV.
    #[getter]
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.counts().iter())
    }

    /// Per-UAV candidate indices of placement `index`, a tuple of one per UAV.
    fn decode<'py>(&self, py: Python<'py>, index: i64) -> PyResult<Bound<'py, PyTuple>> {
        let c = self.inner.decode(self.check_index(index)?);
        PyTuple::new(py, c.iter())
    }

    /// Placement index of per-UAV candidate indices `candidates` (one integer per UAV).
    fn encode(&self, candidates: Vec<i64>) -> PyResult<usize> {
        let c = check_candidates(&self.inner, &candidates)?;
        Ok(self.inner.index(c))
    }

    /// UAV positions of placement `index`: a (K, 3) array for K UAVs, row m = UAV m+1's
    /// (x, y, z) [m].
    fn positions<'py>(&self, py: Python<'py>, index: i64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = self.inner.decode(self.check_index(index)?);
        let rows: Vec<Vec<f64>> = (0..c.len())
            .map(|m| self.inner.per_uav[m][c[m]].pos.to_array().to_vec())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// UAV `uav`'s (1..=K) candidates: an (n, 3) array of (x, y, z) [m] in candidate order.
    fn candidates<'py>(&self, py: Python<'py>, uav: i64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let k = self.inner.uavs();
        if !(1..=k as i64).contains(&uav) {
            return Err(PyValueError::new_err(format!(
                "uav {uav} is out of range; valid: 1..={k}"
            )));
        }
        let rows: Vec<Vec<f64>> = self.inner.per_uav[uav as usize - 1]
            .iter()
            .map(|c| c.pos.to_array().to_vec())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        let c: Vec<String> = self.inner.counts().iter().map(usize::to_string).collect();
        format!(
            "Placements(count={}, counts=({}))",
            self.inner.len(),
            c.join(", ")
        )
    }
}

/// One candidate index per UAV, each within its UAV's candidates.
pub(crate) fn check_candidates(p: &Placements, c: &[i64]) -> PyResult<PerUav<usize>> {
    if c.len() != p.uavs() {
        return Err(PyValueError::new_err(format!(
            "candidates: {} values given, one per UAV ({}) expected",
            c.len(),
            p.uavs()
        )));
    }
    let n = p.counts();
    let mut out = PerUav::filled(p.uavs(), 0);
    for m in 0..p.uavs() {
        if c[m] < 0 || c[m] as u64 >= n[m] as u64 {
            return Err(PyValueError::new_err(format!(
                "candidates: UAV{} candidate {} is out of range; valid: 0..={}",
                m + 1,
                c[m],
                n[m] - 1
            )));
        }
        out[m] = c[m] as usize;
    }
    Ok(out)
}

/// The version of the skyhaul library the module was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// Eq. 10 of agent `agent` (0-based) from local metrics `local` (M1..M3) with `neighbours`
/// (0-based UAVs): the Rust function the training uses.
#[pyfunction]
fn agent_reward(local: [f64; UAVS], agent: usize, neighbours: Vec<usize>) -> PyResult<f64> {
    if agent >= UAVS || neighbours.iter().any(|n| *n >= UAVS) {
        return Err(PyValueError::new_err(format!(
            "agents and neighbours are 0..={}",
            UAVS - 1
        )));
    }
    Ok(skyhaul::reward::agent_reward(&local, agent, &neighbours))
}

/// A placement index's per-UAV grid step of move `a` (0-26): (dx, dy, dz).
#[pyfunction]
fn move_vector(a: usize) -> PyResult<(i32, i32, i32)> {
    if a >= skyhaul::agents::env::MOVES {
        return Err(PyValueError::new_err(format!(
            "move {a} is out of range; valid: 0..=26"
        )));
    }
    let v = skyhaul::agents::env::move_vector(a);
    Ok((v[0], v[1], v[2]))
}

#[pyfunction]
fn _uavs() -> usize {
    UAVS
}

/// Index arrays as `usize`, refusing negatives (shared by `evaluate`).
pub(crate) fn indices(v: &[i64], n: usize, what: &str) -> PyResult<Vec<usize>> {
    v.iter()
        .map(|&i| {
            if i < 0 || i as u64 >= n as u64 {
                Err(PyIndexError::new_err(format!(
                    "{what} {i} is out of range; valid: 0..={}",
                    n.saturating_sub(1)
                )))
            } else {
                Ok(i as usize)
            }
        })
        .collect()
}

#[pymodule]
fn _skyhaul(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_class::<PyPlacements>()?;
    m.add_class::<table::PyTable>()?;
    m.add_class::<episodes::PyEpisodes>()?;
    m.add_class::<episodes::PyRustEnv>()?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(agent_reward, m)?)?;
    m.add_function(wrap_pyfunction!(move_vector, m)?)?;
    m.add_function(wrap_pyfunction!(_uavs, m)?)?;
    m.add_function(wrap_pyfunction!(table::build_table, m)?)?;
    m.add_function(wrap_pyfunction!(table::read_table, m)?)?;
    m.add_function(wrap_pyfunction!(table::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(table::build_shard, m)?)?;
    m.add_function(wrap_pyfunction!(table::check_shard, m)?)?;
    m.add_function(wrap_pyfunction!(table::merge_shards, m)?)?;
    m.add_function(wrap_pyfunction!(episodes::paper_schedule, m)?)?;
    let d = PyDict::new(m.py());
    d.set_item("uavs", UAVS)?;
    d.set_item("moves", skyhaul::agents::env::MOVES)?;
    let sources: Vec<String> = episodes::REWARD_SOURCES
        .into_iter()
        .map(episodes::source_name)
        .collect();
    d.set_item("reward_sources", sources)?;
    m.add("CONSTANTS", d)?;
    Ok(())
}
