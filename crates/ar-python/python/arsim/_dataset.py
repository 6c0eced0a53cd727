"""Assembly of the `xarray.Dataset` from what `arsim._core` returns."""

from __future__ import annotations

import json
from typing import Any, Dict, Mapping

import numpy as np
import xarray as xr

_DESCRIPTIONS = {
    "mean": "mean per cell",
    "mean_err": "batch-means standard error of the mean (NaN: fewer than two batches)",
    "var": "variance per cell",
    "var_err": "batch-means standard error of the variance (NaN: fewer than two batches)",
    "theory_mean": "exact stationary mean",
    "theory_var": "exact stationary variance",
    "cov": "covariance <d_i d_j>",
    "cov_err": "batch-means standard error of the covariance",
    "theory_cov": "exact stationary covariance",
    "lag_cov": "two-time correlation <d_i(t + lag) d_j(t)>",
    "theory_lag_cov": "exact two-time correlation",
    "lag_cov_err": "batch-means standard error of the two-time correlation",
}


def attributes(summary: Mapping[str, Any]) -> Dict[str, Any]:
    """The summary as netCDF-safe attributes: numbers and strings as they are, everything
    else (tables, lists, booleans) as JSON text; null entries are left out."""
    attrs: Dict[str, Any] = {}
    for key, value in summary.items():
        if value is None:
            continue
        if isinstance(value, (int, float, str)) and not isinstance(value, bool):
            attrs[key] = value
        else:
            attrs[key] = json.dumps(value)
    return attrs


def to_dataset(out: Mapping[str, Any]) -> xr.Dataset:
    """One Dataset: `cell` (1-based) with `x` and `region`, `cell2` for matrices, `lag` for
    two-time correlations; densities unprefixed, train velocities prefixed `velocity_`."""
    x = np.asarray(out["x"])
    m = x.shape[0]
    cells = np.arange(1, m + 1, dtype=np.int64)
    coords: Dict[str, Any] = {
        "cell": ("cell", cells, {"long_name": "cell number (1-based, from the left)"}),
        "cell2": ("cell2", cells.copy(), {"long_name": "second cell of a matrix entry"}),
        "x": ("cell", x, {"long_name": "cell centre"}),
        "region": ("cell", np.asarray(out["region"], dtype=str), {"long_name": "particle or continuum"}),
    }
    lags = list(out["lags"])
    if lags:
        coords["lag"] = ("lag", np.asarray(lags, dtype=np.int64), {"long_name": "lag in continuum steps"})
        step = float(out["step_time"])
        coords["lag_time"] = ("lag", np.asarray(lags, dtype=np.float64) * step, {"long_name": "lag in the model's time"})
    data: Dict[str, Any] = {}
    for prefix, key, what in (("", "density", "density"), ("velocity_", "velocity", "train velocity")):
        p = out.get(key)
        if p is None:
            continue
        for name in ("mean", "mean_err", "var", "var_err", "theory_mean", "theory_var"):
            if name in p:
                data[prefix + name] = ("cell", p[name], {"long_name": f"{what}: {_DESCRIPTIONS[name]}"})
        for name in ("cov", "cov_err", "theory_cov"):
            if name in p:
                data[prefix + name] = (("cell", "cell2"), p[name], {"long_name": f"{what}: {_DESCRIPTIONS[name]}"})
        for src, name in (("lag", "lag_cov"), ("lag_err", "lag_cov_err"), ("theory_lag", "theory_lag_cov")):
            if lags and src in p and len(p[src]) == len(lags):
                data[prefix + name] = (
                    ("lag", "cell", "cell2"),
                    np.stack(p[src]),
                    {"long_name": f"{what}: {_DESCRIPTIONS[name]}"},
                )
    summary = json.loads(out["summary"])
    return xr.Dataset(data, coords=coords, attrs=attributes(summary))
