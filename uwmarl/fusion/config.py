"""The fusion run's own settings (``pipeline.*``; the other stages keep their groups)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from uwmarl.config import register


@dataclass
class PipelineConfig:
    """What the fusion run reuses and how it evaluates."""

    localizer_checkpoint: str | None = None
    """``checkpoints/best.pt`` of a ``uwmarl-localize`` run to reuse; ``None`` trains one."""
    policy_checkpoint: str | None = None
    """``checkpoint.pt`` of a ``uwmarl-train`` run to reuse; ``None`` trains one."""
    policy_resume: str | None = None
    """``policy/checkpoint.pt`` of an interrupted pipeline run (or of a ``uwmarl-train`` run of
    the same settings): the policy stage continues it to ``train.epochs`` (exact resume, the same
    run as an uninterrupted one) instead of training from scratch."""
    localizer_epochs: int | None = 15
    """Epochs of the localizer run (``None``: ``localizer.epochs``)."""
    localizer_n_train: int | None = 50_000
    """Training positions of the localizer run (``None``: ``data.n_train``)."""
    refresh_every: int = 1
    """Env steps between localizer fixes (what is broadcast in between: ``predict``)."""
    predict: str = "hold"
    """Between fixes, in training and every fused evaluation (the tracker's too):
    ``hold`` (the last fix, Algorithm 1 as written) or ``constant_velocity`` (beyond the paper:
    extrapolated with the last two fixes' velocity; ``env.source.localizer.predict``)."""
    extra_refresh: list[int] = field(default_factory=lambda: [5, 10])
    """More refresh intervals to evaluate the fused policy and the tracker at (variants
    ``fused_r<k>`` / ``heuristic_fused_r<k>``; ``[]``: none)."""
    train_source: str = "localizer"
    """Target position the policy trains on: ``localizer`` (Algorithm 1 as written: the trained
    localizer's estimate, every ``train_refresh_every`` steps, during RL training; README,
    "Algorithm 1 as written": it tracks better than training on the true position, seed 0) or
    ``truth``."""
    train_refresh_every: int = 10
    """``train_source=localizer``: env steps between estimates during training."""
    suite_episodes: int | None = None
    """Episodes per suite scenario (``None``: ``suite.episodes``; ``profile=quick`` shrinks it)."""
    suite_horizon: int | None = None
    """Steps per suite episode (``None``: ``suite.horizon``; ``profile=quick`` shrinks it)."""

    threads: int = 1
    """torch threads for every stage."""

    RANGES: ClassVar[dict[str, str]] = {
        "localizer_epochs": "[1,)", "localizer_n_train": "[1,)", "refresh_every": "[1,)",
        "threads": "[1,)", "train_refresh_every": "[1,)", "suite_episodes": "[2,)",
        "suite_horizon": "[1,)"}  # fmt: skip


TRAIN_SOURCES = ("truth", "localizer")


register("pipeline", PipelineConfig)
