"""The training loop learns, logs, checkpoints; every registered model trains on the same data."""

import json

import pytest
import torch

from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.experiment import load_localizer, train_run
from uwmarl.localization.models import MODELS, model_kwargs
from uwmarl.utils.io import load_verified

SMALL = {
    "cnn": LocalizerConfig(name="cnn", channels=[16, 16, 32, 32, 32], hidden=[64]),
    "elman": LocalizerConfig(name="elman", rnn_hidden=64, hidden=[64]),
    "bp": LocalizerConfig(name="bp", hidden=[64, 64], activation="tanh"),
}


def _train(plan, name, out_dir, epochs=12):
    cfg = SMALL[name]
    return train_run(
        plan, name=name, model_kwargs=model_kwargs(name, cfg), epochs=epochs, batch_size=64,
        lr=3e-3, adam_eps=1e-8, lr_schedule="cosine", weight_decay=0.0, eval_batch_size=512,
        n_inversion=5, n_crlb=20, seed=0, out_dir=out_dir, progress=False,
    )


@pytest.mark.parametrize("name", sorted(MODELS))
def test_quick_train_beats_chance_by_a_wide_margin(name, make_plan, tmp_path):
    # 16 cells: chance is 6 %; the field makes the cell easy to tell at 10 % noise
    torch.set_num_threads(1)
    m = _train(make_plan(None), name, tmp_path)
    assert m["test/accuracy"] > 0.6, m["test/accuracy"]
    assert m["test/err_mean_median_m"] < 60.0
    for k in ("test/top5_accuracy", "crlb/rmse_m", "inversion/err_median_m",
              "time/latency_b1_ms", "test/crlb_ratio_mean", "inversion/crlb_ratio"):
        assert k in m and m[k] == m[k]  # present and not NaN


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


def test_two_seeded_runs_match_exactly(make_plan, tmp_path):
    torch.set_num_threads(1)
    plan = make_plan(None, n_train=300, n_val=100, n_test=100)
    a = _train(plan, "bp", tmp_path / "a", epochs=2)
    b = _train(plan, "bp", tmp_path / "b", epochs=2)
    ha = json.loads((tmp_path / "a" / "history.json").read_text())
    hb = json.loads((tmp_path / "b" / "history.json").read_text())
    assert [h["train/loss"] for h in ha] == [h["train/loss"] for h in hb]
    assert a["test/accuracy"] == b["test/accuracy"]


def test_fresh_positions_per_epoch_are_new_and_reproducible(make_plan, tmp_path, monkeypatch):
    plan = make_plan(None, n_train=200, n_val=50, n_test=50, resample_positions=True)
    first = plan.split("train", progress=False)
    e2, e2_again, e3 = plan.fresh_train(2), plan.fresh_train(2), plan.fresh_train(3)
    assert torch.equal(e2["xy"], e2_again["xy"]) and torch.equal(e2["field"], e2_again["field"])
    assert not torch.equal(e2["xy"], first["xy"]) and not torch.equal(e2["xy"], e3["xy"])
    assert e2["xy"].shape == first["xy"].shape
    # the labels follow the fresh positions
    assert torch.equal(e2["label"], plan.spec.grid().index(e2["xy"]))
    # a run draws one fresh set for every epoch after the first
    from uwmarl.localization.experiment import DataPlan

    drawn = []
    real = DataPlan.fresh_train

    def spy(self, epoch, **kw):
        drawn.append(epoch)
        return real(self, epoch, **kw)

    monkeypatch.setattr(DataPlan, "fresh_train", spy)
    _train(plan, "bp", tmp_path, epochs=3)
    assert drawn == [2, 3]
