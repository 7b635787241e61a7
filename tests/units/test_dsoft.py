"""DSoft (eq 30): its hand-written backward is eqs 31-32 and agrees with autograd."""

import torch

from uwmarl.localization.dsoft import DSoft, dsoft, dsoft_grad


def test_derivative_matches_eqs_31_32_literally():
    # eq 31 with f(x)/x taken literally (x != 0) and g from eq 32
    x = torch.linspace(-20, 20, 4001, dtype=torch.float64)
    x = x[x.abs() > 1e-6]
    g = (1 + torch.exp(-x)) ** -1 * (torch.log1p(torch.exp(x)) + 1) ** -2
    literal = dsoft(x) / x + x * g
    torch.testing.assert_close(dsoft_grad(x), literal, rtol=1e-12, atol=1e-12)


def test_module_backward_equals_autograd_of_eq_30():
    x = torch.linspace(-30, 30, 2001, dtype=torch.float64, requires_grad=True)
    (auto,) = torch.autograd.grad(dsoft(x).sum(), x)
    x2 = x.detach().clone().requires_grad_(True)
    (mod,) = torch.autograd.grad(DSoft()(x2).sum(), x2)
    # F.softplus switches to the identity above x = 20; the two routes differ there by ~1e-10
    torch.testing.assert_close(mod, auto, rtol=1e-9, atol=1e-12)
    assert torch.autograd.gradcheck(DSoft(), (torch.randn(20, dtype=torch.float64,
                                                         requires_grad=True),))


def test_shape_of_the_function():
    x = torch.linspace(-40, 40, 80001, dtype=torch.float64)
    f = dsoft(x)
    assert dsoft(torch.zeros(1)).item() == 0.0
    # bounded below, non-monotonic (minimum inside (-2, 0)), unbounded above (f ~ x^2 / (1 + x))
    assert -0.26 < f.min().item() < -0.25  # min -0.2529 at x = -1.370
    assert -2 < x[f.argmin()].item() < 0
    torch.testing.assert_close(f[-1], x[-1] ** 2 / (1 + x[-1]), rtol=1e-12, atol=0)  # sp(x) ~ x
    # softsign of softplus: f(x)/x in (0, 1)
    r = f[x != 0] / x[x != 0]
    assert (r > 0).all() and (r < 1).all()
