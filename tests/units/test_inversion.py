"""Gradient inversion (eqs 15, 17) and the Cramer-Rao bound, on the real forward model."""

import torch

from uwmarl.localization.inversion import crlb_rmse, invert, jacobian_xy, noise_std, weights
from uwmarl.physics import FieldTable, add_noise, data_vector


def _table(spec):
    return FieldTable(spec.sensors(), source_depth=spec.source_depth_m, freq=spec.freq_hz,
                      depth=spec.depth_m, conductivity=spec.conductivity_s_per_m)


def test_jacobian_matches_central_differences(make_spec):
    table = _table(make_spec())
    xy = torch.tensor([[30.0, -70.0], [-150.0, 120.0], [5.0, 5.0]], dtype=torch.float64)
    _, jac = jacobian_xy(table, xy)
    h = 1e-3
    fd = torch.stack([
        (data_vector(table(xy + h * e)) - data_vector(table(xy - h * e))) / (2 * h)
        for e in torch.eye(2, dtype=torch.float64)
    ], dim=-1)
    torch.testing.assert_close(jac, fd, rtol=1e-5, atol=1e-9 * float(fd.abs().max()))


def test_inversion_recovers_known_positions_on_noise_free_data(make_spec):
    spec = make_spec()
    table = _table(spec)
    true = torch.tensor([[37.0, -81.5], [-160.0, 140.0], [120.0, 10.0], [-5.0, -190.0]],
                        dtype=torch.float64)
    d = data_vector(table(true))
    xy, phi = invert(table, d, weights(d, rel_err=0.1, floor_v_per_m=0.0),
                     site_m=spec.site_m, n_grid=24)
    assert (xy - true).norm(dim=-1).max() < 1e-3  # metres
    assert phi.max() < 1e-8


def test_inversion_error_is_near_the_bound_with_noise(make_spec):
    spec = make_spec()
    table = _table(spec)
    g = torch.Generator().manual_seed(0)
    true = (torch.rand(60, 2, generator=g, dtype=torch.float64) - 0.5) * 360
    noisy = add_noise(table(true), 0.1, generator=g)
    d = data_vector(noisy)
    xy, _ = invert(table, d, weights(d, rel_err=0.1, floor_v_per_m=0.0), site_m=spec.site_m,
                   n_grid=24)
    rmse = (xy - true).norm(dim=-1).square().mean().sqrt()
    bound = crlb_rmse(table, true, eta=0.1, floor_v_per_m=0.0).square().mean().sqrt()
    assert 0.5 * bound < rmse < 3 * bound


def test_crlb_scales_linearly_with_eta_and_grows_with_the_floor(make_spec):
    table = _table(make_spec())
    xy = torch.tensor([[30.0, -70.0], [-150.0, 120.0]], dtype=torch.float64)
    b1 = crlb_rmse(table, xy, eta=0.1, floor_v_per_m=0.0)
    b3 = crlb_rmse(table, xy, eta=0.3, floor_v_per_m=0.0)
    assert torch.isfinite(b1).all() and (b1 > 0).all()
    torch.testing.assert_close(b3, 3 * b1, rtol=1e-10, atol=0)
    floor = float(table(xy).abs().median())
    assert (crlb_rmse(table, xy, eta=0.1, floor_v_per_m=floor) > 1.2 * b1).all()


def test_noise_std_matches_add_noise(make_spec):
    table = _table(make_spec())
    e = table(torch.tensor([[40.0, 60.0]], dtype=torch.float64)).expand(20000, -1, -1)
    g = torch.Generator().manual_seed(1)
    d = data_vector(add_noise(e, 0.2, generator=g, floor=1e-9))
    d0 = data_vector(e)
    emp = (d - d0).std(dim=0)
    model = noise_std(d0[:1], eta=0.2, floor_v_per_m=1e-9)[0]
    big = d0[0].abs() > 1e-3 * d0[0].abs().max()
    torch.testing.assert_close(emp[big], model[big], rtol=0.03, atol=0)


def test_refinement_from_a_cell_sized_error_converges_on_noise_free_data(make_spec):
    """One start per sample, a few LM steps: from ~10-20 m off (a cell-sized network error) back
    onto the true position; the better of two starts wins."""
    from uwmarl.localization.inversion import refine

    spec = make_spec()
    table = _table(spec)
    true = torch.tensor([[37.0, -81.5], [-160.0, 140.0], [120.0, 10.0], [-5.0, -190.0]],
                        dtype=torch.float64)
    d = data_vector(table(true))
    w = weights(d, rel_err=0.1, floor_v_per_m=0.0)
    off = torch.tensor([[12.0, -9.0], [-15.0, 6.0], [8.0, 14.0], [-11.0, -13.0]],
                       dtype=torch.float64)
    xy, phi = refine(table, d, w, true + off, site_m=spec.site_m, iters=10)
    assert (xy - true).norm(dim=-1).max() < 1e-3 and phi.max() < 1e-8
    far = true + torch.tensor([[150.0, 150.0]], dtype=torch.float64)  # a useless second start
    xy2, _ = refine(table, d, w, torch.stack([far, true + off], 1), site_m=spec.site_m, iters=10)
    assert (xy2 - true).norm(dim=-1).max() < 1e-3


def test_refinement_error_is_near_the_bound_with_noise(make_spec):
    """With eq 16 noise, refined estimates from a cell-sized start reach the CRLB (within the
    statistical spread of 60 samples): an efficient estimator from one start."""
    from uwmarl.localization.inversion import refine

    spec = make_spec()
    table = _table(spec)
    g = torch.Generator().manual_seed(1)
    true = (torch.rand(60, 2, generator=g, dtype=torch.float64) - 0.5) * 360
    start = true + (torch.rand(60, 2, generator=g, dtype=torch.float64) - 0.5) * 20
    d = data_vector(add_noise(table(true), 0.1, generator=g))
    xy, _ = refine(table, d, weights(d, rel_err=0.1, floor_v_per_m=0.0), start,
                   site_m=spec.site_m, iters=6)
    rmse = (xy - true).norm(dim=-1).square().mean().sqrt()
    bound = crlb_rmse(table, true, eta=0.1, floor_v_per_m=0.0).square().mean().sqrt()
    start_rmse = (start - true).norm(dim=-1).square().mean().sqrt()
    assert rmse < 1.5 * bound < start_rmse
