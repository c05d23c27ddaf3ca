//! The heights study's figure (`skyhaul study heights`): quantities of the best placement at
//! each common UAV height against that height, one line per phase, small multiples of
//! quantity × access model, the height axis logarithmic and the step of the path-loss model
//! marked.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{draw_legend, font, series_colour, tick, DrawResult, Figure, Swatch, LEGEND_W};
use crate::stats::finite_range;

/// One line of a panel: (height [m], value) points, drawn solid or dashed in a series
/// colour.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightLine {
    pub name: String,
    /// Index into `SERIES_COLOURS`.
    pub colour: usize,
    pub dashed: bool,
    pub points: Vec<(f64, f64)>,
}

/// One chart of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightPanel {
    pub title: String,
    pub y_label: String,
    pub lines: Vec<HeightLine>,
}

/// The figure: `rows` × `cols` panels, row-major, and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightsFigure {
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    pub panels: Vec<HeightPanel>,
    /// Heights marked by a vertical dashed line with a label [m] (the model's step).
    pub marks: Vec<(f64, String)>,
    /// Legend entries: name and colour index (a dashed line's name says so).
    pub legend: Vec<(String, usize)>,
    /// The heights whose ticks are labelled [m] (the study's); empty: every tick. A log
    /// axis puts a tick at every unit of each decade, and 70, 80, 90, 100 in a row collide.
    pub labelled: Vec<f64>,
}

/// The height range of the panels' points, widened to a decade's share when all points lie
/// at one height (a log axis needs lo < hi) [m].
fn height_range(panels: &[HeightPanel]) -> (f64, f64) {
    let xs = panels
        .iter()
        .flat_map(|p| p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0)))
        .filter(|x| *x > 0.0);
    match finite_range(xs) {
        Some((lo, hi)) if lo < hi => (lo / 1.15, hi * 1.15),
        Some((x, _)) => (x / 1.5, x * 1.5),
        None => (1.0, 10.0),
    }
}

/// The value range of a panel, padded by 8 % (or 0.01 when flat).
fn value_range(p: &HeightPanel) -> (f64, f64) {
    let ys = p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.1));
    match finite_range(ys) {
        Some((lo, hi)) => {
            let pad = ((hi - lo) * 0.08).max(0.01);
            (lo - pad, hi + pad)
        }
        None => (0.0, 1.0),
    }
}

/// The label of height tick `v` [m]: its number when `labelled` is empty or holds it
/// (within a part in 10⁶), else none.
fn label_of(v: f64, labelled: &[f64]) -> String {
    let near = |h: &f64| (v - h).abs() <= 1e-6 * h.abs().max(1.0);
    if labelled.is_empty() || labelled.iter().any(near) {
        tick(&v)
    } else {
        String::new()
    }
}

impl HeightPanel {
    /// Draws the panel on `area` over heights `x` [m], with the vertical `marks`.
    fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        x: (f64, f64),
        marks: &[(f64, String)],
        labelled: &[f64],
    ) -> DrawResult<DB> {
        let (y0, y1) = value_range(self);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, font(16))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x.0..x.1).log_scale(), y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("common UAV height [m]")
            .y_desc(self.y_label.as_str())
            .label_style(font(13))
            .x_label_formatter(&|v| label_of(*v, labelled))
            .y_label_formatter(&tick)
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()?;
        for (h, label) in marks.iter().filter(|m| m.0 > x.0 && m.0 < x.1) {
            let grey = RGBColor(120, 120, 120);
            let line = vec![(*h, y0), (*h, y1)];
            chart.draw_series(DashedLineSeries::new(line, 5, 5, grey.into()))?;
            let at = (*h * 1.03, y1 - (y1 - y0) * 0.06);
            chart.draw_series(std::iter::once(Text::new(label.clone(), at, font(12))))?;
        }
        for l in &self.lines {
            let c = series_colour(l.colour);
            let pts: Vec<(f64, f64)> = l
                .points
                .iter()
                .copied()
                .filter(|p| p.1.is_finite())
                .collect();
            if l.dashed {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 8, 5, c.stroke_width(2)))?;
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?;
            }
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
        }
        Ok(())
    }
}

impl Figure for HeightsFigure {
    fn size(&self) -> (u32, u32) {
        (
            620 * self.cols as u32 + LEGEND_W,
            380 * self.rows as u32 + 50,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let body = root.titled(&self.title, font(22))?;
        let (body, side) = body.split_horizontally(self.size().0 - LEGEND_W);
        let entries: Vec<(String, RGBColor, Swatch)> = self
            .legend
            .iter()
            .map(|(n, c)| (n.clone(), series_colour(*c), Swatch::Line))
            .collect();
        draw_legend(&side, &entries)?;
        let x = height_range(&self.panels);
        for (area, panel) in body
            .split_evenly((self.rows, self.cols))
            .iter()
            .zip(&self.panels)
        {
            panel.draw_on(area, x, &self.marks, &self.labelled)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::render;

    #[test]
    fn a_height_grid_renders_with_its_labels() {
        let dir = tempfile::tempdir().unwrap();
        let line = |dashed, nan| HeightLine {
            name: "phase 0".into(),
            colour: 0,
            dashed,
            points: vec![
                (10.0, 0.5),
                (20.0, 0.7),
                (100.0, if nan { f64::NAN } else { 0.2 }),
            ],
        };
        let panel = |t: &str| HeightPanel {
            title: t.into(),
            y_label: "R".into(),
            lines: vec![line(false, false), line(true, true)],
        };
        let fig = HeightsFigure {
            title: "heights test".into(),
            rows: 1,
            cols: 2,
            panels: vec![panel("left panel"), panel("right panel")],
            marks: vec![(22.5, "22.5 m step".into())],
            legend: vec![("phase 0".into(), 0)],
            labelled: vec![10.0, 20.0, 100.0],
        };
        let files = render(&fig, &dir.path().join("h")).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        for want in [
            "heights test",
            "left panel",
            "right panel",
            "22.5 m step",
            "phase 0",
        ] {
            assert!(svg.contains(want), "no {want:?} in the SVG");
        }
        assert_eq!(&std::fs::read(&files[1]).unwrap()[..4], b"\x89PNG");
    }

    #[test]
    fn one_height_still_gives_an_axis() {
        let p = HeightPanel {
            title: String::new(),
            y_label: String::new(),
            lines: vec![HeightLine {
                name: String::new(),
                colour: 0,
                dashed: false,
                points: vec![(50.0, 1.0)],
            }],
        };
        let (lo, hi) = height_range(std::slice::from_ref(&p));
        assert!(lo < 50.0 && hi > 50.0);
        assert_eq!(label_of(50.0, &[10.0, 50.0]), "50");
        assert_eq!(label_of(60.0, &[10.0, 50.0]), "");
        assert_eq!(label_of(60.0, &[]), "60");
    }
}
