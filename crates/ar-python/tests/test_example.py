"""The example script runs and writes its plot."""

from __future__ import annotations

import subprocess
import sys

from conftest import REPO


def test_variance_over_mean_example(tmp_path):
    out = tmp_path / "vom.png"
    script = REPO / "examples" / "python" / "variance_over_mean.py"
    p = subprocess.run(
        [sys.executable, "-W", "error", str(script), "--steps", "20000", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "largest z against theory" in p.stdout
