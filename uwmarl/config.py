"""Typed config schemas, registered in Hydra's ConfigStore.

One source of truth: the dataclass defaults are the values the default CLI run uses (Table I
where the paper gives one, otherwise the measured recipe), so the Python API (``EnvConfig()``, ...)
and the CLI run the same experiment. Each group YAML in ``conf/<group>/`` starts with
``defaults: [<group>_schema, _self_]`` so Hydra validates it against the dataclass, and states only
its deltas from those defaults (``tests/contracts/test_config_source.py`` checks both). Entry
points call :func:`to_object` once and pass plain arguments below; nothing under ``uwmarl``
reads ``cfg``.

Each stage keeps its schema next to its code (``uwmarl/<stage>/config.py``) and registers it with
:func:`register` at import; :func:`register_all` imports them so one call sets up the store.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any, ClassVar

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf


def register(group: str, node: type) -> None:
    """Store ``node`` as ``<group>/<group>_schema`` in Hydra's ConfigStore."""
    ConfigStore.instance().store(group=group, name=f"{group}_schema", node=node)


@dataclass
class PhysicsConfig:
    """Layered-sea model of the shaft-rate field (eq 14). Layers: air, seawater, seabed(s)."""

    freq_hz: float = 5.0
    """Shaft-rate frequency in Hz (typical 1-7 Hz)."""
    depth_m: list[float] = field(default_factory=lambda: [0.0, 50.0])
    """Interface depths in m, z positive down: sea surface, seafloor (, deeper interfaces)."""
    conductivity_s_per_m: list[float] = field(default_factory=lambda: [1e-8, 3.33, 1.0])
    """One conductivity per layer incl. air (S/m): air, seawater, seabed (, deeper layers)."""
    moment_am: float = 1.0
    """Dipole moment in A*m (unknown in practice: a scale)."""
    heading_rad: float = 0.0
    """Dipole heading in rad, 0 = x-directed."""
    source_depth_m: float = 5.0
    """Target (dipole) depth below the sea surface in m."""

    RANGES: ClassVar[dict[str, str]] = {"freq_hz": "(0,)", "depth_m": "[0,)",
                                        "conductivity_s_per_m": "(0,)", "moment_am": "(0,)",
                                        "source_depth_m": "[0,)"}  # fmt: skip

    def field_kwargs(self) -> dict:
        """Validated keyword arguments for :func:`uwmarl.physics.hed_field` / ``FieldTable``.

        Raises ConfigError naming the ``physics.*`` key.
        """
        from uwmarl.physics import layer_model
        from uwmarl.utils.errors import ConfigError

        names = {"freq": "physics.freq_hz", "depth": "physics.depth_m",
                 "conductivity": "physics.conductivity_s_per_m"}
        try:
            model = layer_model(self.freq_hz, self.depth_m, self.conductivity_s_per_m)
        except ValueError as exc:
            msg = str(exc)
            for arg, key in names.items():
                if msg.startswith(arg):
                    msg = key + msg[len(arg):]
                    break
            raise ConfigError(msg) from None
        if len(model.depth) < 2:
            raise ConfigError("physics.depth_m needs the sea surface and the seafloor")
        if not model.water_top <= self.source_depth_m <= model.water_bottom:
            raise ConfigError(
                f"physics.source_depth_m = {self.source_depth_m} lies outside the water column "
                f"[{model.water_top}, {model.water_bottom}] m"
            )
        return {"freq": model.freq, "depth": model.depth, "conductivity": model.conductivity}


@dataclass
class DataConfig:
    """A survey site: its extent, the seafloor sensor layout and the measurement noise (eq 16).

    Sensors sit on the seafloor (z = ``physics.depth_m[1]``), evenly spaced along ``n_lines``
    lines parallel to the x-axis. The localization stage extends this with dataset settings.
    """

    name: str = "survey4km"
    site_m: list[float] = field(default_factory=lambda: [-2000.0, 2000.0, -2000.0, 2000.0])
    """Site extent [x_min, x_max, y_min, y_max] in m."""
    n_lines: int = 1
    """Number of sensor lines parallel to the x-axis."""
    sensors_per_line: int = 40
    line_y_m: list[float] | None = None
    """y of each line in m; ``None`` spaces the lines evenly (one line: y = site centre)."""
    noise_eta: float = 0.1
    """Relative noise level eta of eq 16 (0.1 = 10 %)."""
    noise_floor_v_per_m: float = 0.0
    """Optional additive noise floor in V/m (uniform, same form as eq 16); 0 = off."""
    cell_m: float = 100.0
    """Side of the square label cells in m; the cells must tile ``site_m`` exactly."""
    sampling: str = "uniform"
    """Target positions: ``uniform`` over the site, or ``centres`` (only cell centres, the
    paper's "distinct positional points", so labels never sit on a cell boundary)."""
    n_train: int = 100_000
    """Training samples (distinct target positions)."""
    n_val: int = 10_000
    n_test: int = 10_000
    seed: int = 0
    """Data seed; the train / val / test streams are spawned from it independently."""
    representation: str = "logamp_phase"
    """Network input built from the noisy field: ``logamp_phase`` or ``complex`` (see
    ``uwmarl.localization.features``)."""
    resample_noise: bool = True
    """Draw fresh eq 16 noise for the training split every epoch (val / test noise is fixed)."""
    resample_positions: bool = True
    """Draw ``n_train`` fresh target positions (and nuisances) for every epoch after the first,
    from per-epoch streams of ``seed`` (a simulator is an unlimited data source; the forward
    model costs ~1 s per 100k positions; README: one fixed 100k set overfits); false: one fixed
    training set, as in the paper."""
    heading_range_rad: list[float] | None = None
    """Nuisance: dipole heading drawn uniformly from [lo, hi] rad per sample; ``None`` = fixed
    ``physics.heading_rad``."""
    moment_range_am: list[float] | None = None
    """Nuisance: dipole moment drawn log-uniformly from [lo, hi] A*m; ``None`` = fixed."""
    seabed_conductivity_range_s_per_m: list[float] | None = None
    """Nuisance: seabed conductivity drawn log-uniformly from [lo, hi] S/m; ``None`` = fixed."""
    water_depth_range_m: list[float] | None = None
    """Nuisance: water depth drawn uniformly from [lo, hi] m (sensors stay on the seafloor);
    ``None`` = fixed ``physics.depth_m[1]``."""
    source_depth_range_m: list[float] | None = None
    """Nuisance: source depth drawn uniformly from [lo, hi] m (inside the water above the
    seafloor); ``None`` = fixed ``physics.source_depth_m``."""
    n_nuisance_models: int = 8
    """Distinct (seabed conductivity, water depth, source depth) models drawn when any of them is
    randomised; each sample uses one of them (each model costs one field table)."""
    cache_dir: str | None = "outputs/cache/localization"
    """Where generated datasets are cached (key = hash of every value that affects them);
    ``null`` = generate every time."""

    RANGES: ClassVar[dict[str, str]] = {
        "n_lines": "[1,)", "sensors_per_line": "[1,)", "noise_eta": "[0,)",
        "noise_floor_v_per_m": "[0,)", "cell_m": "(0,)", "n_train": "[1,)", "n_val": "[1,)",
        "n_test": "[1,)", "seed": "[0,)", "moment_range_am": "(0,)",
        "seabed_conductivity_range_s_per_m": "(0,)", "water_depth_range_m": "(0,)",
        "source_depth_range_m": "(0,)",
        "n_nuisance_models": "[1,)"}  # fmt: skip


@dataclass
class FieldConfig:
    """What ``uwmarl-field`` computes: the field along the sensor line for the physics config."""

    n_sources: int = 401
    """Source positions along the x-axis across the site."""
    plot: bool = True

    RANGES: ClassVar[dict[str, str]] = {"n_sources": "[2,)"}


_RANGE = re.compile(r"^\s*([\[(])\s*([^,]*)\s*,\s*([^\])]*)\s*([\])])\s*$")


def _bound(text: str) -> float | None:
    text = text.strip()
    return None if text in ("", "inf", "-inf") else float(text)


def check_range(key: str, value: Any, spec: str) -> None:
    """Raise ``ConfigError("<key>=<value>: must be ...")`` unless ``value`` lies in ``spec``.

    ``spec``: an interval ``[lo, hi]`` / ``(lo, hi)`` / ``[lo, )`` (either end open or closed, an
    empty end unbounded). Numbers must be finite whatever the spec.
    """
    from uwmarl.utils.errors import ConfigError

    shown, value = value, float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{key}={shown}: must be a finite number")
    m = _RANGE.match(spec)
    if m is None:  # a schema bug, not a user error
        raise ValueError(f"bad range spec {spec!r} for {key}")
    lo_br, lo, hi, hi_br = m.group(1), _bound(m.group(2)), _bound(m.group(3)), m.group(4)
    ok = (lo is None or (value >= lo if lo_br == "[" else value > lo)) and (
        hi is None or (value <= hi if hi_br == "]" else value < hi))
    if not ok:
        parts = []
        if lo is not None:
            parts.append(f"{'>=' if lo_br == '[' else '>'} {lo:g}")
        if hi is not None:
            parts.append(f"{'<=' if hi_br == ']' else '<'} {hi:g}")
        raise ConfigError(f"{key}={shown}: must be {' and '.join(parts)}")


def check_ranges(obj: Any, prefix: str) -> None:
    """Check every number of a config dataclass (recursively) against the ``RANGES`` its class
    declares next to its fields (``{field: spec}``, see :func:`check_range`); every number, and
    every number in a list, must be finite. ``prefix`` is the config key of ``obj``
    (``algorithm``), so the error names the key the user typed (``algorithm.batch_size``)."""
    ranges = getattr(type(obj), "RANGES", {})
    for f in dataclasses.fields(obj):
        value, key = getattr(obj, f.name), f"{prefix}.{f.name}"
        if dataclasses.is_dataclass(value):
            check_ranges(value, key)
            continue
        spec = ranges.get(f.name)
        values = [(key, value)]
        if isinstance(value, (list, tuple)):
            values = [(f"{key}[{i}]", v) for i, v in enumerate(value)]
            values += [(f"{key}[{i}][{j}]", w) for i, v in enumerate(value)
                       if isinstance(v, (list, tuple)) for j, w in enumerate(v)]  # fmt: skip
        for k, v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            check_range(k, v, "(,)" if spec is None else spec)


def register_all() -> None:
    """Register every schema (idempotent)."""
    register("physics", PhysicsConfig)
    register("data", DataConfig)
    register("field", FieldConfig)
    # Stages register their own schemas on import.
    import importlib

    for mod in ("uwmarl.localization.config", "uwmarl.envs.config", "uwmarl.rl.config"):
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod and not mod.startswith(str(exc.name)):
                raise


def to_object(cfg: DictConfig | Any) -> Any:
    """Convert a (structured) config node to its dataclass instance."""
    return OmegaConf.to_object(cfg) if isinstance(cfg, DictConfig) else cfg
