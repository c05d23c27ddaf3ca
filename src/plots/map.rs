//! The scenario map: sites and sectors, the failed site, the MC area and its regions, the
//! users, every UAV's candidate ground points, and the phase's Opt with its donor links.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{font, tick, DrawResult, Figure, UAV_COLOURS};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;

/// Colours of the first-responder teams, in order.
const TEAM_COLOURS: [RGBColor; 4] = [
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
];

/// What kind of user a map point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UserKind {
    /// Outside the MC area.
    Normal,
    /// Inside the MC area, not a first responder.
    Mc,
    /// Member of first-responder team `t` (inside the MC area or not).
    Team(usize),
}

/// The data of the scenario map; every length in metres, angles in degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct MapData {
    /// Surviving macro sites (x, y).
    pub sites: Vec<[f64; 2]>,
    /// The failed centre site (x, y).
    pub failed_site: [f64; 2],
    /// Sector boresight azimuths of every site [deg, counter-clockwise from +x].
    pub azimuths_deg: Vec<f64>,
    /// Inter-site distance, for the hexagon outlines.
    pub isd_m: f64,
    /// MC disc radius.
    pub mc_radius_m: f64,
    /// Users (x, y, kind).
    pub users: Vec<(f64, f64, UserKind)>,
    /// Candidate ground points (x, y) of each UAV.
    pub candidates: [Vec<[f64; 2]>; UAVS],
    /// The Opt placement of the phase: (x, y, z) of each UAV.
    pub opt: [[f64; 3]; UAVS],
    /// Donor of each UAV of Opt: (cell id, site x, site y).
    pub donors: [(u32, f64, f64); UAVS],
    pub title: String,
}

impl Figure for MapData {
    fn size(&self) -> (u32, u32) {
        (1310, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let r = 1.6 * self.isd_m;
        // The x range extends right of the layout to leave the legend room; with this canvas
        // the two axes keep (nearly) the same metres per pixel, so hexagons stay regular.
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, font(22))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(-r..1.75 * r, -r..r)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(font(14))
            .draw()?;
        let grey = RGBColor(190, 190, 190);
        let hex_r = self.isd_m / 3f64.sqrt();
        for c in self.sites.iter().chain(std::iter::once(&self.failed_site)) {
            let pts: Vec<(f64, f64)> = (0..=6)
                .map(|k| {
                    let a = (30.0 + 60.0 * k as f64).to_radians();
                    (c[0] + hex_r * a.cos(), c[1] + hex_r * a.sin())
                })
                .collect();
            chart.draw_series(std::iter::once(PathElement::new(pts, grey)))?;
        }
        self.draw_mc_area(&mut chart)?;
        self.draw_users(&mut chart)?;
        self.draw_sites(&mut chart)?;
        self.draw_uavs(&mut chart)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(font(14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}

type Chart2d<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

impl MapData {
    fn draw_mc_area<DB: DrawingBackend>(&self, chart: &mut Chart2d<'_, DB>) -> DrawResult<DB> {
        let rr = self.mc_radius_m;
        let disc: Vec<(f64, f64)> = (0..=128)
            .map(|k| {
                let a = k as f64 / 128.0 * std::f64::consts::TAU;
                (rr * a.cos(), rr * a.sin())
            })
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                disc.clone(),
                RGBColor(255, 220, 220).mix(0.45),
            )))?
            .label(format!("MC area (r = {rr} m), regions R1-R3"))
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 5), (x + 18, y + 5)],
                    RGBColor(255, 200, 200).filled(),
                )
            });
        chart.draw_series(std::iter::once(PathElement::new(disc, RED.stroke_width(2))))?;
        // Region borders (SPEC.md 1): R3 = {y > 0}; R1 and R2 split the lower half at x = 0.
        let border = RED.mix(0.8).stroke_width(1);
        chart.draw_series([
            PathElement::new(vec![(-rr, 0.0), (rr, 0.0)], border),
            PathElement::new(vec![(0.0, 0.0), (0.0, -rr)], border),
        ])?;
        for (label, x, y) in [("R1", 0.55, -0.55), ("R2", -0.55, -0.55), ("R3", 0.0, 0.6)] {
            chart.draw_series(std::iter::once(Text::new(
                label,
                (x * rr, y * rr),
                font(18).color(&RED),
            )))?;
        }
        Ok(())
    }

    fn draw_users<DB: DrawingBackend>(&self, chart: &mut Chart2d<'_, DB>) -> DrawResult<DB> {
        let grey = RGBColor(150, 150, 150);
        let normal = self
            .users
            .iter()
            .filter(|u| u.2 == UserKind::Normal)
            .map(|u| Circle::new((u.0, u.1), 2, grey.filled()));
        chart
            .draw_series(normal)?
            .label("user")
            .legend(move |(x, y)| Circle::new((x + 9, y), 3, grey.filled()));
        let mc = self
            .users
            .iter()
            .filter(|u| u.2 == UserKind::Mc)
            .map(|u| Circle::new((u.0, u.1), 3, BLACK.filled()));
        chart
            .draw_series(mc)?
            .label("MC user")
            .legend(|(x, y)| Circle::new((x + 9, y), 3, BLACK.filled()));
        let teams = self.users.iter().filter_map(|u| match u.2 {
            UserKind::Team(t) => Some(t),
            _ => None,
        });
        for t in 0..teams.max().map_or(0, |t| t + 1) {
            let c = TEAM_COLOURS[t % TEAM_COLOURS.len()];
            let members = self
                .users
                .iter()
                .filter(|u| u.2 == UserKind::Team(t))
                .map(move |u| TriangleMarker::new((u.0, u.1), 4, c.filled()));
            chart
                .draw_series(members)?
                .label(format!("team {} member", t + 1))
                .legend(move |(x, y)| TriangleMarker::new((x + 9, y), 5, c.filled()));
        }
        Ok(())
    }

    fn draw_sites<DB: DrawingBackend>(&self, chart: &mut Chart2d<'_, DB>) -> DrawResult<DB> {
        let len = 0.2 * self.isd_m;
        let sectors = self.sites.iter().flat_map(|s| {
            self.azimuths_deg.iter().map(move |a| {
                let a = a.to_radians();
                PathElement::new(
                    vec![(s[0], s[1]), (s[0] + len * a.cos(), s[1] + len * a.sin())],
                    BLACK.stroke_width(2),
                )
            })
        });
        chart.draw_series(sectors)?;
        let sq = |x: f64, y: f64| {
            Rectangle::new([(x - 18.0, y - 18.0), (x + 18.0, y + 18.0)], BLACK.filled())
        };
        chart
            .draw_series(self.sites.iter().map(|s| sq(s[0], s[1])))?
            .label("macro site, sector azimuths")
            .legend(|(x, y)| Rectangle::new([(x + 4, y - 5), (x + 14, y + 5)], BLACK.filled()));
        let [fx, fy] = self.failed_site;
        chart
            .draw_series(std::iter::once(Cross::new(
                (fx, fy),
                9,
                RED.stroke_width(4),
            )))?
            .label("failed site")
            .legend(|(x, y)| Cross::new((x + 9, y), 6, RED.stroke_width(3)));
        Ok(())
    }

    fn draw_uavs<DB: DrawingBackend>(&self, chart: &mut Chart2d<'_, DB>) -> DrawResult<DB> {
        for (m, &c) in UAV_COLOURS.iter().enumerate() {
            chart
                .draw_series(
                    self.candidates[m]
                        .iter()
                        .map(|p| Cross::new((p[0], p[1]), 5, c.stroke_width(2))),
                )?
                .label(format!("UAV{} candidates", m + 1))
                .legend(move |(x, y)| Cross::new((x + 9, y), 5, c.stroke_width(2)));
        }
        for (m, &c) in UAV_COLOURS.iter().enumerate() {
            let [x, y, z] = self.opt[m];
            let (id, dx, dy) = self.donors[m];
            chart.draw_series(DashedLineSeries::new(
                vec![(x, y), (dx, dy)],
                8,
                5,
                c.stroke_width(2),
            ))?;
            chart.draw_series(std::iter::once(Circle::new((x, y), 9, c.filled())))?;
            chart.draw_series(std::iter::once(Circle::new(
                (x, y),
                9,
                BLACK.stroke_width(2),
            )))?;
            let label = format!("UAV{} z={z} m → cell {id}", m + 1);
            chart.draw_series(std::iter::once(Text::new(
                label,
                (x + 25.0, y - 25.0),
                font(14).color(&c),
            )))?;
        }
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("Opt placement, dashed to its donor")
            .legend(|(x, y)| Circle::new((x + 9, y), 6, BLACK.stroke_width(2)));
        Ok(())
    }
}
