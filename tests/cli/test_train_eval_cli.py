"""``uwmarl-train`` / ``uwmarl-eval`` / ``uwmarl-train-figures`` end to end on tiny runs, and
their one-line errors."""

from __future__ import annotations

import json

import pytest

from tests.helpers import compose, run_main, train_kwargs
from uwmarl.rl.checkpoint import CHECKPOINT
from uwmarl.rl.train import train

_run = run_main


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    d = tmp_path_factory.mktemp("ckpt")
    train(**train_kwargs(compose("train.epochs=1"), d))
    return d / CHECKPOINT


def test_eval_checkpoint_and_reference_policies(tiny_checkpoint, tmp_path, monkeypatch, capsys):
    from uwmarl.cli.eval import main

    common = ["profile=quick", "eval.seeds=2", "eval.episodes=2"]
    for policy in ("checkpoint", "heuristic", "random"):
        out = tmp_path / policy
        code, _, err = _run(monkeypatch, capsys, main, f"checkpoint={tiny_checkpoint}",
                            f"policy={policy}", f"hydra.run.dir={out}", *common)  # fmt: skip
        assert code == 0, err
        m = json.loads((out / "metrics.json").read_text())
        assert m["episodes"] == 4 and m["n_agents"] == 2
        for k in ("team_reward", "track_ratio", "track_ratio_all", "mean_distance_m",
                  "time_to_contact_s", "collisions", "connected", "lambda2", "captures"):
            assert k in m
        assert 0.0 <= m["track_ratio_all"] <= m["track_ratio"] <= 1.0
        assert m["track_ratio_ci95"] >= 0.0 and m["team_reward_ci95"] >= 0.0  # over 4 episodes
        assert (out / "trajectory.png").stat().st_size > 1000


def test_cli_errors_are_one_line(tiny_checkpoint, tmp_path, monkeypatch, capsys):
    from uwmarl.cli.eval import main as eval_main
    from uwmarl.cli.train import main as train_main

    cases = [
        (eval_main, [f"checkpoint={tmp_path}/nope.pt"], "checkpoint not found"),
        (eval_main, [f"checkpoint={tiny_checkpoint}", "env.obstacles_m=[[0.0,0.0]]"],
         "env.obstacles_m"),
        (eval_main, ["policy=greedy"], "policy='greedy'"),
        (train_main, ["algorithm.name=nope"], "algorithm.name='nope' is not registered"),
        (train_main, ["algorithm=sac", "algorithm.n_agents=2"], "algorithm.n_agents=2: sac"),
        (train_main, ["algorithm.batch_size=99999"], "algorithm.batch_size=99999"),
        (train_main, [f"resume={tmp_path}/nope.pt"], "checkpoint not found"),
    ]  # fmt: skip
    for main, args, expect in cases:
        code, _, err = _run(monkeypatch, capsys, main, "profile=quick",
                            f"hydra.run.dir={tmp_path}/run", *args)  # fmt: skip
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and expect in lines[0], (args, err)


def test_train_cli_writes_run_folder_and_figures(tmp_path, monkeypatch, capsys):
    from uwmarl.cli.train import main as train_main
    from uwmarl.cli.train_figures import main as fig_main

    run = tmp_path / "runs" / "masac_0"
    code, out, err = _run(monkeypatch, capsys, train_main, "profile=quick", "train.epochs=1",
                          "train.select=safe_track", f"hydra.run.dir={run}")  # fmt: skip
    assert code == 0, err
    assert out.strip().splitlines()[-1] == str(run)
    for f in ("run.json", "history.json", "metrics.json", CHECKPOINT, CHECKPOINT + ".sha256",
              "best.pt", "best.pt.sha256"):
        assert (run / f).is_file(), f
    assert list((run / "tb").rglob("events.out.tfevents*"))
    figs = tmp_path / "figs"
    code, _, err = _run(monkeypatch, capsys, fig_main, f"runs={tmp_path / 'runs'}",
                        f"hydra.run.dir={figs}")  # fmt: skip
    assert code == 0, err
    summary = json.loads((figs / "summary.json").read_text())
    assert summary["final"]["masac"]["seeds"] == 1
    assert (figs / "fig6_reward_curves.png").is_file() and (figs / "fig7_last_epochs.png").is_file()


def test_train_figures_budget_errors_are_one_line(tmp_path, monkeypatch, capsys):
    from uwmarl.cli.train_figures import main as fig_main

    run = tmp_path / "runs" / "masac_0"
    run.mkdir(parents=True)
    (run / "run.json").write_text(json.dumps({"algorithm": "masac"}))
    (run / "history.json").write_text(json.dumps([{"epoch": 1, "train/team_reward": 1.0}]))
    for args, expect in ((["epochs=0"], "epochs=0: must be a positive whole number"),
                         (["epochs=abc"], "epochs=abc"),
                         (["last_epochs=0"], "last_epochs=0"),
                         (["epochs=2"], "epochs=2: the run"),
                         (["epochs=1", "last_epochs=50"], "last_epochs=50: longer than")):
        code, _, err = _run(monkeypatch, capsys, fig_main, f"runs={tmp_path / 'runs'}",
                            f"hydra.run.dir={tmp_path / 'figs'}", *args)  # fmt: skip
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and expect in lines[0], (args, err)
