//! `arsim._core`: the compiled half of the Python package `arsim`.
//!
//! The public Python API (`arsim.run`, `arsim.theory`, `arsim.check`, `arsim.ensemble`), its
//! docstrings, type stubs and the assembly of `xarray.Dataset`s live in the pure-Python
//! package `arsim` beside this crate (`python/arsim`); this module only translates. Every
//! number comes from the Rust code behind the `arsim` command line, reached through
//! [`engine`], so a Python run is the CLI's run bit for bit.
//!
//! Long calls run on a Rust thread while the calling thread, with the GIL released, waits
//! in slices of 100 ms: between slices it reports progress (the steps the run driver last
//! reported) to a Python callback and checks for signals. Every run has an interrupt flag of
//! its own, which the driver looks at before every step: Ctrl-C (or a failing callback)
//! raises the flag of the call it interrupts, which stops within one step, and raises
//! `KeyboardInterrupt` (or the callback's exception); runs in other threads go on.
#![deny(missing_docs)]

pub mod engine;

use ar_cli::config::ConfigError;
use ar_cli::plan::{self, RunOverrides};
use engine::{Job, Outputs, Profile, Source};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::Duration;

/// How long the waiting thread sleeps between progress reports and signal checks.
const SLICE: Duration = Duration::from_millis(100);

fn value_error(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.0)
}

fn runtime_error(e: anyhow::Error) -> PyErr {
    PyRuntimeError::new_err(format!("{e:#}").replace('\n', " "))
}

/// A config as the Python side tags it: `("path", file)`, `("json", text of a dict)` or
/// `("toml", text of a file)`.
fn source(kind: &str, value: String) -> PyResult<Source> {
    match kind {
        "path" => Ok(Source::Path(PathBuf::from(value))),
        "json" => Ok(Source::Json(value)),
        "toml" => Ok(Source::Toml(value)),
        _ => Err(PyValueError::new_err(format!(
            "config source kind {kind:?} is not \"path\", \"json\" or \"toml\""
        ))),
    }
}

/// What a call's work gets from [`wait_for`]: the interrupt flag of this call alone and the
/// counter of steps done that the waiting thread reports.
struct Control {
    interrupt: Arc<AtomicBool>,
    done: Arc<AtomicU64>,
}

/// Run `work` on a Rust thread; wait for it with the GIL released, calling `progress`
/// (`(done, total)`) and checking signals every [`SLICE`]. On a signal or a failing
/// callback, raise this call's interrupt flag, wait for the run to stop and raise.
fn wait_for<T: Send + 'static>(
    py: Python<'_>,
    total: u64,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Control) -> T + Send + 'static,
) -> PyResult<T> {
    let ctl = Control {
        interrupt: Arc::new(AtomicBool::new(false)),
        done: Arc::new(AtomicU64::new(0)),
    };
    let (interrupt, done) = (ctl.interrupt.clone(), ctl.done.clone());
    let (tx, rx) = mpsc::channel();
    // A Mutex makes the receiver shareable with the GIL-free closures below.
    let rx = Mutex::new(rx);
    let handle = std::thread::Builder::new()
        .name("arsim-run".into())
        .spawn(move || {
            // The receiver lives until the result arrives.
            let _ = tx.send(work(&ctl));
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the run thread: {e}")))?;
    let recv = |timeout: Option<Duration>| {
        let rx = rx.lock().expect("only this thread locks it");
        match timeout {
            Some(t) => rx.recv_timeout(t),
            None => rx.recv().map_err(|_| mpsc::RecvTimeoutError::Disconnected),
        }
    };
    loop {
        match py.detach(|| recv(Some(SLICE))) {
            Ok(out) => {
                let _ = handle.join();
                if let Some(cb) = progress {
                    cb.call1((total, total))?;
                }
                return Ok(out);
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let _ = handle.join();
                return Err(PyRuntimeError::new_err("the run thread panicked"));
            }
        }
        let now = done.load(Ordering::Relaxed).min(total);
        let failed = match progress.map(|cb| cb.call1((now, total))) {
            Some(Err(e)) => Some(e),
            _ => py.check_signals().err(),
        };
        if let Some(err) = failed {
            // Stop this call's replicas before their next step, wait for them, and raise.
            interrupt.store(true, Ordering::Relaxed);
            let _ = py.detach(|| recv(None));
            let _ = handle.join();
            return Err(err);
        }
    }
}

/// The command line's overrides; `replicas` is `--replicas`' text (`N` or `A..B`).
fn overrides(
    seed: Option<u64>,
    steps: Option<u64>,
    replicas: Option<&str>,
    threads: usize,
) -> PyResult<RunOverrides> {
    Ok(RunOverrides {
        seed,
        steps,
        replicas: replicas
            .map(plan::parse_replicas)
            .transpose()
            .map_err(value_error)?,
        threads,
    })
}

/// Validate and run a job on a Rust thread ([`wait_for`]), then `finish` its result there.
fn run_job<T: Send + 'static>(
    py: Python<'_>,
    kind: &str,
    config: String,
    over: &RunOverrides,
    progress: Option<&Bound<'_, PyAny>>,
    finish: fn(&Job, &ar_cli::run::RunResult) -> T,
) -> PyResult<T> {
    let job = Job::new(&source(kind, config)?, over).map_err(value_error)?;
    let total = job.total_steps();
    let out = wait_for(py, total, progress, move |ctl| {
        job.simulate(ctl.interrupt.clone(), &ctl.done)
            .map(|r| r.map(|res| finish(&job, &res)))
    })?;
    // Only `wait_for` raises this call's flag, and it returns an error then, so `None` (an
    // interrupted run) cannot reach this line; it would raise KeyboardInterrupt, not panic.
    out.map_err(runtime_error)?
        .ok_or_else(|| PyKeyboardInterrupt::new_err("arsim run interrupted"))
}

/// Validate the run that `run` would do, without running it.
#[pyfunction]
#[pyo3(signature = (kind, config, *, seed=None, steps=None, replicas=None))]
fn validate(
    kind: &str,
    config: String,
    seed: Option<u64>,
    steps: Option<u64>,
    replicas: Option<&str>,
) -> PyResult<()> {
    let over = overrides(seed, steps, replicas, 0)?;
    Job::new(&source(kind, config)?, &over).map_err(value_error)?;
    Ok(())
}

/// `arsim run`: the outputs as a dict of arrays, lists and the summary's JSON text.
#[pyfunction]
#[pyo3(signature = (kind, config, *, seed=None, steps=None, replicas=None, threads=0, progress=None))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    kind: &str,
    config: String,
    seed: Option<u64>,
    steps: Option<u64>,
    replicas: Option<&str>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let over = overrides(seed, steps, replicas, threads)?;
    let out = run_job(py, kind, config, &over, progress.as_ref(), |job, res| {
        job.outputs(res)
    })?;
    outputs_dict(py, &out)
}

/// `arsim run --replicas A..B`: the serialized shard (`shard.json`'s bytes, then its arrays).
#[pyfunction]
#[pyo3(signature = (kind, config, *, start, end, seed=None, steps=None, threads=0, progress=None))]
#[allow(clippy::too_many_arguments)]
fn run_shard<'py>(
    py: Python<'py>,
    kind: &str,
    config: String,
    start: u64,
    end: u64,
    seed: Option<u64>,
    steps: Option<u64>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyBytes>> {
    let over = overrides(seed, steps, Some(&format!("{start}..{end}")), threads)?;
    let bytes = run_job(py, kind, config, &over, progress.as_ref(), |job, res| {
        job.shard(res)
    })?;
    Ok(PyBytes::new(py, &bytes))
}

/// `arsim merge` of serialized shards: the outputs as [`run`] returns them.
#[pyfunction]
fn merge<'py>(py: Python<'py>, shards: Vec<Vec<u8>>) -> PyResult<Bound<'py, PyDict>> {
    let out = wait_for(py, 0, None, move |_| {
        engine::merge(&shards).map(|(job, res)| job.outputs(&res))
    })?;
    outputs_dict(py, &out.map_err(value_error)?)
}

/// `arsim theory`: the outputs (no error columns) as [`run`] returns them.
#[pyfunction]
fn theory<'py>(py: Python<'py>, kind: &str, config: String) -> PyResult<Bound<'py, PyDict>> {
    let src = source(kind, config)?;
    let out = wait_for(py, 0, None, move |_| engine::theory(&src))?;
    outputs_dict(py, &out.map_err(value_error)?)
}

/// `arsim check`: the printed text, the derived numbers and the resolved system's JSON.
#[pyfunction]
fn check<'py>(py: Python<'py>, kind: &str, config: String) -> PyResult<Bound<'py, PyDict>> {
    let c = engine::check(&source(kind, config)?).map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("model", c.model)?;
    d.set_item("cells", c.cells)?;
    let n = &c.numbers;
    d.set_item("dx", n.dx)?;
    d.set_item("dt", n.dt)?;
    d.set_item("continuum_dt", n.continuum_dt)?;
    d.set_item("dt_max", n.dt_max)?;
    d.set_item("lambda", n.lambda)?;
    d.set_item("continuum_lambda", n.continuum_lambda)?;
    d.set_item("expected_walkers", n.expected_walkers.map(|w| w.to_vec()))?;
    d.set_item("expected_jumps", n.expected_jumps)?;
    d.set_item("particle_cells", c.particle_cells.map(|p| p.to_vec()))?;
    d.set_item("system", c.system)?;
    d.set_item("text", c.text)?;
    Ok(d)
}

fn vec1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

fn mat<'py>(py: Python<'py>, m: usize, v: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_slice(py, v).reshape([m, m])?.into_any())
}

fn profile_dict<'py>(py: Python<'py>, m: usize, p: &Profile) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mean", vec1(py, &p.mean))?;
    d.set_item("var", vec1(py, &p.var))?;
    d.set_item("cov", mat(py, m, &p.cov)?)?;
    let opt1 = |name: &str, v: &Option<Vec<f64>>| -> PyResult<()> {
        if let Some(v) = v {
            d.set_item(name, vec1(py, v))?;
        }
        Ok(())
    };
    opt1("mean_err", &p.mean_err)?;
    opt1("var_err", &p.var_err)?;
    opt1("theory_mean", &p.theory_mean)?;
    opt1("theory_var", &p.theory_var)?;
    if let Some(c) = &p.cov_err {
        d.set_item("cov_err", mat(py, m, c)?)?;
    }
    if let Some(c) = &p.theory_cov {
        d.set_item("theory_cov", mat(py, m, c)?)?;
    }
    let lags = |l: &[Vec<f64>]| -> PyResult<Bound<'py, PyList>> {
        let items = l
            .iter()
            .map(|x| mat(py, m, x))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    };
    d.set_item("lag", lags(&p.lag)?)?;
    if let Some(t) = &p.theory_lag {
        d.set_item("theory_lag", lags(t)?)?;
    }
    if let Some(e) = &p.lag_err {
        d.set_item("lag_err", lags(e)?)?;
    }
    Ok(d)
}

fn outputs_dict<'py>(py: Python<'py>, o: &Outputs) -> PyResult<Bound<'py, PyDict>> {
    let m = o.x.len();
    let d = PyDict::new(py);
    d.set_item("x", vec1(py, &o.x))?;
    d.set_item("region", o.region.clone())?;
    d.set_item("lags", o.lags.clone())?;
    d.set_item("step_time", o.step_time)?;
    d.set_item("density", profile_dict(py, m, &o.density)?)?;
    if let Some(v) = &o.velocity {
        d.set_item("velocity", profile_dict(py, m, v)?)?;
    }
    d.set_item("summary", o.summary.as_str())?;
    Ok(d)
}

/// The compiled module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_shard, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(theory, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
