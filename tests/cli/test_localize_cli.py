"""``uwmarl-localize``: eval on a tiny checkpoint, figures, and one-line errors for bad input."""

import json
from dataclasses import dataclass

import pytest

from tests.helpers import run_main
from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.experiment import EvalOptions, train_run
from uwmarl.localization.models import model_kwargs

TINY = [
    "data.site_m=[-200.0,200.0,-200.0,200.0]", "data.sensors_per_line=8", "data.n_train=300",
    "data.n_val=100", "data.n_test=100", "localizer.n_inversion=3", "localizer.n_crlb=10",
]


@dataclass
class Result:
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def localize(monkeypatch, capsys, tmp_path):
    """``uwmarl-localize`` in-process (its ``main``, as the console script calls it): the exit
    code, stdout and stderr a user sees (``tests/cli/test_bad_input.py`` runs the entry points
    as processes)."""
    from uwmarl.cli.localize import main

    def go(args, check=True):
        code, out, err = run_main(monkeypatch, capsys, main, *args,
                                  f"data.cache_dir={tmp_path / 'cache'}",
                                  f"hydra.run.dir={tmp_path / 'run'}")  # fmt: skip
        if check:
            assert code == 0, err[-2000:]
        return Result(code, out, err)

    return go


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory, make_plan):
    out = tmp_path_factory.mktemp("train")
    cfg = LocalizerConfig(channels=[8] * 5, hidden=[32])
    train_run(make_plan(None, n_train=300, n_val=100, n_test=100), name="cnn",
              model_kwargs=model_kwargs("cnn", cfg), epochs=2, batch_size=64, lr=3e-3,
              adam_eps=1e-8, lr_schedule="cosine", weight_decay=0.0,
              evaluation=EvalOptions(eval_batch_size=256, n_inversion=0, n_crlb=0), seed=0,
              out_dir=out, progress=False)
    return out / "checkpoints" / "best.pt"


def test_eval_on_a_tiny_checkpoint_writes_flat_metrics(checkpoint, tmp_path, localize):
    out = localize(["mode=eval", f"checkpoint={checkpoint}", "data.noise_eta=0.2", "data.seed=5",
                    *TINY])
    run = tmp_path / "run"
    assert out.stdout.strip().splitlines()[-1] == str(run)  # the run folder is printed last
    m = json.loads((run / "metrics.json").read_text())
    for k in ("test/accuracy", "test/top5_accuracy", "test/err_centre_median_m",
              "test/err_mean_p90_m", "test/err_mean_rmse_m", "test/crlb_ratio_mean",
              "time/latency_b1_ms", "inversion/err_median_m", "inversion/time_per_sample_s"):
        assert isinstance(m[k], float), k
    assert m["localizer"] == "cnn" and all(not isinstance(v, dict) for v in m.values())


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["mode=eval", "checkpoint=/nonexistent/best.pt"], "checkpoint not found: /nonexistent"),
        (["mode=eval"], "mode=eval needs checkpoint=PATH"),
        (["mode=eval", "CKPT", "localizer=elman"], "holds a 'cnn' model, localizer is 'elman'"),
        (["mode=eval", "CKPT", "data.representation=complex"], "expects inputs (9, 1, 8)"),
        (["mode=eval", "CKPT", "data.cell_m=50"], "label grid"),
        (["localizer.name=resnet"], "unknown localizer 'resnet'"),
        (["data.cell_m=150"], "does not tile"),
        (["mode=predict"], "unknown mode 'predict'"),
    ],
)
def test_bad_input_is_one_line_naming_the_key_or_file(args, match, checkpoint, localize):
    args = [f"checkpoint={checkpoint}" if a == "CKPT" else a for a in args]
    out = localize([*args, *TINY], check=False)
    assert out.returncode == 2, out.stderr[-2000:]
    err = out.stderr.strip()
    assert err.startswith("error: ") and "\n" not in err and match in err, err


def test_corrupt_checkpoint_is_refused(checkpoint, tmp_path, localize):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(checkpoint.read_bytes()[:-10])
    (tmp_path / "bad.pt.sha256").write_text(
        (checkpoint.parent / "best.pt.sha256").read_text())
    out = localize(["mode=eval", f"checkpoint={bad}", *TINY], check=False)
    assert out.returncode == 2 and "corrupt" in out.stderr


def test_figures_from_run_folders(checkpoint, tmp_path, localize):
    out = localize(["mode=figures", f"runs={checkpoint.parent.parent}"])
    run = tmp_path / "run"
    assert (run / "accuracy.png").stat().st_size > 1000 and (run / "loss.png").is_file()
    assert out.stdout.strip().splitlines()[-1] == str(run)
    out = localize(["mode=figures", f"runs={tmp_path / 'nothing'}"], check=False)
    assert out.returncode == 2 and "runs folder not found" in out.stderr


def test_eval_refuses_another_earth_model_unless_allowed(checkpoint, localize):
    """A localizer trained in 50 m of water is refused on 20 m data (naming the physics key),
    and runs there with the explicit override."""
    out = localize(["mode=eval", f"checkpoint={checkpoint}", "physics=shallow20m", *TINY],
                   check=False)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and "physics.depth_m" in lines[0], out.stderr
    localize(["mode=eval", f"checkpoint={checkpoint}", "physics=shallow20m",
              "localizer.allow_physics_mismatch=true", *TINY])
