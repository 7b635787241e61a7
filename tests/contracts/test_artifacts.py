"""Artefacts know what they are: loading the wrong kind or an unknown version is a one-line error
naming the file, what it is and what was expected; interrupted writes leave nothing behind."""

from __future__ import annotations

import os

import pytest

from uwmarl.utils import ConfigError, atomic_torch_save
from uwmarl.utils.io import KINDS, atomic_write_bytes, load_artifact, stamp


@pytest.fixture
def files(tmp_path):
    out = {}
    for kind in KINDS:
        out[kind] = tmp_path / f"{kind}.pt"
        atomic_torch_save(stamp({"payload": 1}, kind), out[kind])
    out["other"] = tmp_path / "other.pt"
    atomic_torch_save([1, 2, 3], out["other"])
    return out


def test_each_loader_refuses_every_other_kind(files):
    for want, (desc, _) in KINDS.items():
        assert load_artifact(files[want], want)["payload"] == 1
        for got in [*KINDS, "other"]:
            if got == want:
                continue
            with pytest.raises(ConfigError) as exc:
                load_artifact(files[got], want)
            msg = str(exc.value)
            assert "\n" not in msg and str(files[got]) in msg and f"expected {desc}" in msg
            assert (KINDS[got][0] if got in KINDS else "not a uwmarl file") in msg


def test_unknown_version_is_refused(tmp_path):
    p = tmp_path / "future.pt"
    atomic_torch_save({**stamp({}, "uwmarl.training-checkpoint"), "version": 99}, p)
    with pytest.raises(ConfigError, match="version 99; this uwmarl reads version 1"):
        load_artifact(p, "uwmarl.training-checkpoint")


def test_command_loaders_name_the_kind(files):
    from uwmarl.rl.checkpoint import load_checkpoint

    with pytest.raises(ConfigError, match="is a localizer checkpoint .*expected a training"):
        load_checkpoint(files["uwmarl.localizer-checkpoint"])
    from uwmarl.fusion.estimators import TrainedLocalizer

    with pytest.raises(ConfigError, match="is a training checkpoint .*expected a localizer"):
        TrainedLocalizer(str(files["uwmarl.training-checkpoint"]))


def test_interrupted_write_leaves_no_orphan(tmp_path):
    target = tmp_path / "x.json"
    orphan = tmp_path / ".x.json.abc123.tmp"  # what a kill -9 during a write leaves
    orphan.write_bytes(b"partial")
    atomic_write_bytes(target, b"{}")
    assert target.read_bytes() == b"{}" and not orphan.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


def test_files_respect_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write_bytes(tmp_path / "a", b"1")
        assert (tmp_path / "a").stat().st_mode & 0o777 == 0o644
        os.umask(0o077)
        atomic_write_bytes(tmp_path / "b", b"1")
        assert (tmp_path / "b").stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(old)
