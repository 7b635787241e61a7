"""The ``device`` key: one resolver, one value per run passed down from the entry point, every
tensor of a run on it, and bad values refused before any work."""

from __future__ import annotations

import json

import pytest
import torch

import uwmarl.cli.pipeline  # noqa: F401 - registers the pipeline schema
from tests.helpers import compose as quick
from tests.helpers import run_main, train_kwargs
from uwmarl.rl.checkpoint import CHECKPOINT, load_checkpoint
from uwmarl.rl.train import train
from uwmarl.utils import ConfigError
from uwmarl.utils.device import resolve_device, rng_state, set_rng_state

needs_cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")


def _tensors(obj, prefix=""):
    """Every tensor of a nested checkpoint payload, by path (TensorDict storages included)."""
    if isinstance(obj, torch.Tensor):
        yield prefix, obj
    elif isinstance(obj, dict) or hasattr(obj, "items"):
        for k, v in obj.items():
            yield from _tensors(v, f"{prefix}/{k}")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _tensors(v, f"{prefix}/{i}")


def _raw(path):
    """A checkpoint as saved: no map_location, every tensor where it was when written."""
    return torch.load(path, weights_only=False)


# ------------------------------------------------------------------------------ resolve_device


def test_resolve_cpu_and_auto(monkeypatch):
    assert resolve_device("cpu") == torch.device("cpu")
    assert resolve_device(torch.device("cpu")) == torch.device("cpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("auto") == torch.device("cpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve_device("auto") == torch.device("cuda")


@pytest.mark.parametrize("bad", ["gpu", "CUDA", "cuda:x", "cuda0", "", "1"])
def test_unknown_device_is_one_line_naming_the_key(bad):
    with pytest.raises(ConfigError) as exc:
        resolve_device(bad)
    assert str(exc.value) == f"device={bad}: must be cpu, cuda, cuda:N or auto"


@pytest.mark.parametrize("name", ["cuda", "cuda:0", "cuda:3"])
def test_cuda_without_cuda_is_refused(monkeypatch, name):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(ConfigError) as exc:
        resolve_device(name)
    assert str(exc.value) == (f"device={name}: CUDA is not available on this machine; "
                              "use device=cpu or device=auto")  # fmt: skip


def test_cpu_rng_state_is_the_torch_state_alone():
    state = rng_state("cpu")
    assert set(state) == {"torch"}  # CPU checkpoints keep their format
    a = torch.rand(3)
    set_rng_state(state, "cpu")
    assert torch.equal(torch.rand(3), a)


# ------------------------------------------------------------------------------ CPU path


def test_training_on_explicit_cpu_keeps_everything_there_and_matches_the_default(tmp_path):
    cfg = quick("train.epochs=1")
    row = train(**train_kwargs(cfg, tmp_path / "cpu", device="cpu"))
    assert row["updates"] > 0 and "eval/track_ratio" in row
    state = _raw(tmp_path / "cpu" / CHECKPOINT)
    tensors = dict(_tensors({"learner": state["learner"], "rng": state["rng"]}))
    assert any("/buffer/" in k for k in tensors) and any("/optimisers/" in k for k in tensors)
    off = {k: t.device for k, t in tensors.items() if t.device != torch.device("cpu")}
    assert not off, off
    assert set(state["rng"]) == {"torch"}
    # the same run without the argument (the default, "cpu") ends in the same state, bit for bit
    train(**train_kwargs(cfg, tmp_path / "default"))
    default = _raw(tmp_path / "default" / CHECKPOINT)
    other = dict(_tensors({"learner": default["learner"], "rng": default["rng"]}))
    assert other.keys() == tensors.keys()
    assert all(torch.equal(other[k], t) for k, t in tensors.items())
    loaded = load_checkpoint(tmp_path / "cpu" / CHECKPOINT, device=torch.device("cpu"))
    assert all(t.device.type == "cpu" for _, t in _tensors(loaded["learner"]))


# ------------------------------------------------------------------------------ entry points


T, E, L, P, F = "uwmarl_train", "uwmarl_eval", "uwmarl_localize", "uwmarl_pipeline", "config"


def _mains():
    from uwmarl.cli import eval as ev
    from uwmarl.cli import field, localize, pipeline
    from uwmarl.cli import train as tr

    return {"train": tr.main, "eval": ev.main, "localize": localize.main,
            "pipeline": pipeline.main, "field": field.main}  # fmt: skip


@pytest.mark.parametrize("cli", ["train", "eval", "localize", "pipeline", "field"])
def test_bad_device_on_a_cli_exits_2_with_one_line(cli, tmp_path, monkeypatch, capsys):
    code, _, err = run_main(monkeypatch, capsys, _mains()[cli], "profile=quick", "device=gpu",
                            f"hydra.run.dir={tmp_path}/run")  # fmt: skip
    lines = err.strip().splitlines()
    assert code == 2 and lines == ["error: device=gpu: must be cpu, cuda, cuda:N or auto"], err
    assert not (tmp_path / "run").exists()  # refused before any work


def test_cuda_on_a_machine_without_it_exits_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    code, _, err = run_main(monkeypatch, capsys, _mains()["train"], "profile=quick",
                            "device=cuda", f"hydra.run.dir={tmp_path}/run")  # fmt: skip
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "device=cuda: CUDA is not available" in lines[0]


def _spy(seen, result):
    def fn(*args, **kwargs):
        seen.append(kwargs["device"])
        return result

    return fn


@pytest.mark.parametrize("cli", ["train", "eval", "localize", "pipeline"])
def test_each_entry_point_passes_the_resolved_device(cli, tmp_path, monkeypatch, capsys):
    """``device=auto`` becomes one torch.device at the entry point, handed to the library."""
    import uwmarl.cli.eval as ev
    import uwmarl.cli.train as tr
    import uwmarl.fusion.pipeline as fp
    import uwmarl.localization.experiment as ex

    seen: list = []
    row = {"epoch": 1, "frames": 1, "updates": 1}
    metrics = {"policy": "heuristic", "episodes": 1.0, "team_reward": 0.0, "track_ratio": 0.0,
               "track_ratio_all": 0.0, "collisions": 0.0}  # fmt: skip
    target = {"train": (tr, "train_run", row), "eval": (ev, "evaluate_report", metrics),
              "localize": (ex, "train_from_config", {}), "pipeline": (fp, "run_fusion", {})}[cli]
    monkeypatch.setattr(target[0], target[1], _spy(seen, target[2]))
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    extra = ["policy=heuristic"] if cli == "eval" else []
    code, _, err = run_main(monkeypatch, capsys, _mains()[cli], "profile=quick", "device=auto",
                            f"hydra.run.dir={tmp_path}/run", *extra)  # fmt: skip
    assert code == 0, err
    assert seen == [torch.device("cpu")]


def test_field_profile_on_cpu(tmp_path, monkeypatch, capsys):
    code, _, err = run_main(monkeypatch, capsys, _mains()["field"], "device=cpu",
                            "field.n_sources=4", "field.plot=false",
                            f"hydra.run.dir={tmp_path}/run")  # fmt: skip
    assert code == 0, err
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["n_sources"] == 4 and m["fast_vs_exact_max_rel_err"] < 1e-2


# ------------------------------------------------------------------------------ CUDA


@needs_cuda
def test_training_and_a_localizer_epoch_on_cuda(tmp_path):
    from tests.localization.conftest import tiny_plan
    from uwmarl.localization.checkpoint import read_localizer
    from uwmarl.localization.config import LocalizerConfig
    from uwmarl.localization.experiment import EvalOptions, train_run
    from uwmarl.localization.models import model_kwargs
    from uwmarl.rl.suite import checkpoint_policy_under_test, policy_env

    cuda = resolve_device("cuda")
    cfg = quick("train.epochs=1")
    row = train(**train_kwargs(cfg, tmp_path / "rl", device=cuda))
    assert row["updates"] > 0 and row["eval/track_ratio"] == row["eval/track_ratio"]
    state = _raw(tmp_path / "rl" / CHECKPOINT)
    learner = dict(_tensors(state["learner"]))
    assert any(t.is_cuda for t in learner.values())
    assert all(t.is_cuda for k, t in learner.items() if "/loss/" in k)
    assert "cuda" in state["rng"]
    # written on CUDA, read on the CPU (and the actor runs there)
    pol = checkpoint_policy_under_test(tmp_path / "rl" / CHECKPOINT, device="cpu")
    env = policy_env(pol, cfg_env(cfg), 2)
    out = pol.make(env)(env.reset())
    assert out.get(("agents", "action")).device.type == "cpu"

    plan = tiny_plan(None, n_train=200, n_val=50, n_test=50)
    loc = LocalizerConfig(name="cnn", channels=[8, 8, 8, 8, 8], hidden=[16])
    m = train_run(plan, name="cnn", model_kwargs=model_kwargs("cnn", loc), epochs=1,
                  batch_size=64, lr=1e-3, adam_eps=1e-8, lr_schedule="constant",
                  weight_decay=0.0, seed=0,
                  evaluation=EvalOptions(eval_batch_size=64, n_inversion=0, n_crlb=0),
                  out_dir=tmp_path / "loc", progress=False, device=cuda)  # fmt: skip
    assert 0.0 <= m["test/accuracy"] <= 1.0
    ckpt, model = read_localizer(tmp_path / "loc" / "checkpoints" / "best.pt", device="cpu")
    assert all(p.device.type == "cpu" for p in model.parameters())


def cfg_env(cfg):
    from uwmarl.config import to_object

    return to_object(cfg.env)
