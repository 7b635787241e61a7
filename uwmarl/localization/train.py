"""One training loop for every registered localizer: Adam on softmax cross-entropy (eqs 28-35).

Per epoch it logs namespaced scalars to TensorBoard (``train/loss``, ``train/accuracy``,
``val/loss``, ``val/accuracy``, ``train/lr``, ``time/epoch_s``, ``time/samples_per_s``), appends
them to ``history.json`` and writes ``checkpoints/last.pt`` (and ``best.pt`` when the validation
accuracy improves) atomically with checksums.
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import torch
from torch import nn
from torch.utils.tensorboard import SummaryWriter
from tqdm import tqdm

from uwmarl.localization.evaluate import predict_logits
from uwmarl.utils.errors import ConfigError
from uwmarl.utils.io import atomic_torch_save, atomic_write_json

LR_SCHEDULES = ("constant", "cosine")
RECIPE_KEYS = ("epochs", "batch_size", "lr", "adam_eps", "lr_schedule", "weight_decay")
"""The keywords of :func:`train` that make up the training recipe (``localizer.*`` keys)."""


def lr_factor(schedule: str, step: int, total: int) -> float:
    """Learning-rate multiplier at optimiser step ``step`` of ``total``."""
    if schedule == "constant":
        return 1.0
    return 0.5 * (1.0 + math.cos(math.pi * min(step, total) / max(total, 1)))


def check_recipe(*, epochs: int, batch_size: int, lr: float, lr_schedule: str) -> None:
    """ConfigError naming the ``localizer.*`` key of an unusable training recipe."""
    if epochs < 1:
        raise ConfigError(f"localizer.epochs must be >= 1, got {epochs}")
    if batch_size < 1:
        raise ConfigError(f"localizer.batch_size must be >= 1, got {batch_size}")
    if not lr > 0:
        raise ConfigError(f"localizer.lr must be > 0, got {lr}")
    if lr_schedule not in LR_SCHEDULES:
        raise ConfigError(f"unknown localizer.lr_schedule '{lr_schedule}'; use {LR_SCHEDULES}")


def full_objective(logits: torch.Tensor, labels: torch.Tensor):
    """Softmax cross-entropy over every cell (eqs 28-29, batch mean) and the argmax hits."""
    return nn.functional.cross_entropy(logits, labels), logits.argmax(-1) == labels


def separable_head(model: nn.Module):
    """The model's :class:`~uwmarl.localization.models.SeparableLogits` head, or ``None``."""
    from uwmarl.localization.models import SeparableLogits

    return next((m for m in model.modules() if isinstance(m, SeparableLogits)), None)


def fit_epoch(model, opt, sched, objective, x, labels, perm, *, batch_size: int,
              bar_label: str, progress: bool) -> tuple[float, int]:
    """One pass of minibatches over ``perm``: (summed loss, correct predictions). ``x``,
    ``labels`` and ``perm`` are on the model's device; ``objective(outputs, labels)`` gives the
    batch's mean loss and its hits (:func:`full_objective`, or the separable head's
    ``loss_and_hits`` on factored outputs)."""
    model.train()
    loss_sum, correct = 0.0, 0
    # per-step bar on a terminal only; logs get the one-line epoch summary
    bar = tqdm(perm.split(batch_size), desc=bar_label, leave=False,
               disable=not (progress and sys.stderr.isatty()))  # fmt: skip
    for idx in bar:
        xb, yb = x[idx], labels[idx]
        loss, hits = objective(model(xb), yb)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        loss_sum += float(loss.detach()) * idx.numel()
        correct += int(hits.sum())
    return loss_sum, correct


def save_epoch(out_dir: Path, history: list, writer, state: dict, *, best: bool) -> None:
    """TensorBoard scalars of the last history row, ``history.json``, ``checkpoints/last.pt``
    (and ``best.pt`` when ``best``)."""
    row = history[-1]
    for k, v in row.items():
        if k != "epoch":
            writer.add_scalar(k, v, row["epoch"])
    writer.flush()
    atomic_write_json(out_dir / "history.json", history)
    atomic_torch_save(state, out_dir / "checkpoints" / "last.pt")
    if best:
        atomic_torch_save(state, out_dir / "checkpoints" / "best.pt")


def train(
    model: nn.Module,
    *,
    train_data: Callable[[int], tuple[torch.Tensor, torch.Tensor]],
    val_inputs: torch.Tensor,
    val_labels: torch.Tensor,
    epochs: int,
    batch_size: int,
    lr: float,
    adam_eps: float,
    lr_schedule: str,
    weight_decay: float,
    seed: int,
    out_dir: Path,
    checkpoint_meta: dict,
    eval_batch_size: int = 4096,
    progress: bool = True,
    device: torch.device | str = "cpu",
    factored_loss: bool = False,
) -> list[dict[str, float]]:
    """Train ``model`` in place on ``device`` (moved there first, with its optimiser); return the
    per-epoch history. The data may live on the CPU: each epoch's inputs go to ``device``.

    ``train_data(epoch)`` gives that epoch's training inputs ``(N, C, H, W)`` and int64 labels
    ``(N,)`` (fresh noise or fresh positions per epoch, or the same tensors; N fixed).
    ``checkpoint_meta`` is stored in every checkpoint next to the weights (model name,
    constructor arguments, input shape, grid). ``factored_loss``: train a separable head on its
    factored loss (the same loss and accuracy, ``localizer.factored_loss``); validation and the
    saved model use the full logits either way.
    """
    check_recipe(epochs=epochs, batch_size=batch_size, lr=lr, lr_schedule=lr_schedule)
    torch.manual_seed(seed)
    out_dir = Path(out_dir)
    device = torch.device(device)
    model.to(device)
    opt = torch.optim.Adam(model.parameters(), lr=lr, eps=adam_eps, weight_decay=weight_decay)
    x, train_labels = train_data(1)
    n = train_labels.numel()
    steps_per_epoch = math.ceil(n / batch_size)
    total = epochs * steps_per_epoch
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda s: lr_factor(lr_schedule, s, total)
    )
    head = separable_head(model)
    if factored_loss and head is None:
        raise ConfigError("localizer.factored_loss=true needs the separable softmax layer "
                          "(localizer.head=separable)")  # fmt: skip
    objective = head.loss_and_hits if factored_loss else full_objective
    writer = SummaryWriter(log_dir=str(out_dir / "tb"))
    history: list[dict[str, float]] = []
    best = -1.0
    shuffle = torch.Generator().manual_seed(seed)
    for epoch in range(1, epochs + 1):
        t0 = time.perf_counter()
        if epoch > 1:
            x, train_labels = train_data(epoch)
        perm = torch.randperm(n, generator=shuffle)
        lr_now = opt.param_groups[0]["lr"]
        with head.factored_outputs() if factored_loss else contextlib.nullcontext():
            loss_sum, correct = fit_epoch(model, opt, sched, objective, x.to(device),
                                          train_labels.to(device), perm.to(device),
                                          batch_size=batch_size, progress=progress,
                                          bar_label=f"epoch {epoch}/{epochs}")  # fmt: skip
        train_s = time.perf_counter() - t0
        val_logits = predict_logits(model, val_inputs, batch_size=eval_batch_size, device=device)
        row = {
            "epoch": epoch,
            "train/loss": loss_sum / n,
            "train/accuracy": correct / n,
            "val/loss": float(nn.functional.cross_entropy(val_logits, val_labels)),
            "val/accuracy": float((val_logits.argmax(-1) == val_labels).double().mean()),
            "train/lr": lr_now,
            "time/epoch_s": time.perf_counter() - t0,
            "time/samples_per_s": n / train_s,
        }
        history.append(row)
        state = {
            **checkpoint_meta,
            "state_dict": model.state_dict(),
            "optimizer": opt.state_dict(),
            "scheduler": sched.state_dict(),
            "epoch": epoch,
            "val_accuracy": row["val/accuracy"],
        }
        save_epoch(out_dir, history, writer, state, best=row["val/accuracy"] > best)
        best = max(best, row["val/accuracy"])
        if progress:
            print(
                f"epoch {epoch:3d}  train/loss {row['train/loss']:.4f}  "
                f"train/acc {row['train/accuracy']:.4f}  val/acc {row['val/accuracy']:.4f}  "
                f"{row['time/epoch_s']:.1f}s",
                flush=True,
            )
    writer.close()
    return history
