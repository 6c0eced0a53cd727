"""`arsim.ensemble` on a real dask.distributed cluster equals `arsim.run` bit for bit."""

from __future__ import annotations

import json

import pytest
from distributed import Client, LocalCluster

import arsim
from arsim._ensemble import shard_bounds
from conftest import same_bits

VARIABLES = ["mean", "mean_err", "var", "var_err", "theory_mean", "theory_var", "cov", "theory_cov", "lag_cov"]


@pytest.fixture(scope="module")
def client():
    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        scheduler_kwargs={"dashboard": False},
    ) as cluster:
        with Client(cluster) as c:
            yield c


def assert_same(a, b, names):
    for name in names:
        assert same_bits(a[name], b[name]), name
    for key, value in a.attrs.items():
        if key != "wall_seconds":
            assert b.attrs[key] == value, key


def test_shard_bounds_cover_the_replicas():
    assert shard_bounds(10, 4) == [(0, 2), (2, 5), (5, 7), (7, 10)]
    assert shard_bounds(3, 3) == [(0, 1), (1, 2), (2, 3)]


def test_four_shards_on_two_workers_equal_one_run(client, diffusion, write_config):
    path = write_config(diffusion)
    whole = arsim.run(path, replicas=5)
    ens = arsim.ensemble(path, replicas=5, shards=4, client=client)
    assert_same(whole, ens, VARIABLES)
    assert json.loads(ens.attrs["replicas"]) == [0, 5]
    # A dict config and other seeds and steps take the same path.
    whole = arsim.run(diffusion, replicas=4, seed=99, steps=3000)
    ens = arsim.ensemble(diffusion, replicas=4, shards=2, client=client, seed=99, steps=3000)
    assert_same(whole, ens, VARIABLES)


def test_train_ensemble(client, train):
    whole = arsim.run(train, replicas=3)
    ens = arsim.ensemble(train, replicas=3, shards=3, client=client)
    assert_same(whole, ens, ["velocity_" + v for v in VARIABLES[:-1]] + VARIABLES[:-1])


def test_own_local_cluster(diffusion):
    diffusion["time"]["steps"] = 2000
    whole = arsim.run(diffusion, replicas=2)
    ens = arsim.ensemble(diffusion, replicas=2, shards=2)
    assert_same(whole, ens, VARIABLES)


def test_bad_input_is_refused_before_submitting(client, diffusion):
    with pytest.raises(ValueError, match=r"shards = 5 must be within 1..=replicas \(4\)"):
        arsim.ensemble(diffusion, replicas=4, shards=5, client=client)
    with pytest.raises(ValueError, match="replicas = 0"):
        arsim.ensemble(diffusion, replicas=0, shards=1, client=client)
    diffusion["grid"]["cells"] = 0
    with pytest.raises(ValueError, match="grid.cells = 0 must be at least 1"):
        arsim.ensemble(diffusion, replicas=2, shards=2, client=client)
    with pytest.raises(ValueError, match="cannot read config"):
        arsim.ensemble("/nonexistent/config.toml", replicas=2, shards=2, client=client)


def test_merge_of_cli_shard_folders(diffusion, write_config, cli, tmp_path):
    path = write_config(diffusion)
    for a, b in ((0, 1), (1, 3), (3, 4)):
        cli("run", path, "--replicas", f"{a}..{b}", "--out", tmp_path / f"shard-{a}")
    cli("merge", tmp_path / "shard-3", tmp_path / "shard-0", tmp_path / "shard-1", "--out", tmp_path / "merged")
    merged = arsim.merge(tmp_path / "shard-1", tmp_path / "shard-0", tmp_path / "shard-3" / "shard.json")
    whole = arsim.run(path, replicas=4)
    assert_same(whole, merged, VARIABLES)
    cli_merged = arsim.merge(tmp_path / "merged")
    assert_same(whole, cli_merged, VARIABLES)
    with pytest.raises(ValueError, match=r"replicas 1\.\.3 are missing between the shards"):
        arsim.merge(tmp_path / "shard-0", tmp_path / "shard-3")
