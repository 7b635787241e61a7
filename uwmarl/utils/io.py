"""Atomic, verified writes: nothing a user produced is lost or half-written.

Every file is written to a temporary sibling, flushed, fsynced and renamed over the target
(``os.replace`` is atomic on POSIX), so a crash leaves either the old file or the new one.
``atomic_torch_save`` stores a SHA-256 of the payload in a ``.sha256`` sidecar; ``load_verified``
checks it before unpickling and raises :class:`~uwmarl.utils.errors.ConfigError` on mismatch.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import torch

from uwmarl.utils.errors import ConfigError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _remove_orphans(path: Path) -> None:
    """Temporary files of earlier writes of ``path`` that were interrupted (kill -9): removed."""
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        try:
            tmp.unlink()
        except OSError:
            pass


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file + fsync + rename), with the permissions
    a plain ``open`` would give (0666 less the umask). Temporary files that an interrupted earlier
    write of the same path left behind are removed first."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _remove_orphans(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as pretty JSON atomically."""
    atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=True) + "\n").encode())


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) atomically."""
    atomic_write_bytes(path, text.encode())


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _sidecar(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def atomic_torch_save(obj: Any, path: str | os.PathLike) -> str:
    """``torch.save`` ``obj`` atomically and record its SHA-256 in ``<path>.sha256``.

    Returns the hex digest. The payload is written before the sidecar, so a crash between the two
    leaves a payload whose digest does not match: :func:`load_verified` then refuses it.
    """
    path = Path(path)
    buf = io.BytesIO()
    torch.save(obj, buf)
    data = buf.getvalue()
    digest = hashlib.sha256(data).hexdigest()
    atomic_write_bytes(path, data)
    atomic_write_bytes(_sidecar(path), (digest + "\n").encode())
    return digest


#: the kinds of file uwmarl writes and reads back: kind -> (description, current version)
KINDS = {
    "uwmarl.training-checkpoint": ("a training checkpoint (uwmarl-train)", 1),
    "uwmarl.localizer-checkpoint": ("a localizer checkpoint (uwmarl-localize)", 1),
    "uwmarl.dataset-cache": ("a localization dataset cache", 1),
}


def stamp(obj: dict, kind: str) -> dict:
    """``obj`` with its ``kind`` and the kind's current ``version`` (see :data:`KINDS`)."""
    return {**obj, "kind": kind, "version": KINDS[kind][1]}


def kind_of(obj: Any) -> tuple[str | None, int | None]:
    """(kind, version) of a loaded payload; files written before kinds existed are recognised
    by their keys (all of them version 1)."""
    if not isinstance(obj, dict):
        return None, None
    if "kind" in obj:
        return obj["kind"], obj.get("version")
    if obj.get("format") == 1 and "learner" in obj:
        return "uwmarl.training-checkpoint", 1
    if obj.get("format") == 1 and "state_dict" in obj and "model" in obj:
        return "uwmarl.localizer-checkpoint", 1
    if set(obj) == {"params", "data"}:
        return "uwmarl.dataset-cache", 1
    return None, None


def load_artifact(path: str | os.PathLike, kind: str, *, map_location="cpu") -> dict:
    """A verified file of ``kind`` with its tensors on ``map_location``: ConfigError naming the
    file, what it is and what was expected when it is another kind, not a uwmarl file, or of a
    version this code does not read."""
    what, version = KINDS[kind]
    obj = load_verified(path, what=what.split(" (")[0].removeprefix("a "),
                        map_location=map_location)
    found, ver = kind_of(obj)
    if found != kind:
        got = KINDS[found][0] if found in KINDS else "not a uwmarl file"
        raise ConfigError(f"{path} is {got}; expected {what}")
    if ver != version:
        raise ConfigError(f"{path} is {what} of version {ver}; this uwmarl reads version "
                          f"{version}")  # fmt: skip
    return obj


def load_verified(path: str | os.PathLike, *, what: str = "file", map_location="cpu") -> Any:
    """Load a file written by :func:`atomic_torch_save` after checking its checksum, its tensors
    mapped to ``map_location`` (files written on any device load on any other).

    Raises ConfigError (one line, naming the file) when it is missing, has no checksum, or the
    checksum does not match.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} not found: {path}")
    side = _sidecar(path)
    if not side.is_file():
        raise ConfigError(f"{what} {path} has no checksum file {side.name}; refusing to load it")
    expected = side.read_text().strip()
    data = path.read_bytes()
    if hashlib.sha256(data).hexdigest() != expected:
        raise ConfigError(f"{what} {path} is corrupt (checksum mismatch)")
    try:
        return torch.load(io.BytesIO(data), map_location=map_location, weights_only=False)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure is a corrupt file to the user
        raise ConfigError(f"{what} {path} could not be read: {type(exc).__name__}") from None


def json_safe(d: dict) -> dict:
    """``d`` with NaN floats as ``None`` (JSON has no NaN; readers see a missing value)."""
    return {k: (None if isinstance(v, float) and v != v else v) for k, v in d.items()}
