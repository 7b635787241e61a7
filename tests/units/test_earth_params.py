"""The earth-parameter records (``uwmarl.localization.earth``) that data, refinement, bound and
metrics share: each names keys that exist, reads and replaces its own entry of an earth model and
nothing else, and agrees with the models the data draw."""

from __future__ import annotations

import math
from dataclasses import fields

import pytest

from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.dataset import DatasetSpec
from uwmarl.localization.earth import EARTH_PARAMS, with_earth
from uwmarl.localization.experiment import _true_earth, nominal_earth, unknown_earth

MODEL = ((0.0, 50.0, 300.0), (1e-8, 3.33, 1.0, 0.5), 5.0)
RANGES = {"seabed_conductivity_range_s_per_m": (0.4, 2.5), "water_depth_range_m": (44.0, 56.0),
          "source_depth_range_m": (2.0, 20.0)}  # fmt: skip


def test_every_record_names_existing_config_and_data_keys():
    loc = {f.name for f in fields(LocalizerConfig)}
    data = {f.name for f in fields(DatasetSpec)}
    for p in EARTH_PARAMS.values():
        assert f"refine_{p.refine}_nodes" in loc and p.range_key in loc, p.name
        assert p.data_range in data, p.name
        assert p.step > 0


@pytest.mark.parametrize("name", list(EARTH_PARAMS))
def test_put_replaces_its_own_entry_only(name):
    p = EARTH_PARAMS[name]
    v = p.get(MODEL) + (0.3 if p.log else 1.5)
    new = p.put(MODEL, v)
    assert p.get(new) == pytest.approx(v, rel=1e-12)
    for q in EARTH_PARAMS.values():
        if q is not p:
            assert q.get(new) == q.get(MODEL)
    changed = [i for i in range(3) if new[i] != MODEL[i]]
    assert len(changed) == 1  # one slot of the model, the rest untouched
    assert with_earth(MODEL, {name: v}) == new
    assert with_earth(MODEL, {}) == MODEL


def test_unknown_earth_is_what_the_data_randomise(make_plan):
    plan = make_plan(None)
    assert unknown_earth(plan) == ({}, {})
    for key, rng in RANGES.items():
        plan = make_plan(None, **{key: rng})
        nominal, steps = unknown_earth(plan)
        (p,) = [p for p in EARTH_PARAMS.values() if p.data_range == key]
        assert set(nominal) == set(steps) == {p.name}
        assert nominal[p.name] == p.get(nominal_earth(plan)) and steps[p.name] == p.step
    plan = make_plan(None, **RANGES)
    assert list(unknown_earth(plan)[0]) == list(EARTH_PARAMS)


def test_true_earth_reads_each_sample_model(make_plan):
    import torch

    plan = make_plan(None, n_nuisance_models=4, **RANGES)
    models = plan.spec.earth_models(plan.seed, "test")
    idx = torch.tensor([3, 0, 2, 2, 1])
    true = _true_earth(plan, {"earth": idx})
    for i, k in enumerate(idx.tolist()):
        depth, cond, src = models[k]
        assert true["water_depth_m"][i] == depth[1] and true["source_depth_m"][i] == src
        assert true["log_seabed_s_per_m"][i] == pytest.approx(math.log(cond[2]), rel=1e-15)
