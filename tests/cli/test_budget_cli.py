"""``uwmarl-train-figures suites=[...] reference=...``: held-out suite rows against the training
budget behind each checkpoint (:mod:`uwmarl.rl.budget`), end to end on a tiny run."""

from __future__ import annotations

import io
import json
import sys
from contextlib import redirect_stderr, redirect_stdout

import pytest

from tests.helpers import run_main
from uwmarl.rl.checkpoint import CHECKPOINT, snapshot_path


def _call(main, *args: str) -> None:
    """Run a console-script ``main`` in-process (module fixtures have no ``capsys``); its output
    in the assertion message if it fails."""
    out, err = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp, redirect_stdout(out), redirect_stderr(err):
        mp.setattr(sys, "argv", ["prog", *args])
        try:
            main()
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
    assert code == 0, err.getvalue()[-2000:]


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory):
    """A 2-epoch run with a snapshot after epoch 1, the quick suite (two of its scenarios) of the
    snapshot and the last checkpoint, and the heuristic's."""
    from uwmarl.cli.eval import main as eval_main
    from uwmarl.cli.train import main as train_main

    root = tmp_path_factory.mktemp("budget")
    run = root / "runs" / "masac_0"
    _call(train_main, "profile=quick", "train.epochs=2", "train.snapshot_every=1",
          f"hydra.run.dir={run}")  # fmt: skip
    ckpts = [str(snapshot_path(run, 1)), str(run / CHECKPOINT)]
    two = "suite.scenarios=[table1,random_starts]"  # two scenarios keep it short
    _call(eval_main, "profile=quick", "suite=quick", two, f"checkpoints=[{','.join(ckpts)}]",
          f"hydra.run.dir={root / 'suite'}")  # fmt: skip
    _call(eval_main, "profile=quick", "suite=quick", two, "policy=heuristic",
          f"hydra.run.dir={root / 'ref'}")  # fmt: skip
    return root, run, ckpts


def _figures(monkeypatch, capsys, root, out, *args):
    from uwmarl.cli.train_figures import main as fig_main

    return run_main(monkeypatch, capsys, fig_main, f"runs={root / 'runs'}",
                    f"suites=[{root / 'suite'}]", f"hydra.run.dir={out}", *args)  # fmt: skip


def test_suite_rows_carry_each_checkpoint_budget(evaluated, tmp_path, monkeypatch, capsys):
    root, run, ckpts = evaluated
    code, _, err = _figures(monkeypatch, capsys, root, tmp_path / "f", f"reference={root / 'ref'}")
    assert code == 0, err
    got = json.loads((tmp_path / "f" / "suite_budget.json").read_text())
    assert (tmp_path / "f" / "suite_vs_wall_time.png").stat().st_size > 1000
    hist = json.loads((run / "history.json").read_text())
    walls = [sum(r["time/collect_s"] + r["time/learn_s"] for r in hist[:e]) / 60 for e in (1, 2)]
    suite = json.loads((root / "suite" / "suite_rows.json").read_text())["rows"]
    scenarios = sorted({r["scenario"] for r in suite})
    for i, (path, epoch) in enumerate(zip(ckpts, (1, 2))):
        rows = [r for r in got["rows"] if r["checkpoint"] == path]
        assert sorted(r["scenario"] for r in rows) == scenarios
        for r in rows:
            assert r["epoch"] == epoch and r["run"] == str(run.resolve())
            assert r["frames"] == hist[epoch - 1]["frames"]
            assert r["updates"] == hist[epoch - 1]["updates"]
            assert r["wall_min"] == pytest.approx(walls[epoch - 1], rel=1e-9)
            src = next(s for s in suite if s["policy"].endswith(f"#{i}")
                       and s["scenario"] == r["scenario"])  # fmt: skip
            assert r["track_ratio"] == src["track_ratio"]
    assert walls[1] > walls[0] > 0
    assert len({r["lineage"] for r in got["rows"]}) == 1  # one training, one line
    # the floors: recomputed here from the rows and the reference's own suite
    ref = {r["scenario"]: r["track_ratio"]
           for r in json.loads((root / "ref" / "suite_rows.json").read_text())}  # fmt: skip
    assert got["reference"] == ref
    for f in got["floors"]:
        rows = [r for r in got["rows"] if r["checkpoint"] == f["checkpoint"]]
        missed = sorted(r["scenario"] for r in rows if r["track_ratio"] < ref[r["scenario"]] - 0.02
                        or r["collisions"] > 0.05)  # fmt: skip
        assert f["missed"] == missed and f["met"] == (not missed)


def test_floor_margin_and_contacts_decide(evaluated, tmp_path, monkeypatch, capsys):
    root, _, ckpts = evaluated
    ref = f"reference={root / 'ref'}"
    code, _, err = _figures(monkeypatch, capsys, root, tmp_path / "lax", ref, "floor_margin=2.0",
                            "max_contacts=1e9")  # fmt: skip
    assert code == 0, err
    floors = json.loads((tmp_path / "lax" / "suite_budget.json").read_text())["floors"]
    assert [f["met"] for f in floors] == [True, True]
    code, _, err = _figures(monkeypatch, capsys, root, tmp_path / "strict", ref,
                            "floor_margin=-2.0")  # fmt: skip
    assert code == 0, err
    floors = json.loads((tmp_path / "strict" / "suite_budget.json").read_text())["floors"]
    n = len(json.loads((root / "ref" / "suite_rows.json").read_text()))
    assert [len(f["missed"]) for f in floors] == [n, n] and not any(f["met"] for f in floors)
    assert sorted(f["checkpoint"] for f in floors) == sorted(ckpts)


def test_bad_budget_inputs_are_one_line(evaluated, tmp_path, monkeypatch, capsys):
    from uwmarl.cli.train_figures import main as fig_main

    root, _, _ = evaluated
    cases = [
        ([f"suites=[{tmp_path / 'nope'}]"], "suite_rows.json not found"),
        ([f"suites=[{root / 'ref'}]"], "pass it as reference="),
        ([f"suites=[{root / 'suite'}]", f"reference={root / 'suite'}"], "holds 3 policies"),
    ]
    for args, expect in cases:
        code, _, err = run_main(monkeypatch, capsys, fig_main, f"runs={root / 'runs'}",
                                f"hydra.run.dir={tmp_path / 'out'}", *args)  # fmt: skip
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and expect in lines[0], (args, err)
