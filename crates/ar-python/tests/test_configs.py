"""Dict and path configs, progress reports, dataset layout."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import arsim
from conftest import REPO, same_bits


def test_dict_and_path_give_the_same_run(diffusion, write_config):
    path = write_config(diffusion)
    a = arsim.run(path, steps=3000)
    b = arsim.run(diffusion, steps=3000)
    c = arsim.run(str(path), steps=3000)
    for name in a.data_vars:
        assert same_bits(a[name], b[name]) and same_bits(a[name], c[name]), name
    assert json.loads(a.attrs["config"]) == json.loads(b.attrs["config"])


def test_shipped_configs_check(tmp_path):
    for name in ("diffusion-stochastic-hybrid.toml", "train-stochastic-hybrid.toml"):
        c = arsim.check(REPO / "configs" / name)
        assert c["text"].endswith("config ok\n")
        assert c["dt"] == 0.05 * c["dt_max"]


def test_layout(diffusion):
    ds = arsim.run(diffusion, steps=2000)
    m = diffusion["grid"]["cells"]
    assert list(ds["cell"].values) == list(range(1, m + 1))
    assert ds["cov"].dims == ("cell", "cell2") and ds["cov"].shape == (m, m)
    assert ds["lag_cov"].dims == ("lag", "cell", "cell2") and list(ds["lag"].values) == [1, 10]
    assert list(ds["region"].values) == ["particle"] * 6 + ["continuum"] * 6
    assert np.allclose(ds["x"], (np.arange(m) + 0.5) / m)
    # Attributes are numbers or strings only (netCDF-safe).
    assert all(isinstance(v, (int, float, str)) for v in ds.attrs.values())
    books = json.loads(ds.attrs["mass_balance"])
    assert {"initial", "final", "left_in", "right_out", "discrepancy"} <= set(books)
    cov = ds["cov"].values
    assert same_bits(np.diag(cov), ds["var"])


def test_progress_callback(diffusion):
    calls = []
    ds = arsim.run(diffusion, steps=300000, replicas=1, progress=lambda d, t: calls.append((d, t)))
    total = 300000 + diffusion["time"]["burn_in"]
    assert calls[-1] == (total, total)
    assert all(t == total for _, t in calls)
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))
    assert ds.attrs["steps"] == 300000


def test_progress_bar(diffusion, capsys):
    arsim.run(diffusion, steps=2000, progress=True)
    assert "arsim run" in capsys.readouterr().err


def test_a_failing_callback_stops_the_run(diffusion):
    diffusion["time"]["steps"] = 10**12

    def fail(done, total):
        raise RuntimeError("stop here")

    try:
        arsim.run(diffusion, progress=fail)
    except RuntimeError as e:
        assert str(e) == "stop here"
    else:
        raise AssertionError("the callback's error was not raised")
    assert same_bits(arsim.run(diffusion, steps=2000)["mean"], arsim.run(diffusion, steps=2000)["mean"])


def test_pathlike(diffusion, write_config):
    p = write_config(diffusion)
    assert isinstance(p, Path)
    assert arsim.check(p)["cells"] == 12
