"""Shared fixtures: the repository, the `arsim` binary, small configs and a CLI runner."""

from __future__ import annotations

import copy
import csv
import json
import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]

# Small versions of the two shipped hybrids: seconds, not minutes.
DIFFUSION: Dict[str, Any] = {
    "grid": {"cells": 12, "length": 1.0},
    "physics": {"model": "diffusion", "diffusion": 1.0, "left_density": 400.0, "right_density": 200.0},
    "method": {"particle": "lattice-walkers", "continuum": "stochastic", "interface": 6},
    "time": {"dt_fraction": 0.05, "steps": 20000, "burn_in": 2000, "sample_every": 5},
    "run": {"seed": 7, "replicas": 3},
    "measure": {"lags": [1, 10]},
}

TRAIN: Dict[str, Any] = {
    "grid": {"cells": 10},
    "physics": {
        "model": "train",
        "tau": 1.0,
        "left_passengers": 100,
        "right_passengers": 60,
        "left_velocity": -1.0,
        "right_velocity": 1.0,
    },
    "method": {"particle": "trains", "continuum": "stochastic", "interface": 5},
    "time": {"dt_fraction": 0.05, "steps": 8000, "burn_in": 1000, "sample_every": 10},
    "run": {"seed": 3, "replicas": 2},
}


def toml_text(cfg: Dict[str, Any]) -> str:
    """The TOML file of a dict config (sections of scalars and lists)."""
    lines: List[str] = []
    for section, table in cfg.items():
        lines.append(f"[{section}]")
        for key, value in table.items():
            lines.append(f"{key} = {json.dumps(value)}")
        lines.append("")
    return "\n".join(lines)


@pytest.fixture(scope="session")
def arsim_bin() -> Path:
    path = Path(os.environ.get("ARSIM_BIN", REPO / "target" / "release" / "arsim"))
    if not path.exists():
        pytest.fail(f"no arsim binary at {path}: build it (cargo build --release -p ar-cli) or set ARSIM_BIN")
    return path


@pytest.fixture
def diffusion() -> Dict[str, Any]:
    return copy.deepcopy(DIFFUSION)


@pytest.fixture
def train() -> Dict[str, Any]:
    return copy.deepcopy(TRAIN)


@pytest.fixture
def write_config(tmp_path: Path):
    def write(cfg: Dict[str, Any], name: str = "config.toml") -> Path:
        p = tmp_path / name
        p.write_text(toml_text(cfg))
        return p

    return write


@pytest.fixture
def cli(arsim_bin: Path):
    """Run `arsim ARGS...`; return the completed process."""

    def run(*args: Any, check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run([str(arsim_bin), *map(str, args)], capture_output=True, text=True, cwd=REPO)
        if check and p.returncode != 0:
            raise AssertionError(f"arsim {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
        return p

    return run


def read_profile(path: Path) -> Dict[str, np.ndarray]:
    """A profile CSV, every float parsed exactly (Rust's `{}` round-trips; empty is NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out: Dict[str, np.ndarray] = {}
    for key in rows[0]:
        if key == "region":
            out[key] = np.array([r[key] for r in rows])
        elif key == "cell":
            out[key] = np.array([int(r[key]) for r in rows])
        else:
            out[key] = np.array([float(r[key]) if r[key] != "" else np.nan for r in rows])
    return out


def read_matrix_csv(path: Path) -> np.ndarray:
    with open(path) as f:
        return np.array([[float(v) for v in line.split(",")] for line in f if line.strip()])


def same_bits(a: Any, b: Any) -> bool:
    """Equal bit for bit (NaNs included), same shape."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))
