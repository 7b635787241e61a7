"""``uwmarl-select``: the snapshots of a run scored again on validation episodes; with the run's
own validation settings it reproduces the in-training scores and best epoch exactly, with more
episodes it scores them anew; ``validation=suite`` scores them as the suite runs its scenarios,
on streams of its own; the run folder is left as it is; bad input is one line."""

from __future__ import annotations

import json

import pytest
import torch

from tests.helpers import compose, run_main
from uwmarl.config import to_object
from uwmarl.rl.checkpoint import load_checkpoint
from uwmarl.rl.train import BEST, train_run


@pytest.fixture(scope="module")
def snapshot_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    cfg = compose("train.epochs=3", "train.eval_every=1", "train.eval_seeds=2",
                  "train.select=safe_track", "train.snapshot_every=1", "train.figure_every=0",
                  "env=train")  # fmt: skip
    train_run(to_object(cfg.algorithm), to_object(cfg.env), to_object(cfg.train),
              to_object(cfg.eval), seed=0, out_dir=d)  # fmt: skip
    return d


def _files(run):
    return {p.relative_to(run): p.stat().st_mtime_ns for p in run.rglob("*") if p.is_file()}


def test_the_runs_own_validation_reproduces_its_selection(snapshot_run, tmp_path, monkeypatch,
                                                         capsys):
    from uwmarl.cli.select import main

    before = _files(snapshot_run)
    history = json.loads((snapshot_run / "history.json").read_text())
    out = tmp_path / "sel"
    # the run's validation: eval.episodes (the quick profile's 2) x train.eval_seeds = 2 seeds
    code, _, err = run_main(monkeypatch, capsys, main, f"run={snapshot_run}", "profile=quick",
                            "eval.seeds=2", f"hydra.run.dir={out}")  # fmt: skip
    assert code == 0, err
    sel = json.loads((out / "selection.json").read_text())
    assert sel["select"] == "safe_track"  # the run's own rule, from its run.json
    assert [r["epoch"] for r in sel["rows"]] == [1, 2, 3]
    assert [r["score"] for r in sel["rows"]] == [r["select/score"] for r in history]
    assert sel["best_epoch"] == history[-1]["select/best_epoch"]
    ours, theirs = load_checkpoint(out / BEST), load_checkpoint(snapshot_run / BEST)
    assert ours["epoch"] == theirs["epoch"] == sel["best_epoch"]
    a, b = ours["learner"]["loss"], theirs["learner"]["loss"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert json.loads((out / "metrics.json").read_text())["episodes"] == 4
    assert "in-training score" in (out / "selection.md").read_text()
    assert _files(snapshot_run) == before  # nothing in the run folder changed


def test_more_episodes_score_anew_from_a_first_epoch(snapshot_run, tmp_path, monkeypatch, capsys):
    from uwmarl.cli.select import main

    out = tmp_path / "sel"
    code, _, err = run_main(monkeypatch, capsys, main, f"run={snapshot_run}", "profile=quick",
                            "eval.episodes=5", "eval.seeds=1", "first_epoch=2", "select=track",
                            f"hydra.run.dir={out}")  # fmt: skip
    assert code == 0, err
    sel = json.loads((out / "selection.json").read_text())
    assert [r["epoch"] for r in sel["rows"]] == [2, 3] and sel["episodes"] == 5
    assert all(r["score"] == r["track_ratio"] for r in sel["rows"])  # the `track` rule
    best = max(sel["rows"], key=lambda r: (r["score"], -r["epoch"]))
    assert sel["best_epoch"] == best["epoch"] == load_checkpoint(out / BEST)["epoch"]


SMALL_SUITE = ("suite.episodes=2", "suite.horizon=15", "suite.n_layouts=1")


def test_suite_validation_scores_as_the_suite_runs_its_scenarios(snapshot_run, tmp_path,
                                                                  monkeypatch, capsys):
    from uwmarl.cli.select import main
    from uwmarl.rl.suite import checkpoint_policy_under_test, run_scenario, scenario_seed

    out = tmp_path / "sel"
    code, _, err = run_main(monkeypatch, capsys, main, f"run={snapshot_run}", "profile=quick",
                            "validation=suite", *SMALL_SUITE, f"hydra.run.dir={out}")
    assert code == 0, err
    sel = json.loads((out / "selection.json").read_text())
    names = ["random_starts", "evasive", "layouts"]  # conf/suite/validation.yaml
    assert sel["validation"] == "suite" and sel["scenarios"] == names and sel["episodes"] == 6
    cfg = compose(*SMALL_SUITE, config="uwmarl_select")
    suite, base = to_object(cfg.suite), to_object(cfg.env)
    # none of the reported suite's streams: another base seed gives other scenario seeds
    reported = to_object(compose("suite=default", config="uwmarl_eval").suite)
    assert suite.seed != reported.seed
    assert {scenario_seed(suite.seed, n) for n in names}.isdisjoint(
        {scenario_seed(reported.seed, n) for n in names})
    for row in sel["rows"]:  # safe_track, the run's rule: its mean over the scenarios
        per = [row[f"{n}/track_ratio"] - row[f"{n}/collisions"] - row[f"{n}/exits"]
               for n in names]
        assert row["score"] == pytest.approx(sum(per) / 3, abs=1e-9)
    best = max(sel["rows"], key=lambda r: (r["score"], -r["epoch"]))
    assert sel["best_epoch"] == best["epoch"] == load_checkpoint(out / BEST)["epoch"]
    # the stored per-scenario numbers are the suite's own run of that snapshot
    pol = checkpoint_policy_under_test(out / BEST)
    for n in names:
        rows, _ = run_scenario(pol, n, base, suite)
        assert best[f"{n}/track_ratio"] == pytest.approx(
            sum(r["track_ratio"] for r in rows) / len(rows), abs=1e-12)
    assert "evasive track" in (out / "selection.md").read_text()


def test_select_errors_are_one_line(snapshot_run, tmp_path, monkeypatch, capsys):
    import shutil

    from uwmarl.cli.select import main

    bare, untold = tmp_path / "bare", tmp_path / "untold"
    bare.mkdir()
    shutil.copytree(snapshot_run / "snapshots", untold / "snapshots")  # no run.json: no rule
    cases = [
        ([], "run= is required"),
        ([f"run={tmp_path}/nope"], "no such run folder"),
        ([f"run={bare}"], "holds no policy snapshot"),
        ([f"run={snapshot_run}", "first_epoch=9"], "holds no policy snapshot from epoch 9"),
        ([f"run={snapshot_run}", "select=nope"], "select='nope'"),
        ([f"run={untold}"], "select= is needed"),
        ([f"run={snapshot_run}", "first_epoch=0"], "first_epoch=0"),
        ([f"run={snapshot_run}", f"hydra.run.dir={snapshot_run}"], "the run folder itself"),
        ([f"run={snapshot_run}", "validation=nope"], "validation='nope'"),
        ([f"run={snapshot_run}", "validation=suite", "suite.seed=50000"],
         "suite.seed=50000 is the reported suite's seed"),
        ([f"run={snapshot_run}", "validation=suite", "suite.scenarios=[random_starts,table1]"],
         "suite.scenarios: table1 run the reported suite's target path"),
        ([f"run={snapshot_run}", "validation=suite", "suite.scenarios=[nope]"],
         "unknown scenario 'nope'"),
    ]
    for args, expect in cases:
        extra = [] if any(a.startswith("hydra.run.dir") for a in args) else [
            f"hydra.run.dir={tmp_path}/out"]
        code, _, err = run_main(monkeypatch, capsys, main, "profile=quick", *args, *extra)
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and expect in lines[0], (args, err)
