//! The figures of `skyhaul reproduce` (issue 5), drawn with plotters from plain data that
//! `reproduce` computes, so that every figure's numbers are the numbers of its CSV.
//!
//! Each figure is written twice, as SVG and as PNG, both rendered in memory and written
//! through `io::write_atomic`, so an interrupted run never leaves half an image.
//! Text uses the embedded DejaVu Sans (assets/), so machines without fonts render it too.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::layout::UAVS;
use crate::stats::finite_range;

/// Result of drawing on a backend `DB`.
pub type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something that draws itself on any plotters backend.
pub trait Figure {
    /// Canvas size [px].
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Colours of UAV1..UAV3, the paper's blue, green and red.
pub const UAV_COLOURS: [RGBColor; UAVS] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

/// Colours of series (methods, cases), in order.
pub const SERIES_COLOURS: [RGBColor; 8] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

const TEAM_COLOURS: [RGBColor; 4] = [
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
];

fn series_colour(i: usize) -> RGBColor {
    SERIES_COLOURS[i % SERIES_COLOURS.len()]
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font, so registration only fails if plotters changes
        // its font loader; text would then be missing, which the integration test notices.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/DejaVuSans.ttf"),
        );
    });
}

fn draw_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(
        format!("drawing {}", path.display()),
        std::io::Error::other(e.to_string()),
    )
}

/// Writes `fig` as `<stem>.svg` and `<stem>.png`, each atomically; returns both paths.
pub fn render(fig: &impl Figure, stem: &Path) -> Result<Vec<PathBuf>> {
    register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, fig.size()).into_drawing_area();
        fig.draw(&root).map_err(|e| draw_error(&svg, e))?;
        root.present().map_err(|e| draw_error(&svg, e))?;
    }
    write_atomic(&svg, |w| w.write_all(text.as_bytes()))?;
    write_png(fig, &png)?;
    Ok(vec![svg, png])
}

/// Draws `fig` into an RGB buffer and writes it as PNG through `io::write_atomic`.
fn write_png(fig: &impl Figure, png: &Path) -> Result<()> {
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        fig.draw(&root).map_err(|e| draw_error(png, e))?;
        root.present().map_err(|e| draw_error(png, e))?;
    }
    write_atomic(png, |out| {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(out)
            .write_image(&rgb, w, h, image::ColorType::Rgb8)
            .map_err(std::io::Error::other)
    })
}

fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", size).into_font().into()
}

/// Axis tick text: no trailing zeros ("200", "0.85"), unlike plotters' "200.0".
fn tick(v: &f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Swatch {
    Line,
    Box,
}

/// A legend in its own area (pixel coordinates), one entry per line, so that it never hides
/// data.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, Swatch)],
) -> DrawResult<DB> {
    for (i, (name, c, sw)) in entries.iter().enumerate() {
        let y = 60 + 26 * i as i32;
        match sw {
            Swatch::Line => {
                area.draw(&PathElement::new(vec![(10, y), (40, y)], c.stroke_width(3)))?
            }
            Swatch::Box => area.draw(&Rectangle::new([(14, y - 7), (36, y + 7)], c.filled()))?,
        }
        area.draw(&Text::new(name.clone(), (48, y - 8), font(15)))?;
    }
    Ok(())
}

/// Width of the legend strip right of a chart [px].
const LEGEND_W: u32 = 330;

// ---------------------------------------------------------------------------------------------
// Scenario map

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

// ---------------------------------------------------------------------------------------------
// Fig. 5: backhaul rate range per candidate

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

// ---------------------------------------------------------------------------------------------
// Figs. 6 and 7: reward curves

/// One method's curve: mean and 95 % band over seeds at each x.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveSeries {
    pub name: String,
    /// Iteration (across phases for Fig. 6) [-].
    pub x: Vec<f64>,
    /// Reward R [-].
    pub mean: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// Data of Figs. 6 and 7.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardCurves {
    pub title: String,
    pub x_label: String,
    pub series: Vec<CurveSeries>,
    /// Opt reward as a step line: (x_start, x_end, reward) per phase.
    pub opt: Vec<(f64, f64, f64)>,
    /// Phase boundaries to mark, with the label of the phase that starts there.
    pub phase_starts: Vec<(f64, String)>,
}

/// At most `n` evenly spaced indices of `len` points, the last included: curves of thousands
/// of iterations would make the SVG heavy without showing more.
fn thin(len: usize, n: usize) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..n).map(|i| i * (len - 1) / (n - 1)).collect();
    v.dedup();
    v
}

impl Figure for RewardCurves {
    fn size(&self) -> (u32, u32) {
        if self.phase_starts.len() > 1 {
            (1700 + LEGEND_W, 700)
        } else {
            (1100 + LEGEND_W, 700)
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (plot, side) = root.split_horizontally(self.size().0 - LEGEND_W);
        let mut entries: Vec<(String, RGBColor, Swatch)> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.clone(), series_colour(i), Swatch::Line))
            .collect();
        entries.push(("Opt (exhaustive search)".into(), BLACK, Swatch::Line));
        draw_legend(&side, &entries)?;
        let root = &plot;
        let xs = finite_range(
            self.series
                .iter()
                .flat_map(|s| s.x.iter().copied())
                .chain(self.opt.iter().flat_map(|o| [o.0, o.1])),
        );
        let ys = finite_range(
            self.series
                .iter()
                .flat_map(|s| s.lo.iter().chain(&s.hi).copied())
                .chain(self.opt.iter().map(|o| o.2)),
        );
        let (x0, x1) = match xs {
            Some((a, b)) if a < b => (a, b),
            _ => (0.0, 1.0),
        };
        let (y0, y1) = match ys {
            Some((a, b)) => {
                let pad = ((b - a) * 0.05).max(0.01);
                (a - pad, b + pad)
            }
            None => (0.0, 1.0),
        };
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, font(22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc("reward R")
            .label_style(font(14))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()?;
        for (x, label) in &self.phase_starts {
            chart.draw_series(DashedLineSeries::new(
                vec![(*x, y0), (*x, y1)],
                6,
                6,
                RGBColor(120, 120, 120).into(),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                label.clone(),
                (*x + (x1 - x0) * 0.005, y0 + (y1 - y0) * 0.03),
                font(14),
            )))?;
        }
        for (i, s) in self.series.iter().enumerate() {
            let c = series_colour(i);
            let idx = thin(s.x.len(), 600);
            let band: Vec<(f64, f64)> = idx
                .iter()
                .map(|&k| (s.x[k], s.hi[k]))
                .chain(idx.iter().rev().map(|&k| (s.x[k], s.lo[k])))
                .filter(|p| p.1.is_finite())
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.15))))?;
            chart.draw_series(LineSeries::new(
                idx.iter()
                    .map(|&k| (s.x[k], s.mean[k]))
                    .filter(|p| p.1.is_finite()),
                c.stroke_width(2),
            ))?;
        }
        // One segment per phase: Opt jumps between phases, and a joined line would slope.
        for o in &self.opt {
            chart.draw_series(LineSeries::new(
                [(o.0, o.2), (o.1, o.2)],
                BLACK.stroke_width(2),
            ))?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Figs. 8 and 9: grouped bars

/// One bar: a value and its 95 % interval (equal to the value when there is none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bar {
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
}

impl Bar {
    /// A bar without an interval.
    pub fn exact(value: f64) -> Self {
        Bar {
            value,
            lo: value,
            hi: value,
        }
    }
}

/// A grouped bar chart: `groups` along x, one bar per series in each group.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupedBars {
    pub title: String,
    pub y_label: String,
    pub groups: Vec<String>,
    /// (series name, one bar per group).
    pub series: Vec<(String, Vec<Bar>)>,
    /// Optional reference per group, drawn as a black line across the group (Opt).
    pub reference: Option<(String, Vec<f64>)>,
    /// Start the y axis at the lowest bar rather than 0 (rewards differ in the 2nd digit).
    pub zoom: bool,
    /// Print each bar's value above it (Fig. 9, where some bars are 0 and invisible).
    pub values: bool,
}

impl GroupedBars {
    fn y_range(&self) -> (f64, f64) {
        let vals = self
            .series
            .iter()
            .flat_map(|s| s.1.iter().flat_map(|b| [b.value, b.lo, b.hi]));
        let refs = self.reference.iter().flat_map(|r| r.1.iter().copied());
        let Some((lo, hi)) = finite_range(vals.chain(refs)) else {
            return (0.0, 1.0);
        };
        let top = if hi > 0.0 { hi * 1.12 } else { 1.0 };
        if self.zoom {
            let pad = ((hi - lo) * 0.3).max(0.01);
            ((lo - pad).max(0.0), hi + pad)
        } else {
            (lo.min(0.0), top)
        }
    }

    /// Draws the chart into `area` (used directly for small multiples).
    pub fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (y0, y1) = self.y_range();
        let n = self.groups.len().max(1);
        let groups = self.groups.clone();
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, font(18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    groups.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(self.y_label.as_str())
            .y_label_formatter(&tick)
            .label_style(font(13))
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()?;
        let k = self.series.len().max(1) as f64;
        let w = 0.8 / k;
        for (i, (name, bars)) in self.series.iter().enumerate() {
            let c = series_colour(i);
            let left = |g: usize| g as f64 - 0.4 + i as f64 * w;
            let rects = bars.iter().enumerate().map(|(g, b)| {
                Rectangle::new(
                    [
                        (left(g) + 0.1 * w, y0.max(0.0).min(b.value)),
                        (left(g) + 0.9 * w, b.value),
                    ],
                    c.filled(),
                )
            });
            chart.draw_series(rects)?;
            if self.values {
                // Above the whisker when there is one, centred on the bar.
                let above = font(13).pos(Pos::new(HPos::Center, VPos::Bottom));
                let labels = bars.iter().enumerate().map(|(g, b)| {
                    let y = b.value.max(b.hi) + 0.01 * (y1 - y0);
                    Text::new(tick(&b.value), (left(g) + 0.5 * w, y), above.clone())
                });
                chart.draw_series(labels)?;
            }
            let _ = name;
            // The `errorbar` feature of plotters is off; a whisker is three short paths.
            let whiskers = bars
                .iter()
                .enumerate()
                .filter(|(_, b)| b.hi > b.lo)
                .flat_map(|(g, b)| {
                    let x = left(g) + 0.5 * w;
                    let e = 0.2 * w;
                    [
                        vec![(x, b.lo), (x, b.hi)],
                        vec![(x - e, b.lo), (x + e, b.lo)],
                        vec![(x - e, b.hi), (x + e, b.hi)],
                    ]
                });
            chart.draw_series(whiskers.map(|p| PathElement::new(p, BLACK.stroke_width(1))))?;
        }
        if let Some((_, refs)) = &self.reference {
            let lines = refs.iter().enumerate().map(|(g, r)| {
                PathElement::new(
                    vec![(g as f64 - 0.45, *r), (g as f64 + 0.45, *r)],
                    BLACK.stroke_width(3),
                )
            });
            chart.draw_series(lines)?;
        }
        Ok(())
    }

    fn legend_entries(&self) -> Vec<(String, RGBColor, Swatch)> {
        let mut e: Vec<_> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| (s.0.clone(), series_colour(i), Swatch::Box))
            .collect();
        if let Some((name, _)) = &self.reference {
            e.push((name.clone(), BLACK, Swatch::Line));
        }
        e
    }
}

impl Figure for GroupedBars {
    fn size(&self) -> (u32, u32) {
        (1300 + LEGEND_W, 650)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (plot, side) = root.split_horizontally(self.size().0 - LEGEND_W);
        draw_legend(&side, &self.legend_entries())?;
        self.draw_on(&plot)
    }
}

/// Small multiples of bar charts in a grid of `rows` × `cols`, with a common title.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGrid {
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    /// Row-major panels.
    pub panels: Vec<GroupedBars>,
}

impl Figure for BarGrid {
    fn size(&self) -> (u32, u32) {
        (
            480 * self.cols as u32 + LEGEND_W,
            420 * self.rows as u32 + 50,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let body = root.titled(&self.title, font(22))?;
        let (body, side) = body.split_horizontally(self.size().0 - LEGEND_W);
        if let Some(first) = self.panels.first() {
            draw_legend(&side, &first.legend_entries())?;
        }
        for (area, panel) in body
            .split_evenly((self.rows, self.cols))
            .iter()
            .zip(&self.panels)
        {
            panel.draw_on(area)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thin_keeps_ends_and_bounds_the_count() {
        assert_eq!(thin(5, 10), vec![0, 1, 2, 3, 4]);
        let t = thin(1500, 600);
        assert!(t.len() <= 600);
        assert_eq!(t[0], 0);
        assert_eq!(*t.last().unwrap(), 1499);
    }

    #[test]
    fn render_writes_a_png_and_an_svg_with_text() {
        let dir = tempfile::tempdir().unwrap();
        let fig = GroupedBars {
            title: "test".into(),
            y_label: "v".into(),
            groups: vec!["a".into(), "b".into()],
            series: vec![(
                "s".into(),
                vec![
                    Bar::exact(1.0),
                    Bar {
                        value: 2.0,
                        lo: 1.5,
                        hi: 2.5,
                    },
                ],
            )],
            reference: Some(("ref".into(), vec![1.5, 2.2])),
            zoom: false,
            values: true,
        };
        let files = render(&fig, &dir.path().join("bars")).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("test"));
        let png = std::fs::read(&files[1]).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // Nothing but the two figures: the temporary PNG was renamed, not left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
