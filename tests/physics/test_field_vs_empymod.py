"""The forward model against empymod.

Required agreement (both paths): relative error <= 1e-4 wherever |E| > 1e-6 * max|E| over the
compared set. Receivers on the seafloor at offsets 1 m - 4 km and four azimuths; frequencies
0.5-10 Hz, water depths 20-200 m, seabed conductivities 0.1-3.33 S/m, sources near the surface and
mid-water, three headings.
"""

import numpy as np
import pytest
import torch

from tests.physics._empymod_ref import empymod_field
from uwmarl.physics import hed_field

pytest.importorskip("empymod")

OFFSETS = np.array([1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 2000.0, 4000.0])
AZIMUTHS = np.deg2rad([0.0, 37.0, 90.0, 200.0])

# (freq Hz, water depth m, seabed S/m, source depth m, heading rad)
CASES = [
    (0.5, 50.0, 1.0, 5.0, 0.0),
    (5.0, 50.0, 1.0, 5.0, 0.0),
    (10.0, 50.0, 0.1, 25.0, 0.7),
    (2.0, 20.0, 3.33, 4.0, np.pi / 2),
    (5.0, 20.0, 0.1, 10.0, 0.3),
    (1.0, 200.0, 1.0, 100.0, 0.0),
    (7.0, 200.0, 0.3, 6.0, 2.0),
    (3.0, 100.0, 3.33, 50.0, -1.0),
]
AIR, SEA = 1e-8, 3.33
TOL = 1e-4


def _receivers(h: float, x0: float = 0.0, y0: float = 0.0) -> np.ndarray:
    rr, aa = np.meshgrid(OFFSETS, AZIMUTHS, indexing="ij")
    return np.stack(
        [x0 + rr.ravel() * np.cos(aa.ravel()), y0 + rr.ravel() * np.sin(aa.ravel()),
         np.full(rr.size, h)], -1,
    )


def _rel_err(got: np.ndarray, ref: np.ndarray) -> float:
    mask = np.abs(ref) > 1e-6 * np.abs(ref).max()
    return float((np.abs(got - ref)[mask] / np.abs(ref)[mask]).max())


@pytest.mark.parametrize("method", ["exact", "fast"])
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"f{c[0]}-h{c[1]}-sb{c[2]}-zs{c[3]}")
def test_matches_empymod(case, method):
    freq, h, seabed, zs, heading = case
    depth, cond = (0.0, h), (AIR, SEA, seabed)
    src = np.array([12.5, -7.0, zs])
    rec = _receivers(h, *src[:2])
    ref = empymod_field(src, rec, freq=freq, depth=depth, conductivity=cond, heading=heading)
    got = hed_field(
        torch.tensor(src), torch.tensor(rec), freq=freq, depth=depth, conductivity=cond,
        heading=heading, method=method,
    ).numpy()
    assert got.dtype == np.complex128 and got.shape == (len(rec), 3)
    assert _rel_err(got, ref) <= TOL


def test_four_layers_match_empymod():
    """N layers: air / sea / sediment / basement."""
    depth, cond = (0.0, 60.0, 90.0), (AIR, SEA, 0.5, 0.05)
    src = np.array([0.0, 0.0, 8.0])
    rec = _receivers(60.0)
    ref = empymod_field(src, rec, freq=4.0, depth=depth, conductivity=cond)
    for method in ("exact", "fast"):
        got = hed_field(
            torch.tensor(src), torch.tensor(rec), freq=4.0, depth=depth, conductivity=cond,
            method=method,
        ).numpy()
        assert _rel_err(got, ref) <= TOL, method


def test_receiver_inside_water_column_matches_empymod():
    depth, cond = (0.0, 50.0), (AIR, SEA, 1.0)
    src = np.array([0.0, 0.0, 5.0])
    rec = _receivers(30.0)
    ref = empymod_field(src, rec, freq=5.0, depth=depth, conductivity=cond)
    got = hed_field(torch.tensor(src), torch.tensor(rec), freq=5.0, depth=depth,
                    conductivity=cond).numpy()
    assert _rel_err(got, ref) <= TOL


def test_reference_magnitudes():
    """Published-style reference values (5 Hz, 50 m water, 1 A m, inline, seafloor)."""
    rec = np.array([[x, 0.0, 50.0] for x in (100.0, 500.0, 1000.0, 2000.0)])
    e = hed_field(torch.tensor([0.0, 0.0, 5.0]), torch.tensor(rec), freq=5.0, depth=(0.0, 50.0),
                  conductivity=(AIR, SEA, 1.0)).abs()[:, 0].numpy()
    np.testing.assert_allclose(e, [6.7e-8, 7.4e-10, 4.1e-11, 6.6e-12], rtol=0.02)
