"""The fusion run's own settings (``pipeline.*``; the other stages keep their groups)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from uwmarl.config import register


@dataclass
class PipelineConfig:
    """What the fusion run reuses and how it evaluates."""

    localizer_checkpoint: str | None = None
    """``checkpoints/best.pt`` of a ``uwmarl-localize`` run to reuse; ``None`` trains one."""
    policy_checkpoint: str | None = None
    """``checkpoint.pt`` of a ``uwmarl-train`` run to reuse; ``None`` trains one."""
    localizer_epochs: int | None = 15
    """Epochs of the localizer run (``None``: ``localizer.epochs``)."""
    localizer_n_train: int | None = 50_000
    """Training positions of the localizer run (``None``: ``data.n_train``)."""
    refresh_every: int = 1
    """Env steps between localizer estimates (the estimate is held in between)."""
    suite_episodes: int | None = None
    """Episodes per suite scenario (``None``: ``suite.episodes``; ``profile=quick`` shrinks it)."""
    suite_horizon: int | None = None
    """Steps per suite episode (``None``: ``suite.horizon``; ``profile=quick`` shrinks it)."""

    threads: int = 1
    """torch threads for every stage."""

    RANGES: ClassVar[dict[str, str]] = {
        "localizer_epochs": "[1,)", "localizer_n_train": "[1,)", "refresh_every": "[1,)",
        "threads": "[1,)", "suite_episodes": "[2,)", "suite_horizon": "[1,)"}  # fmt: skip


register("pipeline", PipelineConfig)
