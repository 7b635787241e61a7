"""The dataset cache: keyed on every value that affects the data; a corrupt, mismatched or foreign
file is reported and regenerated, never used; an unwritable folder is a one-line error."""

import pytest

from tests.helpers import tensors_equal
from uwmarl.localization.dataset import load_split
from uwmarl.utils.errors import ConfigError


def test_cache_hit_change_and_corruption(cache_dir, capsys, make_spec):
    tiny_spec = make_spec
    spec = tiny_spec()
    a = load_split(spec, split="train", n=100, seed=0, cache_dir=cache_dir, progress=False)
    files = sorted(cache_dir.glob("*.pt"))
    assert len(files) == 1 and files[0].with_name(files[0].name + ".sha256").is_file()
    b = load_split(spec, split="train", n=100, seed=0, cache_dir=cache_dir, progress=False)
    assert tensors_equal(a, b)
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
    assert tensors_equal(a, c)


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
    assert tensors_equal(a, b)


def test_cache_of_the_wrong_object_or_unwritable_dir(cache_dir, capsys, make_spec, tmp_path):
    """A cache file that holds another object is reported and regenerated; a cache folder that
    cannot be created is a one-line error naming data.cache_dir."""
    from uwmarl.utils.io import atomic_torch_save

    spec = make_spec()
    a = load_split(spec, split="test", n=30, seed=0, cache_dir=cache_dir, progress=False)
    (path,) = cache_dir.glob("*.pt")
    atomic_torch_save([1, 2, 3], path)  # valid checksum, wrong content
    b = load_split(spec, split="test", n=30, seed=0, cache_dir=cache_dir, progress=False)
    assert "not a uwmarl file" in capsys.readouterr().err and tensors_equal(a, b)
    blocker = tmp_path / "file"
    blocker.write_text("x")  # a file where the cache folder should be
    with pytest.raises(ConfigError, match=r"data.cache_dir=.*cannot write") as exc:
        load_split(spec, split="test", n=30, seed=0, cache_dir=blocker / "sub", progress=False)
    assert "\n" not in str(exc.value)
