"""Gradient inversion (eqs 15, 17) and the Cramer-Rao bound, on the real forward model."""

import math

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


def _dipole_problem(spec, n, seed, eta):
    """n samples with random moment (log-uniform 0.3-3 A m) and heading (any), noisy data."""
    table = _table(spec)
    g = torch.Generator().manual_seed(seed)
    true = (torch.rand(n, 2, generator=g, dtype=torch.float64) - 0.5) * 360
    moment = torch.exp(torch.empty(n, dtype=torch.float64).uniform_(-1.2, 1.1, generator=g))
    heading = (torch.rand(n, generator=g, dtype=torch.float64) - 0.5) * 2 * torch.pi
    field = table(true, moment=moment, heading=heading)
    d = data_vector(add_noise(field, eta, generator=g) if eta > 0 else field)
    return table, true, moment, heading, d


def test_dipole_basis_is_linear_in_the_moment_vector(make_spec):
    from uwmarl.localization.inversion import DipoleBasis

    table = _table(make_spec())
    xy = torch.tensor([[30.0, -70.0], [-150.0, 120.0]], dtype=torch.float64)
    m, h = torch.tensor([0.7, 2.5], dtype=torch.float64), torch.tensor([0.4, -2.2],
                                                                         dtype=torch.float64)
    basis = DipoleBasis(table)(xy)  # (2, 2, R, 3)
    q = torch.stack([m * torch.cos(h), m * torch.sin(h)], -1)
    combined = (basis * q[:, :, None, None]).sum(1)
    torch.testing.assert_close(combined, table(xy, moment=m, heading=h), rtol=1e-10, atol=0)


def test_dipole_refinement_recovers_position_heading_and_moment(make_spec):
    """Heading and moment unknown, noise-free data, a cell-sized start: position, moment and
    heading come back; the heading is not the data's only unknown, so the known-dipole refinement
    started from the nominal dipole cannot do the same."""
    from uwmarl.localization.inversion import DipoleBasis, refine, refine_dipole

    spec = make_spec()
    table, true, moment, heading, d = _dipole_problem(spec, 8, 2, 0.0)
    w = weights(d, rel_err=0.1, floor_v_per_m=0.0)
    g = torch.Generator().manual_seed(3)
    start = true + (torch.rand(8, 2, generator=g, dtype=torch.float64) - 0.5) * 30
    xy, m, h, phi = refine_dipole(DipoleBasis(table), d, w, start, site_m=spec.site_m, iters=12)
    assert (xy - true).norm(dim=-1).max() < 1e-3 and phi.max() < 1e-8
    torch.testing.assert_close(m, moment, rtol=1e-5, atol=0)
    dh = torch.remainder(h - heading + torch.pi, 2 * torch.pi) - torch.pi
    assert dh.abs().max() < 1e-5
    xy_known, _ = refine(table, d, w, start, site_m=spec.site_m, iters=12)  # nominal m = 1, h = 0
    assert (xy_known - true).norm(dim=-1).max() > 1.0


def test_dipole_bound_is_above_the_known_bound_and_reached_with_noise(make_spec):
    from uwmarl.localization.inversion import DipoleBasis, crlb_rmse_dipole, refine_dipole

    spec = make_spec()
    table, true, moment, heading, d = _dipole_problem(spec, 60, 4, 0.1)
    basis = DipoleBasis(table)
    known = crlb_rmse(lambda p: table(p, moment=moment, heading=heading), true, eta=0.1,
                      floor_v_per_m=0.0)  # fmt: skip
    unknown = crlb_rmse_dipole(basis, true, moment, heading, eta=0.1, floor_v_per_m=0.0)
    assert (unknown >= known * (1 - 1e-9)).all() and (unknown > 1.01 * known).any()
    g = torch.Generator().manual_seed(5)
    start = true + (torch.rand(60, 2, generator=g, dtype=torch.float64) - 0.5) * 20
    xy, *_ = refine_dipole(basis, d, weights(d, rel_err=0.1, floor_v_per_m=0.0), start,
                           site_m=spec.site_m, iters=20)  # fmt: skip
    rmse = (xy - true).norm(dim=-1).square().mean().sqrt()
    assert rmse < 1.5 * unknown.square().mean().sqrt()


def test_gated_refinement_retries_only_the_samples_noise_does_not_explain(make_spec):
    """Two passes: a sample whose first start lies outside the basin keeps a misfit far above
    eq 16's expectation and is retried from its other starts; good samples are not retried and
    get the same answer as the one-start refinement."""
    from uwmarl.localization.inversion import (
        BoundForward,
        expected_misfit,
        refine,
        refine_gated,
    )

    spec = make_spec()
    table = _table(spec)
    g = torch.Generator().manual_seed(7)
    n = 40
    true = (torch.rand(n, 2, generator=g, dtype=torch.float64) - 0.5) * 300
    d = data_vector(add_noise(table(true), 0.1, generator=g))
    w = weights(d, rel_err=0.1, floor_v_per_m=0.0)
    start = true + (torch.rand(n, 2, generator=g, dtype=torch.float64) - 0.5) * 10
    start[:4] = -true[:4]  # four starts far off (mirrored through the site centre)
    fallback = (true + 3.0)[:, None]  # a good second start for every sample
    one = torch.ones(n, 1, dtype=torch.float64)
    forward = BoundForward(table, one, 0.0 * one)
    xy, phi, n_bad = refine_gated(forward, d, w, start, fallback, site_m=spec.site_m, iters=8)
    assert 4 <= n_bad <= 8  # the far starts (and at most a few hard samples) are retried
    assert (xy - true).norm(dim=-1).max() < 5.0
    assert phi.max() < 3 * expected_misfit(d.shape[-1])
    xy1, _ = refine(forward, d, w, start, site_m=spec.site_m, iters=8)
    good = (xy1 - true).norm(dim=-1) < 5.0
    torch.testing.assert_close(xy[good], xy1[good])  # the first pass is the one-start refinement
    # a short first pass leaves some samples unconverged: the gate retries them with more steps
    xy3, phi3, n3 = refine_gated(forward, d, w, start, fallback, site_m=spec.site_m, iters=2,
                                 retry_iters=12)  # fmt: skip
    assert n3 >= n_bad and (xy3 - true).norm(dim=-1).max() < 5.0
    assert phi3.max() < 3 * expected_misfit(d.shape[-1])
    # eq 16 noise with eq 17 weights: the misfit at the truth averages D / 3
    phi_true = (w * (d - data_vector(table(true)))).square().sum(-1)
    assert abs(float(phi_true.mean()) / expected_misfit(d.shape[-1]) - 1) < 0.15


def test_closed_form_jacobian_is_the_automatic_derivative(make_spec):
    """FieldTable.field_and_jacobian (used by every refinement, inversion and bound) against
    forward-mode AD of the same table (a plain callable takes that path), for per-sample moments
    and headings, through BoundForward and the dipole basis."""
    from uwmarl.localization.inversion import BoundForward, DipoleBasis

    spec = make_spec()
    table = _table(spec)
    g = torch.Generator().manual_seed(0)
    x0, x1, y0, y1 = spec.site_m
    xy = torch.stack([x0 + (x1 - x0) * torch.rand(16, 3, generator=g, dtype=torch.float64),
                      y0 + (y1 - y0) * torch.rand(16, 3, generator=g, dtype=torch.float64)], -1)
    mom = 0.3 + 3 * torch.rand(16, 1, generator=g, dtype=torch.float64)
    head = 6.3 * torch.rand(16, 1, generator=g, dtype=torch.float64)
    bound = BoundForward(table, mom, head)
    basis = DipoleBasis(table)
    for closed, plain in ((bound, lambda p: bound(p)), (basis, lambda p: basis(p))):
        d, jac = jacobian_xy(closed, xy)
        d_ad, jac_ad = jacobian_xy(plain, xy)
        assert torch.equal(d, d_ad)
        scale = jac_ad.abs().amax(-2, keepdim=True)  # per sample and coordinate
        assert float(((jac - jac_ad).abs() / scale).max()) < 1e-10


def test_earth_bound_is_above_the_dipole_bound_and_step_independent(make_plan):
    """With the source depth, water depth and seabed conductivity unknown too, the position bound
    can only grow (more unknowns, same data), grows measurably, and does not depend on the
    central-difference steps (halving them moves it by < 1 %)."""
    from uwmarl.localization.earth import EARTH_PARAMS
    from uwmarl.localization.experiment import earth_table
    from uwmarl.localization.inversion import DipoleBasis, crlb_rmse_dipole, crlb_rmse_earth

    plan = make_plan(None)
    spec = plan.spec
    table, true, moment, heading, _ = _dipole_problem(spec, 40, 7, 0.0)
    earth = {"source_depth_m": spec.source_depth_m, "water_depth_m": spec.depth_m[1],
             "log_seabed_s_per_m": float(torch.log(torch.tensor(spec.conductivity_s_per_m[2])))}
    steps = {name: p.step for name, p in EARTH_PARAMS.items()}

    def make(e):
        return earth_table(plan, e)

    assert torch.equal(make(earth)(true), table(true))  # the nominal earth is the plan's table
    dipole = crlb_rmse_dipole(DipoleBasis(table), true, moment, heading, eta=0.1,
                              floor_v_per_m=0.0)  # fmt: skip
    full = crlb_rmse_earth(make, earth, steps, true, moment, heading, eta=0.1,
                           floor_v_per_m=0.0)  # fmt: skip
    half = crlb_rmse_earth(make, earth, {k: v / 2 for k, v in steps.items()}, true,
                           moment, heading, eta=0.1, floor_v_per_m=0.0)  # fmt: skip
    assert (full >= dipole * (1 - 1e-9)).all() and (full > 1.05 * dipole).any()
    torch.testing.assert_close(half, full, rtol=1e-2, atol=0.0)
    one = crlb_rmse_earth(make, earth, {"source_depth_m": 0.05}, true, moment, heading,
                          eta=0.1, floor_v_per_m=0.0)  # fmt: skip
    assert (one >= dipole * (1 - 1e-9)).all() and (full >= one * (1 - 1e-9)).all()


def _seabed_table(spec, log_sigma):
    if isinstance(log_sigma, dict):
        log_sigma = log_sigma["s"]
    cond = (*spec.conductivity_s_per_m[:2], math.exp(log_sigma))
    return FieldTable(spec.sensors(), source_depth=spec.source_depth_m, freq=spec.freq_hz,
                      depth=spec.depth_m, conductivity=cond)


def test_earth_line_interpolates_its_nodes_and_its_jacobian_matches_differences(make_spec):
    """At a node the interpolated data are that node's; between nodes the (x, y, s) Jacobian of
    the interpolated unit-dipole data equals central differences (rtol 1e-5)."""
    from uwmarl.localization.inversion import EarthGrid, _basis_and_jacobian

    spec = make_spec()
    line = EarthGrid(lambda s: _seabed_table(spec, s),
                     {"s": torch.linspace(-0.7, 0.7, 5, dtype=torch.float64)})
    xy = torch.tensor([[30.0, -70.0], [-150.0, 120.0]], dtype=torch.float64)
    at_node = torch.cat([xy, torch.full((2, 1), float(line.nodes[0][3]), dtype=torch.float64)],
                        -1)  # fmt: skip
    a, _ = line.basis_and_jacobian(at_node, (2,))
    torch.testing.assert_close(a, _basis_and_jacobian(line.bases[(3,)], xy)[0], rtol=1e-12,
                               atol=0)  # fmt: skip
    theta = torch.cat([xy, torch.tensor([[0.13], [-0.21]], dtype=torch.float64)], -1)
    _, da = line.basis_and_jacobian(theta, (2,))
    for k, h in enumerate((1e-3, 1e-3, 1e-5)):
        e = torch.zeros(3, dtype=torch.float64)
        e[k] = h
        fd = (line.basis_and_jacobian(theta + e, (2,))[0]
              - line.basis_and_jacobian(theta - e, (2,))[0]) / (2 * h)  # fmt: skip
        torch.testing.assert_close(da[..., k], fd, rtol=1e-5, atol=1e-9 * fd.abs().max())


def test_earth_refinement_recovers_the_seabed_conductivity(make_spec):
    """Noise-free data of dipoles (unknown heading and moment) over a seabed of 1.37 S/m, which
    lies between the nodes (0.5-2 S/m, 7 nodes): the profile + polish finds the conductivity to
    0.3 % and the positions to 5 cm (the rest is the interpolation's error), where the dipole
    refinement that assumes the nominal 1 S/m is metres off."""
    from uwmarl.localization.inversion import DipoleBasis, EarthGrid, refine_dipole, refine_earth

    spec = make_spec()
    s_true = math.log(1.37)
    truth = _seabed_table(spec, s_true)
    g = torch.Generator().manual_seed(11)
    true = (torch.rand(8, 2, generator=g, dtype=torch.float64) - 0.5) * 360
    moment = torch.exp(torch.empty(8, dtype=torch.float64).uniform_(-1.2, 1.1, generator=g))
    heading = (torch.rand(8, generator=g, dtype=torch.float64) - 0.5) * 2 * torch.pi
    d = data_vector(truth(true, moment=moment, heading=heading))
    w = weights(d, rel_err=0.1, floor_v_per_m=0.0)
    start = true + (torch.rand(8, 2, generator=g, dtype=torch.float64) - 0.5) * 30
    line = EarthGrid(lambda s: _seabed_table(spec, s),
                     {"s": torch.linspace(math.log(0.5), math.log(2.0), 7, dtype=torch.float64)})
    xy, m, h, s, phi = refine_earth(line, d, w, start, site_m=spec.site_m, iters=20)
    assert (s[:, 0] - s_true).abs().max() < 3e-3
    assert (xy - true).norm(dim=-1).max() < 0.05
    torch.testing.assert_close(m, moment, rtol=1e-3, atol=0)
    nominal, *_ = refine_dipole(DipoleBasis(_table(spec)), d, w, start, site_m=spec.site_m,
                                iters=20)  # fmt: skip
    assert (nominal - true).norm(dim=-1).max() > 2.0


def _earth_table(spec, e):
    cond = (*spec.conductivity_s_per_m[:2], math.exp(e["s"]))
    return FieldTable(spec.sensors(), source_depth=e["z"], freq=spec.freq_hz,
                      depth=spec.depth_m, conductivity=cond)


def test_earth_grid_in_two_parameters(make_spec):
    """Seabed conductivity and source depth unknown (1.37 S/m, 8.3 m: between the nodes of a
    5 x 4 grid): the 2-D Jacobian matches central differences, and the refinement finds both
    parameters and the positions from noise-free data."""
    from uwmarl.localization.inversion import EarthGrid, refine_earth

    spec = make_spec()
    grid = EarthGrid(lambda e: _earth_table(spec, e), {
        "s": torch.linspace(math.log(0.5), math.log(2.0), 5, dtype=torch.float64),
        "z": torch.linspace(3.0, 15.0, 4, dtype=torch.float64)})  # fmt: skip
    theta = torch.tensor([[30.0, -70.0, 0.21, 8.0]], dtype=torch.float64)
    _, da = grid.basis_and_jacobian(theta, (2, 1))
    for k, h in enumerate((1e-3, 1e-3, 1e-5, 1e-4)):
        e = torch.zeros(4, dtype=torch.float64)
        e[k] = h
        fd = (grid.basis_and_jacobian(theta + e, (2, 1))[0]
              - grid.basis_and_jacobian(theta - e, (2, 1))[0]) / (2 * h)  # fmt: skip
        torch.testing.assert_close(da[..., k], fd, rtol=1e-5, atol=1e-9 * fd.abs().max())
    truth = _earth_table(spec, {"s": math.log(1.37), "z": 8.3})
    g = torch.Generator().manual_seed(12)
    true = (torch.rand(6, 2, generator=g, dtype=torch.float64) - 0.5) * 360
    moment = torch.exp(torch.empty(6, dtype=torch.float64).uniform_(-1.2, 1.1, generator=g))
    heading = (torch.rand(6, generator=g, dtype=torch.float64) - 0.5) * 2 * torch.pi
    d = data_vector(truth(true, moment=moment, heading=heading))
    start = true + (torch.rand(6, 2, generator=g, dtype=torch.float64) - 0.5) * 30
    xy, m, h, s, phi = refine_earth(grid, d, weights(d, rel_err=0.1, floor_v_per_m=0.0), start,
                                    site_m=spec.site_m, iters=20)  # fmt: skip
    assert (s[:, 0] - math.log(1.37)).abs().max() < 3e-3 and (s[:, 1] - 8.3).abs().max() < 0.1
    assert (xy - true).norm(dim=-1).max() < 0.03
