//! Tables: `build_table`, `read_table`, `evaluate`, shards (`build_shard`, `check_shard`,
//! `merge_shards`), and `Table` with its columns as NumPy
//! arrays.
//!
//! The library keeps a table row by row (`TableRow`, what its writers and the environment
//! read), so the columns are gathered once per table, on first use, into vectors that NumPy
//! then owns without a second copy; the arrays are read-only, as the table is.

use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;

use numpy::PyArray1;
use pyo3::exceptions::{PyImportError, PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::GILOnceCell;
use pyo3::types::{PyDict, PyList};

use skyhaul::backend::{select_for, BackendChoice};
use skyhaul::oracle::stream::{shard_phase, CHUNK_ROWS};
use skyhaul::oracle::{build_phase, check_phase, evaluate_placements, table_row};
use skyhaul::reward::Normalisation;
use skyhaul::scenario::RewardWeights;
use skyhaul::table::shard::{check_shard as check_shard_files, merge};
use skyhaul::table::{header_for, kpis::values, Format, Output, PhaseTable, TableRow};

use crate::errors::{guard, to_py};
use crate::{indices, json_loads, PyScenario};

/// One phase's table of every placement (SPEC.md 8): its columns (`columns`, the CSV's,
/// as NumPy arrays), Opt, the reference cases and the normalisation bounds.
#[pyclass(name = "Table", module = "skyhaul", frozen)]
pub struct PyTable {
    pub(crate) inner: Arc<PhaseTable>,
    /// The weights of eq. 9 of the scenario the table belongs to (for `write`).
    weights: RewardWeights,
    columns: GILOnceCell<Py<PyDict>>,
}

impl PyTable {
    pub(crate) fn new(t: PhaseTable, weights: RewardWeights) -> Self {
        PyTable {
            inner: Arc::new(t),
            weights,
            columns: GILOnceCell::new(),
        }
    }

    fn columns_dict<'py>(&self, py: Python<'py>) -> PyResult<&Bound<'py, PyDict>> {
        let d = self
            .columns
            .get_or_try_init(py, || -> PyResult<Py<PyDict>> {
                Ok(column_dict(py, self.inner.uavs(), &self.inner.rows)?.unbind())
            })?;
        Ok(d.bind(py))
    }
}

/// The columns of `rows` (of `uavs` UAVs), in `header_for` order: `index` and the donors as
/// int64, the rest as float64, each array read-only.
fn column_dict<'py>(
    py: Python<'py>,
    uavs: usize,
    rows: &[TableRow],
) -> PyResult<Bound<'py, PyDict>> {
    let names = header_for(uavs);
    let n = rows.len();
    // Gathered in header order: index, 3·uavs positions, the KPI values with the donors
    // after bh_ul, mean_dl_all, mean_ul_all, reward, m1..m3.
    let mut index = Vec::with_capacity(n);
    let mut f: Vec<Vec<f64>> = (0..names.len()).map(|_| Vec::with_capacity(n)).collect();
    let mut donors: Vec<Vec<i64>> = (0..uavs).map(|_| Vec::with_capacity(n)).collect();
    for r in rows {
        index.push(r.index as i64);
        let mut c = 1;
        for p in r.pos.iter().flatten() {
            f[c].push(*p);
            c += 1;
        }
        let v = values(&r.kpi);
        // values(): mc 6, regions 18, bh_dl, bh_ul (one per UAV), mean_dl_all, mean_ul_all.
        let split = v.len() - 2;
        for x in &v[..split] {
            f[c].push(*x);
            c += 1;
        }
        for (m, d) in r.kpi.donor.iter().enumerate() {
            donors[m].push(*d as i64);
        }
        c += uavs;
        for x in [v[split], v[split + 1], r.reward].iter().chain(r.m.iter()) {
            f[c].push(*x);
            c += 1;
        }
    }
    let d = PyDict::new(py);
    let mut donors = donors.into_iter();
    for (i, name) in names.iter().enumerate() {
        let arr: Bound<'py, PyAny> = if i == 0 {
            PyArray1::from_vec(py, std::mem::take(&mut index)).into_any()
        } else if name.starts_with("donor_") {
            PyArray1::from_vec(py, donors.next().unwrap_or_default()).into_any()
        } else {
            PyArray1::from_vec(py, std::mem::take(&mut f[i])).into_any()
        };
        let kw = PyDict::new(py);
        kw.set_item("write", false)?;
        arr.call_method("setflags", (), Some(&kw))?;
        d.set_item(name, arr)?;
    }
    Ok(d)
}

#[pymethods]
impl PyTable {
    /// The phase the table is of.
    #[getter]
    fn phase(&self) -> usize {
        self.inner.meta.phase
    }

    /// The model hash of the scenario that made the table.
    #[getter]
    fn hash(&self) -> String {
        self.inner.meta.scenario_hash.clone()
    }

    /// Name of the scenario that made the table.
    #[getter]
    fn scenario_name(&self) -> String {
        self.inner.meta.scenario_name.clone()
    }

    fn __len__(&self) -> usize {
        self.inner.rows.len()
    }

    /// The column names, in the CSV's order.
    #[getter]
    fn column_names(&self) -> Vec<String> {
        header_for(self.inner.uavs())
    }

    /// Every column as a read-only NumPy array, name → array, in the CSV's order: `index`
    /// and `donor_1..K` int64, the rest float64 (positions [m], drop rates [fraction],
    /// throughputs and backhaul rates [Mbps], rewards [-]).
    #[getter]
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.columns_dict(py)?.copy()
    }

    /// The column `name` as a read-only NumPy array.
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.columns_dict(py)?.get_item(name)?.ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no column {name:?}; the columns are {}",
                header_for(self.inner.uavs()).join(", ")
            ))
        })
    }

    fn __contains__(&self, name: &str) -> bool {
        header_for(self.inner.uavs()).iter().any(|h| h == name)
    }

    /// Opt, the exhaustive-search optimum (the row of highest global reward, the first on
    /// ties): dict with `index`, `pos` ([[x, y, z]] per UAV [m]), `kpi`, `reward`, `m`.
    #[getter]
    fn opt<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_json(py, &self.inner.meta.opt)
    }

    /// The reference cases without UAVs: dict `seven_macro` (all sites on) and `six_macro`
    /// (centre off), each with the MC users' and each region's KPIs and the all-user means.
    #[getter]
    fn references<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_json(py, &self.inner.meta.reference)
    }

    /// The min-max bounds of eq. 9's normalisation: dict `mc` and `region` (one per region),
    /// each with `min` and `max` KPI dicts.
    #[getter]
    fn normalisation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_json(py, &self.inner.meta.normalisation)
    }

    /// All of the table's metadata (what `phase{P}.json` holds but the data file).
    #[getter]
    fn meta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_json(py, &self.inner.meta)
    }

    /// Writes `phase{P}.csv` and `phase{P}.json` into `folder` (created if missing), as
    /// `skyhaul table` writes them; `read_table` and `skyhaul train` read them back.
    fn write(&self, py: Python<'_>, folder: PathBuf) -> PyResult<()> {
        let t = self.inner.clone();
        let w = self.weights.clone();
        py.allow_threads(move || {
            guard(|| {
                std::fs::create_dir_all(&folder).map_err(|e| {
                    to_py(skyhaul::Error::io(
                        format!("creating {}", folder.display()),
                        e,
                    ))
                })?;
                t.write(&folder, &w).map(|_| ()).map_err(to_py)
            })
        })
    }

    /// The table as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|_| {
            PyImportError::new_err("Table.to_pandas needs pandas: pip install pandas")
        })?;
        let cols = self.columns_dict(py)?;
        let kw = PyDict::new(py);
        kw.set_item("columns", PyList::new(py, header_for(self.inner.uavs()))?)?;
        pd.getattr("DataFrame")?.call((cols,), Some(&kw))
    }

    /// The table as a pyarrow Table (needs pyarrow).
    fn to_arrow<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pa = py.import("pyarrow").map_err(|_| {
            PyImportError::new_err("Table.to_arrow needs pyarrow: pip install pyarrow")
        })?;
        pa.getattr("table")?.call1((self.columns_dict(py)?,))
    }

    fn __repr__(&self) -> String {
        let m = &self.inner.meta;
        format!(
            "Table(scenario={:?}, hash={:?}, phase={}, placements={}, opt_index={}, opt_reward={})",
            m.scenario_name,
            &m.scenario_hash[..m.scenario_hash.len().min(12)],
            m.phase,
            self.inner.rows.len(),
            m.opt.index,
            m.opt.reward
        )
    }
}

fn to_json<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyValueError::new_err(e.to_string()))?;
    json_loads(py, &text)
}

fn phase_of(s: &skyhaul::Scenario, phase: i64) -> PyResult<usize> {
    let last = s.phases.count - 1;
    if phase < 0 || phase as u64 > last as u64 {
        return Err(PyValueError::new_err(format!(
            "phase {phase} does not exist: the scenario has phases 0..={last}"
        )));
    }
    Ok(phase as usize)
}

/// The table of phase `phase` of `scenario`, every placement evaluated on `backend`
/// (`"auto"`: a hardware GPU when there is one, else the CPU; `"cpu"`: rayon, f64, the
/// reference; `"gpu"`: WGSL through wgpu, f32, on whatever adapter exists). The rows are
/// those `skyhaul table` writes for the same scenario, phase and backend.
#[pyfunction]
#[pyo3(signature = (scenario, phase = 0, backend = "auto"))]
pub fn build_table(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    phase: i64,
    backend: &str,
) -> PyResult<PyTable> {
    let s = scenario.inner.clone();
    let p = phase_of(&s, phase)?;
    let choice = BackendChoice::from_str(backend).map_err(to_py)?;
    let t = py.allow_threads(move || {
        guard(|| {
            check_phase(&s, p).map_err(to_py)?;
            // The CLI's estimate against the machine's limits, before any work.
            let limit = skyhaul::memory::limit(None).map_err(to_py)?;
            skyhaul::memory::in_memory_table(&s)
                .check(&limit)
                .map_err(to_py)?;
            let ev = select_for(choice, &s).map_err(to_py)?;
            build_phase(&s, p, ev.as_ref(), choice == BackendChoice::Auto, &|_| {}).map_err(to_py)
        })
    })?;
    Ok(PyTable::new(t, scenario.inner.reward.clone()))
}

/// Phase `phase`'s table from `folder` (what `skyhaul table --out folder` wrote), with the
/// CLI's checks: the JSON's model hash against `scenario`'s (a mismatch is a `ValueError`
/// naming both hashes), the data file's SHA-256, every value, reward, Opt and the bounds.
/// A missing file is a `FileNotFoundError`.
#[pyfunction]
pub fn read_table(
    py: Python<'_>,
    folder: PathBuf,
    phase: i64,
    scenario: PyRef<'_, PyScenario>,
) -> PyResult<PyTable> {
    let s = scenario.inner.clone();
    let p = phase_of(&s, phase)?;
    let t = py.allow_threads(move || {
        guard(|| PhaseTable::read(&folder, p, Some(&s.model_hash())).map_err(to_py))
    })?;
    Ok(PyTable::new(t, scenario.inner.reward.clone()))
}

/// The KPIs of the placements `placements` (indices) of phase `phase` only, on `backend`
/// (the numbers of those rows of the table `build_table` makes on that backend): dict of
/// NumPy arrays, the table's columns but the rewards. With `table` (a `Table` of the same
/// scenario and phase), also `reward` and `m1..m3` under that table's normalisation bounds.
#[pyfunction]
#[pyo3(signature = (scenario, phase, placements, table = None, backend = "cpu"))]
pub fn evaluate<'py>(
    py: Python<'py>,
    scenario: PyRef<'_, PyScenario>,
    phase: i64,
    placements: Vec<i64>,
    table: Option<PyRef<'_, PyTable>>,
    backend: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.inner.clone();
    let p = phase_of(&s, phase)?;
    let pl = scenario.placements.clone();
    let idx = indices(&placements, pl.len(), "placement index")?;
    let choice = BackendChoice::from_str(backend).map_err(to_py)?;
    if let Some(t) = &table {
        if t.inner.meta.scenario_hash != s.model_hash() || t.inner.meta.phase != p {
            return Err(PyValueError::new_err(format!(
                "table: phase {} of the scenario with hash {}, expected phase {p} of hash {}",
                t.inner.meta.phase,
                &t.inner.meta.scenario_hash[..t.inner.meta.scenario_hash.len().min(12)],
                &s.model_hash()[..12]
            )));
        }
    }
    let norm = table.as_ref().map(|t| t.inner.meta.normalisation.clone());
    let rows: Vec<TableRow> = py.allow_threads(|| {
        guard(|| {
            let ev = select_for(choice, &s).map_err(to_py)?;
            let auto = choice == BackendChoice::Auto;
            let kpis = evaluate_placements(&s, p, &idx, ev.as_ref(), auto).map_err(to_py)?;
            // Without a table there are no bounds to score by; these stand in, and the
            // reward columns they give are dropped below.
            let norm = norm.unwrap_or_else(|| Normalisation::over(&kpis));
            Ok(idx
                .iter()
                .zip(&kpis)
                .map(|(&i, k)| table_row(&s, &pl, i, k, &norm))
                .collect())
        })
    })?;
    let d = column_dict(py, pl.uavs(), &rows)?;
    if table.is_none() {
        for k in ["reward", "m1", "m2", "m3"] {
            d.del_item(k)?;
        }
    }
    Ok(d)
}

fn create_dir(folder: &std::path::Path) -> PyResult<()> {
    std::fs::create_dir_all(folder).map_err(|e| {
        to_py(skyhaul::Error::io(
            format!("creating {}", folder.display()),
            e,
        ))
    })
}

/// `(i, n)` as a shard i of N, 0 ≤ i < N.
fn shard_of(i: i64, n: i64) -> PyResult<(usize, usize)> {
    if n < 1 || i < 0 || i >= n {
        return Err(PyValueError::new_err(format!(
            "shard {i}/{n}: expected 0 <= i < n and n >= 1, e.g. 0/4 (the first of four shards)"
        )));
    }
    Ok((i as usize, n as usize))
}

/// Shard `i` of `n` of phase `phase` of `scenario`, written into `folder` (created if
/// missing) as `skyhaul table --shard i/n --phase phase --out folder` writes it:
/// `phase{P}-shard{i}-of-{n}.kpis` and `.json`. Returns the shard's JSON as a dict.
#[pyfunction]
#[pyo3(signature = (scenario, phase, i, n, folder, backend = "cpu"))]
pub fn build_shard<'py>(
    py: Python<'py>,
    scenario: PyRef<'_, PyScenario>,
    phase: i64,
    i: i64,
    n: i64,
    folder: PathBuf,
    backend: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario.inner.clone();
    let p = phase_of(&s, phase)?;
    let shard = shard_of(i, n)?;
    let choice = BackendChoice::from_str(backend).map_err(to_py)?;
    let m = py.allow_threads(move || {
        guard(|| {
            create_dir(&folder)?;
            let ev = select_for(choice, &s).map_err(to_py)?;
            shard_phase(
                &s,
                p,
                shard,
                ev.as_ref(),
                choice == BackendChoice::Auto,
                CHUNK_ROWS,
                &folder,
                &|_| {},
            )
            .map_err(to_py)
        })
    })?;
    to_json(py, &m)
}

/// Shard `i` of `n` of phase `phase` of `scenario` in `folder`, checked as `merge_shards`
/// checks it (its JSON names this scenario's hash, phase and slice; its rows file has the
/// recorded length and SHA-256): the shard's JSON as a dict, or `ValueError` /
/// `FileNotFoundError` saying what is wrong.
#[pyfunction]
pub fn check_shard<'py>(
    py: Python<'py>,
    scenario: PyRef<'_, PyScenario>,
    phase: i64,
    i: i64,
    n: i64,
    folder: PathBuf,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario.inner.clone();
    let p = phase_of(&s, phase)?;
    let shard = shard_of(i, n)?;
    let m = py.allow_threads(move || {
        guard(|| check_shard_files(&folder, p, shard, &s.model_hash()).map_err(to_py))
    })?;
    to_json(py, &m)
}

/// Merges `shards` (a folder: every shard JSON in it; or a list of shard JSONs and folders)
/// into `out`, as `skyhaul merge SHARDS --out out` does (`format`: `"auto"`, `"csv"` or
/// `"parquet"`), refusing shards of another scenario, a missing or a repeated shard; returns
/// the merged tables, read back from `out` with `read_table`'s checks, in phase order.
#[pyfunction]
#[pyo3(signature = (shards, out, format = "auto"))]
pub fn merge_shards(
    py: Python<'_>,
    shards: &Bound<'_, PyAny>,
    out: PathBuf,
    format: &str,
) -> PyResult<Vec<PyTable>> {
    let paths: Vec<PathBuf> = match shards.extract::<PathBuf>() {
        Ok(p) => vec![p],
        Err(_) => shards.extract().map_err(|_| {
            PyValueError::new_err(
                "merge_shards: shards must be a folder (str or os.PathLike) or a list of shard JSONs and folders",
            )
        })?,
    };
    let format = match format {
        "auto" => None,
        "csv" => Some(Format::Csv),
        "parquet" => Some(Format::Parquet),
        f => {
            return Err(PyValueError::new_err(format!(
                "format {f:?}: expected \"auto\", \"csv\" or \"parquet\""
            )))
        }
    };
    let tables = py.allow_threads(move || {
        guard(|| {
            let output = |rows| Ok(Output::choose(format, None, rows));
            let spread = &skyhaul::oracle::stream::merged_spread;
            let metas = merge(&paths, &out, output, spread).map_err(to_py)?;
            metas
                .iter()
                .map(|m| {
                    let t = PhaseTable::read(&out, m.meta.phase, Some(&m.meta.scenario_hash))
                        .map_err(to_py)?;
                    Ok((t, m.file.reward_weights.clone()))
                })
                .collect::<PyResult<Vec<_>>>()
        })
    })?;
    Ok(tables
        .into_iter()
        .map(|(t, w)| PyTable::new(t, w))
        .collect())
}
