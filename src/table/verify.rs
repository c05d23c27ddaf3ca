//! The checks every table reader makes (issue: tables defend themselves): the data file is
//! the one its JSON describes (SHA-256), every value is finite and in its range, every reward
//! and local metric is eq. 9 of its row's KPIs under the recorded bounds, and the Opt row and
//! the bounds are those of the rows. Each failure says which row and column, what it holds
//! and what was expected.

use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::MAX_MACRO;
use crate::reward::{rewards, Normalisation};

use super::columns::kpi_columns;
use super::kpis::{values, ColumnBounds};
use super::{DataFile, FileMeta, TableMeta, TableRow};
use crate::layout::REGIONS;
use crate::scenario::RewardWeights;

/// Checks the values of one group's six KPIs: drop rates in [0, 1], throughputs ≥ 0 and
/// finite; `what` names the group in a message.
pub fn check_group(k: &Kpis, what: &str) -> Result<(), String> {
    for (name, v) in Kpis::NAMES.iter().zip(k.to_array()) {
        let ok = if name.starts_with("drop") {
            (0.0..=1.0).contains(&v)
        } else {
            v.is_finite() && v >= 0.0
        };
        if !ok {
            let range = if name.starts_with("drop") {
                "a fraction in [0, 1]"
            } else {
                "a finite throughput ≥ 0 Mbps"
            };
            return Err(format!("{what}`{name}` holds {v:?}, expected {range}"));
        }
    }
    Ok(())
}

/// Checks every KPI of a placement: `check_group` for each group, backhaul rates and means
/// finite and ≥ 0, donors among the macro cells.
pub fn check_kpis(k: &PlacementKpis) -> Result<(), String> {
    check_group(&k.mc, "")?;
    for (r, g) in k.region.iter().enumerate() {
        check_group(g, &format!("r{}_", r + 1))?;
    }
    let names = kpi_columns(k.donor.len());
    let v = values(k);
    for (i, x) in v.iter().enumerate().skip(6 * (1 + REGIONS)) {
        if !(x.is_finite() && *x >= 0.0) {
            return Err(format!(
                "`{}` holds {x:?}, expected a finite rate ≥ 0 Mbps",
                names[i]
            ));
        }
    }
    for (m, d) in k.donor.iter().enumerate() {
        if *d as usize >= MAX_MACRO {
            return Err(format!(
                "`donor_{}` holds {d}, expected a macro cell id below {MAX_MACRO}",
                m + 1
            ));
        }
    }
    Ok(())
}

/// Checks one row: finite positions, `check_kpis`, and reward and local metrics equal to
/// eq. 9 of the KPIs under `norm` and the JSON's weights, bit for bit (the writer computed
/// them so, and the files hold every f64 exactly).
pub fn check_row(r: &TableRow, w: &RewardWeights, norm: &Normalisation) -> Result<(), String> {
    if let Some(x) = r.pos.iter().flatten().find(|x| !x.is_finite()) {
        return Err(format!(
            "a UAV position holds {x:?}, expected a finite coordinate"
        ));
    }
    check_kpis(&r.kpi)?;
    let (reward, m) = rewards(&r.kpi, norm, w);
    if r.reward.to_bits() != reward.to_bits() {
        return Err(format!(
            "`reward` holds {:?}, expected {reward:?}: eq. 9 of the row's KPIs under the bounds its JSON records",
            r.reward
        ));
    }
    for (i, (got, want)) in r.m.iter().zip(m).enumerate() {
        if got.to_bits() != want.to_bits() {
            return Err(format!(
                "`m{}` holds {got:?}, expected {want:?}: eq. 9 of region R{}'s KPIs under the recorded bounds",
                i + 1,
                i + 1
            ));
        }
    }
    Ok(())
}

/// Checks a whole table's rows against its JSON: indices (0, 1, … for a full table; distinct,
/// best first, the first being Opt, for a top-K one), every row (`check_row`), the bounds
/// recomputed from the rows (full tables), the Opt row, and the reference cases.
pub fn check_table(
    meta: &TableMeta,
    file: &FileMeta,
    data: &DataFile,
    rows: &[TableRow],
) -> Result<(), String> {
    let norm = &meta.normalisation;
    let full = data.top_k.is_none();
    if rows.len() != data.rows {
        return Err(format!(
            "{} rows, the JSON records {}",
            rows.len(),
            data.rows
        ));
    }
    if full && rows.len() != meta.placements {
        return Err(format!(
            "{} rows, the JSON records {} placements",
            rows.len(),
            meta.placements
        ));
    }
    for (i, r) in rows.iter().enumerate() {
        let at = || format!("row {} (placement {})", i + 1, r.index);
        if r.pos.len() != file.uavs || r.kpi.donor.len() != file.uavs {
            return Err(format!(
                "{}: not {} UAVs, as the JSON records",
                at(),
                file.uavs
            ));
        }
        if full && r.index != i {
            return Err(format!("row {} has index {}, expected {i}", i + 1, r.index));
        }
        if r.index >= meta.placements {
            return Err(format!(
                "{}: index beyond the {} placements",
                at(),
                meta.placements
            ));
        }
        check_row(r, &file.reward_weights, norm).map_err(|e| format!("{}: {e}", at()))?;
    }
    check_references(meta)?;
    check_opt(meta, rows, full)?;
    if full {
        let mut b = ColumnBounds::new(file.uavs);
        let kpis: Vec<PlacementKpis> = rows.iter().map(|r| r.kpi).collect();
        b.update(&kpis);
        if b.normalisation() != *norm {
            return Err(
                "the normalisation bounds the JSON records are not the minima and maxima of the rows' KPI columns"
                    .into(),
            );
        }
    } else {
        let sorted = rows.windows(2).all(|w| {
            w[0].reward > w[1].reward || (w[0].reward == w[1].reward && w[0].index < w[1].index)
        });
        if !sorted {
            return Err("the top-K rows are not in descending order of reward".into());
        }
    }
    Ok(())
}

/// The Opt row: an index inside the table, the row at that index, and the first maximum.
fn check_opt(meta: &TableMeta, rows: &[TableRow], full: bool) -> Result<(), String> {
    let o = &meta.opt;
    if o.index >= meta.placements {
        return Err(format!(
            "opt.index is {}, expected a placement index in 0..{}",
            o.index, meta.placements
        ));
    }
    let row = if full {
        &rows[o.index]
    } else {
        rows.first().ok_or("a top-K table without rows")?
    };
    if row != o {
        return Err(format!(
            "opt (placement {}, reward {}) is not the table's row {} (reward {})",
            o.index, o.reward, row.index, row.reward
        ));
    }
    if full {
        let first_max = rows
            .iter()
            .position(|r| r.reward > o.reward || (r.reward == o.reward && r.index < o.index));
        if let Some(i) = first_max {
            return Err(format!(
                "opt is placement {} (reward {}), but placement {} has reward {}: expected the first row of highest reward",
                o.index, o.reward, rows[i].index, rows[i].reward
            ));
        }
    }
    Ok(())
}

fn check_references(meta: &TableMeta) -> Result<(), String> {
    let refs = [
        ("reference.seven_macro", &meta.reference.seven_macro),
        ("reference.six_macro", &meta.reference.six_macro),
    ];
    for (name, r) in refs {
        check_group(&r.mc, "").map_err(|e| format!("{name}: {e}"))?;
        for (i, g) in r.region.iter().enumerate() {
            check_group(g, &format!("r{}_", i + 1)).map_err(|e| format!("{name}: {e}"))?;
        }
        for (k, v) in [
            ("mean_dl_all", r.mean_dl_all),
            ("mean_ul_all", r.mean_ul_all),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "{name}.{k} holds {v:?}, expected a finite rate ≥ 0"
                ));
            }
        }
    }
    Ok(())
}
