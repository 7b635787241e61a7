"""Localizer training is seeded: two runs match exactly; fresh positions per epoch are new and
reproducible."""

import json

import torch

from tests.helpers import train_small_localizer as _train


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
