"""Training is reproducible: resuming k epochs after k equals 2k straight, bit for bit, and two
identical runs serialise to the same bytes."""

from __future__ import annotations

import json

import pytest
import torch

from tests.helpers import compose, train_kwargs
from uwmarl.rl.checkpoint import CHECKPOINT
from uwmarl.rl.train import train
from uwmarl.utils import load_verified


def _flat_state(state: dict) -> dict[str, torch.Tensor]:
    """Every tensor of a checkpoint, by path (parameters, targets, optimisers, buffer, RNG)."""
    out = {}

    def walk(prefix, obj):
        if isinstance(obj, torch.Tensor):
            out[prefix] = obj
        elif isinstance(obj, dict):
            for k, v in obj.items():
                walk(f"{prefix}/{k}", v)
        elif isinstance(obj, (list, tuple)):
            for i, v in enumerate(obj):
                walk(f"{prefix}/{i}", v)
        elif hasattr(obj, "items"):  # TensorDict-like storage
            for k, v in obj.items():
                walk(f"{prefix}/{k}", v)
    walk("", {k: state[k] for k in ("learner", "rng")})
    return out


@pytest.mark.parametrize("name", ["masac", "ppo"])
def test_resume_k_plus_k_equals_2k(name, tmp_path):
    cfg = compose(f"algorithm={name}", "train.epochs=2", "train.eval_every=0")
    train(**train_kwargs(cfg, tmp_path / "straight"))
    train(**train_kwargs(cfg, tmp_path / "first", epochs=1))
    train(**train_kwargs(cfg, tmp_path / "second", resume=tmp_path / "first" / CHECKPOINT))
    a = load_verified(tmp_path / "straight" / CHECKPOINT)
    b = load_verified(tmp_path / "second" / CHECKPOINT)
    assert a["epoch"] == b["epoch"] == 2
    assert a["learner"]["counters"] == b["learner"]["counters"]
    fa, fb = _flat_state(a), _flat_state(b)
    assert fa.keys() == fb.keys() and len(fa) > 10
    for k in fa:
        assert torch.equal(fa[k], fb[k]), k
    strip = [{k: v for k, v in r.items() if not k.startswith("time/")} for r in a["history"]]
    strip_b = [{k: v for k, v in r.items() if not k.startswith("time/")} for r in b["history"]]
    assert json.dumps(strip) == json.dumps(strip_b)


def test_resume_is_exact_when_building_the_envs_draws_from_the_global_generator(tmp_path,
                                                                              monkeypatch):
    """An env whose construction draws from torch's global generator (the localizer target
    source initialises a network before loading its weights) must not shift a resumed run: every
    object is built before the checkpoint's RNG state is restored."""
    import uwmarl.rl.train as train_mod

    class DrawingEnv(train_mod.AUVTrackingEnv):
        def __init__(self, *args, **kwargs):
            torch.rand(7)  # what a network's initialisation does
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(train_mod, "AUVTrackingEnv", DrawingEnv)
    cfg = compose("train.epochs=2", "train.eval_every=2")
    train(**train_kwargs(cfg, tmp_path / "straight"))
    train(**train_kwargs(cfg, tmp_path / "first", epochs=1))
    train(**train_kwargs(cfg, tmp_path / "second", resume=tmp_path / "first" / CHECKPOINT))
    fa = _flat_state(load_verified(tmp_path / "straight" / CHECKPOINT))
    fb = _flat_state(load_verified(tmp_path / "second" / CHECKPOINT))
    assert fa.keys() == fb.keys() and len(fa) > 10
    for k in fa:
        assert torch.equal(fa[k], fb[k]), k


def test_identical_runs_give_identical_checkpoint_bytes(tmp_path):
    """The checkpoint holds the filled replay rows only (no uninitialised memory): two identical
    runs serialise to the same bytes, timings aside."""
    import io

    cfg = compose("train.epochs=1", "train.eval_every=0")
    blobs = []
    for run in ("a", "b"):
        train(**train_kwargs(cfg, tmp_path / run))
        state = load_verified(tmp_path / run / CHECKPOINT)
        assert state["kind"] == "uwmarl.training-checkpoint" and state["version"] == 1
        n = state["learner"]["buffer"]["len"]
        assert 0 < n < 5000 and state["learner"]["buffer"]["rows"].shape[0] == n
        buf = io.BytesIO()
        torch.save({k: state[k] for k in ("learner", "rng", "algorithm", "env")}, buf)
        blobs.append(buf.getvalue())
    assert blobs[0] == blobs[1]


def test_checkpoint_selection_keeps_the_best_evaluation_and_leaves_training_as_it_is(tmp_path):
    """``train.select``: every evaluated row carries its score under the rule, ``best.pt`` is the
    checkpoint of the earliest best epoch, and the learner ends bit-identical to a run that never
    evaluates (the evaluation draws on its own generator only). A resumed run carries the best
    over: its ``best.pt`` and ``select/...`` entries are those of the uninterrupted run."""
    from uwmarl.rl.train import BEST, SELECTION

    plain = compose("train.epochs=3", "train.eval_every=0")
    sel = compose("train.epochs=3", "train.eval_every=1", "train.eval_seeds=2",
                  "train.select=safe_track")
    train(**train_kwargs(plain, tmp_path / "plain"))
    train(**train_kwargs(sel, tmp_path / "sel"))
    fa = _flat_state(load_verified(tmp_path / "plain" / CHECKPOINT))
    fb = _flat_state(load_verified(tmp_path / "sel" / CHECKPOINT))
    assert fa.keys() == fb.keys() and all(torch.equal(fa[k], fb[k]) for k in fa)

    rows = load_verified(tmp_path / "sel" / CHECKPOINT)["history"]
    rule = SELECTION["safe_track"]
    for r in rows:
        metrics = {k[len("eval/"):]: v for k, v in r.items() if k.startswith("eval/")}
        assert metrics["episodes"] == 2 * sel.eval.episodes
        assert r["select/score"] == rule(metrics)
    scores = [r["select/score"] for r in rows]
    best = scores.index(max(scores)) + 1
    assert [r["select/best_epoch"] for r in rows][-1] == best
    kept = load_verified(tmp_path / "sel" / BEST)
    assert kept["epoch"] == best and len(kept["history"]) == best

    train(**train_kwargs(sel, tmp_path / "first", epochs=2))
    train(**train_kwargs(sel, tmp_path / "second", resume=tmp_path / "first" / CHECKPOINT))
    again = load_verified(tmp_path / "second" / CHECKPOINT)["history"]
    assert [(r["select/score"], r["select/best_epoch"]) for r in again] == [
        (r["select/score"], r["select/best_epoch"]) for r in rows]
    assert load_verified(tmp_path / "second" / BEST)["epoch"] == best
