"""3-DOF underactuated AUV in the horizontal plane (Sec II-A, eqs 1-5; limits of eq 20).

State per vehicle: earth-fixed pose ``eta = (x, y, theta)`` in (m, m, rad) and body-fixed velocity
``nu = (u, v, r)`` in (m/s, m/s, rad/s): surge, sway, yaw rate. Controls ``tau = (X, 0, N)``: surge
force (N) and yaw moment (N m); there is no sway actuator.

Model (eq 2) with a diagonal mass matrix ``M = diag(m11, m22, m33)`` (rigid body + added mass)::

    M nu_dot + C(nu) nu + D(nu) nu + G(eta) + sigma = tau
    C(nu) nu = (-m22 v r,  m11 u r,  (m22 - m11) u v)        rigid-body + added-mass Coriolis
    D(nu) nu = (d_lin + d_quad |nu|) * nu                     linear + quadratic damping
    G(eta)   = 0                                              neutrally buoyant, horizontal plane

Discretisation (eqs 4-5) with period dt. Eq 5 as printed drops ``C(nu) nu``; eq 2 has it and we keep
it. ``semi_implicit=True`` treats the damping implicitly (``nu_{t+1}`` in ``D(nu_t) nu_{t+1}``): the
quadratic sway/yaw drag of a small AUV makes explicit Euler unstable beyond dt ~ 0.05 s, while the
implicit form is stable at any dt and agrees with eq 5 to first order in dt.

An irrotational constant current ``V_c`` is handled exactly in the relative-velocity form
(Fossen 2011, Sec 10.3): ``nu`` is the velocity through the water and ``eta_dot = J nu + V_c``.
All functions are pure and batched over any leading shape.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor


def rotation(theta: Tensor) -> Tensor:
    """J(eta) of eq 3: body-to-earth rotation, (...,) rad -> (..., 3, 3)."""
    c, s = torch.cos(theta), torch.sin(theta)
    z, o = torch.zeros_like(theta), torch.ones_like(theta)
    return torch.stack(
        [torch.stack([c, -s, z], -1), torch.stack([s, c, z], -1), torch.stack([z, z, o], -1)], -2
    )


def to_body(vec: Tensor, cos: Tensor, sin: Tensor) -> Tensor:
    """Earth-fixed (..., 2) vectors in the body frame of heading theta: J(theta)^T v (eq 3's
    rotation, transposed); ``cos`` / ``sin`` of theta broadcast against ``vec[..., 0]``."""
    x, y = vec[..., 0], vec[..., 1]
    return torch.stack([cos * x + sin * y, cos * y - sin * x], -1)


def to_earth(vec: Tensor, cos: Tensor, sin: Tensor) -> Tensor:
    """Body-frame (..., 2) vectors in the earth frame: J(theta) v (eq 3)."""
    x, y = vec[..., 0], vec[..., 1]
    return torch.stack([cos * x - sin * y, sin * x + cos * y], -1)


def body_to_earth(nu: Tensor, theta: Tensor) -> Tensor:
    """J(theta) nu without forming J: (..., 3), (...,) -> (..., 3) earth-fixed rates."""
    xy = to_earth(nu[..., :2], torch.cos(theta), torch.sin(theta))
    return torch.cat([xy, nu[..., 2:]], -1)


def coriolis(nu: Tensor, mass: Tensor) -> Tensor:
    """C(nu) nu for a diagonal M = diag(m11, m22, m33): (..., 3), (3,) -> (..., 3) in N, N, N m.

    Rigid-body plus added-mass Coriolis and centripetal terms (Fossen 2011, Ch. 6), in 3 DOF.
    """
    coef = torch.stack([-mass[1], mass[0], mass[1] - mass[0]])
    first = nu[..., [1, 0, 0]]  # v, u, u
    second = nu[..., [2, 2, 1]]  # r, r, v
    return coef * first * second


def damping(nu: Tensor, lin: Tensor, quad: Tensor) -> Tensor:
    """D(nu) nu = (d_lin + d_quad |nu|) nu: (..., 3), (3,), (3,) -> (..., 3) in N, N, N m."""
    return (lin + quad * nu.abs()) * nu


def wrap_angle(theta: Tensor) -> Tensor:
    """Wrap angles to [-pi, pi)."""
    return torch.remainder(theta + math.pi, 2 * math.pi) - math.pi


def apply_limits(
    nu_new: Tensor,
    nu_old: Tensor,
    dt: float,
    *,
    max_speed: float,
    max_accel: float,
    max_yaw_rate: float,
) -> Tensor:
    """Enforce Table I / eq 20: |d(u,v)/dt| <= max_accel, |(u,v)| <= max_speed, |r| <= max_yaw_rate.

    The acceleration limit scales the change of the linear velocity (direction kept); the speed
    limit then scales (u, v) back onto the disc of radius ``max_speed``. Shapes (..., 3); units SI.
    """
    dv = nu_new[..., :2] - nu_old[..., :2]
    dv_norm = dv.norm(dim=-1, keepdim=True)
    lim = max_accel * dt
    dv = dv * torch.clamp(lim / dv_norm.clamp_min(1e-12), max=1.0)
    uv = nu_old[..., :2] + dv
    speed = uv.norm(dim=-1, keepdim=True)
    uv = uv * torch.clamp(max_speed / speed.clamp_min(1e-12), max=1.0)
    r = nu_new[..., 2:].clamp(-max_yaw_rate, max_yaw_rate)
    return torch.cat([uv, r], -1)


def auv_step(
    eta: Tensor,
    nu: Tensor,
    tau: Tensor,
    *,
    mass: Tensor,
    lin_damping: Tensor,
    quad_damping: Tensor,
    dt: float,
    max_speed: float,
    max_accel: float,
    max_yaw_rate: float,
    sigma: Tensor | None = None,
    current: Tensor | None = None,
    semi_implicit: bool = True,
) -> tuple[Tensor, Tensor]:
    """One control period of eqs 4-5 (with the limits of eq 20).

    Args:
        eta: (..., 3) pose (x m, y m, theta rad), earth-fixed.
        nu: (..., 3) body velocity (u m/s, v m/s, r rad/s) relative to the water.
        tau: (..., 3) control (surge N, sway N (0 for this vehicle), yaw N m).
        mass: (3,) diagonal of M (kg, kg, kg m^2), rigid body plus added mass.
        lin_damping, quad_damping: (3,) damping coefficients (kg/s..., kg/m...), non-negative.
        dt: period Delta T in s.
        sigma: (..., 3) disturbance force of eq 2 (N, N, N m) or None.
        current: (2,) or (..., 2) earth-fixed current in m/s or None.
        semi_implicit: damping implicit (stable); False gives eq 5 exactly as written (+ C nu).

    Returns:
        ``(eta_next, nu_next)``: eq 4 advances the pose with ``nu_t``; eq 5 the velocity; theta is
        wrapped to [-pi, pi).
    """
    rates = body_to_earth(nu, eta[..., 2])
    if current is not None:
        rates = rates + torch.nn.functional.pad(current.expand_as(rates[..., :2]), (0, 1))
    eta_next = eta + dt * rates
    eta_next = torch.cat([eta_next[..., :2], wrap_angle(eta_next[..., 2:])], -1)

    force = tau - coriolis(nu, mass)
    if sigma is not None:
        force = force - sigma
    h = dt / mass  # (3,)
    if semi_implicit:
        nu_next = (nu + h * force) / (1.0 + h * lin_damping + (h * quad_damping) * nu.abs())
    else:
        nu_next = nu + h * (force - damping(nu, lin_damping, quad_damping))
    nu_next = apply_limits(
        nu_next, nu, dt, max_speed=max_speed, max_accel=max_accel, max_yaw_rate=max_yaw_rate
    )
    return eta_next, nu_next
