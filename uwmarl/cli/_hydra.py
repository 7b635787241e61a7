"""Shared plumbing for the Hydra entry points.

* the config path (``conf/`` at the repository root, or the copy next to the package);
* :func:`cli` builds a console-script ``main`` around a task function ``task(cfg)``:

  1. **Before any work** (and before any job of a sweep starts) the command line is composed once
     per sweep combination (including the sweep a config declares in ``hydra.sweeper.params``,
     e.g. ``+experiment=fig3``) and every typed config node is validated (:func:`precheck`): Hydra's
     own errors (unknown key, unknown group option, wrong type, bad override syntax) and values
     outside a schema's declared ``RANGES`` become one line, ``error: ...``, exit status 2. With
     ``HYDRA_FULL_ERROR=1`` Hydra's full message is shown instead.
  2. A :class:`~uwmarl.utils.errors.ConfigError` (or another ``ValueError`` raised by input
     validation) inside the task is printed as one line and exits with status 2; the run folder
     is printed last.
  3. **Sweeps keep going.** In a multirun a failing job writes ``status.json`` (``failed`` and a
     one-line reason) into its folder and the sweep goes on; every job that ends writes
     ``status.json`` (``ok``). When the sweep ends, :class:`SweepSummary` writes
     ``sweep_summary.json`` into the sweep folder and the command exits with status 1 and the
     count of failed jobs if any failed.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import os
import sys
import traceback
from collections.abc import Callable
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from uwmarl.config import check_ranges, register_all
from uwmarl.utils import ConfigError, TrainingDiverged

CONF_DIR = str(Path(__file__).resolve().parents[2] / "conf")
MAX_PRECHECK = 256  # sweep combinations composed up front (larger sweeps check the first ones)
_PASS_THROUGH = ("--help", "-h", "--hydra-help", "--info", "-i", "--cfg", "-c", "--resolve",
                 "--shell-completion", "-sc", "--package", "-p", "--config-path", "-cp",
                 "--config-name", "-cn", "--config-dir", "-cd", "--experimental-rerun")  # fmt: skip
_failed_jobs: list[int] = []  # set by SweepSummary in the process that launched the sweep


def run_dir() -> Path:
    """The Hydra run folder of the current job."""
    return Path(HydraConfig.get().runtime.output_dir)


def one_line(exc: BaseException) -> str:
    """A Hydra / OmegaConf error as one line: what failed and why (the cause's first line), and
    for an unknown group option the options there are."""
    text = str(exc)
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    head = lines[0] if lines else type(exc).__name__
    if "Available options in" in text:
        opts = [ln.strip() for ln in text.split("Available options in", 1)[1].splitlines()[1:]]
        opts = list(itertools.takewhile(lambda x: x and ":" not in x, opts))
        opts = [o for o in opts if not o.endswith("_schema")]
        return f"{head}; choose from: {', '.join(opts)}" if opts else head
    cause = exc.__cause__
    if cause is not None and str(cause).strip():
        return f"{head}: {str(cause).strip().splitlines()[0]}"
    return head


#: a typed node's own checks beyond its declared ranges, by schema class name: (module, function)
NODE_CHECKS = {
    "EnvConfig": ("uwmarl.envs.validate", "validate_env_config"),
    "SuiteConfig": ("uwmarl.rl.suite", "validate_suite"),
    "TrainConfig": ("uwmarl.rl.train", "validate_train"),
    "AlgorithmConfig": ("uwmarl.rl.learner", "validate_algorithm"),
    "LocalizerConfig": ("uwmarl.localization.config", "validate_localizer"),
}


def validate_tree(cfg: DictConfig) -> None:
    """Validate every typed node of a composed config once: the root ``device``
    (:func:`uwmarl.utils.device.resolve_device`), declared ranges and finiteness
    (:func:`uwmarl.config.check_ranges`), then the node's own checks (:data:`NODE_CHECKS`)."""
    import importlib

    from uwmarl.config import to_object
    from uwmarl.utils.device import resolve_device

    if "device" in cfg:
        resolve_device(cfg.device)

    for key in cfg:
        node = cfg[key]
        if not OmegaConf.is_config(node) or OmegaConf.get_type(node) in (dict, list, None):
            continue
        obj = to_object(node)
        if not dataclasses.is_dataclass(obj):
            continue
        check_ranges(obj, str(key))
        check = NODE_CHECKS.get(type(obj).__name__)
        if check is not None:
            getattr(importlib.import_module(check[0]), check[1])(obj)


def _combinations(overrides: list[str], multirun: bool) -> list[list[str]]:
    """The command line's own sweep: one override list per combination (or ``overrides``)."""
    if not multirun:
        return [overrides]
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(overrides)
    choices = [[f"{o.get_key_element()}={v}" for v in o.sweep_string_iterator()]
               if o.is_sweep_override() else [o.input_line] for o in parsed]  # fmt: skip
    return [list(c) for c in itertools.islice(itertools.product(*choices), MAX_PRECHECK)]


def _jobs(overrides: list[str], declared: dict) -> list[list[str]]:
    """Every job's overrides in launch order, as Hydra's basic sweeper builds them: the sweep a
    config declares (``hydra.sweeper.params``) first, the command line winning for a key."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(
        [f"{k}={v}" for k, v in declared.items()] + overrides)
    by_key: dict[str, list[str]] = {}
    for o in parsed:
        key = o.get_key_element()
        by_key[key] = ([f"{key}={v}" for v in o.sweep_string_iterator()]
                       if o.is_sweep_override() else [o.input_line])  # fmt: skip
    return [list(c) for c in itertools.islice(itertools.product(*by_key.values()), MAX_PRECHECK)]


def sweep_combinations(config_name: str, args: list[str]) -> list[list[str]]:
    """The overrides of every job ``args`` launches, in job order (job ``i`` is folder
    ``<i>_<overrides>``): one list without ``-m``; with ``-m`` every combination of the command
    line's sweeps and of the sweep the composed config declares (``+experiment=fig3`` sweeps
    ``localizer``). Must run inside Hydra's ``initialize_config_dir``."""
    from hydra import compose

    multirun = any(a in ("-m", "--multirun") for a in args)
    overrides = [a for a in args if not a.startswith("-")]
    combos = _combinations(overrides, multirun)
    if not multirun:
        return combos
    first = compose(config_name=config_name, overrides=combos[0], return_hydra_config=True)
    return _jobs(overrides, dict(first.hydra.sweeper.get("params") or {}))


def precheck(config_name: str, args: list[str]) -> str | None:
    """Compose ``args`` (each sweep combination with ``-m``, the config's declared sweep
    included) and validate: the one-line message of the first problem, or ``None``."""
    if any(a.split("=", 1)[0] in _PASS_THROUGH for a in args):
        return None
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
            for combo in sweep_combinations(config_name, args):
                cfg = compose(config_name=config_name, overrides=combo)
                validate_tree(cfg)
    except ValueError as exc:  # ConfigError and other validation errors
        return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    except (HydraException, OmegaConfBaseException) as exc:
        return one_line(exc)
    return None


class SweepSummary(Callback):
    """At the end of a multirun: ``sweep_summary.json`` (each job's status and reason) in the
    sweep folder, and the failed count for the exit status."""

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        sweep = Path(str(config.hydra.sweep.dir))
        jobs = []
        for status in sorted(sweep.glob("*/status.json")):
            try:
                jobs.append({"job": status.parent.name, **json.loads(status.read_text())})
            except (OSError, ValueError):
                jobs.append({"job": status.parent.name, "status": "unknown"})
        failed = [j for j in jobs if j.get("status") != "ok"]
        from uwmarl.utils.io import atomic_write_json

        atomic_write_json(sweep / "sweep_summary.json",
                          {"jobs": len(jobs), "failed": len(failed), "status": jobs})
        if failed:
            print(f"error: {len(failed)} of {len(jobs)} sweep jobs failed; see "
                  f"{sweep / 'sweep_summary.json'}", file=sys.stderr)  # fmt: skip
            _failed_jobs.append(len(failed))


def _status(status: str, reason: str | None = None) -> None:
    from uwmarl.utils.io import atomic_write_json

    atomic_write_json(run_dir() / "status.json", {"status": status, "reason": reason})


def cli(task: Callable[[DictConfig], object], *, config_name: str = "config") -> Callable[[], None]:
    """Build a console-script ``main`` around ``task(cfg)`` (see the module docstring)."""
    register_all()

    @hydra.main(config_path=CONF_DIR, config_name=config_name, version_base="1.3")
    @functools.wraps(task)
    def _main(cfg: DictConfig) -> None:
        multirun = HydraConfig.get().mode == RunMode.MULTIRUN
        try:
            task(cfg)
        except (ConfigError, TrainingDiverged) as exc:  # user input / divergence: one line
            print(f"error: {exc}", file=sys.stderr)
            if not multirun:
                sys.exit(2)
            _status("failed", str(exc).splitlines()[0])
            return
        except Exception as exc:  # noqa: BLE001 - in a sweep a crash must not stop the others
            if not multirun:
                raise
            traceback.print_exc()
            first = str(exc).splitlines()[0] if str(exc) else ""
            _status("failed", f"{type(exc).__name__}: {first}")
            return
        if multirun:
            _status("ok")
        print(run_dir())

    def main() -> None:
        if not Path(CONF_DIR).is_dir():  # the commands read conf/ of a source checkout
            print(f"error: config folder {CONF_DIR} not found; install uwmarl from its source "
                  "checkout with `make install` (pip install -e .)", file=sys.stderr)  # fmt: skip
            sys.exit(2)
        error = precheck(config_name, sys.argv[1:])
        if error is not None and os.environ.get("HYDRA_FULL_ERROR") != "1":
            print(f"error: {error}", file=sys.stderr)
            sys.exit(2)
        _failed_jobs.clear()
        _main()
        if _failed_jobs:
            sys.exit(1)

    main.__wrapped__ = task
    return main
