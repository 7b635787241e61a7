"""``uwmarl-field`` end to end: outputs written, the run folder printed last, bad input one line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np


def _run(tmp_path: Path, *overrides: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "uwmarl.cli.field", "profile=quick",
         f"hydra.run.dir={tmp_path}", *overrides],
        capture_output=True, text=True, timeout=240,
    )


def test_field_command_writes_outputs(tmp_path):
    res = _run(tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == str(tmp_path)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["n_sources"] == 41 and metrics["n_sensors"] == 40
    assert metrics["fast_vs_exact_max_rel_err"] < 1e-4
    data = np.load(tmp_path / "field.npz")
    assert data["field_v_per_m"].shape == (41, 40, 3)
    assert (tmp_path / "field_profile.png").stat().st_size > 1000


def test_field_command_bad_value_is_one_line(tmp_path):
    res = _run(tmp_path, "physics.freq_hz=-2")
    assert res.returncode == 2
    want = "error: physics.freq_hz=-2.0: must be > 0"
    assert res.stderr.strip().splitlines() == [want]
