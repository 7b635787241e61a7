"""Datasets: eq 16 noise statistics, cell-centre sampling, nuisance earth models."""

import math

import pytest
import torch

from uwmarl.localization.dataset import generate_split, noisy_field
from uwmarl.utils.errors import ConfigError


def test_noise_is_seeded_and_follows_eq_16(make_spec):
    tiny_spec = make_spec
    clean = generate_split(tiny_spec(), split="test", n=300, seed=0, progress=False)["field"]
    n1 = noisy_field(clean, eta=0.1, floor_v_per_m=0.0, seed=5)
    assert torch.equal(n1, noisy_field(clean, eta=0.1, floor_v_per_m=0.0, seed=5))
    assert not torch.equal(n1, noisy_field(clean, eta=0.1, floor_v_per_m=0.0, seed=6))
    c = clean.to(torch.complex128)
    rel = (n1.real - c.real) / c.real
    assert float(rel.abs().max()) <= 0.1 + 1e-6  # |G| <= A * eta
    assert abs(float(rel.std()) - 0.1 / math.sqrt(3)) < 0.003  # U[-1, 1] * eta
    torch.testing.assert_close(noisy_field(clean, eta=0.0, floor_v_per_m=0.0, seed=1), c)
    with pytest.raises(ConfigError, match="data.noise_eta"):
        noisy_field(clean, eta=-0.1, floor_v_per_m=0.0, seed=1)


def test_centres_sampling_puts_every_target_on_a_cell_centre(make_spec):
    tiny_spec = make_spec
    spec = tiny_spec(sampling="centres")
    s = generate_split(spec, split="train", n=64, seed=0, progress=False)
    torch.testing.assert_close(s["xy"], spec.grid().centres()[s["label"]])
    assert torch.bincount(s["label"], minlength=16).tolist() == [4] * 16  # balanced


def test_nuisance_earth_models_are_used_and_validated(make_spec):
    tiny_spec = make_spec
    spec = tiny_spec(seabed_conductivity_range_s_per_m=(0.1, 1.0), water_depth_range_m=(40, 60),
                     n_nuisance_models=3)
    s = generate_split(spec, split="train", n=90, seed=0, progress=False)
    models = spec.earth_models(0, "train")
    assert len(models) == 3 and len(set(models)) == 3
    assert set(s["earth"].tolist()) == {0, 1, 2}
    # the source depth is a nuisance of its own, drawn inside the water column
    spec = tiny_spec(source_depth_range_m=(2.0, 30.0), n_nuisance_models=4)
    models = spec.earth_models(0, "train")
    src = [m[2] for m in models]
    assert len(set(src)) == 4 and all(2.0 <= v <= 30.0 for v in src)
    assert all(m[0] == spec.depth_m and m[1] == spec.conductivity_s_per_m for m in models)
    s = generate_split(spec, split="train", n=40, seed=0, progress=False)
    nominal = generate_split(tiny_spec(), split="train", n=40, seed=0, progress=False)
    torch.testing.assert_close(s["xy"], nominal["xy"])  # same positions, other source depths
    moved = (torch.tensor([src[k] for k in s["earth"].tolist()]) - spec.source_depth_m).abs() > 1
    assert moved.any()
    assert not torch.allclose(s["field"][moved], nominal["field"][moved])
    # datasets made without the option keep their cache keys
    assert "source_depth_range_m" not in tiny_spec().cache_params("train", 4, 0)
    with pytest.raises(ConfigError, match="data.source_depth_range_m"):
        tiny_spec(source_depth_range_m=(5.0, 80.0)).validate()
    with pytest.raises(ConfigError, match="data.sampling"):
        tiny_spec(sampling="grid").validate()
    with pytest.raises(ConfigError, match="physics.source_depth_m"):
        tiny_spec(source_depth_m=60.0).validate()
