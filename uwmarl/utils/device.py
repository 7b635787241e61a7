"""The one place where the ``device`` config key becomes a :class:`torch.device`.

Every entry point calls :func:`resolve_device` once and passes the result down as a plain
argument; nothing below the entry points reads ``device`` from a config. The CLI precheck calls it
too, so a bad value exits with status 2 before any work.

Also the float32 matrix-product precision a learner's update runs under (:func:`matmul_precision`,
``algorithm.matmul_precision``).
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator

import torch

from uwmarl.utils.errors import ConfigError

DEVICES = ("cpu", "cuda", "cuda:N", "auto")
_CUDA = re.compile(r"cuda(:\d+)?")


def resolve_device(name: str | torch.device) -> torch.device:
    """``cpu``, ``cuda``, ``cuda:N`` or ``auto`` (CUDA when available, else the CPU) as a
    :class:`torch.device`. One-line ConfigError naming ``device`` for any other value and for a
    CUDA device this machine does not have."""
    if isinstance(name, torch.device):
        name = str(name)
    text = str(name).strip()
    if text == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if text == "cpu":
        return torch.device("cpu")
    if not _CUDA.fullmatch(text):
        raise ConfigError(f"device={text}: must be {', '.join(DEVICES[:-1])} or {DEVICES[-1]}")
    if not torch.cuda.is_available():
        raise ConfigError(f"device={text}: CUDA is not available on this machine; use device=cpu "
                          "or device=auto")  # fmt: skip
    dev = torch.device(text)
    if dev.index is not None and dev.index >= torch.cuda.device_count():
        raise ConfigError(f"device={text}: this machine has {torch.cuda.device_count()} CUDA "
                          "device(s)")  # fmt: skip
    return dev


def rng_state(device: torch.device | str) -> dict:
    """The global RNG state an exact resume needs: the CPU generator's, and the CUDA one's when
    ``device`` is a CUDA device."""
    state = {"torch": torch.get_rng_state()}
    device = torch.device(device)
    if device.type == "cuda":
        state["cuda"] = torch.cuda.get_rng_state(device)
    return state


def set_rng_state(state: dict, device: torch.device | str) -> None:
    """Inverse of :func:`rng_state` (a CUDA state is restored only onto a CUDA device; a
    checkpoint written on another device leaves the CUDA generator as seeded)."""
    torch.set_rng_state(state["torch"].cpu())
    device = torch.device(device)
    if device.type == "cuda" and "cuda" in state:
        torch.cuda.set_rng_state(state["cuda"].cpu(), device)


#: torch's float32 matrix-product precisions (:func:`torch.set_float32_matmul_precision`):
#: ``highest`` exact float32; ``high`` TF32 on CUDA (float32 on a CPU); ``medium`` bfloat16
#: products with float32 accumulation (CUDA, and CPUs whose oneDNN has bfloat16, e.g. AMX).
MATMUL_PRECISIONS = ("highest", "high", "medium")


def check_matmul_precision(name: str) -> str:
    """``name`` if it is one of :data:`MATMUL_PRECISIONS`, else a one-line ConfigError naming
    ``algorithm.matmul_precision``."""
    if name not in MATMUL_PRECISIONS:
        raise ConfigError(f"algorithm.matmul_precision={name!r}: must be one of "
                          f"{', '.join(MATMUL_PRECISIONS)}")  # fmt: skip
    return name


@contextlib.contextmanager
def matmul_precision(name: str) -> Iterator[None]:
    """Run the block with float32 matrix products at precision ``name``, then restore the
    process's setting (what the rest of the process computes is unchanged)."""
    prev = torch.get_float32_matmul_precision()
    if name == prev:
        yield
        return
    torch.set_float32_matmul_precision(name)
    try:
        yield
    finally:
        torch.set_float32_matmul_precision(prev)
