//! Figs. 6 and 7: reward against iteration, a method's mean over seeds with its 95 % band,
//! and Opt as a step line per phase.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{draw_legend, font, series_colour, tick, DrawResult, Figure, Swatch, LEGEND_W};
use crate::stats::finite_range;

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
    /// What y is ("reward R", or the regret 1 − R/Opt).
    pub y_label: String,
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
            .y_desc(self.y_label.as_str())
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
}
