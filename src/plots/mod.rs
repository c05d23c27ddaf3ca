//! The figures of `skyhaul reproduce` and `skyhaul study`, drawn with plotters from plain
//! data that those commands compute, so that every figure's numbers are the numbers of its
//! CSV.
//!
//! This file holds what every figure shares: the `Figure` trait, `render`, the font,
//! colours, legend and tick labels. Each figure family has its own file:
//! - `map`: the scenario map (`MapData`);
//! - `backhaul`: the backhaul rate range per candidate of Fig. 5 (`BackhaulRange`);
//! - `curves`: reward curves with their bands, Figs. 6 and 7 (`RewardCurves`);
//! - `bars`: grouped bars and grids of them, Figs. 8 and 9 (`GroupedBars`, `BarGrid`);
//! - `heights`: lines over the common UAV height, the heights study's figure
//!   (`HeightsFigure`).
//!
//! Each figure is written twice, as SVG and as PNG, both rendered in memory and written
//! through `io::write_atomic`, so an interrupted run never leaves half an image.
//! Text uses the embedded DejaVu Sans (assets/), so machines without fonts render it too.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};
use crate::io::write_atomic;
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;

pub mod backhaul;
pub mod bars;
pub mod curves;
pub mod heights;
pub mod map;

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

/// A figure of any type behind one pointer, as a list of figures of different types holds
/// it: `Figure` is generic over the backend, so it cannot be a trait object itself.
pub trait AnyFigure {
    /// `render(self, stem)`.
    fn render(&self, stem: &Path) -> Result<Vec<PathBuf>>;
}

impl<F: Figure> AnyFigure for F {
    fn render(&self, stem: &Path) -> Result<Vec<PathBuf>> {
        render(self, stem)
    }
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

pub(crate) fn series_colour(i: usize) -> RGBColor {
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

/// `fig` drawn into an RGB buffer, row-major, 3 bytes a pixel, with its width and height
/// [px]; `what` names it in an error.
pub fn rgb(fig: &impl Figure, what: &Path) -> Result<(Vec<u8>, u32, u32)> {
    register_font();
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        fig.draw(&root).map_err(|e| draw_error(what, e))?;
        root.present().map_err(|e| draw_error(what, e))?;
    }
    Ok((rgb, w, h))
}

/// Draws `fig` into an RGB buffer and writes it as PNG through `io::write_atomic`.
fn write_png(fig: &impl Figure, png: &Path) -> Result<()> {
    let (rgb, w, h) = rgb(fig, png)?;
    write_atomic(png, |out| {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(out)
            .write_image(&rgb, w, h, image::ColorType::Rgb8)
            .map_err(std::io::Error::other)
    })
}

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", size).into_font().into()
}

/// Axis tick text: no trailing zeros ("200", "0.85"), unlike plotters' "200.0".
pub(crate) fn tick(v: &f64) -> String {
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
pub(crate) enum Swatch {
    Line,
    Box,
}

/// A legend in its own area (pixel coordinates), one entry per line, so that it never hides
/// data.
pub(crate) fn draw_legend<DB: DrawingBackend>(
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
pub(crate) const LEGEND_W: u32 = 330;
