"""Training loop: every algorithm runs on ``profile=quick``; resume == straight; a non-finite loss
stops training and keeps the last good checkpoint; bad input gives one-line errors."""

from __future__ import annotations

import json

import pytest
import torch

from tests.helpers import compose, train_kwargs
from uwmarl.rl.checkpoint import CHECKPOINT, load_checkpoint
from uwmarl.rl.registry import ALGORITHMS, algorithm_spec, resolve_n_agents
from uwmarl.rl.train import train
from uwmarl.utils import ConfigError, TrainingDiverged, load_verified

algorithm_spec("masac")  # fills the registry
NAMES = sorted(ALGORITHMS)


@pytest.mark.parametrize("name", NAMES)
def test_every_algorithm_runs_two_quick_epochs(name, tmp_path):
    cfg = compose(f"algorithm={name}")
    row = train(**train_kwargs(cfg, tmp_path))
    hist = json.loads((tmp_path / "history.json").read_text())
    assert [r["epoch"] for r in hist] == [1, 2]
    assert row["updates"] > 0
    assert row["frames"] == 2 * cfg.train.num_envs * cfg.train.steps_per_epoch
    assert any(k.startswith("loss/") for k in row) and "eval/track_ratio" in row
    state = load_checkpoint(tmp_path / CHECKPOINT, algorithm=name)
    assert state["epoch"] == 2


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


def test_non_finite_loss_stops_and_keeps_last_good_checkpoint(tmp_path, monkeypatch):
    from uwmarl.rl import learner

    cfg = compose("train.epochs=3", "train.eval_every=0")
    real = learner.OffPolicyLearner.losses

    def poisoned(self, batch):
        out = real(self, batch)
        if self.frames > cfg.train.num_envs * cfg.train.steps_per_epoch:  # from epoch 2 on
            out["loss_qvalue"] = out["loss_qvalue"] * float("nan")
        return out

    monkeypatch.setattr(learner.OffPolicyLearner, "losses", poisoned)
    with pytest.raises(TrainingDiverged) as err:
        train(**train_kwargs(cfg, tmp_path))
    msg = str(err.value)
    assert "\n" not in msg and "loss/qvalue" in msg and "epoch 2" in msg and CHECKPOINT in msg
    assert load_checkpoint(tmp_path / CHECKPOINT)["epoch"] == 1


def test_bad_input_is_one_line_naming_the_key(tmp_path):
    with pytest.raises(ConfigError, match=r"algorithm.name='nope'"):
        algorithm_spec("nope")
    with pytest.raises(ConfigError, match=r"algorithm.n_agents=2: sac"):
        resolve_n_agents("sac", 2, 2)
    with pytest.raises(ConfigError, match=r"algorithm.batch_size=512 is larger than "
                                          r"algorithm.buffer_size=100"):  # fmt: skip
        train(**train_kwargs(compose("algorithm.batch_size=512", "algorithm.buffer_size=100"),
                             tmp_path))  # fmt: skip
    with pytest.raises(ConfigError, match=r"checkpoint not found: .*missing.pt"):
        train(**train_kwargs(compose(), tmp_path, resume=tmp_path / "missing.pt"))
    train(**train_kwargs(compose("train.epochs=1"), tmp_path / "m"))
    with pytest.raises(ConfigError, match=r"trained with algorithm=masac, not sac"):
        train(**train_kwargs(compose("algorithm=sac"), tmp_path / "s",
                             resume=tmp_path / "m" / CHECKPOINT))  # fmt: skip
    with pytest.raises(ConfigError, match=r"trained with env.obstacles_m giving 4, this run has 3"):
        train(**train_kwargs(compose("train.epochs=2",
                                   "env.obstacles_m=[[-20.0,10.0],[-10.0,-15.0],[0.0,10.0]]"),
                             tmp_path / "o", resume=tmp_path / "m" / CHECKPOINT))  # fmt: skip
    with pytest.raises(ConfigError, match=r"does not match this run .*hidden"):
        train(**train_kwargs(compose("algorithm.hidden=32"), tmp_path / "h",
                             resume=tmp_path / "m" / CHECKPOINT))  # fmt: skip
    with pytest.raises(ConfigError, match=r"trained with env.action_mode=direct, this run has "
                                          r"residual"):  # fmt: skip
        train(**train_kwargs(compose("train.epochs=2", "env.action_mode=residual"), tmp_path / "r",
                             resume=tmp_path / "m" / CHECKPOINT))  # fmt: skip
    with pytest.raises(ConfigError, match=r"train.warmup_policy=heuristic with "
                                          r"env.action_mode=residual"):  # fmt: skip
        train(**train_kwargs(compose("env.action_mode=residual", "train.warmup_policy=heuristic"),
                             tmp_path / "w"))  # fmt: skip


def test_heuristic_warmup_runs_and_is_off_policy_only(tmp_path):
    cfg = compose("train.epochs=1", "train.eval_every=0", "train.warmup_policy=heuristic",
                "algorithm.warmup_frames=200")  # fmt: skip
    train(**train_kwargs(cfg, tmp_path))
    state = load_checkpoint(tmp_path / CHECKPOINT)
    assert state["learner"]["counters"]["frames"] == 200
    with pytest.raises(ConfigError, match=r"train.warmup_policy=heuristic needs an off-policy"):
        train(**train_kwargs(compose("algorithm=ppo", "train.warmup_policy=heuristic"), tmp_path))


def test_registry_is_complete_on_import():
    """Importing the registry alone (a fresh interpreter, nothing primed) gives every algorithm
    that conf/algorithm/ offers."""
    import subprocess
    import sys
    from pathlib import Path

    code = "from uwmarl.rl.registry import ALGORITHMS; print(' '.join(sorted(ALGORITHMS)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    conf = Path(__file__).resolve().parents[2] / "conf" / "algorithm"
    assert out.stdout.split() == sorted(p.stem for p in conf.glob("*.yaml"))
