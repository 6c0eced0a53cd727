//! Output files of docs/user-guide.md, written atomically: every file is first written in full to a
//! hidden temporary name inside the output folder and then renamed into place, and all
//! contents are produced before the first file is written, so a failed run leaves no
//! partial results and an interrupted write never leaves a truncated file.

use anyhow::Context;
use ndarray::Array2;
use ndarray_npy::WriteNpyExt;
use std::fmt::Write as _;
use std::path::Path;

/// Files to write: name and contents.
#[derive(Debug, Default)]
pub struct Files(pub Vec<(String, Vec<u8>)>);

impl Files {
    /// Add a text file.
    pub fn text(&mut self, name: impl Into<String>, text: String) {
        self.0.push((name.into(), text.into_bytes()));
    }

    /// Add an `n x n` matrix (row-major) as `NAME.csv` (no header) and `NAME.npy`.
    pub fn matrix(&mut self, name: &str, n: usize, data: &[f64]) -> anyhow::Result<()> {
        let mut s = String::with_capacity(n * n * 12);
        for i in 0..n {
            for j in 0..n {
                if j > 0 {
                    s.push(',');
                }
                write!(s, "{}", data[i * n + j]).expect("write to string");
            }
            s.push('\n');
        }
        self.text(format!("{name}.csv"), s);
        let a = Array2::from_shape_vec((n, n), data.to_vec())?;
        let mut buf = Vec::new();
        a.write_npy(&mut buf).context("encoding .npy")?;
        self.0.push((format!("{name}.npy"), buf));
        Ok(())
    }

    /// Write every file into `dir` (created if needed), each atomically.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (name, bytes) in &self.0 {
            write_atomic(&dir.join(name), bytes)?;
        }
        Ok(())
    }
}

/// Write `bytes` to `path` through a temporary file in the same folder and a rename (the
/// [`ar_core::file::write_atomic`], which also writes the checkpoints and the plots).
///
/// # Errors
/// The file that could not be written or renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(ar_core::file::write_atomic(path, bytes)?)
}

/// One row of a profile file (`density.csv`, `velocity.csv`).
pub use ar_driver::health::Row;

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        // An unavailable error (a single batch) is written as an empty field, never NaN.
        String::new()
    }
}

/// A profile file: `cell,x,region,mean,mean_err,var,var_err[,theory_mean,theory_var]`, cells
/// 1-based (the article's numbering); `with_errors = false` leaves the error columns out
/// (files written by `arsim theory`).
pub fn profile_csv(x: &[f64], regions: &[&str], rows: &[Row], with_errors: bool) -> String {
    let theory = rows.iter().any(|r| r.theory.is_some());
    let mut s = String::from(if with_errors {
        "cell,x,region,mean,mean_err,var,var_err"
    } else {
        "cell,x,region,mean,var"
    });
    if theory {
        s.push_str(",theory_mean,theory_var");
    }
    s.push('\n');
    for (i, r) in rows.iter().enumerate() {
        if with_errors {
            write!(
                s,
                "{},{},{},{},{},{},{}",
                i + 1,
                x[i],
                regions[i],
                r.mean.0,
                num(r.mean.1),
                r.var.0,
                num(r.var.1)
            )
        } else {
            write!(
                s,
                "{},{},{},{},{}",
                i + 1,
                x[i],
                regions[i],
                r.mean.0,
                r.var.0
            )
        }
        .expect("write to string");
        if let Some((m, v)) = r.theory {
            write!(s, ",{m},{v}").expect("write to string");
        } else if theory {
            s.push_str(",,");
        }
        s.push('\n');
    }
    s
}
