"""Config schema of the ``localizer`` group (``conf/localizer/*.yaml``).

One dataclass covers every registered model (the CNN reads ``channels`` / ``kernels`` / ``pool``,
the Elman net ``rnn_hidden`` / ``rnn_layers``, all of them ``hidden``). Its defaults are the paper's
CNN and the training recipe all three models share, so ``conf/localizer/cnn.yaml`` is empty and
the other options state only what their model does differently. Training and run settings sit
here too, so a sweep over ``localizer`` swaps the whole recipe. Registered at import as
``localizer/localizer_schema``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

from uwmarl.config import register


@dataclass
class LocalizerConfig:
    """A localizer (model + training recipe) and what ``uwmarl-localize`` does with it."""

    name: str = "cnn"
    """Registry key in ``uwmarl.localization.models.MODELS``: ``cnn``, ``elman`` or ``bp``."""
    channels: list[int] = field(default_factory=lambda: [32, 32, 64, 64, 64])
    """CNN: output channels of each convolution layer."""
    kernels: list[int] = field(default_factory=lambda: [4, 4, 8, 8, 8])
    """CNN: square kernel size of each layer (Table I: 4x4 in layers 1-2, 8x8 in 3-5); clipped
    to the input's extent along an axis that is shorter than the kernel."""
    pool: list[bool] = field(default_factory=lambda: [False, True, False, True, False])
    """CNN: 2x2 max pooling after this layer (clipped like the kernels)."""
    hidden: list[int] = field(default_factory=lambda: [256])
    """Fully connected hidden widths before the softmax layer (Table I: 256)."""
    head: str = "separable"
    """Softmax layer: ``separable`` (logit of cell (ix, iy) = a[ix] + b[iy]; see
    ``models.SeparableLogits``; README: +2.2 points at equal budget on the 4 km site) or ``dense``
    (one linear output per cell, the paper)."""
    activation: str = "dsoft"
    """Hidden activation: ``dsoft`` (eq 30), ``relu``, ``tanh``, ``sigmoid``, ``softsign``."""
    rnn_hidden: int = 256
    """Elman: hidden state size."""
    rnn_layers: int = 1
    """Elman: stacked recurrent layers."""
    epochs: int = 60
    """Training epochs (paper: 100; 60 of fresh positions at ``lr`` fit a CPU budget, README)."""
    batch_size: int = 256
    """Samples per optimiser step (Table I)."""
    lr: float = 3e-3
    """Adam learning rate (Table I: 3e-4; README's scan, CNN after 4 epochs: val accuracy 0.84 at
    3e-3 against 0.55 at 3e-4)."""
    adam_eps: float = 1e-8
    """Adam stabilisation constant (Table I's sigma)."""
    lr_schedule: str = "cosine"
    """``constant`` (the paper) or ``cosine`` (decay to 0 over the run)."""
    weight_decay: float = 0.0
    factored_loss: bool = False
    """Separable head: train on its factored loss, ``CE(columns) + CE(rows)``, which equals the
    softmax cross-entropy over every cell exactly (other rounding), at O(nx + ny) instead of
    O(nx ny) per sample: what fine grids need (10 m cells over 4 km are 160,000 cells).
    Validation, test and the saved model use the full logits either way."""
    eval_batch_size: int = 4096
    n_inversion: int = 100
    """Test samples also located by gradient inversion (eqs 15, 17); 0 = skip it."""
    n_crlb: int = 1000
    """Test positions at which the Cramer-Rao bound is evaluated; 0 = skip it."""
    n_refine: int = 1000
    """Test samples whose network estimate is refined by Levenberg-Marquardt on eq 15 (beyond the
    paper: ``refined/...`` metrics, :func:`uwmarl.localization.inversion.refine`); 0 = skip."""
    refine_iters: int = 4
    """Levenberg-Marquardt steps of the refinement (with ``refine_gate > 0``: of its first pass;
    ``refine_gate=0`` wants about 8)."""
    refine_cells: int = 1
    """Starts of the refinement besides the softmax-mean position: the centres of the network's
    ``refine_cells`` most probable cells (the start with the lowest final misfit wins)."""
    refine_grid: int = 5
    """``n > 0``: the refinement also starts from the 2 best points (log-amplitude misfit) of an
    ``n x n`` grid spanning one cell either side of the softmax-mean position (rescues estimates
    outside eq 15's basin near the sensors: on the 4 km site RMSE 1.05x instead of 3.2x the CRLB,
    at about 2.5x the cost; README); 0 = off."""
    refine_gate: float = 3.0
    """``g > 0``: two passes, the softmax-mean start alone for every sample, then all the starts
    (top cells and the local scan) only for the samples whose misfit stays above g times its
    expectation under eq 16 noise (:func:`uwmarl.localization.inversion.refine_gated`): the same
    fixes for the few samples that need them (0.86 % on the 4 km site), at the cost of one start
    for the rest. ``0``: every start for every sample in one pass."""
    refine_retry_iters: int | None = 12
    """``refine_gate > 0``: Levenberg-Marquardt steps of the second pass (``None``:
    ``refine_iters``); the retried samples also restart from their first-pass result (README,
    4 km site: 4 + 12 steps give the accuracy and RMSE of 8 steps in one pass, 1.07x the CRLB,
    at 103x the inversion's speed)."""
    refine_dipole: bool = False
    """Also refine with the heading and the moment unknown (``refined_dipole/...`` metrics and
    the bound with the moment vector unknown, ``crlb_dipole/...``;
    :func:`uwmarl.localization.inversion.refine_dipole`): what a localizer of a real source must
    do. The water depth, conductivities and source depth stay at their nominal values (assumed
    known); the plain refinement is given each sample's true heading and moment."""
    refine_dipole_iters: int = 20
    """Levenberg-Marquardt steps of the dipole refinement (it converges in more steps)."""
    refine_source_depths: list[float] | None = None
    """Dipole refinement: also search the source depth over these values in m (one field table
    each; the depth of least misfit wins per sample, ``refined_dipole/source_depth_err_m``);
    ``None``: the nominal ``physics.source_depth_m`` is assumed known."""
    refine_seabed_nodes: int = 0
    """Dipole refinement with the earth unknown too (:func:`uwmarl.localization.inversion.
    refine_earth`): ``M >= 3`` estimates the seabed conductivity from field tables at M
    log-spaced values over ``refine_seabed_range_s_per_m`` (a profile over the grid of every
    estimated parameter's nodes, then Levenberg-Marquardt over the position and the parameters,
    interpolated between the nodes around the best; ``refined_dipole/seabed_log_err_median``);
    ``0``: the nominal seabed is assumed known."""
    refine_seabed_range_s_per_m: list[float] = field(default_factory=lambda: [0.4, 2.5])
    """``refine_seabed_nodes``: the prior range of the seabed conductivity in S/m."""
    refine_water_depth_nodes: int = 0
    """As ``refine_seabed_nodes``, for the water depth (uniform nodes over
    ``refine_water_depth_range_m``; the seafloor sensors move with it;
    ``refined_dipole/water_depth_err_m_median``)."""
    refine_water_depth_range_m: list[float] = field(default_factory=lambda: [44.0, 56.0])
    """``refine_water_depth_nodes``: the prior range of the water depth in m."""
    refine_source_depth_nodes: int = 0
    """As ``refine_seabed_nodes``, for the source depth (uniform nodes over
    ``refine_source_depth_range_m``; not with ``refine_source_depths``)."""
    refine_source_depth_range_m: list[float] = field(default_factory=lambda: [2.0, 32.0])
    """``refine_source_depth_nodes``: the prior range of the source depth in m."""
    num_threads: int = 0
    """CPU threads for torch (0 = torch's default). 1 is fastest when other jobs share the cores:
    intra-op threads that wait on each other for a busy core slow training down many times."""
    mode: str = "train"
    """``train``, ``eval`` (needs ``checkpoint``) or ``figures`` (needs ``runs``)."""
    checkpoint: str | None = None
    """Checkpoint file for ``mode=eval`` (a run's ``checkpoints/best.pt``)."""
    allow_physics_mismatch: bool = False
    """``mode=eval``: evaluate a checkpoint on data of another earth model (``physics.*``) instead
    of refusing it (e.g. to measure how a localizer degrades off its training model)."""
    runs: str | None = None
    """``mode=figures``: a run folder or a multirun folder holding run folders."""

    RANGES: ClassVar[dict[str, str]] = {
        "channels": "[1,)", "kernels": "[1,)", "hidden": "[1,)", "rnn_hidden": "[1,)",
        "rnn_layers": "[1,)", "epochs": "[1,)", "batch_size": "[1,)", "lr": "(0,)",
        "adam_eps": "(0,)", "weight_decay": "[0,)", "eval_batch_size": "[1,)",
        "n_inversion": "[0,)", "n_crlb": "[0,)", "n_refine": "[0,)", "refine_iters": "[1,)",
        "refine_cells": "[1,)", "refine_grid": "[0,)", "refine_dipole_iters": "[1,)",
        "refine_gate": "[0,)", "refine_retry_iters": "[1,)", "refine_seabed_nodes": "[0,)",
        "refine_water_depth_nodes": "[0,)", "refine_source_depth_nodes": "[0,)",
        "num_threads": "[0,)"}  # fmt: skip


register("localizer", LocalizerConfig)


def validate_localizer(loc: LocalizerConfig) -> None:
    """The checks of a ``localizer`` node beyond its ranges (one-line ConfigErrors)."""
    from uwmarl.localization.earth import EARTH_PARAMS
    from uwmarl.utils.errors import ConfigError

    for p in EARTH_PARAMS.values():
        key, range_key, unit = p.refine, p.range_key, p.unit
        nodes, lo_hi = getattr(loc, f"refine_{key}_nodes"), list(getattr(loc, range_key))
        if nodes == 0:
            continue
        if nodes < 3:
            raise ConfigError(f"localizer.refine_{key}_nodes={nodes}: use 0 (known) or at "
                              "least 3 nodes")  # fmt: skip
        if not loc.refine_dipole:
            raise ConfigError(f"localizer.refine_{key}_nodes needs localizer.refine_dipole=true")
        if (len(lo_hi) != 2 or not all(math.isfinite(v) for v in lo_hi)
                or not 0 < lo_hi[0] < lo_hi[1]):  # fmt: skip
            raise ConfigError(f"localizer.{range_key}={lo_hi} must be [low, high] {unit} with "
                              "0 < low < high")  # fmt: skip
    if loc.refine_source_depth_nodes and loc.refine_source_depths:
        raise ConfigError("localizer.refine_source_depth_nodes and localizer.refine_source_depths "
                          "both search the source depth: set one")  # fmt: skip
    if loc.factored_loss and loc.head != "separable":
        raise ConfigError(f"localizer.factored_loss=true needs localizer.head=separable, not "
                          f"{loc.head}")  # fmt: skip
