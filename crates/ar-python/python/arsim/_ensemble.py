"""Ensembles on dask.distributed: shards of replicas, merged as ``arsim merge`` merges."""

from __future__ import annotations

import json
import os
import uuid
from pathlib import Path
from typing import Any, List, Optional, Tuple, Union

import xarray as xr

from . import _core
from ._config import Config, count, portable
from ._dataset import to_dataset


def shard_bounds(replicas: int, shards: int) -> List[Tuple[int, int]]:
    """``shards`` contiguous replica ranges covering ``0..replicas``, sizes differing by at
    most one."""
    return [(replicas * i // shards, replicas * (i + 1) // shards) for i in range(shards)]


def run_shard(
    kind: str,
    text: str,
    start: int,
    end: int,
    seed: Optional[int],
    steps: Optional[int],
    threads: int,
) -> bytes:
    """One task: ``arsim run --replicas START..END``, returning the bytes of its
    ``shard.json`` followed by its ``.npy`` arrays."""
    return _core.run_shard(kind, text, start=start, end=end, seed=seed, steps=steps, threads=threads)


def ensemble(
    config: Config,
    *,
    replicas: int,
    shards: int,
    client: Any = None,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    threads_per_shard: int = 1,
) -> xr.Dataset:
    """Run ``replicas`` replicas as ``shards`` dask tasks and merge them exactly.

    Task ``i`` runs the replica range ``A..B`` that ``arsim run --replicas A..B`` runs (the
    ranges split ``0..replicas`` into ``shards`` contiguous pieces) and returns its
    mergeable shard (the bytes of the CLI's ``shard.json`` followed by its ``.npy`` arrays);
    the shards are merged in replica order by the code of ``arsim merge``. The result equals
    ``run(config, replicas=replicas, seed=seed, steps=steps)`` bit for bit (the attribute
    ``wall_seconds`` is the sum over the shards).

    Parameters
    ----------
    config
        Path to a TOML config file or a dict of its sections; a file is read here and its
        text sent to the workers, so they need not see it.
    replicas
        Replicas in all (``0..replicas``).
    shards
        Tasks, ``1 <= shards <= replicas``.
    client
        A ``dask.distributed.Client``. Without one a ``LocalCluster`` (one single-threaded
        worker per core, at most ``shards``) is started and closed afterwards.
    seed, steps
        As in :func:`arsim.run`.
    threads_per_shard
        Rust threads of each task (default 1: one task per dask worker thread).

    Raises
    ------
    ValueError
        Invalid config or options (checked here, before anything is submitted).
    """
    r = count("replicas", replicas, least=1)
    s = count("shards", shards, least=1)
    assert r is not None and s is not None
    if s > r:
        raise ValueError(f"shards = {s} must be within 1..=replicas ({r})")
    kind, text = portable(config)
    seed = count("seed", seed)
    steps = count("steps", steps)
    threads = count("threads_per_shard", threads_per_shard) or 0
    # The whole run's checks, with the CLI's messages, before any task is submitted.
    _core.validate(kind, text, seed=seed, steps=steps, replicas=str(r))

    cluster = None
    if client is None:
        from distributed import Client, LocalCluster

        workers = max(1, min(s, os.cpu_count() or 1))
        # No dashboard, and the scheduler's HTTP server on a free port (not 8787, which
        # another cluster may hold).
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            scheduler_kwargs={"dashboard": False},
        )
        client = Client(cluster)
    try:
        tag = uuid.uuid4().hex[:8]
        futures = [
            client.submit(
                run_shard, kind, text, a, b, seed, steps, threads, key=f"arsim-shard-{a}-{b}-{tag}", pure=False
            )
            for a, b in shard_bounds(r, s)
        ]
        blobs = client.gather(futures)
    finally:
        if cluster is not None:
            client.close()
            cluster.close()
    return to_dataset(_core.merge(list(blobs)))


def merge(*shards: Union[str, "os.PathLike[str]"]) -> xr.Dataset:
    """Merge the output folders of ``arsim run --replicas A..B`` (or their ``shard.json``
    files), exactly as ``arsim merge`` does, into the Dataset of one run over all their
    replicas.

    Raises
    ------
    ValueError
        Unreadable shards, shards of different configs, seeds or steps, overlapping replica
        ranges or gaps (the CLI's messages, naming shards by position).
    """
    if not shards:
        raise ValueError("merge needs at least one shard folder")
    return to_dataset(_core.merge([_shard_blob(Path(s)) for s in shards]))


def _shard_blob(p: Path) -> bytes:
    """The shard in folder ``p`` (or of the ``shard.json`` file ``p``) as one blob: the bytes
    of ``shard.json`` followed by the ``.npy`` array files it lists, in its order (what
    ``run_shard`` returns). The digests and shapes are checked by ``_core.merge``."""
    head = p / "shard.json" if p.is_dir() else p
    try:
        text = head.read_bytes()
        try:
            files = [a["file"] for a in json.loads(text).get("arrays", [])]
        except (ValueError, AttributeError, KeyError, TypeError):
            files = []  # not a shard file: ``_core.merge`` says why
        for f in files:
            if not isinstance(f, str) or "/" in f or "\\" in f or f.startswith("."):
                raise ValueError(f"shard {head}: array file {f!r} is not a file name")
        return text + b"".join((head.parent / f).read_bytes() for f in files)
    except OSError as e:
        raise ValueError(f"cannot read shard {head}: {e}") from None
