//! CSV exports: a phase's users, cells and candidates (`skyhaul scenario export`) and the
//! link calculator (`skyhaul links`) researchers use to calibrate against other simulators.

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::antenna::{sector_gain_dbi, Sector};
use crate::error::{Error, Result};
use crate::io::write_csv as csv_file;
use crate::layout::macro_cells;
use crate::mobility::phase_users;
use crate::placement::Placements;
use crate::propagation::link_loss;
use crate::scenario::Scenario;

/// Writes users.csv, cells.csv and candidates.csv of `phase` into `dir`; returns the paths.
pub fn export(s: &Scenario, phase: usize, dir: &Path) -> Result<Vec<PathBuf>> {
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
    let up = dir.join("users.csv");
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
    let cp = dir.join("cells.csv");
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
    let kp = dir.join("candidates.csv");
    csv_file(&kp, &["uav", "x", "y", "z"], rows)?;
    Ok(vec![up, cp, kp])
}

const LINK_INPUT: [&str; 6] = ["bs_x", "bs_y", "bs_h", "ut_x", "ut_y", "ut_h"];

/// Evaluates every link of `input` (columns bs_x,bs_y,bs_h,ut_x,ut_y,ut_h and optionally
/// az_deg,downtilt_deg) with the scenario's profile, carrier and antenna; writes `out` with
/// d2d,d3d,p_los,pl_los_db,pl_nlos_db,pl_db (and gain_dbi with a sector). Returns the count.
pub fn links(s: &Scenario, input: &Path, out: &Path) -> Result<usize> {
    let bad = |m: String| Error::Links(m).in_file(input);
    let mut rd = csv::Reader::from_path(input).map_err(|e| bad(e.to_string()))?;
    let hdr: Vec<String> = rd
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    let col = |name: &str| hdr.iter().position(|h| h == name);
    let mut idx = Vec::new();
    for name in LINK_INPUT {
        idx.push(col(name).ok_or_else(|| bad(format!("missing column `{name}`")))?);
    }
    let sector = match (col("az_deg"), col("downtilt_deg")) {
        (Some(a), Some(t)) => Some((a, t)),
        (None, None) => None,
        _ => return Err(bad("az_deg and downtilt_deg go together".into())),
    };
    let mech = s.mechanical_tilt();
    let mut rows = Vec::new();
    for (i, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |c: usize, name: &str| -> Result<f64> {
            let v = rec.get(c).unwrap_or("").trim();
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("row {}: `{name}` is not a number: {v:?}", i + 1)))
        };
        let v: Vec<f64> = idx
            .iter()
            .zip(LINK_INPUT)
            .map(|(c, n)| num(*c, n))
            .collect::<Result<_>>()?;
        let (bs, ut) = (DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5]));
        let l = link_loss(s.propagation.profile, s.layout.carrier_ghz, bs, ut);
        let mut row: Vec<String> = rec.iter().map(str::to_string).collect();
        row.extend(
            [l.d2d, l.d3d, l.p_los, l.pl_los_db, l.pl_nlos_db, l.pl_db]
                .iter()
                .map(|x| x.to_string()),
        );
        if let Some((a, t)) = sector {
            let sec = Sector {
                azimuth_deg: num(a, "az_deg")?,
                downtilt_deg: num(t, "downtilt_deg")?,
            };
            row.push(sector_gain_dbi(&s.antenna, sec, bs, ut, mech).to_string());
        }
        rows.push(row);
    }
    let mut header: Vec<&str> = hdr.iter().map(String::as_str).collect();
    header.extend(["d2d", "d3d", "p_los", "pl_los_db", "pl_nlos_db", "pl_db"]);
    if sector.is_some() {
        header.push("gain_dbi");
    }
    let n = rows.len();
    csv_file(out, &header, rows)?;
    Ok(n)
}
