//! CSV exports: a phase's users, cells and candidates (`skyhaul scenario export`) and the
//! link calculator (`skyhaul links`) researchers use to calibrate against other simulators.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::antenna::{sector_gain_dbi, Sector};
use crate::error::{Error, Result};
use crate::io::{check_output_dir, open_input, write_atomic_with, write_csv as csv_file, Staging};
use crate::layout::macro_cells;
use crate::mobility::phase_users;
use crate::placement::Placements;
use crate::propagation::{link_loss, LinkKind, PathModel};
use crate::scenario::Scenario;
use crate::scenario::MAX_UAV_HEIGHT_M;

/// The files `export` writes into its folder.
pub const EXPORT_FILES: [&str; 3] = ["users.csv", "cells.csv", "candidates.csv"];

/// Writes users.csv, cells.csv and candidates.csv of `phase` into `dir`, all three or none
/// (through a staging folder); returns the paths.
pub fn export(s: &Scenario, phase: usize, dir: &Path) -> Result<Vec<PathBuf>> {
    let files: Vec<PathBuf> = EXPORT_FILES.iter().map(PathBuf::from).collect();
    check_output_dir(dir, "--dir", &files)?;
    let staging = Staging::new(dir, "--dir")?;
    let staged = write_export(s, phase, staging.path())?;
    staging.commit(&staged)
}

/// `export` into `dir` itself.
fn write_export(s: &Scenario, phase: usize, dir: &Path) -> Result<Vec<PathBuf>> {
    let users = phase_users(s, phase);
    let rows = users
        .iter()
        .map(|u| {
            vec![
                u.id.to_string(),
                u.pos.x.to_string(),
                u.pos.y.to_string(),
                u.pos.z.to_string(),
                (u.is_mc() as u8).to_string(),
                u.region.to_string(),
                u.team.map(|t| t.to_string()).unwrap_or_default(),
            ]
        })
        .collect();
    let up = dir.join(EXPORT_FILES[0]);
    csv_file(&up, &["id", "x", "y", "z", "mc", "region", "team"], rows)?;
    // All 21 macro cells; the failed centre site's are marked so the map can show them.
    let rows = macro_cells(s, true)
        .iter()
        .map(|c| {
            let kind = if c.site == 0 { "macro_failed" } else { "macro" };
            vec![
                c.id.to_string(),
                kind.to_string(),
                c.site.to_string(),
                c.pos.x.to_string(),
                c.pos.y.to_string(),
                c.pos.z.to_string(),
                c.azimuth_deg.to_string(),
                s.macro_bs.downtilt_deg.to_string(),
                s.macro_bs.power_dbm.to_string(),
            ]
        })
        .collect();
    let cp = dir.join(EXPORT_FILES[1]);
    csv_file(
        &cp,
        &[
            "id",
            "kind",
            "site",
            "x",
            "y",
            "z",
            "azimuth_deg",
            "downtilt_deg",
            "power_dbm",
        ],
        rows,
    )?;
    let rows = Placements::new(s)
        .all()
        .iter()
        .map(|c| {
            vec![
                (c.uav + 1).to_string(),
                c.pos.x.to_string(),
                c.pos.y.to_string(),
                c.pos.z.to_string(),
            ]
        })
        .collect();
    let kp = dir.join(EXPORT_FILES[2]);
    csv_file(&kp, &["uav", "x", "y", "z"], rows)?;
    Ok(vec![up, cp, kp])
}

/// The input columns of `links`, in the order they are read.
const LINK_INPUT: [&str; 6] = ["bs_x", "bs_y", "bs_h", "ut_x", "ut_y", "ut_h"];
/// The optional sector columns, given together.
const LINK_SECTOR: [&str; 2] = ["az_deg", "downtilt_deg"];
/// The optional column saying which end is the UAV: `bs`, `ut` or empty (SPEC.md 4.1).
const LINK_UAV_END: &str = "uav_end";
/// The output columns after the input's.
const LINK_OUTPUT: [&str; 6] = ["d2d", "d3d", "p_los", "pl_los_db", "pl_nlos_db", "pl_db"];

/// Largest |x| and |y| a `links` row may give [m]: 1 000 km, far beyond any cell yet small
/// enough that every distance and path loss is a finite f64.
pub const LINK_MAX_COORD_M: f64 = 1e6;
/// Largest antenna height a `links` row may give [m] (heights are above 0).
pub const LINK_MAX_HEIGHT_M: f64 = 1e4;
/// Longest line of a `links` input [bytes]: a row of eight numbers is far shorter; a file
/// without line breaks is refused at this length instead of being buffered whole.
pub const LINK_MAX_LINE: usize = 64 * 1024;
/// Sector azimuth range [deg].
pub const LINK_AZIMUTH_DEG: (f64, f64) = (-360.0, 360.0);
/// Sector downtilt range [deg].
pub const LINK_DOWNTILT_DEG: (f64, f64) = (-90.0, 90.0);

/// Column positions of a `links` input.
struct LinkColumns {
    /// Of `LINK_INPUT`, in its order.
    ends: [usize; 6],
    /// Of `LINK_SECTOR`, when given.
    sector: Option<[usize; 2]>,
    /// Of `LINK_UAV_END`, when given.
    uav_end: Option<usize>,
}

/// Checks a `links` header: every column known, none twice, the six end columns present,
/// the sector columns both or neither.
fn link_columns(hdr: &[String]) -> std::result::Result<LinkColumns, String> {
    let known = || {
        format!(
            "the columns are {}, optionally {LINK_UAV_END} and, optionally and together, {}",
            LINK_INPUT.join(","),
            LINK_SECTOR.join(",")
        )
    };
    for (i, h) in hdr.iter().enumerate() {
        let h_ = h.as_str();
        if !LINK_INPUT.contains(&h_) && !LINK_SECTOR.contains(&h_) && h_ != LINK_UAV_END {
            return Err(format!("unknown column `{h}`: {}", known()));
        }
        if hdr[..i].contains(h) {
            return Err(format!("column `{h}` appears twice"));
        }
    }
    let col = |name: &str| hdr.iter().position(|h| h == name);
    let mut ends = [0; 6];
    for (e, name) in ends.iter_mut().zip(LINK_INPUT) {
        *e = col(name).ok_or_else(|| format!("missing column `{name}`: {}", known()))?;
    }
    let sector = match (col(LINK_SECTOR[0]), col(LINK_SECTOR[1])) {
        (Some(a), Some(t)) => Some([a, t]),
        (None, None) => None,
        _ => return Err("az_deg and downtilt_deg go together".into()),
    };
    Ok(LinkColumns {
        ends,
        sector,
        uav_end: col(LINK_UAV_END),
    })
}

/// The kind of a `links` row from its `uav_end` cell (`bs`: an access link from the UAV,
/// `ut`: a backhaul link to it, empty: a ground link), with the UAV's height checked against
/// SPEC.md 4.1's range.
fn link_kind(cell: &str, bs: DVec3, ut: DVec3) -> std::result::Result<LinkKind, String> {
    let (kind, uav, other) = match cell.trim() {
        "" => return Ok(LinkKind::Ground),
        "bs" => (LinkKind::Access, bs.z, ut.z),
        "ut" => (LinkKind::Backhaul, ut.z, bs.z),
        v => return Err(format!("`{LINK_UAV_END}` = {v:?}: valid bs, ut or empty")),
    };
    let end = cell.trim();
    if uav > MAX_UAV_HEIGHT_M {
        return Err(format!(
            "`{end}_h` = {uav} is above the UAVs' {MAX_UAV_HEIGHT_M} m (uav_end = {end}): valid (0, {MAX_UAV_HEIGHT_M}] m"
        ));
    }
    if kind == LinkKind::Access && uav <= other {
        return Err(format!(
            "`bs_h` = {uav} is not above `ut_h` = {other}: the UAV of an access link (uav_end = bs) is above its user: valid ({other}, {MAX_UAV_HEIGHT_M}] m"
        ));
    }
    Ok(kind)
}

/// The valid range of input column `name`: (low, high, whether low itself is excluded).
fn link_range(name: &str) -> (f64, f64, bool) {
    match name {
        "bs_h" | "ut_h" => (0.0, LINK_MAX_HEIGHT_M, true),
        "az_deg" => (LINK_AZIMUTH_DEG.0, LINK_AZIMUTH_DEG.1, false),
        "downtilt_deg" => (LINK_DOWNTILT_DEG.0, LINK_DOWNTILT_DEG.1, false),
        _ => (-LINK_MAX_COORD_M, LINK_MAX_COORD_M, false),
    }
}

/// The number in cell `c` of `rec`, refused unless finite and within its column's range.
fn link_value(rec: &csv::StringRecord, c: usize, name: &str) -> std::result::Result<f64, String> {
    let v = rec.get(c).unwrap_or("").trim();
    let (lo, hi, open) = link_range(name);
    let range = format!("{}{lo}, {hi}]", if open { "(" } else { "[" });
    let unit = if name.ends_with("_deg") { "deg" } else { "m" };
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() && (x > lo || (!open && x == lo)) && x <= hi => Ok(x),
        Ok(x) if !x.is_finite() => Err(format!(
            "`{name}` = {v} is not finite: valid {range} {unit}"
        )),
        Ok(_) => Err(format!(
            "`{name}` = {v} is out of range: valid {range} {unit}"
        )),
        Err(_) => Err(format!(
            "`{name}` is not a number: {v:?} (valid {range} {unit})"
        )),
    }
}

/// Evaluates every link of `input` (columns bs_x,bs_y,bs_h,ut_x,ut_y,ut_h, optionally
/// uav_end and optionally az_deg,downtilt_deg; see `link_range` and `link_kind` for the
/// valid values) with the scenario's profile, UAV access model, carrier and antenna; writes `out` with the input columns then
/// d2d,d3d,p_los,pl_los_db,pl_nlos_db,pl_db (and gain_dbi with a sector). Rows stream from
/// the input to the output one at a time (memory does not grow with the row count); a bad
/// row anywhere leaves `out` as it was. Returns the count.
pub fn links(s: &Scenario, input: &Path, out: &Path) -> Result<usize> {
    let bad = |m: String| Error::Links(m).in_file(input);
    let mut rd = csv::Reader::from_reader(open_input(input, "--input", LINK_MAX_LINE)?);
    if let (Ok(a), Ok(b)) = (std::fs::canonicalize(input), std::fs::canonicalize(out)) {
        if a == b {
            return Err(Error::Invalid(format!(
                "--out {} is the --input file; write the links elsewhere",
                out.display()
            )));
        }
    }
    let hdr: Vec<String> = rd
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    let cols = link_columns(&hdr).map_err(bad)?;
    let mut header: Vec<&str> = hdr.iter().map(String::as_str).collect();
    header.extend(LINK_OUTPUT);
    if cols.sector.is_some() {
        header.push("gain_dbi");
    }
    let mech = s.mechanical_tilt();
    let model = PathModel::new(s);
    write_atomic_with(out, |w| {
        let wr = |e: csv::Error| Error::io(format!("writing {}", out.display()), e.into());
        let mut c = csv::Writer::from_writer(w);
        c.write_record(&header).map_err(wr)?;
        let mut rec = csv::StringRecord::new();
        let mut row: Vec<f64> = Vec::with_capacity(LINK_OUTPUT.len() + 1);
        let mut cell = String::new();
        let mut n = 0;
        while rd.read_record(&mut rec).map_err(|e| bad(e.to_string()))? {
            let line = rec.position().map_or(n + 2, |p| p.line() as usize);
            let at = |m: String| bad(format!("row {} (line {line}): {m}", n + 1));
            let mut v = [0.0; 6];
            for ((x, &c), name) in v.iter_mut().zip(&cols.ends).zip(LINK_INPUT) {
                *x = link_value(&rec, c, name).map_err(at)?;
            }
            let (bs, ut) = (DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5]));
            let kind = match cols.uav_end {
                Some(c) => link_kind(rec.get(c).unwrap_or(""), bs, ut).map_err(at)?,
                None => LinkKind::Ground,
            };
            let l = link_loss(&model, kind, bs, ut);
            row.clear();
            row.extend([l.d2d, l.d3d, l.p_los, l.pl_los_db, l.pl_nlos_db, l.pl_db]);
            if let Some([a, t]) = cols.sector {
                let sec = Sector {
                    azimuth_deg: link_value(&rec, a, LINK_SECTOR[0]).map_err(at)?,
                    downtilt_deg: link_value(&rec, t, LINK_SECTOR[1]).map_err(at)?,
                };
                row.push(sector_gain_dbi(&s.antenna, sec, bs, ut, mech));
            }
            if let Some(i) = row.iter().position(|x| !x.is_finite()) {
                let name = header.get(hdr.len() + i).unwrap_or(&"gain_dbi");
                return Err(at(format!("`{name}` would not be finite ({})", row[i])));
            }
            for cell in &rec {
                c.write_field(cell).map_err(wr)?;
            }
            for x in &row {
                cell.clear();
                write!(cell, "{x}").expect("formatting into a String");
                c.write_field(&cell).map_err(wr)?;
            }
            c.write_record(None::<&[u8]>).map_err(wr)?;
            n += 1;
        }
        c.flush()
            .map_err(|e| Error::io(format!("writing {}", out.display()), e))?;
        Ok(n)
    })
}
