"""Classifier outputs -> cell accuracy, position estimates and their errors in metres.

Two position estimates come from one softmax output ``q`` (eq 28) over the cells: the centre of
the most probable cell, and the probability-weighted mean of all cell centres (``sum_k q_k c_k``).
"""

from __future__ import annotations

import time

import torch
from torch import nn

from uwmarl.localization.layout import LabelGrid


@torch.no_grad()
def predict_logits(model: nn.Module, x: torch.Tensor, *, batch_size: int = 4096,
                   device: torch.device | str = "cpu") -> torch.Tensor:
    """Logits float32 ``(N, n_classes)`` on the CPU for inputs ``(N, C, H, W)``, in eval mode;
    each batch goes to ``device``, the model's."""
    was_training = model.training
    model.eval()
    out = torch.cat([model(xb.to(device)).cpu() for xb in x.split(batch_size)])
    model.train(was_training)
    return out


def position_estimates(
    logits: torch.Tensor, grid: LabelGrid
) -> tuple[torch.Tensor, torch.Tensor]:
    """``(N, K)`` logits -> (argmax cell centre, softmax-weighted mean of centres), ``(N, 2)`` m."""
    centres = grid.centres(torch.float64)
    q = torch.softmax(logits.double(), dim=-1)
    return centres[logits.argmax(dim=-1)], q @ centres


def error_stats(err: torch.Tensor, prefix: str) -> dict[str, float]:
    """Median, 90th percentile and RMS of position errors ``(N,)`` m under ``prefix``."""
    err = err.double()
    return {
        f"{prefix}_median_m": float(err.median()),
        f"{prefix}_p90_m": float(torch.quantile(err, 0.9)),
        f"{prefix}_rmse_m": float(err.square().mean().sqrt()),
    }


def classification_metrics(
    logits: torch.Tensor,
    labels: torch.Tensor,
    xy: torch.Tensor,
    grid: LabelGrid,
    *,
    prefix: str = "test",
) -> dict[str, float]:
    """Flat metrics: cell accuracy, top-5 accuracy, loss and both estimates' errors (m)."""
    k = min(5, logits.shape[1])
    top = logits.topk(k, dim=-1).indices
    centre, mean = position_estimates(logits, grid)
    out = {
        f"{prefix}/accuracy": float((top[:, 0] == labels).double().mean()),
        f"{prefix}/top5_accuracy": float((top == labels[:, None]).any(dim=-1).double().mean()),
        f"{prefix}/loss": float(nn.functional.cross_entropy(logits.float(), labels)),
        f"{prefix}/n": int(labels.numel()),
    }
    out |= error_stats((centre - xy).norm(dim=-1), f"{prefix}/err_centre")
    out |= error_stats((mean - xy).norm(dim=-1), f"{prefix}/err_mean")
    return out


@torch.no_grad()
def latency(model: nn.Module, x: torch.Tensor, *, batch_size: int, repeats: int,
            best: bool = False, device: torch.device | str = "cpu") -> float:
    """Median (``best``: minimum) wall time (s) of one forward pass on ``batch_size`` inputs
    taken from ``x``, on ``device`` (the model's; a CUDA pass is timed to its end)."""
    model.eval()
    xb = x[:batch_size]
    if xb.shape[0] < batch_size:  # tile a small test set up to the batch
        xb = xb.repeat((batch_size + xb.shape[0] - 1) // xb.shape[0], 1, 1, 1)[:batch_size]
    device = torch.device(device)
    xb = xb.to(device)
    sync = torch.cuda.synchronize if device.type == "cuda" else (lambda: None)
    model(xb)  # warm-up (allocations, kernel selection)
    sync()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        model(xb)
        sync()
        times.append(time.perf_counter() - t0)
    t = torch.tensor(times)
    return float(t.min() if best else t.median())
