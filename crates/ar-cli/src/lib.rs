//! The `arsim` command-line tool: config parsing, run drivers, output files and figures.
//!
//! The binary is a thin shell over this library, so the CLI's behaviour is testable
//! in-process and its pieces (config resolution, atomic output) are reusable.
#![deny(missing_docs)]

pub mod commands;
pub mod config;
pub mod figure;
pub mod output;
pub mod plot;
pub mod run;
pub mod theory;
