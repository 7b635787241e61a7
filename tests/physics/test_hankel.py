"""Both Hankel evaluators against closed-form transform pairs.

For ``K = lambda^nu e^{-a lambda}`` the transforms of g_{nu nu}(t) = J_nu(t) t^-nu are
``r^-nu * int e^{-a lambda} J_nu(lambda r) d lambda = r^{-2 nu} (R - a)^nu / R``, R = sqrt(a^2+r^2)
(Gradshteyn & Ryzhik 6.611.1). Tolerances: 1e-9 relative for the quadrature; 1e-9 relative to
max_r |r F(r)| for the lattice filter (its error is absolute in r F, see hankel.py).
"""

import numpy as np
import pytest
import torch

from uwmarl.physics.hankel import ORDERS, LatticeFilter, quad_transform

A = 7.0  # decay length in m, like a reflected path


def closed_form(r: np.ndarray) -> np.ndarray:
    R = np.sqrt(A**2 + r**2)
    cols = []
    for nu, _ in ORDERS:
        if nu == 0:
            cols.append(1 / R)
        else:
            # small-r safe form of (R - a)^nu / (r^{2 nu} R): R - a = r^2 / (R + a)
            cols.append((1.0 / (R + A)) ** nu / R)
    return np.stack(cols, -1)


def kernel(lam: torch.Tensor) -> torch.Tensor:
    e = torch.exp(-A * lam)
    return torch.stack([e, lam * e, lam**2 * e], -1).to(torch.complex128)


R_TEST = np.geomspace(1e-3, 5e3, 41)


def test_quadrature_matches_closed_form():
    got = quad_transform(kernel, torch.tensor(R_TEST), a_min=A).real.numpy()
    want = closed_form(R_TEST)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)


def test_lattice_filter_matches_closed_form():
    filt = LatticeFilter(r_min=1e-3, r_max=5e3, a_min=A)
    got = filt.transform(kernel(torch.tensor(filt.lam))).real.numpy()
    want = closed_form(filt.r)
    scale = np.abs(filt.r[:, None] * want).max(0)
    err = np.abs(filt.r[:, None] * (got - want)) / scale
    assert err.max() < 1e-9, err.max()


def test_quadrature_is_differentiable_in_r():
    r = torch.tensor([3.0, 300.0], dtype=torch.float64, requires_grad=True)
    out = quad_transform(kernel, r, a_min=A).real[:, 0].sum()
    (g,) = torch.autograd.grad(out, r)
    R = np.sqrt(A**2 + r.detach().numpy() ** 2)
    np.testing.assert_allclose(g.numpy(), -r.detach().numpy() / R**3, rtol=1e-8)


@pytest.mark.parametrize("delta", [0.05, 0.1])
def test_lattice_filter_spacing_options(delta):
    filt = LatticeFilter(r_min=1.0, r_max=1e3, a_min=A, delta=delta)
    got = filt.transform(kernel(torch.tensor(filt.lam))).real.numpy()[:, 0]
    np.testing.assert_allclose(got, closed_form(filt.r)[:, 0], rtol=1e-8)
