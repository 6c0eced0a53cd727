"""arsim: algorithm-refinement hybrids with fluctuations, from Python.

A particle method in part of a 1-D domain, a continuum PDE solver in the rest, and the exact
theory of their second moments. The four functions run exactly the code of the ``arsim``
command line and return its output files as an :class:`xarray.Dataset` (or a dict):

- :func:`run` -- ``arsim run CONFIG``: measured means, variances and covariances with
  batch-means errors, and the exact theory beside them where it exists.
- :func:`theory` -- ``arsim theory CONFIG``: the exact stationary moments.
- :func:`check` -- ``arsim check CONFIG``: validate a config and report dx, dt, lambda...
- :func:`ensemble` -- ``arsim run --replicas A..B`` on dask.distributed workers, merged as
  ``arsim merge`` merges, equal bit for bit to ``run(config, replicas=R)``.
- :func:`merge` -- ``arsim merge SHARD...``: the folders of ``arsim run --replicas A..B``
  (a scheduler's job array, say) as one Dataset.

A config is a path to a TOML file or a dict of the same sections::

    import arsim
    ds = arsim.run("configs/diffusion-stochastic-hybrid.toml", steps=100_000)
    (ds["var"] / ds["mean"]).plot()

Bad input raises :class:`ValueError` with the command line's one-line message.
"""

from __future__ import annotations

import json
from typing import Any, Callable, Dict, Optional, Tuple, Union

import xarray as xr

from . import _core
from ._config import Config, count, replicas_text, source
from ._dataset import to_dataset
from ._ensemble import ensemble, merge

__all__ = ["run", "theory", "check", "ensemble", "merge", "Config", "__version__"]
__version__: str = _core.__version__

Progress = Union[bool, Callable[[int, int], Any], None]


def _progress(progress: Progress) -> Tuple[Optional[Callable[[int, int], Any]], Callable[[], None]]:
    """A ``(done, total)`` callback and what closes it."""
    if progress is None or progress is False:
        return None, lambda: None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return None, lambda: None
        bar = tqdm(total=0, unit="step", unit_scale=True, desc="arsim run")

        def update(done: int, total: int) -> None:
            if bar.total != total:
                bar.total = total
            bar.update(done - bar.n)

        return update, bar.close
    if callable(progress):
        return progress, lambda: None
    raise TypeError("progress must be None, a bool or a callable (done, total)")


def run(
    config: Config,
    *,
    steps: Optional[int] = None,
    seed: Optional[int] = None,
    replicas: Union[int, Tuple[int, int], range, str, None] = None,
    threads: Optional[int] = None,
    progress: Progress = None,
) -> xr.Dataset:
    """Run a simulation, as ``arsim run CONFIG``, and return its statistics.

    Parameters
    ----------
    config
        Path to a TOML config file, or a dict of its sections (``{"grid": {"cells": 20},
        "physics": {...}, ...}``).
    steps
        Measured continuum steps per replica (``--steps``; default ``time.steps``).
    seed
        Master seed (``--seed``; default ``run.seed``).
    replicas
        ``N`` (replicas ``0..N``), a pair or range ``(A, B)`` or the text ``"A..B"``
        (``--replicas``; default ``0..run.replicas``). Replica ``r`` has the same random
        streams whatever range it is run in.
    threads
        Worker threads (``--threads``; default all cores). The result does not depend on it.
    progress
        ``True`` for a tqdm bar (when tqdm is installed), or a callable ``(done, total)``
        called about every 0.1 s with the steps done by all replicas (burn-in included).

    Returns
    -------
    xarray.Dataset
        Dimension ``cell`` (1-based) with coordinates ``x`` and ``region``; ``mean``,
        ``mean_err``, ``var``, ``var_err``, ``theory_mean`` and ``theory_var`` (where exact
        theory exists) on ``cell``; ``cov`` and ``theory_cov`` on ``(cell, cell2)``;
        ``lag_cov`` and ``theory_lag_cov`` on ``(lag, cell, cell2)`` when ``measure.lags``
        is set; for the train model the same for velocities, prefixed ``velocity_``. The
        attributes are ``summary.json``'s entries (tables and lists as JSON text). The
        numbers are the CLI's bit for bit for the same config and seed.

    Raises
    ------
    ValueError
        Invalid config or options, with the command line's one-line message.
    KeyboardInterrupt
        On Ctrl-C: the replicas of this call stop before their next step and nothing is
        returned; runs in other threads go on.

    The computation runs on Rust threads with the GIL released.
    """
    kind, text = source(config)
    callback, close = _progress(progress)
    try:
        out = _core.run(
            kind,
            text,
            seed=count("seed", seed),
            steps=count("steps", steps),
            replicas=replicas_text(replicas),
            threads=count("threads", threads) or 0,
            progress=callback,
        )
    finally:
        close()
    return to_dataset(out)


def theory(config: Config) -> xr.Dataset:
    """The exact stationary moments of a config, as ``arsim theory CONFIG`` writes them.

    Returns a Dataset laid out as :func:`run`'s, with the theory's ``mean``, ``var`` and
    ``cov`` (no error variables, no ``theory_*`` duplicates), ``lag_cov`` when
    ``measure.lags`` is set, ``velocity_*`` for the train model, and the theory summary
    (solver, relative residual, what the theory is) as attributes.

    Raises
    ------
    ValueError
        Invalid config, or a config without exact theory (the CLI's line).
    """
    kind, text = source(config)
    return to_dataset(_core.theory(kind, text))


def check(config: Config) -> Dict[str, Any]:
    """Validate a config, as ``arsim check CONFIG``, and return its derived numbers.

    The dict holds ``model``, ``cells``, ``dx``, ``dt`` (particle step), ``continuum_dt``,
    ``dt_max``, ``lambda`` (``D dt / dx^2`` of the particle step), ``continuum_lambda`` and
    ``expected_walkers`` (diffusion: walkers per cell at the left and right reservoirs),
    ``expected_jumps`` (trains: jump events per particle step per train; entries that do not
    apply are ``None``), ``particle_cells`` (1-based inclusive, or ``None``), ``system`` (the
    resolved system, as in ``summary.json``) and ``text`` (what ``arsim check`` prints).

    Raises
    ------
    ValueError
        Invalid config, with the command line's one-line message.
    """
    kind, text = source(config)
    out = dict(_core.check(kind, text))
    out["system"] = json.loads(out["system"])
    return out
