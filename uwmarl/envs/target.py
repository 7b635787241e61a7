"""The target: how it moves, and where the AUVs believe it is.

**Motion models** (registry ``TARGET_MOTIONS``; all keep the target inside the site and steer it
around obstacles, at a constant speed below the AUVs'):

* ``static``: does not move.
* ``scripted``: loops through a fixed list of waypoints.
* ``random_waypoints``: heads to a random free point, draws a new one on arrival.
* ``evasive``: flees the nearest AUV when it comes within ``flee_radius_m``, else wanders like
  ``random_waypoints``.

Motion state is a dict of tensors: ``pos`` (B, 2) m, ``vel`` (B, 2) m/s, ``goal`` (B, 2) m and
``wp`` (B,) long (scripted waypoint index).

**Position sources** (registry ``TARGET_SOURCES``): the estimate of the target position that the
base station broadcasts to the AUVs.

* ``truth``: the true position.
* ``noisy``: the true position plus fresh Gaussian noise (``sigma`` m per axis) every step.
* ``localizer``: the localization stage (Sec II-D). Every ``refresh_every`` steps the shaft-rate
  field at the tracking-site seafloor sensors is computed from the true position, corrupted with
  the noise of eq 16, and handed to an estimator ``readings -> xy``; the estimate is held between
  refreshes (it goes stale while the target moves).

An estimator is any callable satisfying :class:`TargetEstimator`; built ones come from the
``ESTIMATORS`` registry (``grid_match`` here; trained localizers register themselves there).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import torch
from torch import Tensor

from uwmarl.envs.scenario import sample_free_points
from uwmarl.utils.errors import ConfigError

# ----------------------------------------------------------------------------- steering


def steer(
    pos: Tensor,
    desired: Tensor,
    bounds: Tensor,
    centres: Tensor,
    radii: Tensor,
    avoid_distance_m: float,
) -> Tensor:
    """Unit heading (B, 2) from a desired direction (B, 2), bent around obstacles and walls.

    Within ``avoid_distance_m`` of an obstacle surface a repulsive and a tangential push (on the
    side the desired direction already points to) are added, growing linearly as the gap closes;
    walls push inwards the same way.
    """
    out = desired
    if centres.shape[0]:
        rel = pos.unsqueeze(-2) - centres  # (B, K, 2)
        dist = rel.norm(dim=-1, keepdim=True).clamp_min(1e-6)
        away = rel / dist
        w = (2.0 - (dist - radii.unsqueeze(-1)) * (2.0 / avoid_distance_m)).clamp(0.0, 2.0)
        tang = torch.stack([-away[..., 1], away[..., 0]], -1)  # away rotated by +90 degrees
        ahead = (tang * desired.unsqueeze(-2)).sum(-1, keepdim=True) >= 0
        out = out + (w * (away + torch.where(ahead, tang, -tang))).sum(-2)
    k = 2.0 / avoid_distance_m
    push_lo = (2.0 - (pos - bounds[0]) * k).clamp(0.0, 2.0)
    push_hi = (2.0 - (bounds[1] - pos) * k).clamp(0.0, 2.0)
    out = out + (push_lo - push_hi)
    return out / out.norm(dim=-1, keepdim=True).clamp_min(1e-6)


def _unit(v: Tensor) -> Tensor:
    return v / v.norm(dim=-1, keepdim=True).clamp_min(1e-6)


# ----------------------------------------------------------------------------- motion models


@dataclass
class Arena:
    """Static geometry the target moves in (tensors on the env's device)."""

    bounds: Tensor
    """(2, 2) [[x_min, y_min], [x_max, y_max]] in m."""
    centres: Tensor
    """(K, 2) obstacle centres in m."""
    radii: Tensor
    """(K,) obstacle radii in m."""


class TargetMotion:
    """Base motion model. Subclasses implement :meth:`desired` (a direction)."""

    def __init__(
        self,
        arena: Arena,
        *,
        speed_mps: float,
        dt_s: float,
        avoid_distance_m: float,
        clearance_m: float,
        waypoints_m: Tensor | None = None,
        flee_radius_m: float = 8.0,
    ) -> None:
        self.arena = arena
        self.speed = speed_mps
        self.dt = dt_s
        self.avoid = avoid_distance_m
        self.clearance = clearance_m
        self.waypoints = waypoints_m
        self.flee_radius = flee_radius_m

    def reset(self, state: dict[str, Tensor], generator: torch.Generator) -> dict[str, Tensor]:
        """New motion state for freshly placed targets (``state["pos"]`` set by the caller)."""
        state = dict(state)
        state["vel"] = torch.zeros_like(state["pos"])
        state["goal"] = self._new_goal(state["pos"], generator)
        state["wp"] = torch.zeros(
            state["pos"].shape[0], dtype=torch.long, device=state["pos"].device
        )
        return state

    def _new_goal(self, pos: Tensor, generator: torch.Generator) -> Tensor:
        a = self.arena
        return sample_free_points(
            pos.shape[0], a.bounds, a.centres, a.radii, self.clearance, generator
        )

    def desired(self, state: dict[str, Tensor], auv_xy: Tensor) -> Tensor:
        """Desired direction (B, 2) before obstacle avoidance."""
        return _unit(state["goal"] - state["pos"])

    def step(
        self, state: dict[str, Tensor], auv_xy: Tensor, generator: torch.Generator
    ) -> dict[str, Tensor]:
        """Advance by dt. ``auv_xy`` (B, N, 2) m (used by ``evasive``)."""
        a = self.arena
        heading = steer(
            state["pos"], self.desired(state, auv_xy), a.bounds, a.centres, a.radii, self.avoid
        )
        vel = self.speed * heading
        pos = state["pos"] + self.dt * vel
        margin = 0.25
        pos = torch.maximum(torch.minimum(pos, a.bounds[1] - margin), a.bounds[0] + margin)
        new = dict(state, pos=pos, vel=vel)
        return self._advance_goal(new, generator)

    def _advance_goal(
        self, state: dict[str, Tensor], generator: torch.Generator
    ) -> dict[str, Tensor]:
        arrived = (state["goal"] - state["pos"]).norm(dim=-1) < max(self.speed * self.dt, 0.5)
        idx = arrived.nonzero().squeeze(-1)
        if idx.numel():
            goal = self._new_goal(state["pos"][idx], generator)
            state["goal"] = state["goal"].index_copy(0, idx, goal)
        return state


class StaticMotion(TargetMotion):
    """The target stays where it was placed."""

    def step(self, state, auv_xy, generator):
        return dict(state, vel=torch.zeros_like(state["vel"]))


class ScriptedMotion(TargetMotion):
    """Loop through ``waypoints_m`` (W, 2) in order, from the first one not at the start."""

    def reset(self, state, generator):
        state = dict(state)
        pos = state["pos"]
        wps = self.waypoints
        at_first = (pos - wps[0]).norm(dim=-1) < 0.5
        wp = at_first.long() % wps.shape[0]
        state.update(vel=torch.zeros_like(pos), wp=wp, goal=wps[wp])
        return state

    def _advance_goal(self, state, generator):
        arrived = (state["goal"] - state["pos"]).norm(dim=-1) < max(self.speed * self.dt, 0.5)
        wp = torch.where(arrived, (state["wp"] + 1) % self.waypoints.shape[0], state["wp"])
        state["wp"] = wp
        state["goal"] = self.waypoints[wp]
        return state


class RandomWaypointMotion(TargetMotion):
    """Head to a random free point; draw a new one on arrival."""


class EvasiveMotion(TargetMotion):
    """Flee the nearest AUV within ``flee_radius_m`` (walls and obstacles avoided), else wander."""

    def desired(self, state, auv_xy):
        rel = state["pos"].unsqueeze(-2) - auv_xy  # (B, N, 2)
        dist = rel.norm(dim=-1)
        near = dist.argmin(-1, keepdim=True)
        away = rel.gather(-2, near.unsqueeze(-1).expand(-1, 1, 2)).squeeze(-2)
        dmin = dist.gather(-1, near)
        wander = _unit(state["goal"] - state["pos"])
        return torch.where(dmin < self.flee_radius, _unit(away), wander)


TARGET_MOTIONS: dict[str, type[TargetMotion]] = {
    "static": StaticMotion,
    "scripted": ScriptedMotion,
    "random_waypoints": RandomWaypointMotion,
    "evasive": EvasiveMotion,
}


def register_motion(name: str, cls: type[TargetMotion]) -> None:
    """Add a motion model under ``name`` (selectable as ``env.target.motion=<name>``)."""
    TARGET_MOTIONS[name] = cls


# ----------------------------------------------------------------------------- sources


@runtime_checkable
class TargetEstimator(Protocol):
    """A localizer: sensor readings -> estimated target position.

    ``readings``: complex128 (B, R, 3), the (noisy) field (Ex, Ey, Ez) in V/m at the R sensors.
    Returns (B, 2) float, the estimated (x, y) in m. Feature extraction and normalisation are the
    estimator's own business (it was trained with them).
    """

    def __call__(self, readings: Tensor) -> Tensor: ...


FieldFn = Callable[[Tensor], Tensor]
"""``src_xy`` float64 (B, 2) m -> complex128 (B, R, 3) V/m at the sensors."""
NoiseFn = Callable[[Tensor, float, torch.Generator], Tensor]
"""``(E, eta, generator) -> noisy E`` (eq 16)."""


class TargetSource:
    """Base: the estimate is the truth. ``reset`` / ``step`` return (B, 2) estimates."""

    def reset(self, true_xy: Tensor, generator: torch.Generator) -> Tensor:
        return true_xy.clone()

    def step(
        self, true_xy: Tensor, estimate: Tensor, step_count: Tensor, generator: torch.Generator
    ) -> Tensor:
        """New estimate after a step; ``step_count`` (B,) steps since each env's reset."""
        return true_xy.clone()


class TruthSource(TargetSource):
    """The AUVs receive the true target position."""


class NoisySource(TargetSource):
    """True position plus i.i.d. Gaussian noise of std ``sigma_m`` per axis, every step."""

    def __init__(self, sigma_m: float) -> None:
        self.sigma = sigma_m

    def _noisy(self, true_xy: Tensor, generator: torch.Generator) -> Tensor:
        noise = torch.randn(
            true_xy.shape, generator=generator, device=true_xy.device, dtype=true_xy.dtype
        )
        return true_xy + self.sigma * noise

    def reset(self, true_xy, generator):
        return self._noisy(true_xy, generator)

    def step(self, true_xy, estimate, step_count, generator):
        return self._noisy(true_xy, generator)


class LocalizerSource(TargetSource):
    """The localization stage: field at the sensors (true position) + eq 16 noise -> estimator.

    Args:
        field_fn: maps float64 (B, 2) source positions to complex128 (B, R, 3) sensor fields.
        noise_fn: ``(E, eta, generator) -> E + G`` with G of eq 16.
        estimator: a :class:`TargetEstimator`.
        eta: relative noise level of eq 16.
        refresh_every: recompute every k steps (per env, counted from its reset); held in between.
    """

    def __init__(
        self,
        field_fn: FieldFn,
        noise_fn: NoiseFn,
        estimator: TargetEstimator,
        *,
        eta: float,
        refresh_every: int,
    ) -> None:
        self.field_fn = field_fn
        self.noise_fn = noise_fn
        self.estimator = estimator
        self.eta = eta
        self.k = refresh_every

    def readings(self, true_xy: Tensor, generator: torch.Generator) -> Tensor:
        """Noisy sensor readings complex128 (B, R, 3) for true positions (B, 2)."""
        field = self.field_fn(true_xy.to(torch.float64))
        return self.noise_fn(field, self.eta, generator)

    def _estimate(self, true_xy: Tensor, generator: torch.Generator) -> Tensor:
        est = self.estimator(self.readings(true_xy, generator))
        return est.to(device=true_xy.device, dtype=true_xy.dtype)

    def reset(self, true_xy, generator):
        return self._estimate(true_xy, generator)

    def step(self, true_xy, estimate, step_count, generator):
        due = (step_count % self.k) == 0
        if not bool(due.any()):
            return estimate
        return torch.where(due.unsqueeze(-1), self._estimate(true_xy, generator), estimate)


TARGET_SOURCES = ("truth", "noisy", "localizer")


# ----------------------------------------------------------------------------- estimators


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
    """A network trained by ``uwmarl-localize`` (imported lazily: the localization stage)."""
    if not ctx.checkpoint:
        raise ConfigError(
            "env.source.localizer.estimator=trained needs env.source.localizer.checkpoint=PATH"
        )
    from uwmarl.localization.estimator import TrainedLocalizer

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
    from uwmarl.localization.layout import sensor_positions

    return sensor_positions(site_m=site, n_lines=n_lines, sensors_per_line=per_line,
                            line_y_m=None, seafloor_m=depth_m)


def hed_field_fn(sensors_xyz: Tensor, physics, *, r_max_m: float) -> FieldFn:
    """The fast tabulated HED field of the physics stage at fixed sensors (imported lazily).

    ``physics`` is a :class:`uwmarl.config.PhysicsConfig` (its ``field_kwargs`` validates it);
    ``r_max_m`` is the largest source-sensor offset to tabulate (the site diagonal suffices).
    """
    from uwmarl.physics import FieldTable  # the physics stage; heavy, so only when used

    table = FieldTable(sensors_xyz, source_depth=physics.source_depth_m, r_max=r_max_m,
                       **physics.field_kwargs())

    def field(src_xy: Tensor) -> Tensor:
        return table(src_xy, moment=physics.moment_am, heading=physics.heading_rad)

    return field


def eq16_noise_fn(floor_v_per_m: float = 0.0) -> NoiseFn:
    """Eq 16 noise from the physics stage (imported lazily)."""
    from uwmarl.physics import add_noise

    def noise(field: Tensor, eta: float, generator: torch.Generator) -> Tensor:
        return add_noise(field, eta, generator=generator, floor=floor_v_per_m)

    return noise


__all__ = [
    "ESTIMATORS",
    "TARGET_MOTIONS",
    "TARGET_SOURCES",
    "Arena",
    "EstimatorContext",
    "GridMatchEstimator",
    "LocalizerSource",
    "NoisySource",
    "TargetEstimator",
    "TargetMotion",
    "TargetSource",
    "TruthSource",
    "eq16_noise_fn",
    "hed_field_fn",
    "register_estimator",
    "register_motion",
    "steer",
    "tracking_sensors",
]
