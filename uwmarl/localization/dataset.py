"""Seeded, cached localization datasets from the layered-sea forward model.

A split holds the *clean* field of ``n`` target positions (complex64 ``(n, R, 3)`` V/m, with the
sample's dipole moment and heading applied), the positions ``xy`` (float64 ``(n, 2)`` m), the cell
labels, and the nuisance values used. Eq 16 noise is added afterwards by :func:`noisy_field` with
its own seeded generator, which is cheap, so the training split can get fresh noise every epoch and
a change of noise level needs no new forward modelling.

Clean splits are cached under ``cache_dir`` in a file named by the SHA-256 of every value that
affects them (:meth:`DatasetSpec.cache_params`), written atomically with a checksum sidecar. A
file that fails its checksum or whose stored parameters differ from the request is regenerated,
with a message, never used. Train / val / test use streams spawned independently from ``seed``.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from uwmarl.localization.layout import LabelGrid, check_site, sensor_positions
from uwmarl.utils.errors import ConfigError
from uwmarl.utils.io import atomic_torch_save, load_artifact, stamp

SPLITS = ("train", "val", "test")
SAMPLINGS = ("uniform", "centres")
# Bumped whenever generation changes in a way the parameters do not capture.
GENERATOR_VERSION = 1
_PURPOSES = ("positions", "noise")


def stream_seed(seed: int, split: str, purpose: str, *extra: int) -> int:
    """A 64-bit seed for one (split, purpose[, epoch]) stream, independent of all the others."""
    key = (SPLITS.index(split), _PURPOSES.index(purpose), *extra)
    return int(np.random.SeedSequence(seed, spawn_key=key).generate_state(1, np.uint64)[0])


@dataclass(frozen=True)
class DatasetSpec:
    """Everything that determines a clean split (built once from the config at the entry point).

    Lengths in m, conductivities in S/m, frequency in Hz, headings in rad, moments in A*m.
    """

    site_m: tuple[float, float, float, float]
    cell_m: float
    n_lines: int
    sensors_per_line: int
    line_y_m: tuple[float, ...] | None
    sampling: str
    freq_hz: float
    depth_m: tuple[float, ...]
    conductivity_s_per_m: tuple[float, ...]
    source_depth_m: float
    moment_am: float
    heading_rad: float
    heading_range_rad: tuple[float, float] | None = None
    moment_range_am: tuple[float, float] | None = None
    seabed_conductivity_range_s_per_m: tuple[float, float] | None = None
    water_depth_range_m: tuple[float, float] | None = None
    n_nuisance_models: int = 8
    source_depth_range_m: tuple[float, float] | None = None

    def physics(self):
        """The earth model and source as a :class:`uwmarl.config.PhysicsConfig`."""
        from uwmarl.config import PhysicsConfig

        return PhysicsConfig(freq_hz=self.freq_hz, depth_m=list(self.depth_m),
                             conductivity_s_per_m=list(self.conductivity_s_per_m),
                             moment_am=self.moment_am, heading_rad=self.heading_rad,
                             source_depth_m=self.source_depth_m)  # fmt: skip

    @classmethod
    def from_config(cls, data: object, physics: object) -> DatasetSpec:
        """Build (and validate) from a ``DataConfig`` and a ``PhysicsConfig``."""

        def pair(v: list[float] | None, key: str) -> tuple[float, float] | None:
            if v is None:
                return None
            if len(v) != 2 or not v[1] >= v[0]:
                raise ConfigError(f"data.{key} must be [lo, hi] with hi >= lo, got {list(v)}")
            return float(v[0]), float(v[1])

        spec = cls(
            site_m=check_site(data.site_m),
            cell_m=float(data.cell_m),
            n_lines=int(data.n_lines),
            sensors_per_line=int(data.sensors_per_line),
            line_y_m=None if data.line_y_m is None else tuple(float(v) for v in data.line_y_m),
            sampling=str(data.sampling),
            freq_hz=float(physics.freq_hz),
            depth_m=tuple(float(v) for v in physics.depth_m),
            conductivity_s_per_m=tuple(float(v) for v in physics.conductivity_s_per_m),
            source_depth_m=float(physics.source_depth_m),
            moment_am=float(physics.moment_am),
            heading_rad=float(physics.heading_rad),
            heading_range_rad=pair(data.heading_range_rad, "heading_range_rad"),
            moment_range_am=pair(data.moment_range_am, "moment_range_am"),
            seabed_conductivity_range_s_per_m=pair(
                data.seabed_conductivity_range_s_per_m, "seabed_conductivity_range_s_per_m"
            ),
            water_depth_range_m=pair(data.water_depth_range_m, "water_depth_range_m"),
            n_nuisance_models=int(data.n_nuisance_models),
            source_depth_range_m=pair(data.source_depth_range_m, "source_depth_range_m"),
        )
        spec.validate()
        return spec

    def validate(self) -> None:
        self.grid()  # cell size and site
        self.sensors()
        if self.sampling not in SAMPLINGS:
            raise ConfigError(f"unknown data.sampling '{self.sampling}'; choose from {SAMPLINGS}")
        self.physics().field_kwargs()  # the one layered-model and water-column check
        if not self.source_depth_m < self.seafloor_m:  # the sensors lie on the seafloor
            raise ConfigError(
                f"physics.source_depth_m={self.source_depth_m} must lie above the seafloor "
                f"sensors (z = {self.seafloor_m} m)"
            )
        if self.moment_range_am is not None and not self.moment_range_am[0] > 0:
            raise ConfigError("data.moment_range_am must be positive")
        if self.seabed_conductivity_range_s_per_m is not None and not (
            self.seabed_conductivity_range_s_per_m[0] > 0
        ):
            raise ConfigError("data.seabed_conductivity_range_s_per_m must be positive")
        if self.water_depth_range_m is not None and not (
            self.water_depth_range_m[0] > self.source_depth_m
        ):
            raise ConfigError("data.water_depth_range_m must stay deeper than the source")
        if self.source_depth_range_m is not None:
            lo, hi = self.source_depth_range_m
            floor = self.seafloor_m if self.water_depth_range_m is None else min(
                self.seafloor_m, self.water_depth_range_m[0])
            if not (lo > self.depth_m[0] and hi < floor):
                raise ConfigError(f"data.source_depth_range_m={[lo, hi]} must lie inside the "
                                  f"water, below {self.depth_m[0]} m and above the shallowest "
                                  f"seafloor ({floor} m)")  # fmt: skip
        if self.n_nuisance_models < 1:
            raise ConfigError("data.n_nuisance_models must be >= 1")

    @property
    def seafloor_m(self) -> float:
        return self.depth_m[1]

    @property
    def randomises_earth(self) -> bool:
        return (
            self.seabed_conductivity_range_s_per_m is not None
            or self.water_depth_range_m is not None
            or self.source_depth_range_m is not None
        )

    def grid(self) -> LabelGrid:
        return LabelGrid.build(self.site_m, self.cell_m)

    def sensors(self, seafloor_m: float | None = None) -> torch.Tensor:
        """Sensor positions ``(R, 3)`` m on the seafloor (``seafloor_m`` overrides its depth)."""
        return sensor_positions(
            site_m=self.site_m,
            n_lines=self.n_lines,
            sensors_per_line=self.sensors_per_line,
            line_y_m=None if self.line_y_m is None else list(self.line_y_m),
            seafloor_m=self.seafloor_m if seafloor_m is None else seafloor_m,
        )

    def cache_params(self, split: str, n: int, seed: int) -> dict:
        """Every value that affects the clean split (the cache key is their hash)."""
        p = asdict(self)
        if not self.randomises_earth:
            p.pop("n_nuisance_models")
        if self.source_depth_range_m is None:  # keys of datasets made before the option
            p.pop("source_depth_range_m")
        return {"split": split, "n": int(n), "seed": int(seed), "version": GENERATOR_VERSION, **p}

    def earth_models(self, seed: int, split: str) -> list[tuple]:
        """(depth_m, conductivity_s_per_m, source_depth_m) of each model a split draws from.

        One nominal model unless the seabed conductivity, water depth or source depth is
        randomised; then ``n_nuisance_models`` drawn log-uniform (conductivity) / uniform (depths).
        """
        if not self.randomises_earth:
            return [(self.depth_m, self.conductivity_s_per_m, self.source_depth_m)]
        rng = np.random.default_rng(stream_seed(seed, split, "positions", 1))
        models = []
        for _ in range(self.n_nuisance_models):
            depth, cond = list(self.depth_m), list(self.conductivity_s_per_m)
            if self.water_depth_range_m is not None:
                depth[1] = float(rng.uniform(*self.water_depth_range_m))
                if len(depth) > 2 and depth[2] <= depth[1]:
                    raise ConfigError("data.water_depth_range_m reaches a deeper interface")
            if self.seabed_conductivity_range_s_per_m is not None:
                lo, hi = self.seabed_conductivity_range_s_per_m
                cond[2] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
            src = self.source_depth_m
            if self.source_depth_range_m is not None:  # drawn after the others: their draws
                src = float(rng.uniform(*self.source_depth_range_m))  # stay as they were
            models.append((tuple(depth), tuple(cond), src))
        return models


def _positions(
    spec: DatasetSpec, n: int, g: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor]:
    """Target positions ``(n, 2)`` m and labels ``(n,)`` per ``spec.sampling``."""
    grid = spec.grid()
    if spec.sampling == "centres":
        # Balanced classes: every cell appears n // K or n // K + 1 times, in random order.
        labels = (torch.arange(n) % grid.n_classes)[torch.randperm(n, generator=g)]
        return grid.centres()[labels], labels
    x0, x1, y0, y1 = spec.site_m
    u = torch.rand(n, 2, generator=g, dtype=torch.float64)
    xy = torch.stack([x0 + (x1 - x0) * u[:, 0], y0 + (y1 - y0) * u[:, 1]], dim=-1)
    return xy, grid.index(xy)


def generate_split(
    spec: DatasetSpec, *, split: str, n: int, seed: int, chunk: int = 8192, progress: bool = True
) -> dict[str, torch.Tensor]:
    """Forward-model one clean split (deterministic in ``(spec, split, n, seed)``).

    Returns ``field`` complex64 ``(n, R, 3)`` V/m, ``xy`` float64 ``(n, 2)`` m, ``label`` int64
    ``(n,)``, ``moment`` / ``heading`` float64 ``(n,)`` (A*m, rad) and ``earth`` int64 ``(n,)``
    (index into :meth:`DatasetSpec.earth_models`).
    """
    from uwmarl.physics import FieldTable

    if split not in SPLITS:
        raise ConfigError(f"unknown split '{split}'; choose from {SPLITS}")
    if n < 1:
        raise ConfigError(f"data.n_{split} must be >= 1, got {n}")
    g = torch.Generator().manual_seed(stream_seed(seed, split, "positions"))
    xy, labels = _positions(spec, n, g)
    if spec.heading_range_rad is None:
        heading = torch.full((n,), spec.heading_rad, dtype=torch.float64)
    else:
        lo, hi = spec.heading_range_rad
        heading = lo + (hi - lo) * torch.rand(n, generator=g, dtype=torch.float64)
    if spec.moment_range_am is None:
        moment = torch.full((n,), spec.moment_am, dtype=torch.float64)
    else:
        lo, hi = (math.log(v) for v in spec.moment_range_am)
        moment = torch.exp(lo + (hi - lo) * torch.rand(n, generator=g, dtype=torch.float64))
    models = spec.earth_models(seed, split)
    earth = torch.randint(len(models), (n,), generator=g)

    n_rec = spec.n_lines * spec.sensors_per_line
    field = torch.empty(n, n_rec, 3, dtype=torch.complex64)
    steps = sum(math.ceil(int((earth == k).sum()) / chunk) for k in range(len(models)))
    bar = tqdm(total=steps, desc=f"forward model ({split}, n={n})", disable=not progress,
               file=sys.stderr, leave=False)
    for k, (depth, cond, src) in enumerate(models):
        idx = torch.nonzero(earth == k).flatten()
        if idx.numel() == 0:
            continue
        table = FieldTable(
            spec.sensors(seafloor_m=depth[1]),
            source_depth=src,
            freq=spec.freq_hz,
            depth=depth,
            conductivity=cond,
        )
        for part in idx.split(chunk):
            with torch.no_grad():
                e = table(xy[part], moment=moment[part], heading=heading[part])
            field[part] = e.to(torch.complex64)
            bar.update()
    bar.close()
    return {
        "field": field,
        "xy": xy,
        "label": labels,
        "moment": moment,
        "heading": heading,
        "earth": earth,
    }


def _cache_path(cache_dir: str | Path, params: dict) -> Path:
    blob = json.dumps(params, sort_keys=True, default=list).encode()
    key = hashlib.sha256(blob).hexdigest()[:24]
    return Path(cache_dir) / f"{params['split']}-{key}.pt"


def load_split(
    spec: DatasetSpec,
    *,
    split: str,
    n: int,
    seed: int,
    cache_dir: str | Path | None,
    progress: bool = True,
) -> dict[str, torch.Tensor]:
    """A clean split from the cache, or generated and cached (``cache_dir=None``: no cache)."""
    if cache_dir is None:
        return generate_split(spec, split=split, n=n, seed=seed, progress=progress)
    params = json.loads(json.dumps(spec.cache_params(split, n, seed), default=list))
    path = _cache_path(cache_dir, params)
    if path.exists():
        try:
            payload = load_artifact(path, "uwmarl.dataset-cache")
            if payload.get("params") != params:
                raise ConfigError(f"dataset cache {path} was made with other parameters")
            return payload["data"]
        except ConfigError as exc:
            print(f"warning: {exc}; regenerating it", file=sys.stderr)
    data = generate_split(spec, split=split, n=n, seed=seed, progress=progress)
    try:
        atomic_torch_save(stamp({"params": params, "data": data}, "uwmarl.dataset-cache"), path)
    except OSError as exc:
        raise ConfigError(f"data.cache_dir={cache_dir}: cannot write the dataset cache "
                          f"({exc.strerror or exc})") from None  # fmt: skip
    return data


def check_noise(eta: float, floor_v_per_m: float) -> None:
    """ConfigError naming ``data.noise_eta`` / ``data.noise_floor_v_per_m`` if negative."""
    if eta < 0:
        raise ConfigError(f"data.noise_eta must be >= 0, got {eta}")
    if floor_v_per_m < 0:
        raise ConfigError(f"data.noise_floor_v_per_m must be >= 0, got {floor_v_per_m}")


def noisy_field(
    field: torch.Tensor,
    *,
    eta: float,
    floor_v_per_m: float,
    seed: int,
    chunk: int = 65536,
) -> torch.Tensor:
    """Eq 16 noise on a clean field ``(n, R, 3)`` -> complex128, deterministic in ``seed``."""
    from uwmarl.physics import add_noise

    check_noise(eta, floor_v_per_m)
    g = torch.Generator().manual_seed(seed)
    parts = [
        add_noise(f.to(torch.complex128), eta, generator=g, floor=floor_v_per_m)
        for f in field.split(chunk)
    ]
    return torch.cat(parts)
