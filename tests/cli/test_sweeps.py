"""Multirun sweeps as README writes them: the default sweep folder, parallel jobs on this machine
(joblib) and through submitit (its local executor stands in for a Slurm cluster)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def _sweep(cwd: Path, module: str, *args: str, timeout: int = 400):
    res = subprocess.run([sys.executable, "-m", module, "-m", *args], cwd=cwd,
                         capture_output=True, text=True, timeout=timeout)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    return res


def _job_dirs(cwd: Path, command: str) -> list[Path]:
    sweeps = sorted((cwd / "outputs" / "multirun" / command).iterdir())
    assert len(sweeps) == 1
    return sorted(p for p in sweeps[0].iterdir() if p.is_dir() and p.name[0].isdigit())


def test_default_sweep_folder(tmp_path):
    """`uwmarl-eval -m ...` with no hydra.sweep.dir: both jobs under outputs/multirun/eval/."""
    _sweep(tmp_path, "uwmarl.cli.eval", "profile=quick", "eval.seeds=1",
           "policy=heuristic,random")
    jobs = _job_dirs(tmp_path, "eval")
    assert [p.name.split("_")[0] for p in jobs] == ["0", "1"]
    assert {json.loads((p / "metrics.json").read_text())["policy"] for p in jobs} == {
        "heuristic", "random"}


@pytest.mark.parametrize("launcher", ["local", "submitit_local"])
def test_parallel_launchers_run_two_training_jobs(tmp_path, launcher):
    extra = ["hydra.launcher.timeout_min=10"] if launcher.startswith("submitit") else []
    _sweep(tmp_path, "uwmarl.cli.train", f"hydra/launcher={launcher}", *extra, "profile=quick",
           "train.epochs=1", "train.eval_every=0", "seed=0,1")
    jobs = _job_dirs(tmp_path, "train")
    assert len(jobs) == 2
    seeds = sorted(json.loads((p / "metrics.json").read_text())["seed"] for p in jobs)
    assert seeds == [0, 1]
    for p in jobs:
        assert (p / "checkpoint.pt").is_file() and (p / "history.json").is_file()


def test_a_failing_job_does_not_stop_the_sweep(tmp_path):
    """Job 0 fails (no checkpoint given), job 1 still runs; the summary names the failure and the
    sweep exits 1."""
    res = subprocess.run([sys.executable, "-m", "uwmarl.cli.eval", "-m", "profile=quick",
                          "eval.seeds=1", "policy=checkpoint,heuristic"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 1, res.stderr[-2000:]
    assert "1 of 2 sweep jobs failed" in res.stderr
    jobs = _job_dirs(tmp_path, "eval")
    assert json.loads((jobs[0] / "status.json").read_text())["status"] == "failed"
    assert "checkpoint= is required" in json.loads((jobs[0] / "status.json").read_text())["reason"]
    assert json.loads((jobs[1] / "status.json").read_text())["status"] == "ok"
    assert (jobs[1] / "metrics.json").is_file()
    summary = json.loads((jobs[0].parent / "sweep_summary.json").read_text())
    assert summary["jobs"] == 2 and summary["failed"] == 1
