//! The scenario map: the layout, the phase-0 users, every UAV's candidates and the phase-0
//! Opt with its donor links.

use super::output::{Csv, FigureOutput};
use crate::error::Result;
use crate::layout::{ground_points, site_positions, PAPER_UAVS as UAVS, SECTORS};
use crate::mobility::phase_users;
use crate::plots::map::{MapData, UserKind};
use crate::reproduce::context::Context;
use crate::scenario::Scenario;
use crate::table::{PhaseTable, TableRow};

/// The map and its CSV.
pub fn make(ctx: &Context<'_>) -> Result<FigureOutput> {
    let map = map_data(ctx.scenario, ctx.t0());
    let csv = map_csv(&map);
    Ok(FigureOutput {
        figure: Box::new(map),
        csv,
    })
}

fn map_data(s: &Scenario, t0: &PhaseTable) -> MapData {
    let opt = &t0.meta.opt;
    let title = format!(
        "Scenario {}: phase 0, Opt placement #{} (reward {:.4})",
        s.name, opt.index, opt.reward
    );
    map_at(s, 0, opt, title)
}

/// The map of phase `phase`'s users with the UAVs of `row` (drawn where Opt goes, with their
/// donor links) under `title`: the reproduction's map with phase 0's Opt, the Python
/// environments' `render()` with the UAVs where they stand.
pub fn map_at(s: &Scenario, phase: usize, row: &TableRow, title: String) -> MapData {
    let sites = site_positions(s);
    let users = phase_users(s, phase)
        .iter()
        .map(|u| {
            let kind = match u.team {
                Some(t) => UserKind::Team(t),
                None if u.is_mc() => UserKind::Mc,
                None => UserKind::Normal,
            };
            (u.pos.x, u.pos.y, kind)
        })
        .collect();
    let donors = std::array::from_fn(|m| {
        let id = row.kpi.donor[m];
        let site = sites
            .get(id as usize / SECTORS)
            .copied()
            .unwrap_or_default();
        (id, site.x, site.y)
    });
    MapData {
        sites: sites[1..].iter().map(|p| [p.x, p.y]).collect(),
        failed_site: [sites[0].x, sites[0].y],
        azimuths_deg: s.layout.sector_azimuths_deg.to_vec(),
        isd_m: s.layout.isd_m,
        mc_radius_m: s.mc_area.radius_m,
        users,
        candidates: std::array::from_fn(|m| {
            ground_points(s, m).iter().map(|g| [g.2.x, g.2.y]).collect()
        }),
        opt: std::array::from_fn(|m| row.pos[m]),
        donors,
        title,
    }
}

/// One row per drawn element: sites, sectors, users, candidates and Opt's UAVs.
fn map_csv(map: &MapData) -> Csv {
    let mut rows = Vec::new();
    let e = String::new;
    let row = |layer: &str, id: String, x: f64, y: f64, z: String, rest: [String; 4]| {
        let mut r = vec![layer.to_string(), id, x.to_string(), y.to_string(), z];
        r.extend(rest);
        r
    };
    let s = site_positions_from(map);
    for (site, p) in s.iter().enumerate() {
        let layer = if site == 0 { "failed_site" } else { "site" };
        rows.push(row(
            layer,
            site.to_string(),
            p[0],
            p[1],
            e(),
            [e(), e(), e(), e()],
        ));
    }
    // Sectors of the surviving sites, with their global cell ids (site·3 + sector).
    for (site, p) in s.iter().enumerate().skip(1) {
        for (k, a) in map.azimuths_deg.iter().enumerate() {
            let id = site * SECTORS + k;
            rows.push(row(
                "sector",
                id.to_string(),
                p[0],
                p[1],
                e(),
                [a.to_string(), e(), e(), e()],
            ));
        }
    }
    for (i, u) in map.users.iter().enumerate() {
        let (kind, team) = match u.2 {
            UserKind::Normal => ("user", e()),
            UserKind::Mc => ("mc_user", e()),
            UserKind::Team(t) => ("team_member", t.to_string()),
        };
        rows.push(row(
            kind,
            i.to_string(),
            u.0,
            u.1,
            e(),
            [e(), team, e(), e()],
        ));
    }
    for (m, c) in map.candidates.iter().enumerate() {
        for p in c {
            rows.push(row(
                "candidate",
                (m + 1).to_string(),
                p[0],
                p[1],
                e(),
                [e(), e(), e(), e()],
            ));
        }
    }
    for m in 0..UAVS {
        let [x, y, z] = map.opt[m];
        let (id, dx, dy) = map.donors[m];
        rows.push(row(
            "opt_uav",
            (m + 1).to_string(),
            x,
            y,
            z.to_string(),
            [e(), e(), id.to_string(), format!("{dx} {dy}")],
        ));
    }
    Csv::new(
        &[
            "layer",
            "id",
            "x",
            "y",
            "z",
            "azimuth_deg",
            "team",
            "donor_cell",
            "donor_site_xy",
        ],
        rows,
    )
}

/// All seven site positions of the map, the failed one first (its index is 0 as in `layout`).
fn site_positions_from(map: &MapData) -> Vec<[f64; 2]> {
    std::iter::once(map.failed_site)
        .chain(map.sites.iter().copied())
        .collect()
}
