"""DSoft activation (eq 30) with the analytic derivative of eqs 31-32.

``f(x) = x * xi(ln(1 + e^x))`` with the softsign ``xi(u) = u / (1 + |u|)`` (the paper prints
``x(1+|x|)-1``, i.e. ``x * (1+|x|)^-1``). Unbounded above, bounded below (min -0.253 at
x = -1.37), non-monotonic and smooth. Since ``ln(1 + e^x) > 0`` the softsign needs no ``|.|`` here.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def dsoft(x: torch.Tensor) -> torch.Tensor:
    """Eq 30 in plain torch ops (autograd differentiates this one; used as the reference)."""
    sp = F.softplus(x)
    return x * sp / (1.0 + sp)


def dsoft_grad(x: torch.Tensor) -> torch.Tensor:
    """Eqs 31-32: ``f'(x) = f(x)/x + x g(x)``, ``g(x) = (1 + e^-x)^-1 (ln(1 + e^x) + 1)^-2``.

    ``f(x)/x`` is evaluated as ``xi(ln(1 + e^x))`` so that x = 0 needs no special case.
    """
    sp = F.softplus(x)
    g = torch.sigmoid(x) / (sp + 1.0) ** 2
    return sp / (1.0 + sp) + x * g


class _DSoftFn(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:  # noqa: D102
        ctx.save_for_backward(x)
        return dsoft(x)

    @staticmethod
    def backward(ctx, grad_out: torch.Tensor) -> torch.Tensor:  # noqa: D102
        (x,) = ctx.saved_tensors
        return grad_out * dsoft_grad(x)


class DSoft(nn.Module):
    """Elementwise DSoft (eq 30); backward uses eqs 31-32 and stores only the input."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return _DSoftFn.apply(x)
