//! Figs. 8 and 9: grouped bars with 95 % whiskers, and grids of them (small multiples).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{draw_legend, font, series_colour, tick, DrawResult, Figure, Swatch, LEGEND_W};
use crate::stats::finite_range;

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
        for (i, (_, bars)) in self.series.iter().enumerate() {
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
    use crate::plots::render;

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
