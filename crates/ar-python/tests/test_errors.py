"""Bad input raises ValueError with the command line's one-line message."""

from __future__ import annotations

import re

import pytest

import arsim

PREFIX = "arsim: error: "


def cli_message(cli, *args):
    p = cli(*args, check=False)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip()
    assert line.startswith(PREFIX) and "\n" not in line
    return line[len(PREFIX):]


def raises_exactly(message, fn, *args, **kwargs):
    with pytest.raises(ValueError) as e:
        fn(*args, **kwargs)
    assert str(e.value) == message
    return e


CASES = [
    (lambda c: c["grid"].update(celss=3), "celss", True),
    (lambda c: c["time"].update(dt_fraction=2.0), "time.dt", True),
    (lambda c: c["physics"].pop("diffusion"), "physics.diffusion", True),
    (lambda c: c["method"].update(particle="latice-walkers"), "latice-walkers", True),
    (lambda c: c["method"].update(interface=40), "method.interface", True),
    # A run's own check, which `arsim check` applies too.
    (lambda c: c["time"].update(sample_every=20000), "fewer than 2 samples", True),
]


@pytest.mark.parametrize("edit,key,bad_config", CASES)
def test_config_errors_are_the_cli_s(edit, key, bad_config, diffusion, write_config, cli):
    edit(diffusion)
    path = write_config(diffusion)
    msg = cli_message(cli, "run", path, "--out", path.parent / "out")
    assert key in msg
    raises_exactly(msg, arsim.run, path)
    if bad_config:
        raises_exactly(cli_message(cli, "check", path), arsim.check, path)
    else:
        assert cli("check", path).returncode == 0 and arsim.check(path)["text"].endswith("config ok\n")
    # A dict goes through the same parser: the same message, but for where in the
    # (generated) TOML text a parse error is.
    with pytest.raises(ValueError) as e:
        arsim.run(diffusion)
    where = r" \((in .*|line \d+)\)$"
    assert re.sub(where, "", str(e.value)) == re.sub(where, "", msg)


def test_option_errors_are_the_cli_s(diffusion, write_config, cli):
    path = write_config(diffusion)
    out = path.parent / "out"
    raises_exactly(cli_message(cli, "run", path, "--out", out, "--steps", 0), arsim.run, path, steps=0)
    raises_exactly(cli_message(cli, "run", path, "--out", out, "--replicas", "3..1"), arsim.run, path, replicas="3..1")
    raises_exactly(cli_message(cli, "run", path, "--out", out, "--replicas", "0"), arsim.run, path, replicas=0)
    raises_exactly(cli_message(cli, "run", path, "--out", out, "--replicas", "2..2"), arsim.run, path, replicas=(2, 2))
    missing = path.parent / "missing.toml"
    raises_exactly(cli_message(cli, "check", missing), arsim.check, missing)
    raises_exactly(cli_message(cli, "theory", missing), arsim.theory, missing)


def test_python_side_errors(diffusion):
    with pytest.raises(ValueError, match="seed = -1"):
        arsim.run(diffusion, seed=-1)
    with pytest.raises(TypeError):
        arsim.run(diffusion, steps=1.5)
    with pytest.raises(TypeError):
        arsim.run(42)
    diffusion["physics"]["left_density"] = None
    with pytest.raises(ValueError, match=r"physics.left_density is None"):
        arsim.check(diffusion)
    diffusion["physics"]["left_density"] = float("nan")
    with pytest.raises(ValueError, match=r"physics.left_density = nan must be finite"):
        arsim.check(diffusion)
    with pytest.raises(ValueError, match="extra is not a known key"):
        arsim.check({"grid": {"cells": 4}, "extra": {}})
