//! What a figure job computes: the drawing and the CSV of the numbers it draws.

use std::path::Path;

use crate::error::Result;
use crate::plots::AnyFigure;

/// A CSV file's content: the header and the rows, every value already formatted.
#[derive(Debug, Clone, PartialEq)]
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    /// A CSV with the column names `header`.
    pub fn new(header: &[&str], rows: Vec<Vec<String>>) -> Self {
        Csv {
            header: header.iter().map(|h| h.to_string()).collect(),
            rows,
        }
    }

    /// Writes it to `path` atomically.
    pub fn write(self, path: &Path) -> Result<()> {
        let h: Vec<&str> = self.header.iter().map(String::as_str).collect();
        crate::io::write_csv(path, &h, self.rows)
    }
}

/// A figure's drawing and its CSV.
pub struct FigureOutput {
    pub figure: Box<dyn AnyFigure>,
    pub csv: Csv,
}
