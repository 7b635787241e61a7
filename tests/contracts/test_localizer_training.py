"""The localizer training loop logs, checkpoints and restores: the reloaded best checkpoint gives
the accuracy the run reported."""

import json

import pytest

from tests.helpers import train_small_localizer as _train
from uwmarl.localization.experiment import load_localizer
from uwmarl.utils.io import load_verified


def test_logs_checkpoints_and_restore(make_plan, tmp_path):
    plan = make_plan(None, n_train=400, n_val=100, n_test=100)
    m = _train(plan, "cnn", tmp_path, epochs=3)
    hist = json.loads((tmp_path / "history.json").read_text())
    assert [h["epoch"] for h in hist] == [1, 2, 3]
    assert {"train/loss", "val/accuracy", "train/lr", "time/epoch_s"} <= hist[0].keys()
    assert hist[-1]["train/lr"] < hist[0]["train/lr"]  # cosine schedule
    assert list((tmp_path / "tb").glob("events.out.tfevents.*"))
    best = load_verified(tmp_path / "checkpoints" / "best.pt")
    last = load_verified(tmp_path / "checkpoints" / "last.pt")
    assert last["epoch"] == 3 and best["val_accuracy"] == max(h["val/accuracy"] for h in hist)
    assert m["train/best_epoch"] == best["epoch"]
    # a reloaded checkpoint gives the same logits as the model that was saved
    model = load_localizer(str(tmp_path / "checkpoints" / "best.pt"), plan, name="cnn")
    from uwmarl.localization.evaluate import predict_logits

    clean = plan.split("test", progress=False)
    x = plan.inputs(plan.noisy(clean, "test"))
    acc = float((predict_logits(model, x).argmax(-1) == clean["label"]).double().mean())
    assert acc == pytest.approx(m["test/accuracy"])
