//! A table as Parquet (arrow-rs): the CSV's columns under the same names, typed — `index`
//! UInt64, positions, KPIs, rewards and local metrics Float64, donors UInt32, none nullable
//! — in row groups of `ROW_GROUP` rows, Snappy-compressed. Written row group by row group
//! (the writer never holds more than one), read back into rows for `train` and the tests.

use std::io::Write;
use std::sync::Arc;

use arrow::array::{Array, ArrayRef, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;

use super::columns::{donor_columns, header_for, kpi_columns, m_columns, pos_columns};
use super::kpis::{from_values, value_count, values};
use super::TableRow;
use crate::layout::{PerUav, MAX_UAVS, REGIONS};

/// Rows per row group: large enough for good compression and fast scans, small enough that
/// the writer's buffers stay near 25 MB.
pub const ROW_GROUP: usize = 1 << 16;

/// The Arrow schema of a table of `uavs` UAVs, columns in `columns::header_for` order.
pub fn schema(uavs: usize) -> SchemaRef {
    let donors = donor_columns(uavs);
    let fields: Vec<Field> = header_for(uavs)
        .into_iter()
        .map(|name| {
            let t = if name == "index" {
                DataType::UInt64
            } else if donors.contains(&name) {
                DataType::UInt32
            } else {
                DataType::Float64
            };
            Field::new(name, t, false)
        })
        .collect();
    Arc::new(Schema::new(fields))
}

/// Columns of the rows of one row group, filled row by row (and emptied by `take`).
struct Columns {
    index: Vec<u64>,
    pos: Vec<Vec<f64>>,
    kpi: Vec<Vec<f64>>,
    donor: Vec<Vec<u32>>,
    reward: Vec<f64>,
    m: Vec<Vec<f64>>,
}

impl Columns {
    fn new(uavs: usize) -> Self {
        Columns {
            index: Vec::with_capacity(ROW_GROUP),
            pos: vec![Vec::new(); 3 * uavs],
            kpi: vec![Vec::new(); value_count(uavs)],
            donor: vec![Vec::new(); uavs],
            reward: Vec::with_capacity(ROW_GROUP),
            m: vec![Vec::new(); REGIONS],
        }
    }

    fn push(&mut self, r: &TableRow) {
        self.index.push(r.index as u64);
        for (c, x) in self.pos.iter_mut().zip(r.pos.iter().flatten()) {
            c.push(*x);
        }
        for (c, x) in self.kpi.iter_mut().zip(values(&r.kpi).iter()) {
            c.push(*x);
        }
        for (c, d) in self.donor.iter_mut().zip(r.kpi.donor) {
            c.push(d);
        }
        self.reward.push(r.reward);
        for (c, x) in self.m.iter_mut().zip(r.m) {
            c.push(x);
        }
    }

    fn len(&self) -> usize {
        self.index.len()
    }

    /// The rows so far as a batch in the schema's column order; empties the columns.
    fn take(&mut self, schema: &SchemaRef) -> parquet::errors::Result<RecordBatch> {
        let f = |v: &mut Vec<f64>| Arc::new(Float64Array::from(std::mem::take(v))) as ArrayRef;
        let kpi: Vec<ArrayRef> = self.kpi.iter_mut().map(f).collect();
        // File order: index, positions, the 6 + 6·3 region KPIs, bh_dl, bh_ul, donors,
        // the two means, reward, m (`columns::header_for`).
        let split = 6 * (1 + REGIONS) + 2 * self.donor.len();
        let mut cols: Vec<ArrayRef> =
            vec![Arc::new(UInt64Array::from(std::mem::take(&mut self.index)))];
        cols.extend(self.pos.iter_mut().map(f));
        cols.extend(kpi[..split].iter().cloned());
        cols.extend(
            self.donor
                .iter_mut()
                .map(|v| Arc::new(UInt32Array::from(std::mem::take(v))) as ArrayRef),
        );
        cols.extend(kpi[split..].iter().cloned());
        cols.push(f(&mut self.reward));
        cols.extend(self.m.iter_mut().map(f));
        Ok(RecordBatch::try_new(schema.clone(), cols)?)
    }
}

/// Rows → a Parquet file, written to `out` a row group at a time.
pub struct ParquetSink<'w> {
    out: &'w mut dyn Write,
    schema: SchemaRef,
    writer: ArrowWriter<Vec<u8>>,
    cols: Columns,
}

fn to_io(e: parquet::errors::ParquetError) -> std::io::Error {
    std::io::Error::other(e)
}

impl<'w> ParquetSink<'w> {
    /// A sink of rows of `uavs` UAVs.
    pub fn new(out: &'w mut dyn Write, uavs: usize) -> std::io::Result<Self> {
        let schema = schema(uavs);
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_max_row_group_row_count(Some(ROW_GROUP))
            .build();
        // The writer encodes into a Vec that `drain` empties into `out` after every row
        // group: the file is written as it is made, whatever `out` is.
        let writer =
            ArrowWriter::try_new(Vec::new(), schema.clone(), Some(props)).map_err(to_io)?;
        Ok(ParquetSink {
            out,
            schema,
            writer,
            cols: Columns::new(uavs),
        })
    }

    pub fn push(&mut self, r: &TableRow) -> std::io::Result<()> {
        self.cols.push(r);
        if self.cols.len() == ROW_GROUP {
            self.flush_group()?;
        }
        Ok(())
    }

    fn flush_group(&mut self) -> std::io::Result<()> {
        let batch = self.cols.take(&self.schema).map_err(to_io)?;
        self.writer.write(&batch).map_err(to_io)?;
        self.writer.flush().map_err(to_io)?;
        self.drain()
    }

    fn drain(&mut self) -> std::io::Result<()> {
        let bytes = std::mem::take(self.writer.inner_mut());
        self.out.write_all(&bytes)
    }

    /// Writes the last row group and the footer.
    pub fn finish(mut self) -> std::io::Result<()> {
        if self.cols.len() > 0 {
            self.flush_group()?;
        }
        self.writer.finish().map_err(to_io)?;
        self.drain()
    }
}

/// Every row of a table's Parquet file, in file order; an error names the column or row.
pub fn read_rows(file: std::fs::File) -> Result<Vec<TableRow>, String> {
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| e.to_string())?;
    let got = builder.schema().clone();
    let uavs = (0..MAX_UAVS)
        .take_while(|m| got.field_with_name(&format!("uav{}_x", m + 1)).is_ok())
        .count();
    let want = schema(uavs);
    for f in want.fields() {
        match got.field_with_name(f.name()) {
            Err(_) => return Err(format!("no column `{}`", f.name())),
            Ok(g) if g.data_type() != f.data_type() => {
                return Err(format!(
                    "column `{}` is {}, {} expected",
                    f.name(),
                    g.data_type(),
                    f.data_type()
                ))
            }
            Ok(_) => {}
        }
    }
    let reader = builder
        .with_batch_size(ROW_GROUP)
        .build()
        .map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| e.to_string())?;
        read_batch(&batch, uavs, &mut rows)?;
    }
    Ok(rows)
}

fn column<'b, T: 'static>(batch: &'b RecordBatch, name: &str) -> Result<&'b T, String> {
    let c = batch
        .column_by_name(name)
        .ok_or_else(|| format!("no column `{name}`"))?;
    if c.null_count() > 0 {
        return Err(format!("column `{name}` holds nulls"));
    }
    c.as_any()
        .downcast_ref::<T>()
        .ok_or_else(|| format!("column `{name}` has the wrong type"))
}

fn read_batch(batch: &RecordBatch, uavs: usize, rows: &mut Vec<TableRow>) -> Result<(), String> {
    let f64s = |names: Vec<String>| -> Result<Vec<&Float64Array>, String> {
        names
            .iter()
            .map(|n| column::<Float64Array>(batch, n))
            .collect()
    };
    let index = column::<UInt64Array>(batch, "index")?;
    let pos = f64s(pos_columns(uavs))?;
    let kpi = f64s(kpi_columns(uavs))?;
    let m = f64s(m_columns())?;
    let reward = column::<Float64Array>(batch, "reward")?;
    let donor: Vec<&UInt32Array> = donor_columns(uavs)
        .iter()
        .map(|n| column::<UInt32Array>(batch, n))
        .collect::<Result<_, _>>()?;
    for i in 0..batch.num_rows() {
        let v: Vec<f64> = kpi.iter().map(|c| c.value(i)).collect();
        let d: Vec<u32> = donor.iter().map(|c| c.value(i)).collect();
        rows.push(TableRow {
            index: index.value(i) as usize,
            pos: PerUav::from_fn(uavs, |u| std::array::from_fn(|a| pos[3 * u + a].value(i))),
            kpi: from_values(&v, &d),
            reward: reward.value(i),
            m: std::array::from_fn(|u| m[u].value(i)),
        });
    }
    Ok(())
}
