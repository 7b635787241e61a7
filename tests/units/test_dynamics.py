"""AUV dynamics (eqs 1-5, 20): hand-computed steps, limits, frames."""

from __future__ import annotations

import math

import pytest
import torch

from uwmarl.envs import dynamics

MASS = torch.tensor([31.41, 65.98, 8.33])
LIN = torch.tensor([0.0, 42.9, 3.0])
QUAD = torch.tensor([1.62, 1310.0, 94.0])
LIMITS = dict(max_speed=3.0, max_accel=5.0, max_yaw_rate=1.6)


def step(eta, nu, tau, dt=0.2, **kw):
    args = dict(mass=MASS, lin_damping=LIN, quad_damping=QUAD, dt=dt, **LIMITS)
    args.update(kw)
    return dynamics.auv_step(
        torch.tensor(eta, dtype=torch.float64),
        torch.tensor(nu, dtype=torch.float64),
        torch.tensor(tau, dtype=torch.float64),
        **{k: (v.double() if isinstance(v, torch.Tensor) else v) for k, v in args.items()},
    )


def test_rotation_is_eq3_and_orthogonal():
    th = torch.tensor([0.3, -2.0])
    j = dynamics.rotation(th)
    c, s = math.cos(0.3), math.sin(0.3)
    assert torch.allclose(j[0], torch.tensor([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))
    eye = torch.eye(3).expand(2, 3, 3)
    assert torch.allclose(j @ j.transpose(-1, -2), eye, atol=1e-6)
    nu = torch.tensor([[1.0, 0.5, 0.2], [0.3, -0.1, 1.0]])
    assert torch.allclose(dynamics.body_to_earth(nu, th), (j @ nu.unsqueeze(-1)).squeeze(-1))


def test_euler_step_matches_hand_computation():
    # eta = (1, 2, pi/2), nu = (1, 0.1, 0.2), tau = (20, 0, 5), dt = 0.1, explicit eq 5
    dt = 0.1
    eta, nu, tau = [1.0, 2.0, math.pi / 2], [1.0, 0.1, 0.2], [20.0, 0.0, 5.0]
    e1, n1 = step(eta, nu, tau, dt=dt, semi_implicit=False)
    # eq 4: x += dt (cos th u - sin th v) = 1 + 0.1 (0 - 0.1); y += dt (sin th u + cos th v) = 2.1
    assert e1[0].item() == pytest.approx(0.99, abs=1e-9)
    assert e1[1].item() == pytest.approx(2.1, abs=1e-9)
    assert e1[2].item() == pytest.approx(math.pi / 2 + 0.02, abs=1e-9)
    m11, m22, m33 = MASS.double().tolist()
    u, v, r = nu
    cor = [-m22 * v * r, m11 * u * r, (m22 - m11) * u * v]
    dmp = [(0.0 + 1.62 * u) * u, (42.9 + 1310.0 * v) * v, (3.0 + 94.0 * r) * r]
    want = [nu[i] + dt * (tau[i] - cor[i] - dmp[i]) / [m11, m22, m33][i] for i in range(3)]
    # the sway change exceeds nothing here: |d(u,v)| / dt < 5 m/s^2
    assert n1.tolist() == pytest.approx(want, abs=1e-9)


def test_semi_implicit_matches_hand_computation_and_euler_to_first_order():
    dt = 0.1
    eta, nu, tau = [0.0, 0.0, 0.0], [1.0, 0.1, 0.2], [20.0, 0.0, 5.0]
    _, n1 = step(eta, nu, tau, dt=dt)
    m = MASS.double()
    nu_t = torch.tensor(nu, dtype=torch.float64)
    cor = dynamics.coriolis(nu_t, m)
    want = (nu_t + dt * (torch.tensor(tau, dtype=torch.float64) - cor) / m) / (
        1 + dt * (LIN.double() + QUAD.double() * nu_t.abs()) / m
    )
    assert torch.allclose(n1, want, atol=1e-12)
    # both integrators agree to O(dt^2) for a small step
    small = 1e-3
    _, a = step(eta, nu, tau, dt=small)
    _, b = step(eta, nu, tau, dt=small, semi_implicit=False)
    assert (a - b).abs().max().item() < 5 * small**2 * 1e3


def test_semi_implicit_is_stable_where_euler_blows_up():
    # yaw at 1.5 rad/s, no moment: quadratic drag 94 r^2 / 8.33 makes explicit Euler at dt = 0.5
    # overshoot through zero; the implicit form decays monotonically.
    _, ni = step([0, 0, 0], [0.0, 0.0, 1.5], [0, 0, 0], dt=0.5)
    _, ne = step([0, 0, 0], [0.0, 0.0, 1.5], [0, 0, 0], dt=0.5, semi_implicit=False)
    assert 0.0 < ni[2].item() < 1.5
    assert ne[2].item() < 0.0  # overshoot (then clipped to the yaw-rate limit)


def test_coriolis_does_no_work():
    nu = torch.randn(100, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    power = (dynamics.coriolis(nu, MASS.double()) * nu).sum(-1)
    assert power.abs().max().item() < 1e-12


def test_speed_acceleration_and_yaw_rate_limits():
    # huge surge force from rest: acceleration capped at 5 m/s^2
    _, n1 = step([0, 0, 0], [0, 0, 0], [1e5, 0, 0], dt=0.2)
    assert n1[0].item() == pytest.approx(5.0 * 0.2, rel=1e-9)
    # near top speed: |(u, v)| capped at 3 m/s
    _, n2 = step([0, 0, 0], [2.9, 0.5, 0], [1e4, 0, 0], dt=0.2, max_accel=1e9)
    assert n2[:2].norm().item() == pytest.approx(3.0, rel=1e-9)
    # yaw rate capped at 1.6 rad/s
    _, n3 = step([0, 0, 0], [0, 0, 1.5], [0, 0, 1e5], dt=0.2)
    assert n3[2].item() == pytest.approx(1.6)


def test_steady_surge_speed_balances_drag():
    # tau = d_quad u^2 + d_lin u: at 150 N the terminal speed would be sqrt(150 / 1.62) = 9.6 m/s,
    # so the speed limit binds; at 10 N it is sqrt(10 / 1.62) = 2.48 m/s.
    nu = torch.zeros(3, dtype=torch.float64)
    eta = torch.zeros(3, dtype=torch.float64)
    tau = torch.tensor([10.0, 0.0, 0.0], dtype=torch.float64)
    for _ in range(3000):
        eta, nu = dynamics.auv_step(
            eta, nu, tau, mass=MASS.double(), lin_damping=LIN.double(),
            quad_damping=QUAD.double(), dt=0.05, **LIMITS,
        )  # fmt: skip
    assert nu[0].item() == pytest.approx(math.sqrt(10.0 / 1.62), rel=1e-6)
    assert abs(nu[1].item()) < 1e-9 and abs(nu[2].item()) < 1e-9


def test_current_drifts_the_pose_and_sigma_opposes_tau():
    e1, _ = step([0, 0, 0], [0, 0, 0], [0, 0, 0], dt=0.5, current=torch.tensor([0.2, -0.1]))
    assert e1[:2].tolist() == pytest.approx([0.1, -0.05])
    _, n1 = step([0, 0, 0], [0, 0, 0], [10, 0, 0], dt=0.1, sigma=torch.tensor([10.0, 0, 0]))
    assert n1.abs().max().item() == 0.0


def test_heading_wraps():
    e1, _ = step([0, 0, math.pi - 0.01], [0, 0, 1.0], [0, 0, 0], dt=0.1)
    assert -math.pi <= e1[2].item() < math.pi
    assert e1[2].item() == pytest.approx(-math.pi + 0.09, abs=1e-9)
