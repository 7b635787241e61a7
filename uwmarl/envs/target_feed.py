"""Where the AUVs believe the target is: the position sources (registry ``SOURCES``).

The base station broadcasts an estimate of the target position to the AUVs:

* ``truth``: the true position.
* ``noisy``: the true position plus fresh Gaussian noise (``sigma`` m per axis) every step.
* ``localizer``: the localization stage (Sec II-D, Algorithm 1). Every ``refresh_every`` steps
  the shaft-rate field at the tracking-site seafloor sensors is computed from the true position,
  corrupted with the noise of eq 16, and handed to an estimator ``readings -> xy`` (a *fix*).
  Between fixes a predictor (registry ``PREDICTORS``) says what the base station broadcasts:
  ``hold`` keeps the last fix (it goes stale while the target moves; Algorithm 1 as written),
  ``constant_velocity`` (beyond the paper) extrapolates it with the velocity of the last two
  fixes, capped at ``predict_max_speed_mps``.

A source's per-env state is a dict of (B, ...) tensors with at least ``est`` (B, 2), the
broadcast estimate; the env keeps it like the target's motion state (partial resets copy rows).

:class:`LocalizerSource` is generic (a field function, a noise function and an estimator); what
fills it (the HED field table, eq 16, the grid-match or trained estimators) is stage 1 and lives in
:mod:`uwmarl.fusion.sources`. This module is the one place where ``envs`` reaches that stage, and
it does so lazily, only for ``source.kind=localizer``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import torch
from torch import Tensor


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


State = dict[str, Tensor]
"""A source's per-env state: ``est`` (B, 2), the broadcast estimate, plus the source's own."""


class TargetSource:
    """Base: the estimate is the truth. ``reset`` / ``step`` return the new state, whose keys
    are ``state_keys`` (each (B, 2))."""

    state_keys: tuple[str, ...] = ("est",)

    def reset(self, true_xy: Tensor, generator: torch.Generator) -> State:
        return {"est": true_xy.clone()}

    def step(
        self, true_xy: Tensor, state: State, step_count: Tensor, generator: torch.Generator
    ) -> State:
        """State after a step; ``step_count`` (B,) steps since each env's reset."""
        return {"est": true_xy.clone()}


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
        return {"est": self._noisy(true_xy, generator)}

    def step(self, true_xy, state, step_count, generator):
        return {"est": self._noisy(true_xy, generator)}


# ----------------------------------------------------------------------------- predictors


def hold(fix: Tensor, vel: Tensor, age_s: Tensor) -> Tensor:
    """The last fix, as it is (Algorithm 1 as written)."""
    return fix


def constant_velocity(fix: Tensor, vel: Tensor, age_s: Tensor) -> Tensor:
    """The last fix moved on at the velocity of the last two fixes for the fix's age."""
    return fix + vel * age_s.unsqueeze(-1)


#: ``source.localizer.predict`` -> ``(fix (B, 2) m, velocity (B, 2) m/s, age (B,) s) -> (B, 2)``
PREDICTORS: dict[str, Callable[[Tensor, Tensor, Tensor], Tensor]] = {
    "hold": hold,
    "constant_velocity": constant_velocity,
}


class LocalizerSource(TargetSource):
    """The localization stage: field at the sensors (true position) + eq 16 noise -> estimator.

    Args:
        field_fn: maps float64 (B, 2) source positions to complex128 (B, R, 3) sensor fields.
        noise_fn: ``(E, eta, generator) -> E + G`` with G of eq 16.
        estimator: a :class:`TargetEstimator`.
        eta: relative noise level of eq 16.
        refresh_every: a new fix every k steps (per env, counted from its reset).
        predict: a :data:`PREDICTORS` name: the broadcast estimate between fixes.
        dt_s: the env's control period (the fixes' age in s).
        max_speed_mps: cap on the fix velocity's norm (a gross fix or a respawned target must
            not send the extrapolation across the site).

    State: ``est`` (broadcast), ``fix`` (the last fix) and ``vel`` (the velocity between the
    last two fixes; 0 until a second fix).
    """

    state_keys = ("est", "fix", "vel")

    def __init__(
        self,
        field_fn: FieldFn,
        noise_fn: NoiseFn,
        estimator: TargetEstimator,
        *,
        eta: float,
        refresh_every: int,
        predict: str,
        dt_s: float,
        max_speed_mps: float,
    ) -> None:
        self.field_fn = field_fn
        self.noise_fn = noise_fn
        self.estimator = estimator
        self.eta = eta
        self.k = refresh_every
        self.predict = PREDICTORS[predict]
        self.dt = dt_s
        self.max_speed = max_speed_mps

    def readings(self, true_xy: Tensor, generator: torch.Generator) -> Tensor:
        """Noisy sensor readings complex128 (B, R, 3) for true positions (B, 2)."""
        field = self.field_fn(true_xy.to(torch.float64))
        return self.noise_fn(field, self.eta, generator)

    def _estimate(self, true_xy: Tensor, generator: torch.Generator) -> Tensor:
        est = self.estimator(self.readings(true_xy, generator))
        return est.to(device=true_xy.device, dtype=true_xy.dtype)

    def reset(self, true_xy, generator):
        fix = self._estimate(true_xy, generator)
        return {"est": fix, "fix": fix.clone(), "vel": torch.zeros_like(fix)}

    def step(self, true_xy, state, step_count, generator):
        fix, vel = state["fix"], state["vel"]
        due = (step_count % self.k) == 0
        if bool(due.any()):
            new = self._estimate(true_xy, generator)
            v = (new - fix) / (self.k * self.dt)
            v = v * (self.max_speed / v.norm(dim=-1, keepdim=True).clamp_min(self.max_speed))
            d = due.unsqueeze(-1)
            fix, vel = torch.where(d, new, fix), torch.where(d, v, vel)
        age_s = (step_count % self.k).to(fix.dtype) * self.dt
        return {"est": self.predict(fix, vel, age_s), "fix": fix, "vel": vel}




def _localizer(src, *, site, diagonal_m: float, dt_s: float, estimator=None, field_fn=None,
               noise_fn=None) -> LocalizerSource:
    from uwmarl.fusion.sources import localizer_source  # stage 1: only when asked for

    return localizer_source(src.localizer, site=site, diagonal_m=diagonal_m, dt_s=dt_s,
                            estimator=estimator, field_fn=field_fn, noise_fn=noise_fn)  # fmt: skip


#: ``source.kind`` -> ``(source config, *, site, diagonal_m, dt_s, estimator, field_fn, noise_fn)
#: -> TargetSource``
SOURCES: dict[str, Callable[..., TargetSource]] = {
    "truth": lambda src, **_: TruthSource(),
    "noisy": lambda src, **_: NoisySource(src.noise_std_m),
    "localizer": _localizer,
}


def estimator_names() -> list[str]:
    """The names ``source.localizer.estimator`` accepts (the fusion stage's registry)."""
    from uwmarl.fusion.sources import ESTIMATORS

    return list(ESTIMATORS)


__all__ = [
    "SOURCES",
    "FieldFn",
    "LocalizerSource",
    "NoiseFn",
    "NoisySource",
    "PREDICTORS",
    "State",
    "TargetEstimator",
    "TargetSource",
    "TruthSource",
    "estimator_names",
]
