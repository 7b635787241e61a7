"""Small shared helpers: atomic, verified file I/O, user-facing errors, the device."""

from uwmarl.utils.device import matmul_precision, resolve_device
from uwmarl.utils.errors import ConfigError, TrainingDiverged, first_compiled_call
from uwmarl.utils.io import (
    atomic_torch_save,
    atomic_write_bytes,
    atomic_write_json,
    file_sha256,
    load_verified,
)

__all__ = [
    "ConfigError",
    "TrainingDiverged",
    "atomic_torch_save",
    "atomic_write_bytes",
    "atomic_write_json",
    "file_sha256",
    "first_compiled_call",
    "load_verified",
    "matmul_precision",
    "resolve_device",
]
