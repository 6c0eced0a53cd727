//! The `arsim` command-line tool: config parsing, output files and figures, over the run
//! driver `ar_driver` (the loop, statistics and checkpoints live there; [`run`] adds the
//! concrete systems, the progress bar and the signal handling).
//!
//! The binary is a thin shell over this library, so the CLI's behaviour is testable
//! in-process and its pieces (config resolution, atomic output) are reusable.
//!
//! # Example
//!
//! Parse and resolve a config, then print what `arsim check` prints:
//!
//! ```
//! let text = r#"
//! [grid]
//! cells = 20
//! [physics]
//! model = "diffusion"
//! diffusion = 1.0
//! left_density = 1000.0
//! right_density = 1000.0
//! [method]
//! particle = "lattice-walkers"
//! continuum = "stochastic"
//! interface = 10
//! [time]
//! dt_fraction = 0.05
//! steps = 1000
//! "#;
//! let cfg = ar_cli::config::parse(text).unwrap();
//! let sys = cfg.resolve().unwrap();
//! assert!(ar_cli::commands::check::check_text(&sys).contains("lambda     0.025"));
//! // A step above the stability bound is refused with one line naming the key.
//! let bad = ar_cli::config::parse(&text.replace("0.05", "2.0")).unwrap().resolve();
//! assert!(bad.unwrap_err().to_string().contains("time.dt"));
//! ```
#![deny(missing_docs)]

pub mod advise;
pub mod checkpoint;
pub mod cli;
pub mod commands;
pub mod config;
pub mod exclusion;
pub mod figure;
pub mod limits;
pub mod output;
pub mod plan;
pub mod results;
pub mod run;
pub mod run_dir;
pub mod shard;
pub mod theory;
