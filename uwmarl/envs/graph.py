"""The AUV network as an SNR-weighted graph (Sec II-C, eqs 11-13).

Edge weight ``a_ij`` is the link SNR of eq 12 in dB; links below the detection threshold DT are cut
(eq 13). The Laplacian is ``L = D - A`` (eq 11). With DT >= 0 every kept weight is positive, so L is
positive semi-definite and its second-smallest eigenvalue ``lambda_2 >= 0`` is zero exactly when the
graph is disconnected (the paper's "lambda_2 < 0" case cannot occur with non-negative weights).
"""

from __future__ import annotations

import torch
from torch import Tensor


def link_adjacency(snr_db: Tensor, threshold_db: float) -> Tensor:
    """Eq 13 off-diagonal: A_ij = a_ij if a_ij >= DT and i != j, else 0. (..., N, N) dB -> same."""
    n = snr_db.shape[-1]
    eye = torch.eye(n, dtype=torch.bool, device=snr_db.device)
    keep = (snr_db >= threshold_db) & ~eye
    return torch.where(keep, snr_db, torch.zeros_like(snr_db))


def laplacian(adjacency: Tensor) -> Tensor:
    """Eq 11: L = D - A with d_i = sum_j A_ij. (..., N, N) symmetric -> (..., N, N)."""
    return torch.diag_embed(adjacency.sum(-1)) - adjacency


def algebraic_connectivity(lap: Tensor) -> Tensor:
    """lambda_2(L): second-smallest eigenvalue of a symmetric Laplacian, (..., N, N) -> (...,).

    N = 1 has no second eigenvalue: 0 is returned (no network, no connectivity reward). N = 2 uses
    the closed form lambda_2 = 2 a_12; larger N a batched symmetric eigensolver.
    """
    n = lap.shape[-1]
    if n == 1:
        return torch.zeros(lap.shape[:-2], dtype=lap.dtype, device=lap.device)
    if n == 2:
        return -2.0 * lap[..., 0, 1]
    return torch.linalg.eigvalsh(lap)[..., 1]
