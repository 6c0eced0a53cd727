//! Reading back the CSV files a run writes (`density.csv`, `density_cov.csv`, ...).

use anyhow::{bail, Context};
use std::path::Path;

/// A CSV file with a header row: columns by name.
#[derive(Debug, Clone)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// Parse CSV text with a header row (no quoting: the run files never need it).
    ///
    /// # Errors
    /// An empty file or rows of the wrong length.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<String> = match lines.next() {
            Some(h) => h.split(',').map(|s| s.trim().to_string()).collect(),
            None => bail!("empty CSV file"),
        };
        let mut rows = Vec::new();
        for (k, l) in lines.enumerate() {
            let r: Vec<String> = l.split(',').map(|s| s.trim().to_string()).collect();
            if r.len() != header.len() {
                bail!(
                    "row {} has {} fields, the header {}",
                    k + 2,
                    r.len(),
                    header.len()
                );
            }
            rows.push(r);
        }
        Ok(Self { header, rows })
    }

    /// Read and parse a file.
    ///
    /// # Errors
    /// A read failure or a malformed file.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("parsing {}", path.display()))
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Whether a column exists.
    pub fn has(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// A column as numbers (empty fields, written for unavailable errors, become `NaN`),
    /// or `None` if there is no such column.
    pub fn numbers(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.header.iter().position(|h| h == name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r[k].parse().unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// A column as text, or `None` if there is no such column.
    pub fn text(&self, name: &str) -> Option<Vec<String>> {
        let k = self.header.iter().position(|h| h == name)?;
        Some(self.rows.iter().map(|r| r[k].clone()).collect())
    }
}

/// Read a square matrix written by `Files::matrix` (`NAME.csv`, no header): `(n, row-major)`.
///
/// # Errors
/// A read failure, a non-number or a non-square shape.
pub fn read_matrix(path: &Path) -> anyhow::Result<(usize, Vec<f64>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut data = Vec::new();
    let mut n = 0;
    for l in text.lines().filter(|l| !l.trim().is_empty()) {
        for f in l.split(',') {
            data.push(
                f.trim()
                    .parse::<f64>()
                    .with_context(|| format!("{}: not a number: {f:?}", path.display()))?,
            );
        }
        n += 1;
    }
    if n * n != data.len() {
        bail!(
            "{}: {} values in {} rows is not a square matrix",
            path.display(),
            data.len(),
            n
        );
    }
    Ok((n, data))
}
