"""Shared plumbing for the Hydra entry points.

* the config path (``conf/`` at the repository root, or the copy next to the package),
* :func:`cli` wraps a task function: a :class:`~uwmarl.utils.errors.ConfigError` (or another
  ``ValueError`` raised by input validation) is printed as one line and exits with status 2,
  and the run folder is printed last.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from uwmarl.config import register_all

CONF_DIR = str(Path(__file__).resolve().parents[2] / "conf")


def run_dir() -> Path:
    """The Hydra run folder of the current job."""
    return Path(HydraConfig.get().runtime.output_dir)


def cli(task: Callable[[DictConfig], object], *, config_name: str = "config") -> Callable[[], None]:
    """Build a console-script ``main`` around ``task(cfg)``."""
    register_all()

    @hydra.main(config_path=CONF_DIR, config_name=config_name, version_base="1.3")
    @functools.wraps(task)
    def _main(cfg: DictConfig) -> None:
        try:
            task(cfg)
        except ValueError as exc:  # ConfigError and validation errors: one line, no traceback
            print(f"error: {exc}", file=sys.stderr)
            sys.exit(2)
        print(run_dir())

    return _main
