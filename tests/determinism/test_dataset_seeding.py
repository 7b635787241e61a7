"""Datasets are a pure function of the spec, the split and the seed."""

import torch

from tests.helpers import tensors_equal
from uwmarl.localization.dataset import generate_split


def test_same_seed_same_tensors_and_splits_differ(make_spec):
    tiny_spec = make_spec
    spec = tiny_spec(heading_range_rad=(0.0, 1.0), moment_range_am=(0.5, 2.0))
    a = generate_split(spec, split="train", n=200, seed=3, progress=False)
    b = generate_split(spec, split="train", n=200, seed=3, progress=False)
    assert tensors_equal(a, b)
    c = generate_split(spec, split="val", n=200, seed=3, progress=False)
    d = generate_split(spec, split="train", n=200, seed=4, progress=False)
    assert not torch.equal(a["xy"], c["xy"]) and not torch.equal(a["xy"], d["xy"])
    assert a["field"].shape == (200, 8, 3) and a["field"].dtype == torch.complex64
    assert a["xy"].dtype == torch.float64 and a["label"].dtype == torch.int64
    assert 0.5 <= float(a["moment"].min()) and float(a["moment"].max()) <= 2.0
