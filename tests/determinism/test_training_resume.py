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
