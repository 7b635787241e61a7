"""Eq 16 noise, eq 17 data weights and the eq 15 misfit."""

import numpy as np
import pytest
import torch

from uwmarl.physics import add_noise, data_vector, data_weights, misfit


def _field(n=20000):
    g = torch.Generator().manual_seed(1)
    re = torch.randn(n, generator=g, dtype=torch.float64) * 1e-9
    im = torch.randn(n, generator=g, dtype=torch.float64) * 1e-10
    return torch.complex(re, im)


def test_relative_noise_is_bounded_uniform_and_seeded():
    e = _field()
    state = torch.get_rng_state()
    a = add_noise(e, 0.1, generator=torch.Generator().manual_seed(7))
    b = add_noise(e, 0.1, generator=torch.Generator().manual_seed(7))
    c = add_noise(e, 0.1, generator=torch.Generator().manual_seed(8))
    assert torch.equal(torch.get_rng_state(), state)  # global RNG untouched
    assert torch.equal(a, b) and not torch.equal(a, c)
    rel_re = ((a.real - e.real) / e.real.abs()).numpy()
    rel_im = ((a.imag - e.imag) / e.imag.abs()).numpy()
    for rel in (rel_re, rel_im):
        assert np.abs(rel).max() <= 0.1 + 1e-12
        # U[-0.1, 0.1]: mean 0, variance 0.01 / 3
        assert abs(rel.mean()) < 3e-3
        assert abs(rel.var() - 0.01 / 3) < 3e-4
    # independent draws for real and imaginary parts
    assert abs(np.corrcoef(rel_re, rel_im)[0, 1]) < 0.03


def test_zero_noise_is_identity_and_floor_adds_absolute_noise():
    e = _field(1000)
    assert torch.equal(add_noise(e, 0.0, generator=torch.Generator()), e)
    f = add_noise(e, 0.0, generator=torch.Generator().manual_seed(0), floor=1e-12)
    dev = (f - e).real.abs()
    assert dev.max() <= 1e-12 and dev.max() > 0.5e-12


def test_amplitude_reference():
    e = _field(1000)
    a = add_noise(e, 0.2, generator=torch.Generator().manual_seed(0), relative_to="amplitude")
    assert ((a - e).real.abs() <= 0.2 * e.abs() + 1e-30).all()


@pytest.mark.parametrize("kw", [{"eta": -0.1}, {"eta": 0.1, "floor": -1.0},
                                {"eta": 0.1, "relative_to": "x"}])
def test_bad_noise_arguments(kw):
    with pytest.raises(ValueError):
        add_noise(_field(10), generator=torch.Generator(), **kw)


def test_data_vector_layout():
    e = torch.complex(torch.arange(6.0).reshape(2, 3), -torch.arange(6.0).reshape(2, 3))
    d = data_vector(e[None])
    assert d.shape == (1, 12)
    np.testing.assert_array_equal(d[0, :6].numpy(), np.arange(6.0))
    np.testing.assert_array_equal(d[0, 6:].numpy(), -np.arange(6.0))


def test_weights_and_misfit():
    d = torch.tensor([1e-9, -2e-9, 0.0], dtype=torch.float64)
    w = data_weights(d, 0.1, 1e-12)
    np.testing.assert_allclose(w.numpy(), 1 / (np.abs(d.numpy()) * 0.1 + 1e-12))
    assert misfit(d, d, w).item() == 0.0
    pred = d * 1.1
    want = float((((d - pred) * w) ** 2).sum())
    np.testing.assert_allclose(misfit(d, pred, w).item(), want)
    # a datum off by its own relative error contributes ~1 to the misfit
    d1 = torch.tensor([1e-6], dtype=torch.float64)
    np.testing.assert_allclose(misfit(d1, d1 * 1.1, data_weights(d1, 0.1, 1e-30)).item(), 1.0)
    with pytest.raises(ValueError, match="floor"):
        data_weights(d, 0.1, 0.0)


def test_weights_accept_a_floor_per_sample():
    d = torch.tensor([[1e-9, 2e-9], [1e-12, 3e-12]], dtype=torch.float64)
    floor = torch.tensor([[1e-12], [1e-15]], dtype=torch.float64)
    w = data_weights(d, 0.1, floor)
    np.testing.assert_allclose(w.numpy(), 1 / (np.abs(d.numpy()) * 0.1 + floor.numpy()))
    with pytest.raises(ValueError, match="floor"):
        data_weights(d, 0.1, torch.tensor([[1e-12], [0.0]], dtype=torch.float64))
