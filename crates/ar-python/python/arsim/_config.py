"""How a config reaches the Rust parser: a TOML file by its path, or a dict as JSON."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from typing import Any, Tuple, Union

Config = Union[str, "os.PathLike[str]", Mapping[str, Any]]
"""A path to a TOML config file, or a dict of the same sections."""


def _check_values(value: Any, key: str) -> None:
    # JSON has neither None-valued keys in TOML nor non-finite numbers: say which key.
    if isinstance(value, Mapping):
        for k, v in value.items():
            if not isinstance(k, str):
                raise ValueError(f"config: key {k!r} in {key or 'the top level'} is not a string")
            _check_values(v, f"{key}.{k}" if key else k)
    elif isinstance(value, (list, tuple)):
        for v in value:
            _check_values(v, key)
    elif value is None:
        raise ValueError(f"config: {key} is None: leave the key out instead")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"config: {key} = {value} must be finite")


def source(config: Config) -> Tuple[str, str]:
    """The tagged source `_core` takes: ``("path", file)`` or ``("json", text)``."""
    if isinstance(config, Mapping):
        _check_values(config, "")
        return "json", json.dumps(config)
    if isinstance(config, (str, os.PathLike)):
        return "path", os.fspath(config)
    raise TypeError(
        f"config must be a path to a TOML file or a dict of its sections, not {type(config).__name__}"
    )


def portable(config: Config) -> Tuple[str, str]:
    """A source that other machines can read: a file's TOML text instead of its path."""
    kind, value = source(config)
    if kind == "path":
        try:
            with open(value, encoding="utf-8") as f:
                return "toml", f.read()
        except OSError as e:
            # The CLI's own line for an unreadable config.
            raise ValueError(f"cannot read config {value}: {e}") from None
    return kind, value


def replicas_text(replicas: Any) -> Union[str, None]:
    """``--replicas`` as the CLI takes it: ``N`` (``0..N``) or ``A..B``."""
    if replicas is None:
        return None
    if isinstance(replicas, bool):
        raise TypeError("replicas must be an int, a (start, end) pair, a range or 'A..B'")
    if isinstance(replicas, int):
        return str(replicas)
    if isinstance(replicas, range):
        if replicas.step != 1:
            raise ValueError(f"replicas = {replicas!r} must have step 1")
        return f"{replicas.start}..{replicas.stop}"
    if isinstance(replicas, tuple) and len(replicas) == 2:
        return f"{int(replicas[0])}..{int(replicas[1])}"
    if isinstance(replicas, str):
        return replicas
    raise TypeError("replicas must be an int, a (start, end) pair, a range or 'A..B'")


def count(name: str, value: Any, *, least: int = 0) -> Union[int, None]:
    """A non-negative integer option (``None`` stays ``None``), as a ``ValueError`` otherwise."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name} must be an int, not {type(value).__name__}")
    if value < least or value >= 2**64:
        raise ValueError(f"{name} = {value} must be within {least}..2^64")
    return value
