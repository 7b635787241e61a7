"""``uwmarl-eval suite=...`` end to end: one checkpoint, one checkpoint per seed, and its
one-line errors."""

from __future__ import annotations

import json

import pytest

from tests.helpers import compose, run_main, train_kwargs
from uwmarl.rl.checkpoint import CHECKPOINT
from uwmarl.rl.train import train

_run = run_main


def test_suite_cli_checkpoint_and_errors(tmp_path, monkeypatch, capsys):
    from uwmarl.cli.eval import main

    train(**train_kwargs(compose("train.epochs=1", "env.obs_near_m=4.0",
                                 "env.obs_mate_velocity=true"), tmp_path / "ck"))
    ckpt = tmp_path / "ck" / CHECKPOINT
    out = tmp_path / "suite"
    code, stdout, err = _run(monkeypatch, capsys, main, "suite=quick", f"checkpoint={ckpt}",
                             f"hydra.run.dir={out}")  # fmt: skip
    assert code == 0, err
    flat = json.loads((out / "suite.json").read_text())
    assert flat["policy"] == "masac" and flat["table1/episodes"] == 2
    assert "| table1 | masac | 2 |" in (out / "suite.md").read_text()
    assert (out / "trajectory_layouts.png").is_file()
    from uwmarl.envs.render import load_episode

    episode, scene, _ = load_episode(out / "trajectory_layouts.npz")  # redrawable by make figures
    assert episode["pose"].shape[1:] == (2, 3) and scene["n_agents"] == 2
    # one checkpoint per training seed: every seed's rows, then the mean +- CI over seeds
    seeds = tmp_path / "seeds"
    code, _, err = _run(monkeypatch, capsys, main, "suite=quick", f"checkpoints=[{ckpt},{ckpt}]",
                        "suite.scenarios=[table1,random_starts]", f"hydra.run.dir={seeds}")
    assert code == 0, err
    rows = json.loads((seeds / "suite_rows.json").read_text())["rows"]
    assert [r["policy"] for r in rows] == ["masac #0", "masac #1", "masac, 2 seeds"] * 2
    for a, b, m in (rows[0:3], rows[3:6]):
        assert m["track_ratio"] == pytest.approx(a["track_ratio"]) and m["track_ratio_ci95"] == 0
        assert m["seeds"] == 2 and m["episodes"] == a["episodes"] + b["episodes"]
    cases = [
        (["suite=nope", "policy=heuristic"], "suite"),
        (["suite=quick", "policy=heuristic", "suite.scenarios=[table1,moon]"], "'moon'"),
        (["suite=quick", "policy=heuristic", "suite.episodes=1"], "suite.episodes=1"),
        (["suite=quick", f"checkpoint={ckpt}", "env.obstacles_m=[[0.0,0.0]]"], "obstacles"),
        (["suite=quick", f"checkpoint={tmp_path}/none.pt"], "checkpoint not found"),
    ]
    for args, expect in cases:
        code, _, err = _run(monkeypatch, capsys, main, f"hydra.run.dir={tmp_path}/e", *args)
        lines = err.strip().splitlines()
        if args[0] == "suite=nope":  # Hydra's own composition error (not one line yet)
            assert code != 0 and expect in err
            continue
        assert code == 2 and len(lines) == 1 and expect in lines[0], (args, err)
