"""Gradients with respect to the source x, y (needed by the eq 15 inversion)."""

import numpy as np
import pytest
import torch

from uwmarl.physics import FieldTable, hed_field

KW = dict(freq=5.0, depth=(0.0, 50.0), conductivity=(1e-8, 3.33, 1.0))
REC = torch.tensor([[0.0, 0.0, 50.0], [150.0, 40.0, 50.0], [-900.0, 10.0, 50.0]],
                   dtype=torch.float64)


def _fd_grad(fn, xy, h=1e-3):
    g = np.zeros(2)
    for k in range(2):
        e = torch.zeros(2, dtype=torch.float64)
        e[k] = h
        g[k] = (fn(xy + e) - fn(xy - e)).item() / (2 * h)
    return g


@pytest.mark.parametrize("method", ["exact", "fast"])
@pytest.mark.parametrize("xy0", [(37.0, -12.0), (0.5, 0.2), (-400.0, 300.0)])
def test_gradient_matches_finite_differences(method, xy0):
    w = torch.tensor([[1.0, -2.0, 0.5], [0.3, 1.0, 2.0], [3.0, 1.0, -1.0]], dtype=torch.float64)

    def objective(xy):
        src = torch.cat([xy, torch.tensor([5.0], dtype=torch.float64)])
        e = hed_field(src, REC, method=method, **KW)
        return ((e.real * w).sum() + (e.imag * w).sum()) * 1e9

    xy = torch.tensor(xy0, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(objective(xy), xy)
    fd = _fd_grad(objective, xy.detach())
    np.testing.assert_allclose(g.numpy(), fd, rtol=2e-4, atol=1e-6 * np.abs(fd).max())


def test_table_gradient_is_finite_straight_above_a_receiver():
    table = FieldTable(REC, source_depth=5.0, **KW)
    xy = torch.zeros(2, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(table(xy).abs().sum(), xy)
    assert torch.isfinite(g).all()
