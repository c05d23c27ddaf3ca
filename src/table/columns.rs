//! The columns of a table (SPEC.md 8) as functions of the number of UAVs: their names in
//! file order, the CSV text of a row, and the CSV reader that finds each field by name.

use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::{PerUav, MAX_UAVS, REGIONS};

use super::TableRow;

/// Column name of coordinate `a` (0 = x, 1 = y, 2 = z) of UAV `m` (0-based).
fn pos_column(m: usize, a: usize) -> String {
    format!("uav{}_{}", m + 1, ["x", "y", "z"][a])
}

/// Column name of KPI `k` (`Kpis::NAMES` order) of region `r` (0-based; None = MC users).
fn kpi_column(r: Option<usize>, k: usize) -> String {
    match r {
        None => Kpis::NAMES[k].to_string(),
        Some(r) => format!("r{}_{}", r + 1, Kpis::NAMES[k]),
    }
}

/// Column name of the per-UAV quantity `kind` ("bh_dl", "bh_ul", "donor", "m") of UAV `m`.
fn uav_column(kind: &str, m: usize) -> String {
    if kind == "m" {
        format!("m{}", m + 1)
    } else {
        format!("{kind}_{}", m + 1)
    }
}

/// The columns of a table of `uavs` UAVs, in file order: index, positions, the KPI columns
/// with the donors among them (`kpi_columns` without the donors, in the same order), reward,
/// local metrics. The region columns and the local metrics are the MC area's three regions'
/// whatever the UAV count.
pub fn header_for(uavs: usize) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    h.extend((0..uavs).flat_map(|m| (0..3).map(move |a| pos_column(m, a))));
    h.extend((0..6).map(|k| kpi_column(None, k)));
    h.extend((0..REGIONS).flat_map(|r| (0..6).map(move |k| kpi_column(Some(r), k))));
    for kind in ["bh_dl", "bh_ul", "donor"] {
        h.extend((0..uavs).map(|m| uav_column(kind, m)));
    }
    h.extend(["mean_dl_all", "mean_ul_all", "reward"].map(String::from));
    h.extend((0..REGIONS).map(|m| uav_column("m", m)));
    h
}

/// The UAV count of a table header: the UAVs whose `uav{N}_x` column it has, from UAV1 on.
pub fn uavs_of(hdr: &csv::StringRecord) -> usize {
    (0..MAX_UAVS)
        .take_while(|&m| hdr.iter().any(|c| c == pos_column(m, 0)))
        .count()
}

/// The f64 KPI columns of a table of `uavs` UAVs (every KPI but the donors), in file order:
/// the order of `kpis::values` and of the column bounds.
pub fn kpi_columns(uavs: usize) -> Vec<String> {
    let mut h: Vec<String> = (0..6).map(|k| kpi_column(None, k)).collect();
    h.extend((0..REGIONS).flat_map(|r| (0..6).map(move |k| kpi_column(Some(r), k))));
    for kind in ["bh_dl", "bh_ul"] {
        h.extend((0..uavs).map(|m| uav_column(kind, m)));
    }
    h.extend(["mean_dl_all", "mean_ul_all"].map(String::from));
    h
}

/// The donor columns.
pub fn donor_columns(uavs: usize) -> Vec<String> {
    (0..uavs).map(|m| uav_column("donor", m)).collect()
}

/// The local-metric columns (one per region).
pub fn m_columns() -> Vec<String> {
    (0..REGIONS).map(|m| uav_column("m", m)).collect()
}

/// The position columns, UAV by UAV, x, y, z.
pub fn pos_columns(uavs: usize) -> Vec<String> {
    (0..uavs)
        .flat_map(|m| (0..3).map(move |a| pos_column(m, a)))
        .collect()
}

/// The CSV fields of a row, in `header_for` order.
pub fn record(r: &TableRow) -> Vec<String> {
    // `{}` on f64 prints the shortest string that parses back to the same value.
    let mut v = vec![r.index.to_string()];
    v.extend(r.pos.iter().flatten().map(|x| x.to_string()));
    v.extend(r.kpi.mc.to_array().iter().map(|x| x.to_string()));
    for k in &r.kpi.region {
        v.extend(k.to_array().iter().map(|x| x.to_string()));
    }
    v.extend(r.kpi.bh_dl.iter().map(|x| x.to_string()));
    v.extend(r.kpi.bh_ul.iter().map(|x| x.to_string()));
    v.extend(r.kpi.donor.iter().map(|x| x.to_string()));
    v.extend(
        [r.kpi.mean_dl_all, r.kpi.mean_ul_all, r.reward]
            .iter()
            .map(|x| x.to_string()),
    );
    v.extend(r.m.iter().map(|x| x.to_string()));
    v
}

/// Where each field of a row sits in a table CSV, found by name in its header once, so that
/// a file with its columns in another order reads the same.
#[derive(Debug, Clone)]
pub(super) struct Columns {
    index: usize,
    pos: Vec<[usize; 3]>,
    mc: [usize; 6],
    region: [[usize; 6]; REGIONS],
    bh_dl: Vec<usize>,
    bh_ul: Vec<usize>,
    donor: Vec<usize>,
    mean_dl_all: usize,
    mean_ul_all: usize,
    reward: usize,
    m: Vec<usize>,
}

impl Columns {
    /// Positions of every column of `header_for(uavs_of(hdr))` in `hdr`; an error names a
    /// missing or repeated column. Columns beyond those are ignored.
    pub(super) fn from_header(hdr: &csv::StringRecord) -> std::result::Result<Self, String> {
        let mut at = std::collections::HashMap::new();
        for (i, name) in hdr.iter().enumerate() {
            if at.insert(name, i).is_some() {
                return Err(format!("column `{name}` appears twice"));
            }
        }
        let col = |name: &str| {
            at.get(name)
                .copied()
                .ok_or_else(|| format!("no column `{name}`"))
        };
        let uavs = uavs_of(hdr);
        let per_uav = |kind: &str, n: usize| -> std::result::Result<Vec<usize>, String> {
            (0..n).map(|m| col(&uav_column(kind, m))).collect()
        };
        let kpis = |r: Option<usize>| -> std::result::Result<[usize; 6], String> {
            let v: Vec<usize> = (0..6)
                .map(|k| col(&kpi_column(r, k)))
                .collect::<std::result::Result<_, _>>()?;
            Ok(std::array::from_fn(|k| v[k]))
        };
        let mut pos = vec![[0; 3]; uavs];
        for (m, p) in pos.iter_mut().enumerate() {
            for (a, c) in p.iter_mut().enumerate() {
                *c = col(&pos_column(m, a))?;
            }
        }
        Ok(Columns {
            index: col("index")?,
            pos,
            mc: kpis(None)?,
            region: [kpis(Some(0))?, kpis(Some(1))?, kpis(Some(2))?],
            bh_dl: per_uav("bh_dl", uavs)?,
            bh_ul: per_uav("bh_ul", uavs)?,
            donor: per_uav("donor", uavs)?,
            mean_dl_all: col("mean_dl_all")?,
            mean_ul_all: col("mean_ul_all")?,
            reward: col("reward")?,
            m: per_uav("m", REGIONS)?,
        })
    }

    /// One row of the table.
    pub(super) fn parse(
        &self,
        hdr: &csv::StringRecord,
        rec: &csv::StringRecord,
    ) -> std::result::Result<TableRow, String> {
        let text = |i: usize| {
            rec.get(i)
                .ok_or_else(|| format!("no value in column `{}`", hdr.get(i).unwrap_or_default()))
        };
        let f = |i: usize| -> std::result::Result<f64, String> {
            let s = text(i)?;
            s.parse::<f64>().map_err(|_| {
                format!(
                    "column `{}` is not a number: {s:?}",
                    hdr.get(i).unwrap_or_default()
                )
            })
        };
        let all = |cols: &[usize]| -> std::result::Result<Vec<f64>, String> {
            cols.iter().map(|&i| f(i)).collect()
        };
        let per_uav = |cols: &[usize]| -> std::result::Result<PerUav<f64>, String> {
            Ok(PerUav::from_slice(&all(cols)?))
        };
        let kpis = |cols: &[usize; 6]| -> std::result::Result<Kpis, String> {
            let v = all(cols)?;
            Ok(Kpis::from_array(std::array::from_fn(|k| v[k])))
        };
        let s = text(self.index)?;
        let index = s
            .parse::<usize>()
            .map_err(|_| format!("column `index` is not a placement index: {s:?}"))?;
        let mut pos = PerUav::filled(self.pos.len(), [0.0; 3]);
        for (p, cols) in pos.iter_mut().zip(&self.pos) {
            let v = all(cols)?;
            *p = [v[0], v[1], v[2]];
        }
        let donors: Vec<u32> = all(&self.donor)?.iter().map(|&d| d as u32).collect();
        let kpi = PlacementKpis {
            mc: kpis(&self.mc)?,
            region: [
                kpis(&self.region[0])?,
                kpis(&self.region[1])?,
                kpis(&self.region[2])?,
            ],
            bh_dl: per_uav(&self.bh_dl)?,
            bh_ul: per_uav(&self.bh_ul)?,
            donor: PerUav::from_slice(&donors),
            mean_dl_all: f(self.mean_dl_all)?,
            mean_ul_all: f(self.mean_ul_all)?,
        };
        Ok(TableRow {
            index,
            pos,
            kpi,
            reward: f(self.reward)?,
            m: all(&self.m)?.try_into().expect("one per region"),
        })
    }
}

/// Every row of a table CSV, in file order (indices checked by the caller).
pub(super) fn read_rows<R: std::io::Read>(
    rd: &mut csv::Reader<R>,
) -> std::result::Result<Vec<TableRow>, String> {
    let hdr = rd.headers().map_err(|e| e.to_string())?.clone();
    let cols = Columns::from_header(&hdr)?;
    let mut rows = Vec::new();
    for (i, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| e.to_string())?;
        let row = cols
            .parse(&hdr, &rec)
            .map_err(|e| format!("row {}: {e}", i + 1))?;
        rows.push(row);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two rows in which every field holds a different value, so a column read from the
    /// wrong place shows.
    fn rows() -> Vec<TableRow> {
        (0..2)
            .map(|index| {
                let n = std::cell::Cell::new(100.0 * index as f64);
                let next = || {
                    n.set(n.get() + 1.0);
                    n.get() + 0.25
                };
                let kpis = || Kpis::from_array(std::array::from_fn(|_| next()));
                let three = || -> [f64; 3] { std::array::from_fn(|_| next()) };
                TableRow {
                    index,
                    pos: PerUav::from_fn(3, |_| three()),
                    kpi: PlacementKpis {
                        mc: kpis(),
                        region: [kpis(), kpis(), kpis()],
                        bh_dl: PerUav::from_slice(&three()),
                        bh_ul: PerUav::from_slice(&three()),
                        donor: PerUav::from_slice(&[3, 7, 11].map(|d| index as u32 + d)),
                        mean_dl_all: next(),
                        mean_ul_all: next(),
                    },
                    reward: next(),
                    m: three(),
                }
            })
            .collect()
    }

    /// The CSV of `rows` with its columns in the order `order` (positions into `header_for(3)`).
    fn csv_text(rows: &[TableRow], order: &[usize]) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let h = header_for(3);
        w.write_record(order.iter().map(|&i| &h[i])).unwrap();
        for r in rows {
            let rec = record(r);
            w.write_record(order.iter().map(|&i| &rec[i])).unwrap();
        }
        String::from_utf8(w.into_inner().unwrap()).unwrap()
    }

    fn read(text: &str) -> std::result::Result<Vec<TableRow>, String> {
        read_rows(&mut csv::Reader::from_reader(text.as_bytes()))
    }

    #[test]
    fn header_has_the_promised_columns() {
        let h = header_for(3);
        assert_eq!(h.len(), 49);
        assert_eq!(h[1], "uav1_x");
        assert_eq!(h[10], "drop_dl");
        assert_eq!(h[16], "r1_drop_dl");
        assert_eq!(h[34], "bh_dl_1");
        assert_eq!(h[40], "donor_1");
        assert_eq!(h[45], "reward");
        assert_eq!(h[48], "m3");
        let mut unique = h.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), h.len());
    }

    #[test]
    fn rows_read_back_as_written() {
        let order: Vec<usize> = (0..header_for(3).len()).collect();
        assert_eq!(read(&csv_text(&rows(), &order)).unwrap(), rows());
    }

    #[test]
    fn reordered_columns_read_back_the_same_rows() {
        let n = header_for(3).len();
        // Reversed, and every 5th column (5 and 49 are coprime, so each column once).
        let reversed: Vec<usize> = (0..n).rev().collect();
        let shuffled: Vec<usize> = (0..n).map(|i| (i * 5 + 3) % n).collect();
        for order in [reversed, shuffled] {
            let mut sorted = order.clone();
            sorted.sort();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>());
            assert_ne!(order, sorted);
            assert_eq!(read(&csv_text(&rows(), &order)).unwrap(), rows());
        }
    }

    #[test]
    fn a_missing_column_is_named() {
        let h = header_for(3);
        for gone in ["r2_ul_p5", "donor_3", "m1", "index"] {
            let order: Vec<usize> = (0..h.len()).filter(|&i| h[i] != gone).collect();
            let err = read(&csv_text(&rows(), &order)).unwrap_err();
            assert!(err.contains(&format!("`{gone}`")), "{gone}: {err}");
        }
    }

    #[test]
    fn a_repeated_column_is_refused() {
        let mut order: Vec<usize> = (0..header_for(3).len()).collect();
        order.push(45);
        let err = read(&csv_text(&rows(), &order)).unwrap_err();
        assert!(err.contains("`reward` appears twice"), "{err}");
    }
}
