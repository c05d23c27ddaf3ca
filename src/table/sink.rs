//! Pass 2 of a table: rows in index order (rewards computed) → the data file, written as they
//! come through `io::write_atomic` and hashed (SHA-256) on the way, with the Opt row (first
//! maximum of the reward) and, for `--top K`, the K best rows and per-column histograms.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::columns::{kpi_columns, m_columns, record};
use super::kpis::{value_count, values, ColumnBounds};
use super::parquet_file::ParquetSink;
use super::{data_name, DataFile, Format, TableRow};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::scenario::RewardWeights;

/// Tables of more placements than this are written as Parquet under `--format auto`: a CSV
/// row takes about 700 bytes, so the largest automatic CSV is about 1.4 GB.
pub const CSV_MAX_ROWS: usize = 2_000_000;

/// Bins of every histogram of a top-K table.
pub const BINS: usize = 50;

/// What pass 2 writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// Every row, in index order.
    Full(Format),
    /// The `k` best rows by reward (first the Opt row; ties in index order) and histograms.
    Top(usize, Format),
}

impl Output {
    /// The output for `--format` (`None` = auto) and `--top`, for a table of `rows` rows.
    pub fn choose(format: Option<Format>, top: Option<usize>, rows: usize) -> Self {
        let n = top.map_or(rows, |k| k.min(rows));
        let f = format.unwrap_or(if n > CSV_MAX_ROWS {
            Format::Parquet
        } else {
            Format::Csv
        });
        match top {
            Some(k) => Output::Top(k.min(rows), f),
            None => Output::Full(f),
        }
    }

    pub fn format(&self) -> Format {
        match self {
            Output::Full(f) | Output::Top(_, f) => *f,
        }
    }
}

/// A column's histogram: `counts[b]` rows with values in [lo + b·w, lo + (b + 1)·w), w =
/// (hi − lo)/BINS, the last bin closed at hi; every row in bin 0 when hi = lo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    pub column: String,
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<u64>,
}

impl Histogram {
    fn new(column: String, lo: f64, hi: f64) -> Self {
        Histogram {
            column,
            lo,
            hi,
            counts: vec![0; BINS],
        }
    }

    fn add(&mut self, v: f64) {
        let span = self.hi - self.lo;
        let b = if span > 0.0 {
            (((v - self.lo) / span) * BINS as f64).floor()
        } else {
            0.0
        };
        self.counts[(b.max(0.0) as usize).min(BINS - 1)] += 1;
    }
}

/// Histograms of every f64 KPI column over the column's bounds, and of the reward and the
/// local metrics over [0, ω1 + ω2 + ω3] (eq. 9 of KPIs normalised to [0, 1]).
fn histograms(bounds: &ColumnBounds, w: &RewardWeights) -> Vec<Histogram> {
    let top = w.drop + w.p5 + w.p50;
    let uavs = (bounds.min.len() - value_count(0)) / 2;
    let mut h: Vec<Histogram> = kpi_columns(uavs)
        .into_iter()
        .enumerate()
        .map(|(i, c)| Histogram::new(c, bounds.min[i], bounds.max[i]))
        .collect();
    h.push(Histogram::new("reward".into(), 0.0, top));
    h.extend(m_columns().into_iter().map(|c| Histogram::new(c, 0.0, top)));
    h
}

fn add_to(h: &mut [Histogram], r: &TableRow) {
    let v = values(&r.kpi);
    let rest = std::iter::once(r.reward).chain(r.m);
    for (h, x) in h.iter_mut().zip(v.iter().copied().chain(rest)) {
        h.add(x);
    }
}

/// What pass 2 wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    pub data: DataFile,
    /// The Opt row: the first row of highest reward.
    pub opt: TableRow,
    /// With `Output::Top`: the histograms over every row.
    pub histograms: Option<Vec<Histogram>>,
}

/// Rows → a file, one at a time.
enum RowWriter<'w> {
    Csv(csv::Writer<&'w mut dyn Write>),
    Parquet(ParquetSink<'w>),
}

impl<'w> RowWriter<'w> {
    fn new(format: Format, uavs: usize, w: &'w mut dyn Write) -> std::io::Result<Self> {
        Ok(match format {
            Format::Csv => {
                let mut c = csv::Writer::from_writer(w);
                c.write_record(super::columns::header_for(uavs))?;
                RowWriter::Csv(c)
            }
            Format::Parquet => RowWriter::Parquet(ParquetSink::new(w, uavs)?),
        })
    }

    fn push(&mut self, r: &TableRow) -> std::io::Result<()> {
        match self {
            RowWriter::Csv(c) => Ok(c.write_record(record(r))?),
            RowWriter::Parquet(p) => p.push(r),
        }
    }

    fn finish(self) -> std::io::Result<()> {
        match self {
            RowWriter::Csv(mut c) => c.flush(),
            RowWriter::Parquet(p) => p.finish(),
        }
    }
}

/// `w` with a SHA-256 of every byte written through it.
struct Hashing<'a> {
    w: &'a mut dyn Write,
    hash: Sha256,
}

impl Write for Hashing<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.w.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// Writes `path` atomically through `f`, which gets a hashing writer; returns f's value and
/// the file's SHA-256 (hex). An error of `f` leaves no file behind.
pub fn write_hashed<T>(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> Result<T>,
) -> Result<(T, String)> {
    let mut got: Option<Result<(T, String)>> = None;
    let written = write_atomic(path, |w| {
        let mut h = Hashing {
            w,
            hash: Sha256::new(),
        };
        let r = f(&mut h);
        let failed = r.is_err();
        got = Some(r.map(|t| (t, hex(&h.hash.finalize()))));
        if failed {
            Err(std::io::Error::other("stopped"))
        } else {
            Ok(())
        }
    });
    match (got, written) {
        (Some(Err(e)), _) => Err(e),
        (_, Err(e)) => Err(e),
        (Some(Ok(v)), Ok(())) => Ok(v),
        (None, Ok(())) => unreachable!("write_atomic runs its closure"),
    }
}

/// Lower-case hex of a digest.
pub fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// A row ranked for the top K: higher reward first, then lower index.
struct Ranked(TableRow);

impl Ranked {
    fn key(&self) -> (f64, Reverse<usize>) {
        (self.0.reward, Reverse(self.0.index))
    }
}

impl PartialEq for Ranked {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Ranked {}
impl PartialOrd for Ranked {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Ranked {
    fn cmp(&self, o: &Self) -> Ordering {
        let (a, b) = (self.key(), o.key());
        a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
    }
}

/// Context of pass 2 for histograms: the column bounds of pass 1 and the reward weights.
pub struct HistogramSpec<'a> {
    pub bounds: &'a ColumnBounds,
    pub weights: &'a RewardWeights,
}

/// Writes phase `phase`'s data file into `dir` from `rows` (index order, every placement)
/// as `out` asks. `hist` is needed for `Output::Top`.
pub fn write_rows(
    dir: &Path,
    phase: usize,
    out: Output,
    hist: Option<HistogramSpec>,
    uavs: usize,
    rows: &mut dyn Iterator<Item = Result<TableRow>>,
) -> Result<Written> {
    let name = data_name(phase, out);
    let path = dir.join(&name);
    let io = |e: std::io::Error| Error::io(format!("writing {}", path.display()), e);
    let mut opt: Option<TableRow> = None;
    let mut keep = |r: &TableRow| {
        if opt.as_ref().is_none_or(|o| r.reward > o.reward) {
            opt = Some(r.clone());
        }
    };
    let ((count, histograms), sha256) = match out {
        Output::Full(format) => write_hashed(&path, |w| {
            let mut rw = RowWriter::new(format, uavs, w).map_err(io)?;
            let mut n = 0;
            for r in rows {
                let r = r?;
                keep(&r);
                rw.push(&r).map_err(io)?;
                n += 1;
            }
            rw.finish().map_err(io)?;
            Ok((n, None))
        })?,
        Output::Top(k, format) => {
            let spec = hist.expect("a top-K table needs its histogram bounds");
            let mut h = histograms(spec.bounds, spec.weights);
            let mut heap: BinaryHeap<Reverse<Ranked>> = BinaryHeap::with_capacity(k + 1);
            for r in rows {
                let r = r?;
                keep(&r);
                add_to(&mut h, &r);
                heap.push(Reverse(Ranked(r)));
                if heap.len() > k {
                    heap.pop();
                }
            }
            // Ascending `Reverse` order is descending rank: best first.
            let best: Vec<TableRow> = heap.into_sorted_vec().into_iter().map(|r| r.0 .0).collect();
            write_hashed(&path, |w| {
                let mut rw = RowWriter::new(format, uavs, w).map_err(io)?;
                for r in &best {
                    rw.push(r).map_err(io)?;
                }
                rw.finish().map_err(io)?;
                Ok((best.len(), Some(h)))
            })?
        }
    };
    let opt = opt.ok_or_else(|| Error::Invalid(format!("phase {phase}: a table without rows")))?;
    let top_k = match out {
        Output::Top(k, _) => Some(k),
        Output::Full(_) => None,
    };
    Ok(Written {
        data: DataFile {
            file: name,
            format: out.format(),
            rows: count,
            top_k,
            sha256,
        },
        opt,
        histograms,
    })
}
