//! Fig. 5: the range of the three UAVs' mean DL backhaul rate over every placement that puts
//! a UAV on a candidate ground point.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{font, tick, DrawResult, Figure, UAV_COLOURS};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;

/// One candidate ground point of Fig. 5: the range over every placement that puts `uav` there.
#[derive(Debug, Clone, PartialEq)]
pub struct BackhaulPoint {
    /// UAV (0-based).
    pub uav: usize,
    /// Ground point [m].
    pub x: f64,
    pub y: f64,
    /// Lowest and highest mean backhaul rate of the three UAVs [Mbps].
    pub min_mbps: f64,
    pub max_mbps: f64,
}

/// Data of Fig. 5.
#[derive(Debug, Clone, PartialEq)]
pub struct BackhaulRange {
    pub points: Vec<BackhaulPoint>,
    /// Ground points (x, y) [m] of the placement of lowest / highest mean rate.
    pub lowest: [[f64; 2]; UAVS],
    pub highest: [[f64; 2]; UAVS],
    /// Their mean rates [Mbps].
    pub lowest_mbps: f64,
    pub highest_mbps: f64,
    pub mc_radius_m: f64,
    pub title: String,
}

impl BackhaulRange {
    /// Circle radius [px] of a rate: the paper draws the normalised rate as the radius.
    fn radius(&self, v: f64) -> i32 {
        let span = self.highest_mbps - self.lowest_mbps;
        let t = if span > 0.0 {
            ((v - self.lowest_mbps) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        (4.0 + 30.0 * t).round() as i32
    }
}

impl Figure for BackhaulRange {
    fn size(&self) -> (u32, u32) {
        (1000, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, font(20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(-750.0..750.0, -650.0..650.0)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(font(14))
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(230, 230, 230))
            .draw()?;
        let rr = self.mc_radius_m;
        let disc: Vec<(f64, f64)> = (0..=128)
            .map(|k| (k as f64 / 128.0 * std::f64::consts::TAU, rr))
            .map(|(a, r)| (r * a.cos(), r * a.sin()))
            .collect();
        chart.draw_series(std::iter::once(PathElement::new(
            disc,
            RED.mix(0.6).stroke_width(1),
        )))?;
        for (m, &c) in UAV_COLOURS.iter().enumerate() {
            let pts: Vec<&BackhaulPoint> = self.points.iter().filter(|p| p.uav == m).collect();
            chart
                .draw_series(pts.iter().map(|p| {
                    Circle::new((p.x, p.y), self.radius(p.max_mbps), c.mix(0.25).filled())
                }))?
                .label(format!(
                    "UAV{}: outer = highest, inner = lowest rate",
                    m + 1
                ))
                .legend(move |(x, y)| Circle::new((x + 9, y), 6, c.mix(0.4).filled()));
            chart
                .draw_series(pts.iter().map(|p| {
                    Circle::new((p.x, p.y), self.radius(p.max_mbps), c.stroke_width(1))
                }))?;
            chart.draw_series(
                pts.iter()
                    .map(|p| Circle::new((p.x, p.y), self.radius(p.min_mbps), c.filled())),
            )?;
        }
        let tri = |p: &[[f64; 2]; UAVS]| -> Vec<(f64, f64)> {
            p.iter()
                .chain(std::iter::once(&p[0]))
                .map(|q| (q[0], q[1]))
                .collect()
        };
        let purple = RGBColor(128, 0, 128);
        chart
            .draw_series(std::iter::once(PathElement::new(
                tri(&self.highest),
                purple.stroke_width(3),
            )))?
            .label(format!("highest mean: {:.1} Mbps", self.highest_mbps))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], purple.stroke_width(3))
            });
        chart
            .draw_series(DashedLineSeries::new(
                tri(&self.lowest),
                10,
                6,
                BLACK.stroke_width(2),
            ))?
            .label(format!("lowest mean: {:.1} Mbps", self.lowest_mbps))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 8, y)], BLACK.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(font(14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}
