"""`arsim.run` and `arsim.theory` give the CLI's numbers bit for bit."""

from __future__ import annotations

import json

import numpy as np

import arsim
from conftest import read_matrix_csv, read_profile, same_bits


def compare_profile(ds, prefix, csv_path, with_errors=True):
    f = read_profile(csv_path)
    assert list(ds["cell"].values) == list(f["cell"])
    assert same_bits(ds["x"], f["x"])
    assert list(ds["region"].values) == list(f["region"])
    names = ["mean", "var"] + (["mean_err", "var_err"] if with_errors else [])
    if "theory_mean" in f:
        names += ["theory_mean", "theory_var"]
    else:
        assert prefix + "theory_mean" not in ds
    for name in names:
        assert same_bits(ds[prefix + name], f[name]), name


def compare_run(ds, out, velocity=False, lags=()):
    compare_profile(ds, "", out / "density.csv")
    assert same_bits(ds["cov"], np.load(out / "density_cov.npy"))
    assert same_bits(ds["cov"], read_matrix_csv(out / "density_cov.csv"))
    assert same_bits(ds["cov_err"], np.load(out / "density_cov_err.npy"))
    # The covariance's errors on the diagonal are the variances' errors.
    assert same_bits(np.diag(ds["cov_err"].values), ds["var_err"].values)
    if lags:
        times = np.loadtxt(out / "lags.csv", delimiter=",", skiprows=1, ndmin=2)
        assert list(times[:, 0]) == list(lags)
        assert same_bits(ds["lag_time"], times[:, 1])
    for k_index, k in enumerate(lags):
        assert same_bits(ds["lag_cov"].sel(lag=k), np.load(out / f"density_lag{k}.npy"))
        assert same_bits(ds["lag_cov_err"].sel(lag=k), np.load(out / f"density_lag{k}_err.npy"))
        assert int(ds["lag"][k_index]) == k
    if velocity:
        compare_profile(ds, "velocity_", out / "velocity.csv")
        assert same_bits(ds["velocity_cov"], np.load(out / "velocity_cov.npy"))
    else:
        assert "velocity_mean" not in ds
    summary = json.loads((out / "summary.json").read_text())
    for key, value in summary.items():
        # config_file names the file the CLI read (the plots' title), not the run.
        if key in ("wall_seconds", "config_file") or value is None:
            continue
        attr = ds.attrs[key]
        assert (json.loads(attr) if isinstance(attr, str) and not isinstance(value, str) else attr) == value, key


def test_diffusion_run_is_the_cli_s(diffusion, write_config, cli, tmp_path):
    path = write_config(diffusion)
    out = tmp_path / "cli"
    cli("run", path, "--out", out, "--threads", 2)
    ds = arsim.run(path, threads=1)
    compare_run(ds, out, lags=(1, 10))
    assert "theory_cov" in ds and "theory_lag_cov" in ds
    assert ds.attrs["seed"] == 7 and ds.attrs["command"] == "run"


def test_overrides_are_the_cli_s(diffusion, write_config, cli, tmp_path):
    path = write_config(diffusion)
    out = tmp_path / "cli"
    cli("run", path, "--out", out, "--seed", 11, "--steps", 5000, "--replicas", "1..3")
    ds = arsim.run(path, seed=11, steps=5000, replicas=(1, 3))
    compare_run(ds, out, lags=(1, 10))
    assert json.loads(ds.attrs["replicas"]) == [1, 3]
    same = arsim.run(path, seed=11, steps=5000, replicas="1..3", threads=2)
    assert same_bits(same["cov"], ds["cov"])


def test_train_run_is_the_cli_s(train, write_config, cli, tmp_path):
    path = write_config(train)
    out = tmp_path / "cli"
    cli("run", path, "--out", out)
    ds = arsim.run(path)
    compare_run(ds, out, velocity=True)
    for name in ("velocity_mean", "velocity_mean_err", "velocity_var", "velocity_var_err", "velocity_theory_cov"):
        assert name in ds and ds[name].dims[0] == "cell"


def test_theory_is_the_cli_s(diffusion, train, write_config, cli, tmp_path):
    for cfg, velocity in ((diffusion, False), (train, True)):
        path = write_config(cfg)
        out = tmp_path / f"theory-{cfg['physics']['model']}"
        cli("theory", path, "--out", out)
        th = arsim.theory(path)
        compare_profile(th, "", out / "density.csv", with_errors=False)
        assert same_bits(th["cov"], np.load(out / "density_cov.npy"))
        assert "mean_err" not in th and "theory_mean" not in th
        if velocity:
            compare_profile(th, "velocity_", out / "velocity.csv", with_errors=False)
            assert same_bits(th["velocity_cov"], np.load(out / "velocity_cov.npy"))
        else:
            for k in cfg["measure"]["lags"]:
                assert same_bits(th["lag_cov"].sel(lag=k), np.load(out / f"density_lag{k}.npy"))
        summary = json.loads((out / "summary.json").read_text())
        assert json.loads(th.attrs["theory"]) == summary["theory"]
        # The run's theory variables are the same numbers.
        ds = arsim.run(path, steps=200)
        assert same_bits(ds["theory_mean"], th["mean"]) and same_bits(ds["theory_cov"], th["cov"])


def test_check_is_the_cli_s(diffusion, train, write_config, cli):
    for cfg in (diffusion, train):
        path = write_config(cfg)
        c = arsim.check(path)
        assert c["text"] == cli("check", path).stdout
        assert c["model"] == cfg["physics"]["model"] and c["cells"] == cfg["grid"]["cells"]
        assert f"dt         {c['dt']!r} " in c["text"] or f"dt         {c['dt']} " in c["text"]
        assert c["particle_cells"] == [1, cfg["method"]["interface"]]
    d = arsim.check(diffusion)
    assert d["lambda"] == 0.025 and d["expected_jumps"] is None
    assert d["expected_walkers"] == [400.0 * d["dx"], 200.0 * d["dx"]]
    t = arsim.check(train)
    assert t["expected_walkers"] is None and t["expected_jumps"] > 0


def test_a_config_without_theory(cli, tmp_path):
    from conftest import REPO

    path = REPO / "configs" / "figures" / "fig3-gaussian-deterministic.toml"
    p = cli("theory", path, "--out", tmp_path / "theory", check=False)
    assert p.returncode == 2
    message = p.stderr.strip().removeprefix("arsim: error: ")
    assert message.startswith("no exact theory for this config:")
    try:
        arsim.theory(path)
    except ValueError as e:
        assert str(e) == message
    else:
        raise AssertionError("theory() of a config without theory returned")
    out = tmp_path / "run"
    cli("run", path, "--out", out, "--steps", 2000, "--replicas", 1)
    ds = arsim.run(path, steps=2000, replicas=1)
    compare_run(ds, out)
    assert "theory_mean" not in ds and "theory_cov" not in ds
    assert json.loads(ds.attrs["theory"])["available"] is False
    assert "agreement_with_theory" not in ds.attrs
