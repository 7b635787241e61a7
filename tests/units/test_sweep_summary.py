"""The localizer sweep summary: runs that differ only in ``seed`` are pooled (every seed kept,
mean +- Student-t 95 % CI), the per-model pick uses the validation split only, and the numeric
settings a sweep varies get an accuracy / RMSE figure."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from uwmarl.localization.figures import plot_against, summarise_sweep, summary_markdown
from uwmarl.utils import ConfigError


def _run(root, job, overrides, metrics):
    run = root / f"{job}_run"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "overrides.yaml").write_text(
        "".join(f"- {o}\n" for o in ["+experiment=fig3_lr", *overrides]))
    (run / "history.json").write_text(json.dumps([{"epoch": 1, "val/accuracy": 0.5,
                                                   "val/loss": 1.0, "train/accuracy": 0.5,
                                                   "train/loss": 1.0}]))  # fmt: skip
    (run / "metrics.json").write_text(json.dumps(metrics))


def test_seeds_pool_and_the_pick_reads_validation_only(tmp_path):
    job = 0
    # elman at lr 1e-3 is best on validation, worse on test: the pick must follow validation
    table = {("cnn", "0.001"): ([0.90, 0.92, 0.94], [0.91, 0.93, 0.95]),
             ("cnn", "0.003"): ([0.95, 0.96, 0.97], [0.80, 0.80, 0.80]),
             ("elman", "0.001"): ([0.99, 0.99, 0.98], [0.50, 0.50, 0.50]),
             ("elman", "0.003"): ([0.60, 0.70, 0.80], [0.99, 0.99, 0.99])}  # fmt: skip
    for (model, lr), (val, test) in table.items():
        for seed in range(3):
            _run(tmp_path, job, [f"localizer={model}", f"localizer.lr={lr}", f"seed={seed}"],
                 {"localizer": model, "val/best_accuracy": val[seed],
                  "test/accuracy": test[seed], "test/err_mean_rmse_m": 10.0 + seed})
            job += 1
    (tmp_path / "unfinished" / ".hydra").mkdir(parents=True)  # no metrics.json: skipped
    s = summarise_sweep(tmp_path)
    assert len(s["groups"]) == 4
    g = next(g for g in s["groups"] if g["settings"] == {"localizer": "cnn",
                                                          "localizer.lr": "0.001"})
    assert g["seeds"] == [0, 1, 2] and g["test/accuracy"] == [0.91, 0.93, 0.95]
    half = stats.t.ppf(0.975, 2) * np.std([0.91, 0.93, 0.95], ddof=1) / math.sqrt(3)
    assert g["test/accuracy_mean"] == pytest.approx(0.93)
    assert g["test/accuracy_ci95"] == pytest.approx(half, rel=1e-12)
    assert math.isnan(g["refined/accuracy_mean"])
    assert s["selected"] == {"cnn": {"localizer": "cnn", "localizer.lr": "0.003"},
                             "elman": {"localizer": "elman", "localizer.lr": "0.001"}}
    md = summary_markdown(s)
    assert "91.00 % / 93.00 % / 95.00 %" in md and "refined" not in md.split("\n")[2]
    assert "selected for elman" in md and "localizer.lr=0.001" in md
    assert plot_against(s, tmp_path) == ["vs_localizer.lr.png"]
    assert (tmp_path / "vs_localizer.lr.png").stat().st_size > 1000


def test_a_folder_without_finished_runs_is_a_one_line_error(tmp_path):
    _run(tmp_path, 0, ["seed=0"], {})
    (tmp_path / "0_run" / "metrics.json").unlink()
    with pytest.raises(ConfigError, match="no finished localizer run"):
        summarise_sweep(tmp_path)
