"""Closed forms and physical identities of the forward model."""

import math

import numpy as np
import pytest
import torch

from uwmarl.physics import FieldTable, hed_field
from uwmarl.physics.wholespace import hed_wholespace, wholespace_transforms

KW = dict(freq=5.0, depth=(0.0, 50.0), conductivity=(1e-8, 3.33, 1.0))
SRC = torch.tensor([0.0, 0.0, 5.0], dtype=torch.float64)


def _rec(xy, z=50.0):
    xy = np.asarray(xy, dtype=float)
    return torch.tensor(np.c_[xy, np.full(len(xy), z)], dtype=torch.float64)


def test_whole_space_dc_limit():
    """All layers equal and f -> 0: the static dipole (3 (p.R)R - p) / (4 pi sigma R^3)."""
    sigma = 2.0
    rec = torch.tensor([[30.0, 0.0, 40.0], [10.0, 25.0, 20.0], [-50.0, 5.0, 6.0],
                        [0.0, 0.0, 45.0]], dtype=torch.float64)
    e = hed_field(SRC, rec, freq=1e-6, depth=(0.0, 50.0), conductivity=(sigma,) * 3)
    d = (rec - SRC).numpy()
    R = np.linalg.norm(d, axis=-1, keepdims=True)
    p = np.array([1.0, 0.0, 0.0])
    static = (3 * (d @ p)[:, None] * d / R**2 - p) / (4 * math.pi * sigma * R**3)
    np.testing.assert_allclose(e.real.numpy(), static, rtol=1e-6, atol=1e-12 * np.abs(static).max())
    assert np.abs(e.imag.numpy()).max() < 1e-6 * np.abs(static).max()


def test_whole_space_induction_matches_closed_form():
    """Equal layers at 5 Hz: the layered code reduces to the Ward & Hohmann whole space."""
    rec = _rec([[100.0, 0.0], [300.0, 200.0], [-900.0, 50.0]], z=30.0)
    e = hed_field(SRC, rec, freq=5.0, depth=(0.0, 50.0), conductivity=(3.33,) * 3)
    ref = hed_wholespace(rec - SRC, torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64),
                         sigma=3.33, freq=5.0)
    np.testing.assert_allclose(e.numpy(), ref.numpy(), rtol=1e-8)


def test_offset_functions_reproduce_vector_closed_form():
    d = torch.tensor([[120.0, -40.0, 45.0], [0.3, 0.2, 45.0]], dtype=torch.float64)
    from uwmarl.physics.field import _assemble

    p = torch.tensor([math.cos(0.4), math.sin(0.4), 0.0], dtype=torch.float64)
    r = torch.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    ints = wholespace_transforms(r, 45.0, sigma=3.33, freq=5.0)
    np.testing.assert_allclose(_assemble(ints, d, p, 3.33).numpy(),
                               hed_wholespace(d, p, sigma=3.33, freq=5.0).numpy(), rtol=1e-12)


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_symmetries(method):
    """x-directed dipole: Ey = 0 on the dipole axis, Ex even in y, Ez odd in x, Ey odd in y."""
    xs = [50.0, 400.0, 1500.0]
    rec = _rec([[x, 0.0] for x in xs] + [[x, 120.0] for x in xs] + [[x, -120.0] for x in xs]
               + [[-x, 120.0] for x in xs])
    e = hed_field(SRC, rec, method=method, **KW).numpy()
    on_axis, up, down, mirror = e[:3], e[3:6], e[6:9], e[9:12]
    scale = np.abs(e).max()
    assert np.abs(on_axis[:, 1]).max() < 1e-12 * scale
    np.testing.assert_allclose(up[:, 0], down[:, 0], rtol=1e-10)
    np.testing.assert_allclose(up[:, 1], -down[:, 1], rtol=1e-10)
    np.testing.assert_allclose(up[:, 2], -mirror[:, 2], rtol=1e-10)


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_linear_in_moment_and_heading_rotation(method):
    rec = _rec([[80.0, 30.0], [-600.0, 250.0], [1.0, 1.0]])
    ex = hed_field(SRC, rec, method=method, **KW)
    ey = hed_field(SRC, rec, heading=math.pi / 2, method=method, **KW)
    th = 0.83
    e = hed_field(SRC, rec, heading=th, moment=250.0, method=method, **KW)
    np.testing.assert_allclose(e.numpy(), 250.0 * (math.cos(th) * ex + math.sin(th) * ey).numpy(),
                               rtol=1e-10)


def test_rotating_the_survey_rotates_the_field():
    """Dipole at heading th, receiver at R(th) x  ==  R(th) (field of x-dipole at x)."""
    th = 0.6
    c, s = math.cos(th), math.sin(th)
    xy = np.array([[300.0, 40.0], [20.0, -700.0]])
    e0 = hed_field(SRC, _rec(xy), **KW).numpy()
    rot = xy @ np.array([[c, s], [-s, c]])
    e1 = hed_field(SRC, _rec(rot), heading=th, **KW).numpy()
    want_x = c * e0[:, 0] - s * e0[:, 1]
    want_y = s * e0[:, 0] + c * e0[:, 1]
    np.testing.assert_allclose(e1[:, 0], want_x, rtol=1e-8)
    np.testing.assert_allclose(e1[:, 1], want_y, rtol=1e-8, atol=1e-8 * np.abs(e0).max())
    np.testing.assert_allclose(e1[:, 2], e0[:, 2], rtol=1e-8)


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_source_straight_above_receiver_is_finite_and_continuous(method):
    rec = _rec([[0.0, 0.0], [1e-4, 0.0], [0.0, 1e-4]])
    e = hed_field(SRC, rec, method=method, **KW).numpy()
    assert np.isfinite(e).all()
    # moving 0.1 mm off-centre under 45 m of water changes the field by O(r / dz) ~ 2e-6
    tol = 1e-5 * np.abs(e[0]).max()
    np.testing.assert_allclose(e[0], e[1], rtol=1e-6, atol=tol)
    np.testing.assert_allclose(e[0], e[2], rtol=1e-6, atol=tol)
    assert abs(e[0, 1]) < 1e-9 * abs(e[0, 0]) and abs(e[0, 2]) < 1e-9 * abs(e[0, 0])


def test_batched_sources_match_one_by_one():
    rec = _rec([[10.0, 0.0], [500.0, -300.0]])
    src = torch.tensor([[[0.0, 0.0, 5.0], [100.0, 20.0, 5.0]], [[-40.0, 7.0, 12.0],
                       [3.0, 3.0, 5.0]]], dtype=torch.float64)
    heading = torch.tensor([[0.0, 0.5], [1.0, -0.2]], dtype=torch.float64)
    for method in ("exact", "fast"):
        e = hed_field(src, rec, heading=heading, method=method, **KW)
        assert e.shape == (2, 2, 2, 3)
        for i in range(2):
            for j in range(2):
                one = hed_field(src[i, j], rec, heading=float(heading[i, j]), method=method, **KW)
                np.testing.assert_allclose(e[i, j].numpy(), one.numpy(), rtol=1e-12)


def test_fast_path_agrees_with_exact_over_a_survey():
    rec = _rec([[x, 0.0] for x in np.linspace(-1950, 1950, 40)])
    table = FieldTable(rec, source_depth=5.0, **KW)
    gen = torch.Generator().manual_seed(0)
    xy = (torch.rand(6, 2, generator=gen, dtype=torch.float64) - 0.5) * 4000
    fast = table(xy).numpy()
    src = torch.cat([xy, torch.full((6, 1), 5.0, dtype=torch.float64)], -1)
    exact = hed_field(src, rec, **KW).numpy()
    mask = np.abs(exact) > 1e-6 * np.abs(exact).max()
    assert (np.abs(fast - exact)[mask] / np.abs(exact)[mask]).max() < 1e-4
