"""``make figures`` (``python -m uwmarl.cli.figures``): README's figures from small fake run
folders of every kind, the skip line for a missing folder, the one-line error for a folder that is
not a run, and the Makefile's wiring."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import make
from uwmarl.cli.figures import FIGURES, PNG_MAGIC, SOURCES, main
from uwmarl.envs import HeuristicTracker
from uwmarl.envs.render import episode_figure, episode_from_rollout, png_bytes, save_episode

REPO = Path(__file__).resolve().parents[2]


def _json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj))


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """One fake run folder (or sweep) of every input, laid out as the commands write them."""
    root = tmp_path_factory.mktemp("runs")
    env = make(num_envs=1, max_steps=15)
    td = env.rollout(15, HeuristicTracker(env))
    ep, scene = episode_from_rollout(td), env.scene()
    pipe = root / "outputs/pipeline/2026-01-01_00-00-00"  # a folder of runs: the newest is used
    pipe.mkdir(parents=True)
    save_episode(pipe / "trajectory.npz", ep, scene, dt_s=0.2, title="Fig 8: test")
    suite = root / "outputs/eval/2026-01-01_00-00-01"
    _json(suite / "suite.json", {"policy": "masac"})
    save_episode(suite / "trajectory_table1.npz", ep, scene)
    (suite / "trajectory_evasive.png").write_bytes(png_bytes(episode_figure(scene, ep)))
    heur = root / "outputs/eval/2026-01-01_00-00-02"
    _json(heur / "suite.json", {"policy": "heuristic"})
    save_episode(heur / "trajectory_evasive.npz", ep, scene)
    for seed in (0, 1):  # a sweep of two training runs
        job = root / f"outputs/multirun/train/2026-01-01_00-00-03/{seed}_seed={seed}"
        _json(job / "run.json", {"algorithm": "masac", "seed": seed})
        _json(job / "history.json", [
            {"epoch": e, "train/team_reward": float(e + seed), "train/agent_reward": e / 2,
             "eval/track_ratio": 0.1 * e, "eval/collisions": 0.0, "time/collect_s": 1.0,
             "time/learn_s": 2.0} for e in range(1, 4)])  # fmt: skip
    for model in ("cnn", "bp"):
        _json(root / f"outputs/multirun/localize/2026-01-01_00-00-04/0_localizer={model}"
              / "history.json", [{"epoch": e, "val/accuracy": 0.5, "train/accuracy": 0.4,
                                  "val/loss": 1.0 / e, "train/loss": 1.2 / e} for e in (1, 2)])
    field = root / "outputs/field/2026-01-01_00-00-05"
    field.mkdir(parents=True)
    x = np.linspace(-100.0, 100.0, 5)
    np.savez(field / "field.npz", target_x_m=x, sensors_m=np.zeros((3, 3)),
             field_v_per_m=np.ones((5, 3, 3), dtype=np.complex128) * 1e-6)  # fmt: skip
    return root


def _main(monkeypatch, capsys, cwd: Path, *args: str) -> tuple[int, str, str]:
    monkeypatch.chdir(cwd)
    try:
        main(list(args))
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_every_figure_from_the_default_folders(runs, tmp_path, monkeypatch, capsys):
    code, out, err = _main(monkeypatch, capsys, runs, f"FIG_OUT={tmp_path}")
    assert code == 0, err
    for fig in FIGURES:
        data = (tmp_path / fig.name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 1000, fig.name
    assert "skip" not in out
    assert f"{tmp_path / 'heuristic_evasive.png'} <- outputs/eval/2026-01-01_00-00-02" in out
    # the PNG a run drew is taken as it is when its episode was not kept
    assert (tmp_path / "scratch_seed0_evasive.png").read_bytes() == (
        runs / "outputs/eval/2026-01-01_00-00-01/trajectory_evasive.png").read_bytes()


def test_missing_folders_are_skipped_and_non_runs_refused(runs, tmp_path, monkeypatch, capsys):
    out_dir = tmp_path / "figs"
    code, out, _ = _main(monkeypatch, capsys, tmp_path, f"FIG_OUT={out_dir}",
                         f"FIELD_RUN={runs}/outputs/field")  # fmt: skip
    assert code == 0
    assert [p.name for p in out_dir.iterdir()] == ["field_profile.png"]
    skips = [ln for ln in out.splitlines() if ln.startswith("skip ")]
    assert len(skips) == len(SOURCES) - 1 and "PIPELINE_RUN=outputs/pipeline not found" in out
    for bad in (f"PIPELINE_RUN={runs}/outputs/field", f"TRAIN_RUNS={runs}/outputs/eval",
                f"SUITE_RUN={runs}/outputs/eval/2026-01-01_00-00-02",
                f"LOC_RUNS={runs}/outputs/multirun/train", "NOPE=1"):
        code, _, err = _main(monkeypatch, capsys, runs, f"FIG_OUT={tmp_path / 'bad'}", bad)
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), (bad, err)
        assert bad.split("=")[0] in lines[0]
    assert not (tmp_path / "bad").exists()  # nothing written when an input is refused


def test_algo_epochs_draws_the_comparison_at_one_budget(runs, tmp_path, monkeypatch, capsys):
    """``ALGO_EPOCHS=N`` cuts every run of the comparison to its first N epochs (the training
    runs are 3 epochs long): Fig 7's window then ends at epoch N; N beyond a run, or not a
    positive number, is a one-line error before any figure is written."""
    from uwmarl.cli.figures import _train

    sweep = runs / "outputs/multirun/train/2026-01-01_00-00-03"
    assert _train(sweep, "fig7", 2) != _train(sweep, "fig7", None)  # a different window
    assert _train(sweep, "fig7", 3) == _train(sweep, "fig7", None)  # the whole runs
    code, out, err = _main(monkeypatch, capsys, runs, f"FIG_OUT={tmp_path / 'ok'}",
                           "ALGO_EPOCHS=2")  # fmt: skip
    assert code == 0, err
    assert (tmp_path / "ok" / "fig7_algorithms.png").read_bytes() == _train(sweep, "fig7", 2)
    for bad, expect in (("ALGO_EPOCHS=0", "ALGO_EPOCHS=0: must be a positive whole number"),
                        ("ALGO_EPOCHS=two", "ALGO_EPOCHS=two"),
                        ("ALGO_EPOCHS=4", "epochs=4: the run")):
        code, _, err = _main(monkeypatch, capsys, runs, f"FIG_OUT={tmp_path / 'bad'}", bad)
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and expect in lines[0], (bad, err)
    assert not (tmp_path / "bad").exists()  # nothing written when an option is refused


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_make_figures_passes_every_variable(runs, tmp_path):
    """The Makefile's recipe (printed by ``make -n``) names every input, and runs as it is."""
    from uwmarl.cli.figures import DEFAULTS

    res = subprocess.run(["make", "-s", "-n", "-C", str(REPO), "figures", f"PY={sys.executable}",
                          f"FIG_OUT={tmp_path}", f"FIELD_RUN={runs}/outputs/field"],
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert res.returncode == 0, res.stderr
    recipe = res.stdout[res.stdout.index(f"{sys.executable} -m uwmarl.cli.figures"):]
    for key, default in DEFAULTS.items():
        value = {"FIG_OUT": tmp_path, "FIELD_RUN": f"{runs}/outputs/field"}.get(key, default)
        assert f'"{key}={value}"' in recipe, key
    empty = tmp_path / "cwd"
    empty.mkdir()
    run = subprocess.run(recipe, shell=True, cwd=empty, capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "field_profile.png").is_file()
    assert run.stdout.count("skip ") == len(SOURCES) - 1  # every input but FIELD_RUN is missing
