"""Datasets: determinism, independent splits, cache keyed on every value, corrupt-cache handling,
noise statistics, input representations."""

import math

import pytest
import torch

from uwmarl.localization.dataset import generate_split, load_split, noisy_field
from uwmarl.localization.features import REPRESENTATIONS, make_features
from uwmarl.utils.errors import ConfigError


def _equal(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_same_seed_same_tensors_and_splits_differ(make_spec):
    tiny_spec = make_spec
    spec = tiny_spec(heading_range_rad=(0.0, 1.0), moment_range_am=(0.5, 2.0))
    a = generate_split(spec, split="train", n=200, seed=3, progress=False)
    b = generate_split(spec, split="train", n=200, seed=3, progress=False)
    assert _equal(a, b)
    c = generate_split(spec, split="val", n=200, seed=3, progress=False)
    d = generate_split(spec, split="train", n=200, seed=4, progress=False)
    assert not torch.equal(a["xy"], c["xy"]) and not torch.equal(a["xy"], d["xy"])
    assert a["field"].shape == (200, 8, 3) and a["field"].dtype == torch.complex64
    assert a["xy"].dtype == torch.float64 and a["label"].dtype == torch.int64
    assert 0.5 <= float(a["moment"].min()) and float(a["moment"].max()) <= 2.0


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


def test_cache_hit_change_and_corruption(cache_dir, capsys, make_spec):
    tiny_spec = make_spec
    spec = tiny_spec()
    a = load_split(spec, split="train", n=100, seed=0, cache_dir=cache_dir, progress=False)
    files = sorted(cache_dir.glob("*.pt"))
    assert len(files) == 1 and files[0].with_name(files[0].name + ".sha256").is_file()
    b = load_split(spec, split="train", n=100, seed=0, cache_dir=cache_dir, progress=False)
    assert _equal(a, b)
    # any value that affects the data gives another file
    for changed in (tiny_spec(freq_hz=3.0), tiny_spec(conductivity_s_per_m=(1e-8, 3.33, 0.5)),
                    tiny_spec(sensors_per_line=6), tiny_spec(cell_m=50.0)):
        load_split(changed, split="train", n=100, seed=0, cache_dir=cache_dir, progress=False)
    load_split(spec, split="train", n=101, seed=0, cache_dir=cache_dir, progress=False)
    load_split(spec, split="train", n=100, seed=1, cache_dir=cache_dir, progress=False)
    assert len(list(cache_dir.glob("*.pt"))) == 7
    # a corrupt file is detected, reported and regenerated, never used
    data = bytearray(files[0].read_bytes())
    data[len(data) // 2] ^= 0xFF
    files[0].write_bytes(bytes(data))
    c = load_split(spec, split="train", n=100, seed=0, cache_dir=cache_dir, progress=False)
    assert "corrupt" in capsys.readouterr().err
    assert _equal(a, c)


def test_cache_with_other_parameters_is_regenerated(cache_dir, capsys, make_spec):
    tiny_spec = make_spec
    from uwmarl.utils.io import atomic_torch_save, load_verified

    spec = tiny_spec()
    a = load_split(spec, split="val", n=50, seed=0, cache_dir=cache_dir, progress=False)
    (path,) = cache_dir.glob("*.pt")
    payload = load_verified(path)
    payload["params"]["freq_hz"] = 1.0  # a valid file whose recorded parameters do not match
    payload["data"]["xy"] = payload["data"]["xy"] + 1.0
    atomic_torch_save(payload, path)
    b = load_split(spec, split="val", n=50, seed=0, cache_dir=cache_dir, progress=False)
    assert "other parameters" in capsys.readouterr().err
    assert _equal(a, b)


@pytest.mark.parametrize("rep", sorted(REPRESENTATIONS))
def test_representations_are_finite_images(rep, make_plan):
    tiny_plan = make_plan
    plan = tiny_plan(None, representation=rep, n_lines=2, sensors_per_line=4)
    clean = generate_split(plan.spec, split="test", n=20, seed=0, progress=False)
    x = make_features(plan.noisy(clean, "test"), representation=rep, n_lines=2,
                      sensors_per_line=4)
    assert x.shape == (20, REPRESENTATIONS[rep][0], 2, 4) and x.dtype == torch.float32
    assert torch.isfinite(x).all()
    # moment is a pure scale: log-amplitudes shift by ln(m), everything else is unchanged
    if rep == "logamp_phase":
        f = clean["field"].to(torch.complex128)
        y = make_features(2.0 * f, representation=rep, n_lines=2, sensors_per_line=4)
        x0 = make_features(f, representation=rep, n_lines=2, sensors_per_line=4)
        torch.testing.assert_close(y[:, :3] - x0[:, :3], torch.full_like(x0[:, :3], math.log(2)))
        torch.testing.assert_close(y[:, 3:], x0[:, 3:])


def test_nuisance_earth_models_are_used_and_validated(make_spec):
    tiny_spec = make_spec
    spec = tiny_spec(seabed_conductivity_range_s_per_m=(0.1, 1.0), water_depth_range_m=(40, 60),
                     n_nuisance_models=3)
    s = generate_split(spec, split="train", n=90, seed=0, progress=False)
    models = spec.earth_models(0, "train")
    assert len(models) == 3 and len(set(models)) == 3
    assert set(s["earth"].tolist()) == {0, 1, 2}
    with pytest.raises(ConfigError, match="data.sampling"):
        tiny_spec(sampling="grid").validate()
    with pytest.raises(ConfigError, match="physics.source_depth_m"):
        tiny_spec(source_depth_m=60.0).validate()


def test_cache_of_the_wrong_object_or_unwritable_dir(cache_dir, capsys, make_spec, tmp_path):
    """A cache file that holds another object is reported and regenerated; a cache folder that
    cannot be created is a one-line error naming data.cache_dir."""
    from uwmarl.utils.io import atomic_torch_save

    spec = make_spec()
    a = load_split(spec, split="test", n=30, seed=0, cache_dir=cache_dir, progress=False)
    (path,) = cache_dir.glob("*.pt")
    atomic_torch_save([1, 2, 3], path)  # valid checksum, wrong content
    b = load_split(spec, split="test", n=30, seed=0, cache_dir=cache_dir, progress=False)
    assert "not a uwmarl file" in capsys.readouterr().err and _equal(a, b)
    blocker = tmp_path / "file"
    blocker.write_text("x")  # a file where the cache folder should be
    with pytest.raises(ConfigError, match=r"data.cache_dir=.*cannot write") as exc:
        load_split(spec, split="test", n=30, seed=0, cache_dir=blocker / "sub", progress=False)
    assert "\n" not in str(exc.value)
