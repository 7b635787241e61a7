"""``uwmarl-average``: the uniform weight average of a run's policy snapshots is the mean of
their weights, tensor by tensor (the deployed policy it builds acts with those weights, with and
without a weight-averaged actor), everything else the last snapshot's; it evaluates like a
checkpoint, does not resume, leaves the run folder as it is; bad input is one line."""

from __future__ import annotations

import shutil
from collections import OrderedDict
from types import SimpleNamespace

import pytest
import torch

from tests.helpers import compose, run_main
from uwmarl.config import to_object
from uwmarl.envs import AUVTrackingEnv
from uwmarl.rl.average import AVERAGED, average_states
from uwmarl.rl.checkpoint import load_checkpoint, snapshot_path
from uwmarl.rl.suite import checkpoint_policy_under_test
from uwmarl.rl.train import train_run
from uwmarl.utils import ConfigError


def _train(d, *extra):
    cfg = compose("train.epochs=3", "train.snapshot_every=1", "train.figure_every=0",
                  "env=train", *extra)  # fmt: skip
    train_run(to_object(cfg.algorithm), to_object(cfg.env), to_object(cfg.train),
              to_object(cfg.eval), seed=0, out_dir=d)  # fmt: skip
    return d


@pytest.fixture(scope="module", params=["learned", "ema"])
def snapshot_run(request, tmp_path_factory):
    """Three epochs, a snapshot each; deployed: the learned actor, or its weight average."""
    extra = ("algorithm.actor_ema=0.01",) if request.param == "ema" else ()
    return _train(tmp_path_factory.mktemp("run"), *extra)


def _files(run):
    return {p.relative_to(run): p.stat().st_mtime_ns for p in run.rglob("*") if p.is_file()}


def _deployed_params(path):
    pol = checkpoint_policy_under_test(path)
    env = AUVTrackingEnv(to_object(compose("env=train").env), num_envs=1, seed=0)
    return [p.detach().clone() for p in pol.make(env).parameters()]


def test_the_average_is_the_mean_of_the_snapshots_weights(snapshot_run, tmp_path, monkeypatch,
                                                         capsys):
    from uwmarl.cli.average import main

    before = _files(snapshot_run)
    out = tmp_path / "avg"
    code, stdout, err = run_main(monkeypatch, capsys, main, f"run={snapshot_run}",
                                 "first_epoch=2", f"hydra.run.dir={out}")  # fmt: skip
    assert code == 0, err
    assert "averaged 2 snapshots (epochs 2-3)" in stdout
    avg = load_checkpoint(out / AVERAGED)
    two = [load_checkpoint(snapshot_path(snapshot_run, e)) for e in (2, 3)]
    assert avg["averaged"]["epochs"] == [2, 3] and avg["snapshot"] is True
    assert avg["epoch"] == 3  # the last snapshot's epoch and history (rows hold NaN: by epoch)
    assert [r["epoch"] for r in avg["history"]] == [r["epoch"] for r in two[1]["history"]]
    assert avg["learner"]["counters"] == two[1]["learner"]["counters"]
    for part in avg["learner"]:
        if part == "counters":
            continue
        for k, v in avg["learner"][part].items():
            if v.is_floating_point():
                mean = (two[0]["learner"][part][k] + two[1]["learner"][part][k]) / 2
                torch.testing.assert_close(v, mean, rtol=0, atol=1e-7)
    # the deployed policy the suite builds from it acts with the mean weights
    got = _deployed_params(out / AVERAGED)
    a, b = (_deployed_params(snapshot_path(snapshot_run, e)) for e in (2, 3))
    assert len(got) == len(a) > 0
    for g, x, y in zip(got, a, b):
        torch.testing.assert_close(g, (x + y) / 2, rtol=0, atol=1e-7)
    assert any(not torch.equal(x, y) for x, y in zip(a, b))  # the snapshots differ
    assert _files(snapshot_run) == before  # nothing in the run folder changed


def test_the_average_evaluates_like_a_checkpoint_and_does_not_resume(snapshot_run, tmp_path,
                                                                      monkeypatch, capsys):
    from uwmarl.cli.average import main
    from uwmarl.cli.eval import main as eval_main
    from uwmarl.cli.train import main as train_main

    out = tmp_path / "avg"
    assert run_main(monkeypatch, capsys, main, f"run={snapshot_run}", "last_epoch=2",
                    f"hydra.run.dir={out}")[0] == 0  # fmt: skip
    assert load_checkpoint(out / AVERAGED)["averaged"]["epochs"] == [1, 2]
    code, _, err = run_main(monkeypatch, capsys, eval_main, "suite=quick",
                            f"checkpoint={out / AVERAGED}", "suite.scenarios=[table1]",
                            "suite.episodes=2", "suite.horizon=10",
                            f"hydra.run.dir={tmp_path / 'suite'}")  # fmt: skip
    assert code == 0, err
    assert (tmp_path / "suite" / "suite.md").exists()
    code, _, err = run_main(monkeypatch, capsys, train_main, "profile=quick", "env=train",
                            f"resume={out / AVERAGED}", "train.epochs=4",
                            f"hydra.run.dir={tmp_path / 'resumed'}")  # fmt: skip
    assert code == 2 and "snapshot" in err and "Traceback" not in err


def _state(w, *, env=None, algo=None, epoch=1):
    return {"algorithm": algo or {"name": "masac"}, "env": env or {"n_agents": 2}, "epoch": epoch,
            "history": [epoch], "learner": {"loss": OrderedDict(w=w, n=torch.tensor(epoch)),
                                           "counters": {"updates": epoch}}}  # fmt: skip


def test_average_states_closed_form_and_mismatches():
    a, b, c = (_state(torch.full((2, 3), v), epoch=e) for e, v in ((1, 1.0), (2, 2.0), (3, 6.0)))
    out = average_states([a, b, c], ["a.pt", "b.pt", "c.pt"])
    torch.testing.assert_close(out["learner"]["loss"]["w"], torch.full((2, 3), 3.0))
    assert isinstance(out["learner"]["loss"], OrderedDict)
    assert int(out["learner"]["loss"]["n"]) == 3  # integer tensors: the last snapshot's
    assert out["learner"]["counters"] == {"updates": 3} and out["history"] == [3]
    cases = [
        (_state(torch.zeros(3, 2)), "b.pt: learner.loss.w has shape (3, 2)"),
        (_state(torch.zeros(2, 3), env={"n_agents": 4}), "b.pt: trained with other env settings"),
        (_state(torch.zeros(2, 3), algo={"name": "isac"}), "b.pt: trained with other algorithm"),
    ]
    for bad, msg in cases:
        with pytest.raises(ConfigError, match=msg.replace("(", r"\(").replace(")", r"\)")):
            average_states([a, bad], ["a.pt", "b.pt"])
    odd = _state(torch.zeros(2, 3))
    odd["learner"]["loss"] = OrderedDict(v=torch.zeros(2, 3))
    with pytest.raises(ConfigError, match="b.pt: its learner.loss entries differ"):
        average_states([a, odd], ["a.pt", "b.pt"])
    with pytest.raises(ConfigError, match="no snapshot given"):
        average_states([], [])


def test_average_errors_are_one_line(tmp_path, monkeypatch, capsys, tmp_path_factory):
    from uwmarl.cli.average import main

    run = _train(tmp_path_factory.mktemp("short"), "train.epochs=1")
    bare = tmp_path / "bare"
    shutil.copytree(run, bare)
    shutil.rmtree(bare / "snapshots")
    cases = [
        ([], "run= is required"),
        ([f"run={tmp_path / 'nope'}"], "no such run folder"),
        ([f"run={bare}"], "holds no policy snapshot from epoch 1 on"),
        ([f"run={run}", "first_epoch=0"], "first_epoch=0 must be >= 1"),
        ([f"run={run}", "first_epoch=2"], "holds no policy snapshot from epoch 2 on"),
        ([f"run={run}", "first_epoch=2", "last_epoch=1"], "last_epoch=1 is before first_epoch=2"),
    ]
    for args, msg in cases:
        code, _, err = run_main(monkeypatch, capsys, main, *args,
                                f"hydra.run.dir={tmp_path / 'out'}")  # fmt: skip
        assert code == 2 and msg in err and len(err.strip().splitlines()) == 1, (args, err)


def test_a_run_with_average_from_deploys_the_average_uwmarl_average_makes(tmp_path, monkeypatch,
                                                                        capsys):
    """``train.average_from=k``: the run ends by writing ``averaged.pt``, tensor for tensor the
    file ``uwmarl-average run=<run> first_epoch=k`` writes; ``metrics.json`` names it as the
    deployed policy; the pipeline's policy stage returns it, and a resumed run averages again."""
    import json

    from uwmarl.cli.average import main as average_main
    from uwmarl.cli.train import main as train_main
    from uwmarl.fusion.pipeline import train_policy

    run, ref = tmp_path / "run", tmp_path / "ref"
    args = ("profile=quick", "env=train", "train.epochs=3", "train.snapshot_every=1",
            "train.figure_every=0", "train.average_from=2")  # fmt: skip
    code, out, err = run_main(monkeypatch, capsys, train_main, *args, f"hydra.run.dir={run}")
    assert code == 0, err
    assert f"deployed policy {run / AVERAGED}" in out
    assert json.loads((run / "metrics.json").read_text())["deployed"] == AVERAGED
    assert run_main(monkeypatch, capsys, average_main, f"run={run}", "first_epoch=2",
                    f"hydra.run.dir={ref}")[0] == 0  # fmt: skip
    got, want = load_checkpoint(run / AVERAGED), load_checkpoint(ref / AVERAGED)
    assert got["averaged"]["epochs"] == want["averaged"]["epochs"] == [2, 3]
    for part, entries in want["learner"].items():
        if part == "counters":
            assert got["learner"][part] == entries
            continue
        assert entries.keys() == got["learner"][part].keys()
        for k, v in entries.items():
            assert torch.equal(got["learner"][part][k], v), (part, k)
    # the pipeline's policy stage, continuing the run one epoch more, deploys the new average
    cfg = compose(*args[1:], "train.epochs=4")
    pipe = SimpleNamespace(policy_checkpoint=None, policy_resume=str(run / "checkpoint.pt"))
    path = train_policy(pipe, to_object(cfg.algorithm), to_object(cfg.env), to_object(cfg.train),
                        to_object(cfg.eval), seed=0, out=run)  # fmt: skip
    assert path == str(run / AVERAGED)
    assert load_checkpoint(run / AVERAGED)["averaged"]["epochs"] == [2, 3, 4]


@pytest.mark.parametrize(("extra", "msg"), [
    (("train.snapshot_every=0",), "train.average_from=2 averages the run's snapshots: set "
                                  "train.snapshot_every=k"),
    (("train.select=track",), "train.average_from=2 and train.select=track both choose"),
    (("train.average_from=4",), "train.average_from=4 must be between 1 and train.epochs=3"),
    (("train.snapshot_every=2", "train.average_from=3"),
     "train.average_from=3: no snapshot from there to epoch 3 (train.snapshot_every=2)"),
    (("train.average_from=0",), "train.average_from"),
])  # fmt: skip
def test_average_from_errors_are_one_line(extra, msg, tmp_path, monkeypatch, capsys):
    from uwmarl.cli.train import main as train_main

    code, _, err = run_main(monkeypatch, capsys, train_main, "profile=quick", "env=train",
                            "train.epochs=3", "train.snapshot_every=1", "train.average_from=2",
                            *extra, f"hydra.run.dir={tmp_path / 'run'}")  # fmt: skip
    assert code == 2 and msg in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "run" / "checkpoint.pt").exists()


def test_a_run_resumed_into_another_folder_averages_its_whole_window(tmp_path, monkeypatch,
                                                                     capsys):
    """Resumed into a new folder (``make run``'s ``pipeline.policy_resume``), a run carries the
    earlier snapshots over, so ``train.average_from`` averages the same epochs as an uninterrupted
    run would, not only those trained after the resume."""
    from uwmarl.cli.train import main as train_main

    first, second = tmp_path / "first", tmp_path / "second"
    args = ("profile=quick", "env=train", "train.snapshot_every=1", "train.figure_every=0")
    assert run_main(monkeypatch, capsys, train_main, *args, "train.epochs=2",
                    f"hydra.run.dir={first}")[0] == 0  # fmt: skip
    code, _, err = run_main(monkeypatch, capsys, train_main, *args, "train.epochs=3",
                            "train.average_from=1", f"resume={first / 'checkpoint.pt'}",
                            f"hydra.run.dir={second}")  # fmt: skip
    assert code == 0, err
    assert load_checkpoint(second / AVERAGED)["averaged"]["epochs"] == [1, 2, 3]
    for e in (1, 2):  # the carried snapshots are the first run's
        a, b = load_checkpoint(snapshot_path(first, e)), load_checkpoint(snapshot_path(second, e))
        for part, entries in a["learner"].items():
            if part != "counters":
                assert all(torch.equal(b["learner"][part][k], v) for k, v in entries.items())
