"""Training contracts: a non-finite loss stops training and keeps the last good checkpoint; bad
input gives one-line errors; the heuristic warm-up is off-policy only; a residual policy is
evaluated in its own action space."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import compose, to_object, train_kwargs
from uwmarl.rl.checkpoint import CHECKPOINT, load_checkpoint
from uwmarl.rl.registry import algorithm_spec, resolve_n_agents
from uwmarl.rl.train import train
from uwmarl.utils import ConfigError, TrainingDiverged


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


def test_a_checkpoint_predating_an_algorithm_key_resumes_at_its_default(tmp_path):
    """A checkpoint written before an ``algorithm.*`` key existed holds no value for it: it
    resumes when this run keeps the key's schema default (the behaviour it was trained with) and
    is refused, naming the key, when this run sets another value."""
    from uwmarl.utils.io import atomic_torch_save

    train(**train_kwargs(compose("train.epochs=1", "train.eval_every=0"), tmp_path / "m"))
    state = load_checkpoint(tmp_path / "m" / CHECKPOINT)
    assert state["algorithm"].pop("matmul_precision") == "highest"  # the schema default
    atomic_torch_save(state, tmp_path / "old" / CHECKPOINT)
    with pytest.raises(ConfigError, match=r"algorithm keys differ: \['matmul_precision'\]"):
        train(**train_kwargs(compose("train.epochs=2", "train.eval_every=0",
                                     "algorithm.matmul_precision=medium"),
                             tmp_path / "x", resume=tmp_path / "old" / CHECKPOINT))  # fmt: skip
    train(**train_kwargs(compose("train.epochs=2", "train.eval_every=0"), tmp_path / "r",
                         resume=tmp_path / "old" / CHECKPOINT))  # fmt: skip
    assert load_checkpoint(tmp_path / "r" / CHECKPOINT)["epoch"] == 2


def test_policy_snapshots_hold_the_epochs_policy_and_do_not_resume(tmp_path):
    """``train.snapshot_every=k``: every k-th epoch's policy is kept in ``snapshots/``, without
    optimisers or replay buffer; the last one acts exactly like the final checkpoint (same
    actions on the same observations) and resuming from one is a one-line error."""
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.keys import ACTION
    from uwmarl.rl.checkpoint import snapshot_path
    from uwmarl.rl.suite import checkpoint_policy_under_test

    cfg = compose("train.epochs=2", "train.eval_every=0", "train.snapshot_every=1")
    train(**train_kwargs(cfg, tmp_path / "m"))
    assert sorted(p.name for p in (tmp_path / "m" / "snapshots").glob("*.pt")) == [
        "epoch_0001.pt", "epoch_0002.pt"]
    snap = load_checkpoint(snapshot_path(tmp_path / "m", 2))
    full = load_checkpoint(tmp_path / "m" / CHECKPOINT)
    assert snap["epoch"] == full["epoch"] == 2
    assert "buffer" not in snap["learner"] and "optimisers" not in snap["learner"]
    size = snapshot_path(tmp_path / "m", 2).stat().st_size
    assert size < (tmp_path / "m" / CHECKPOINT).stat().st_size / 2
    env = AUVTrackingEnv(to_object(cfg.env), num_envs=4, seed=3)
    td = env.reset()
    acts = [checkpoint_policy_under_test(p).make(env)(td.clone()).get(ACTION)
            for p in (snapshot_path(tmp_path / "m", 2), tmp_path / "m" / CHECKPOINT)]
    assert torch.equal(acts[0], acts[1])
    first = checkpoint_policy_under_test(snapshot_path(tmp_path / "m", 1)).make(env)
    assert not torch.equal(first(td.clone()).get(ACTION), acts[1])
    with pytest.raises(ConfigError, match=r"epoch_0002.pt is a policy snapshot .*checkpoint.pt"):
        train(**train_kwargs(compose("train.epochs=3", "train.eval_every=0"), tmp_path / "r",
                             resume=snapshot_path(tmp_path / "m", 2)))  # fmt: skip


def test_heuristic_warmup_runs_and_is_off_policy_only(tmp_path):
    """``train.warmup_policy=heuristic`` (noise 0): every warm-up frame in the replay buffer holds
    the scripted tracker's action on its stored observation (uniform random warm-up does not);
    an on-policy algorithm refuses it."""
    from uwmarl.envs import AUVTrackingEnv, HeuristicTracker
    from uwmarl.keys import ACTION, OBS

    def warmup_rows(policy, out):
        cfg = compose("train.epochs=1", "train.eval_every=0", f"train.warmup_policy={policy}",
                      "train.warmup_noise=0.0", "algorithm.warmup_frames=200")  # fmt: skip
        kw = train_kwargs(cfg, out)
        train(**kw)
        state = load_checkpoint(out / CHECKPOINT)
        assert state["learner"]["counters"]["frames"] == 200  # the whole epoch is warm-up
        rows = state["learner"]["buffer"]["rows"]
        tracker = HeuristicTracker(AUVTrackingEnv(kw["env_cfg"], num_envs=1))
        return rows.get(ACTION), tracker.act(rows.get(OBS))

    stored, tracker = warmup_rows("heuristic", tmp_path / "h")
    assert stored.shape[0] == 200
    torch.testing.assert_close(stored, tracker, rtol=0, atol=1e-6)
    stored, tracker = warmup_rows("random", tmp_path / "r")
    assert (stored - tracker).abs().max() > 0.5
    with pytest.raises(ConfigError, match=r"train.warmup_policy=heuristic needs an off-policy"):
        train(**train_kwargs(compose("algorithm=ppo", "train.warmup_policy=heuristic"), tmp_path))


def test_residual_checkpoint_evaluates_in_its_own_action_space(tmp_path):
    """A policy trained with ``env.action_mode=residual`` outputs corrections: evaluation rebuilds
    the env in that mode from the checkpoint, whatever ``env.action_mode`` the caller passes, and
    the reference policies always act directly."""
    from uwmarl.config import to_object
    from uwmarl.rl.evaluate import eval_env_config
    from uwmarl.rl.suite import checkpoint_policy_under_test, policy_env

    cfg = compose("train.epochs=1", "env.action_mode=residual", "env.residual_scale=0.25")
    train(**train_kwargs(cfg, tmp_path))
    direct = to_object(compose().env)
    assert direct.action_mode == "direct"
    env = policy_env(checkpoint_policy_under_test(tmp_path / CHECKPOINT), direct, num_envs=2)
    assert env.config.action_mode == "residual" and env.config.residual_scale == 0.25
    ref = eval_env_config(to_object(cfg.env), n_agents=2)
    assert ref.action_mode == "direct"
