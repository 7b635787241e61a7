"""The fusion of the two stages (Algorithm 1): what fills the env's ``localizer`` position source.

:func:`localizer_source` builds a :class:`uwmarl.envs.target_feed.LocalizerSource` from the env's
``source.localizer`` config: the tracking-site sensors (:func:`tracking_sensors`, the layout of the
localization datasets), the fast tabulated HED field at them (:func:`hed_field_fn`, stage 1a),
eq 16 noise (:func:`eq16_noise_fn`) and an estimator from :data:`ESTIMATORS`:

* ``grid_match``: the matched-field baseline :class:`GridMatchEstimator` (no training);
* ``trained``: a network trained by ``uwmarl-localize`` (:class:`uwmarl.fusion.estimators.
  TrainedLocalizer`), which refuses sensors or an earth model other than its own.

An estimator is any callable satisfying :class:`uwmarl.envs.target_feed.TargetEstimator`;
:func:`register_estimator` makes a new one selectable by name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

from uwmarl.envs.target_feed import FieldFn, LocalizerSource, NoiseFn, TargetEstimator
from uwmarl.localization.layout import sensor_positions
from uwmarl.physics import FieldTable, add_noise
from uwmarl.utils.errors import ConfigError


class GridMatchEstimator:
    """Matched-field baseline: the grid point whose noise-free field best fits the readings.

    Minimises the relative misfit ``sum_i |d_i - F_i(g)|^2 / |d_i|^2`` (eq 15 with eq 17-style
    weights, r_i = 1) over a regular grid of candidate positions, as two matrix products.
    Needs no training; its error is about the grid spacing when the noise is small.
    """

    def __init__(self, field_fn: FieldFn, site: tuple[float, float, float, float], step_m: float):
        x0, x1, y0, y1 = site
        xs = torch.arange(x0 + step_m / 2, x1, step_m, dtype=torch.float64)
        ys = torch.arange(y0 + step_m / 2, y1, step_m, dtype=torch.float64)
        gx, gy = torch.meshgrid(xs, ys, indexing="ij")
        self.grid = torch.stack([gx.reshape(-1), gy.reshape(-1)], -1)  # (G, 2)
        table = field_fn(self.grid).reshape(self.grid.shape[0], -1)  # (G, R*3) complex
        self.table_conj = table.conj().T.contiguous()  # (R*3, G)
        self.table_abs2 = (table.abs() ** 2).T.contiguous()  # (R*3, G)

    def __call__(self, readings: Tensor) -> Tensor:
        d = readings.reshape(readings.shape[0], -1).to(torch.complex128)
        w = 1.0 / (d.abs() ** 2).clamp_min(1e-300)
        cross = ((d * w) @ self.table_conj.to(d.device)).real
        misfit = (w @ self.table_abs2.to(d.device)) - 2.0 * cross
        return self.grid.to(d.device)[misfit.argmin(-1)]


@dataclass
class EstimatorContext:
    """What an estimator factory may use to build itself."""

    field_fn: FieldFn
    """Noise-free field at the sensors, see :data:`FieldFn`."""
    sensors_xyz: Tensor
    """(R, 3) float64 sensor positions in m (z positive down)."""
    site: tuple[float, float, float, float]
    """The tracking site in m."""
    grid_step_m: float
    """Grid spacing hint in m."""
    checkpoint: str | None
    """Path of a trained estimator, if any."""
    physics: object | None = None
    """The env's earth model (``PhysicsConfig``); a trained estimator checks it against its own."""


def _trained(ctx: EstimatorContext) -> TargetEstimator:
    """A network trained by ``uwmarl-localize``."""
    if not ctx.checkpoint:
        raise ConfigError(
            "env.source.localizer.estimator=trained needs env.source.localizer.checkpoint=PATH"
        )
    from uwmarl.fusion.estimators import TrainedLocalizer

    return TrainedLocalizer(ctx.checkpoint, sensors_xyz=ctx.sensors_xyz, physics=ctx.physics)


ESTIMATORS: dict[str, Callable[[EstimatorContext], TargetEstimator]] = {
    "grid_match": lambda ctx: GridMatchEstimator(ctx.field_fn, ctx.site, ctx.grid_step_m),
    "trained": _trained,
}


def register_estimator(name: str, factory: Callable[[EstimatorContext], TargetEstimator]) -> None:
    """Make a localizer selectable as ``env.source.localizer.estimator=<name>``."""
    ESTIMATORS[name] = factory


def tracking_sensors(
    site: tuple[float, float, float, float], n_lines: int, per_line: int, depth_m: float
) -> Tensor:
    """(R, 3) float64 seafloor sensors: ``n_lines`` lines along x, cell-centred in the site.

    The same layout as the localization stage's datasets
    (:func:`uwmarl.localization.layout.sensor_positions`), so a localizer trained there reads the
    env's sensors in the order it was trained on.
    """
    return sensor_positions(site_m=site, n_lines=n_lines, sensors_per_line=per_line,
                            line_y_m=None, seafloor_m=depth_m)


def hed_field_fn(sensors_xyz: Tensor, physics, *, r_max_m: float) -> FieldFn:
    """The fast tabulated HED field of the physics stage at fixed sensors.

    ``physics`` is a :class:`uwmarl.config.PhysicsConfig` (its ``field_kwargs`` validates it);
    ``r_max_m`` is the largest source-sensor offset to tabulate (the site diagonal suffices).
    """
    table = FieldTable(sensors_xyz, source_depth=physics.source_depth_m, r_max=r_max_m,
                       **physics.field_kwargs())

    def field(src_xy: Tensor) -> Tensor:
        return table(src_xy, moment=physics.moment_am, heading=physics.heading_rad)

    return field


def eq16_noise_fn(floor_v_per_m: float = 0.0) -> NoiseFn:
    """Eq 16 noise from the physics stage."""
    def noise(field: Tensor, eta: float, generator: torch.Generator) -> Tensor:
        return add_noise(field, eta, generator=generator, floor=floor_v_per_m)

    return noise


def localizer_source(loc, *, site, diagonal_m: float, dt_s: float,
                     estimator: TargetEstimator | None = None,
                     field_fn: FieldFn | None = None,
                     noise_fn: NoiseFn | None = None) -> LocalizerSource:
    """The ``localizer`` position source of an env config's ``source.localizer`` node ``loc``
    on the site ``site`` = (x0, x1, y0, y1) m whose diagonal is ``diagonal_m``; ``estimator`` /
    ``field_fn`` / ``noise_fn`` replace the configured ones (tests, custom localizers); ``dt_s``
    is the env's control period (the predictor's clock). The source's ``sensors_xyz`` is the
    (R, 3) sensor layout."""
    ph = loc.physics
    site = tuple(float(v) for v in site)
    sensors = tracking_sensors(site, loc.n_lines, loc.sensors_per_line, ph.depth_m[1])
    if field_fn is None:
        field_fn = hed_field_fn(sensors, ph, r_max_m=1.5 * diagonal_m)
    if noise_fn is None:
        noise_fn = eq16_noise_fn(loc.noise_floor_v_per_m)
    if estimator is None:
        ctx = EstimatorContext(field_fn, sensors, site, loc.grid_step_m, loc.checkpoint,
                               physics=ph)  # fmt: skip
        estimator = ESTIMATORS[loc.estimator](ctx)
    source = LocalizerSource(field_fn, noise_fn, estimator, eta=loc.noise_eta,
                             refresh_every=loc.refresh_every, predict=loc.predict, dt_s=dt_s,
                             max_speed_mps=loc.predict_max_speed_mps)  # fmt: skip
    source.sensors_xyz = sensors
    return source


__all__ = [
    "ESTIMATORS",
    "EstimatorContext",
    "GridMatchEstimator",
    "eq16_noise_fn",
    "hed_field_fn",
    "localizer_source",
    "register_estimator",
    "tracking_sensors",
]
