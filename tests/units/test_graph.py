"""Connectivity (eqs 11-13): Laplacian and lambda_2 on small known graphs."""

from __future__ import annotations

import pytest
import torch

from uwmarl.envs import graph


def snr_matrix(n: int, edges: dict[tuple[int, int], float], fill: float = -50.0):
    a = torch.full((n, n), fill, dtype=torch.float64)
    for (i, j), w in edges.items():
        a[i, j] = a[j, i] = w
    return a


def test_threshold_cuts_weak_links_and_ignores_the_diagonal():
    snr = snr_matrix(3, {(0, 1): 15.0, (1, 2): 9.0}, fill=0.0)
    snr.fill_diagonal_(99.0)
    adj = graph.link_adjacency(snr, 10.0)
    assert adj.tolist() == [[0, 15.0, 0], [15.0, 0, 0], [0, 0, 0]]
    lap = graph.laplacian(adj)
    assert lap.tolist() == [[15.0, -15.0, 0], [-15.0, 15.0, 0], [0, 0, 0]]
    assert lap.sum(-1).abs().max().item() == 0.0  # rows of a Laplacian sum to zero


def test_lambda2_zero_when_disconnected():
    snr = snr_matrix(4, {(0, 1): 20.0, (2, 3): 20.0})
    lam = graph.algebraic_connectivity(graph.laplacian(graph.link_adjacency(snr, 10.0)))
    assert lam.item() == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("w", [12.0, 30.0])
def test_lambda2_of_known_graphs(w):
    # path P3 with equal weights: spectrum {0, w, 3w}
    p3 = graph.link_adjacency(snr_matrix(3, {(0, 1): w, (1, 2): w}), 10.0)
    assert graph.algebraic_connectivity(graph.laplacian(p3)).item() == pytest.approx(w)
    # complete graph K4: spectrum {0, 4w, 4w, 4w}
    k4 = graph.link_adjacency(snr_matrix(4, {(i, j): w for i in range(4) for j in range(i)}), 10.0)
    assert graph.algebraic_connectivity(graph.laplacian(k4)).item() == pytest.approx(4 * w)
    # a single link: lambda_2 = 2 w (closed form used for N = 2)
    k2 = graph.link_adjacency(snr_matrix(2, {(0, 1): w}), 10.0)
    assert graph.algebraic_connectivity(graph.laplacian(k2)).item() == pytest.approx(2 * w)


def test_batched_and_n2_closed_form_matches_eigensolver():
    g = torch.Generator().manual_seed(0)
    snr = 40 * torch.rand(16, 2, 2, generator=g, dtype=torch.float64)
    snr = (snr + snr.transpose(-1, -2)) / 2
    lap = graph.laplacian(graph.link_adjacency(snr, 10.0))
    assert torch.allclose(graph.algebraic_connectivity(lap), torch.linalg.eigvalsh(lap)[..., 1])
    snr5 = 40 * torch.rand(7, 5, 5, generator=g, dtype=torch.float64)
    lap5 = graph.laplacian(graph.link_adjacency((snr5 + snr5.transpose(-1, -2)) / 2, 10.0))
    lam = graph.algebraic_connectivity(lap5)
    assert lam.shape == (7,) and (lam >= -1e-9).all()


def test_single_agent_has_zero_connectivity():
    lap = torch.zeros(3, 1, 1)
    assert graph.algebraic_connectivity(lap).tolist() == [0.0, 0.0, 0.0]
