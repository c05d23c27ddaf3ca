//! Pass 1 of a table (SPEC.md 8): the KPI rows as the evaluator makes them, before any reward.
//!
//! - The compact KPI row: every f64 KPI (`values`, the order of `columns::kpi_columns`)
//!   little-endian, then the donors as u32: `record_len(uavs)` bytes, 268 for three UAVs. The
//!   placement index and positions are not stored: a file of these rows covers consecutive
//!   indices from a known start. The form of the spill file and of a shard's rows.
//! - `ColumnBounds`: the running minimum and maximum of every f64 KPI column, from which the
//!   normalisation of eq. 9 comes once the last row is in.
//! - `KpiStore`: the rows of pass 1 held in memory when they fit the budget, else spilled to a
//!   temporary file in the output folder (removed when the store is dropped).

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::{PerUav, MAX_UAVS, REGIONS};
use crate::reward::{Bounds, Normalisation};

/// f64 KPI columns of a table of `uavs` UAVs: six over all MC users, six per region, two
/// backhaul rates per UAV, two all-user means.
pub const fn value_count(uavs: usize) -> usize {
    6 * (1 + REGIONS) + 2 * uavs + 2
}

/// f64 KPI columns of a table of the most UAVs: the capacity of `Values`.
pub const VALUES: usize = value_count(MAX_UAVS);

/// Bytes of one compact KPI row of `uavs` UAVs.
pub const fn record_len(uavs: usize) -> usize {
    8 * value_count(uavs) + 4 * uavs
}

/// The f64 KPIs of one row (`values`), the first `value_count(uavs)` of a fixed array.
#[derive(Debug, Clone, Copy)]
pub struct Values {
    v: [f64; VALUES],
    n: usize,
}

impl std::ops::Deref for Values {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.v[..self.n]
    }
}

/// The f64 KPIs of `k` in `columns::kpi_columns` order.
pub fn values(k: &PlacementKpis) -> Values {
    let mut v = [0.0; VALUES];
    let mut at = 0;
    let mut put = |x: f64| {
        v[at] = x;
        at += 1;
    };
    for g in std::iter::once(&k.mc).chain(&k.region) {
        g.to_array().into_iter().for_each(&mut put);
    }
    k.bh_dl.into_iter().chain(k.bh_ul).for_each(&mut put);
    put(k.mean_dl_all);
    put(k.mean_ul_all);
    Values { v, n: at }
}

/// The KPIs of `values` (in `values` order) and `donor`, one per UAV.
pub fn from_values(v: &[f64], donor: &[u32]) -> PlacementKpis {
    let uavs = donor.len();
    let kpis = |g: usize| Kpis::from_array(std::array::from_fn(|i| v[6 * g + i]));
    let b = 6 * (1 + REGIONS);
    PlacementKpis {
        mc: kpis(0),
        region: std::array::from_fn(|r| kpis(1 + r)),
        bh_dl: PerUav::from_fn(uavs, |m| v[b + m]),
        bh_ul: PerUav::from_fn(uavs, |m| v[b + uavs + m]),
        donor: PerUav::from_slice(donor),
        mean_dl_all: v[b + 2 * uavs],
        mean_ul_all: v[b + 2 * uavs + 1],
    }
}

/// Appends the compact row of `k` to `out`.
pub fn encode(k: &PlacementKpis, out: &mut Vec<u8>) {
    for x in values(k).iter() {
        out.extend_from_slice(&x.to_le_bytes());
    }
    for d in k.donor {
        out.extend_from_slice(&d.to_le_bytes());
    }
}

/// The KPIs of one compact row of `uavs` UAVs (`record_len(uavs)` bytes).
pub fn decode(b: &[u8], uavs: usize) -> PlacementKpis {
    let f = |i: usize| f64::from_le_bytes(b[8 * i..8 * i + 8].try_into().expect("8 bytes"));
    let n = value_count(uavs);
    let v: [f64; VALUES] = std::array::from_fn(|i| if i < n { f(i) } else { 0.0 });
    let d0 = 8 * n;
    let donor: [u32; MAX_UAVS] = std::array::from_fn(|m| match m < uavs {
        true => u32::from_le_bytes(b[d0 + 4 * m..d0 + 4 * m + 4].try_into().expect("4 bytes")),
        false => 0,
    });
    from_values(&v[..n], &donor[..uavs])
}

/// Running minimum and maximum of every f64 KPI column (`columns::kpi_columns` order), folded
/// row by row in index order exactly as `Normalisation::over` folds a whole table, so that
/// the bounds and the rewards come out with the same bits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnBounds {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

impl ColumnBounds {
    /// The bounds of no row of a table of `uavs` UAVs.
    pub fn new(uavs: usize) -> Self {
        ColumnBounds {
            min: vec![f64::INFINITY; value_count(uavs)],
            max: vec![f64::NEG_INFINITY; value_count(uavs)],
        }
    }

    /// Folds in `rows`, in order.
    pub fn update(&mut self, rows: &[PlacementKpis]) {
        for k in rows {
            for (i, &v) in values(k).iter().enumerate() {
                self.min[i] = self.min[i].min(v);
                self.max[i] = self.max[i].max(v);
            }
        }
    }

    /// Folds in the bounds of the rows that follow this one's (a later shard's).
    pub fn merge(&mut self, later: &ColumnBounds) {
        for i in 0..self.min.len().min(later.min.len()) {
            self.min[i] = self.min[i].min(later.min[i]);
            self.max[i] = self.max[i].max(later.max[i]);
        }
    }

    /// The normalisation of eq. 9: the bounds of the MC and region columns.
    pub fn normalisation(&self) -> Normalisation {
        let bounds = |g: usize| Bounds {
            min: Kpis::from_array(std::array::from_fn(|i| self.min[6 * g + i])),
            max: Kpis::from_array(std::array::from_fn(|i| self.max[6 * g + i])),
        };
        Normalisation {
            mc: bounds(0),
            region: std::array::from_fn(|r| bounds(1 + r)),
        }
    }

    /// Whether these are bounds of a table of `uavs` UAVs.
    pub fn well_formed(&self, uavs: usize) -> bool {
        let n = value_count(uavs);
        self.min.len() == n && self.max.len() == n
    }
}

/// The KPI rows of pass 1, in index order.
#[derive(Debug)]
pub enum KpiStore {
    /// In memory.
    Memory(Vec<PlacementKpis>),
    /// Spilled in compact rows to a temporary file.
    Spill(Spill),
}

/// A spill file: a `.skyhaul-spill-*` temporary file in the output folder, deleted when
/// dropped.
#[derive(Debug)]
pub struct Spill {
    file: tempfile::NamedTempFile,
    writer: Option<BufWriter<File>>,
    rows: usize,
    uavs: usize,
    buf: Vec<u8>,
}

impl KpiStore {
    /// A store for `rows` rows of `uavs` UAVs: in memory when they take at most `budget`
    /// bytes, else a spill file in `dir`.
    pub fn new(rows: usize, uavs: usize, budget: u64, dir: &Path) -> Result<Self> {
        let bytes = (rows as u128) * size_of::<PlacementKpis>() as u128;
        if bytes <= budget as u128 {
            return Ok(KpiStore::Memory(Vec::new()));
        }
        let what = || format!("creating a spill file in {}", dir.display());
        std::fs::create_dir_all(dir).map_err(|e| Error::io(what(), e))?;
        let file = tempfile::Builder::new()
            .prefix(".skyhaul-spill-")
            .tempfile_in(dir)
            .map_err(|e| Error::io(what(), e))?;
        let writer =
            BufWriter::with_capacity(1 << 20, file.reopen().map_err(|e| Error::io(what(), e))?);
        Ok(KpiStore::Spill(Spill {
            file,
            writer: Some(writer),
            rows: 0,
            uavs,
            buf: Vec::new(),
        }))
    }

    /// "memory" or "spill", as the table's JSON records it.
    pub fn kind(&self) -> &'static str {
        match self {
            KpiStore::Memory(_) => "memory",
            KpiStore::Spill(_) => "spill",
        }
    }

    /// Appends rows that follow the rows already stored.
    pub fn push(&mut self, rows: Vec<PlacementKpis>) -> Result<()> {
        match self {
            KpiStore::Memory(v) if v.is_empty() => *v = rows,
            KpiStore::Memory(v) => v.extend(rows),
            KpiStore::Spill(s) => {
                // Encoded a few thousand rows at a time: the buffer stays at about 1 MB.
                for part in rows.chunks(4096) {
                    s.buf.clear();
                    part.iter().for_each(|k| encode(k, &mut s.buf));
                    let w = s
                        .writer
                        .as_mut()
                        .expect("a spill is written before it is read");
                    w.write_all(&s.buf).map_err(|e| s.error(e))?;
                }
                s.rows += rows.len();
            }
        }
        Ok(())
    }

    /// The stored rows, in order.
    pub fn into_rows(self) -> Result<Box<dyn Iterator<Item = Result<PlacementKpis>>>> {
        match self {
            KpiStore::Memory(v) => Ok(Box::new(v.into_iter().map(Ok))),
            KpiStore::Spill(mut s) => {
                let mut w = s.writer.take().expect("read once");
                w.flush().map_err(|e| s.error(e))?;
                drop(w);
                let mut f = s.file.reopen().map_err(|e| s.error(e))?;
                f.seek(SeekFrom::Start(0)).map_err(|e| s.error(e))?;
                let (rows, uavs) = (s.rows, s.uavs);
                let reader = RecordReader::new(BufReader::with_capacity(1 << 20, f), rows, uavs);
                // The temporary file lives as long as the iterator.
                Ok(Box::new(reader.map(move |r| {
                    let _keep = &s.file;
                    r.map_err(|e| Error::io("reading the spill file", e))
                })))
            }
        }
    }
}

impl Spill {
    fn error(&self, e: std::io::Error) -> Error {
        Error::io(format!("spill file {}", self.file.path().display()), e)
    }
}

/// Compact rows read one by one from `r`, `rows` of them.
pub struct RecordReader<R: Read> {
    r: R,
    left: usize,
    uavs: usize,
    buf: Vec<u8>,
}

impl<R: Read> RecordReader<R> {
    /// `rows` rows of `uavs` UAVs.
    pub fn new(r: R, rows: usize, uavs: usize) -> Self {
        RecordReader {
            r,
            left: rows,
            uavs,
            buf: vec![0; record_len(uavs)],
        }
    }

    /// The reader, once every row is read (a shard's hashing reader, to finish its hash).
    pub fn into_inner(self) -> R {
        self.r
    }
}

impl<R: Read> Iterator for RecordReader<R> {
    type Item = std::io::Result<PlacementKpis>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.left == 0 {
            return None;
        }
        self.left -= 1;
        let uavs = self.uavs;
        Some(
            self.r
                .read_exact(&mut self.buf)
                .map(|()| decode(&self.buf, uavs)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(seed: f64) -> PlacementKpis {
        let v: Vec<f64> = (0..value_count(3))
            .map(|i| seed + i as f64 * 1.25)
            .collect();
        from_values(&v, &[3, 11, 20])
    }

    #[test]
    fn a_record_is_268_bytes_for_three_uavs() {
        // 6 MC + 3·6 region KPIs + 3 + 3 backhaul rates + 2 means = 32 f64, 3 u32 donors.
        assert_eq!(value_count(3), 32);
        assert_eq!(record_len(3), 32 * 8 + 3 * 4);
        let mut b = Vec::new();
        encode(&sample(0.5), &mut b);
        assert_eq!(b.len(), record_len(3));
        assert_eq!(decode(&b, 3), sample(0.5));
        // Five UAVs: two more backhaul rates each way and two more donors.
        let v: Vec<f64> = (0..value_count(5)).map(|i| i as f64).collect();
        let five = from_values(&v, &[1, 2, 3, 4, 5]);
        let mut b = Vec::new();
        encode(&five, &mut b);
        assert_eq!(b.len(), 36 * 8 + 5 * 4);
        assert_eq!(decode(&b, 5), five);
    }

    #[test]
    fn values_follow_the_kpi_columns() {
        let k = sample(1.0);
        let names = super::super::columns::kpi_columns(3);
        let v = values(&k);
        assert_eq!(names.len(), v.len());
        assert_eq!(
            v[names.iter().position(|n| n == "r2_ul_p5").unwrap()],
            k.region[1].ul_p5
        );
        assert_eq!(
            v[names.iter().position(|n| n == "bh_ul_3").unwrap()],
            k.bh_ul[2]
        );
        assert_eq!(
            v[names.iter().position(|n| n == "mean_ul_all").unwrap()],
            k.mean_ul_all
        );
    }

    #[test]
    fn running_bounds_are_the_whole_table_bounds() {
        let rows: Vec<PlacementKpis> = [3.0, -1.0, 7.5, 2.0].map(sample).to_vec();
        let mut b = ColumnBounds::new(3);
        b.update(&rows[..1]);
        let mut later = ColumnBounds::new(3);
        later.update(&rows[1..]);
        b.merge(&later);
        assert_eq!(b.normalisation(), Normalisation::over(&rows));
    }

    #[test]
    fn a_spilled_store_gives_back_its_rows() {
        let dir = tempfile::tempdir().unwrap();
        let rows: Vec<PlacementKpis> = (0..5).map(|i| sample(i as f64)).collect();
        let mut s = KpiStore::new(rows.len(), 3, 0, dir.path()).unwrap();
        assert_eq!(s.kind(), "spill");
        s.push(rows[..2].to_vec()).unwrap();
        s.push(rows[2..].to_vec()).unwrap();
        let back: Vec<PlacementKpis> = s.into_rows().unwrap().map(|r| r.unwrap()).collect();
        assert_eq!(back, rows);
        // The spill file is gone once the rows are read.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
