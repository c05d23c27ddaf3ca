//! Fig. 5: for every candidate ground point of every UAV, the range of the three UAVs' mean
//! DL backhaul rate over the phase-0 placements that put the UAV there.

use std::collections::BTreeMap;

use super::output::{Csv, FigureOutput};
use crate::error::Result;
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::placement::Placements;
use crate::plots::backhaul::{BackhaulPoint, BackhaulRange};
use crate::reproduce::context::Context;
use crate::scenario::Scenario;
use crate::table::{PhaseTable, TableRow};

/// Fig. 5 and its CSV.
pub fn make(ctx: &Context<'_>) -> Result<FigureOutput> {
    let bh = backhaul_range(ctx.scenario, ctx.t0());
    let csv = backhaul_csv(&bh);
    Ok(FigureOutput {
        figure: Box::new(bh),
        csv,
    })
}

/// Mean DL backhaul rate of the three UAVs [Mbps] — the quantity of Fig. 5.
fn mean_bh(r: &TableRow) -> f64 {
    r.kpi.bh_dl.iter().sum::<f64>() / UAVS as f64
}

fn backhaul_range(s: &Scenario, t0: &PhaseTable) -> BackhaulRange {
    let p = Placements::new(s);
    // (uav, ix, iy) → (x, y, count, min, max) over every placement with that ground point.
    type Range = (f64, f64, usize, f64, f64);
    let mut acc: BTreeMap<(usize, usize, usize), Range> = BTreeMap::new();
    for r in &t0.rows {
        let v = mean_bh(r);
        for (m, c) in p.decode(r.index).iter().enumerate() {
            let cand = &p.per_uav[m][*c];
            let e = acc.entry((m, cand.ix, cand.iy)).or_insert((
                cand.pos.x,
                cand.pos.y,
                0,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ));
            e.2 += 1;
            e.3 = e.3.min(v);
            e.4 = e.4.max(v);
        }
    }
    let points = acc
        .iter()
        .map(|((m, _, _), e)| BackhaulPoint {
            uav: *m,
            x: e.0,
            y: e.1,
            min_mbps: e.3,
            max_mbps: e.4,
        })
        .collect();
    let by = |cmp: fn(f64, f64) -> bool| {
        t0.rows.iter().fold(
            &t0.rows[0],
            |b, r| if cmp(mean_bh(r), mean_bh(b)) { r } else { b },
        )
    };
    let (lo, hi) = (by(|a, b| a < b), by(|a, b| a > b));
    let ground = |r: &TableRow| std::array::from_fn(|m| [r.pos[m][0], r.pos[m][1]]);
    BackhaulRange {
        points,
        lowest: ground(lo),
        highest: ground(hi),
        lowest_mbps: mean_bh(lo),
        highest_mbps: mean_bh(hi),
        mc_radius_m: s.mc_area.radius_m,
        title: "Impact of UAV positions on the mean DL backhaul rate of the 3 UAVs (phase 0)"
            .into(),
    }
}

/// One row per candidate (its range), then the ground points of the lowest and highest
/// placement.
fn backhaul_csv(bh: &BackhaulRange) -> Csv {
    let mut rows: Vec<Vec<String>> = bh
        .points
        .iter()
        .map(|p| {
            vec![
                "candidate".into(),
                (p.uav + 1).to_string(),
                p.x.to_string(),
                p.y.to_string(),
                p.min_mbps.to_string(),
                p.max_mbps.to_string(),
            ]
        })
        .collect();
    for (kind, g, v) in [
        ("lowest", bh.lowest, bh.lowest_mbps),
        ("highest", bh.highest, bh.highest_mbps),
    ] {
        for (m, q) in g.iter().enumerate() {
            rows.push(vec![
                kind.into(),
                (m + 1).to_string(),
                q[0].to_string(),
                q[1].to_string(),
                v.to_string(),
                v.to_string(),
            ]);
        }
    }
    Csv::new(&["kind", "uav", "x", "y", "min_mbps", "max_mbps"], rows)
}
