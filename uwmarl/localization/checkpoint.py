"""Localizer checkpoints (kind ``uwmarl.localizer-checkpoint``): the one format, writer and reader.

A checkpoint holds the model name and constructor arguments, the input shape and feature
representation, the label grid, the data spec it was trained on (earth model, sensors, site) and
the weights. :func:`read_localizer` is the one reader: ``uwmarl-localize mode=eval``
(:func:`uwmarl.localization.experiment.load_localizer`) and the tracking env's trained estimator
(:class:`uwmarl.fusion.estimators.TrainedLocalizer`) both rebuild their network with it.
"""

from __future__ import annotations

import json
from dataclasses import fields

import torch
from torch import nn

from uwmarl.localization.dataset import DatasetSpec
from uwmarl.localization.models import build_model
from uwmarl.utils.io import load_artifact, stamp

CHECKPOINT_KIND = "uwmarl.localizer-checkpoint"
PHYSICS_KEYS = ("freq_hz", "depth_m", "conductivity_s_per_m", "source_depth_m", "moment_am",
                "heading_rad")  # fmt: skip


def checkpoint_meta(*, name: str, kwargs: dict, input_shape, representation: str,
                    spec: DatasetSpec, spec_params: dict) -> dict:
    """What a checkpoint must record (next to the weights) to be rebuilt and checked against new
    data; ``spec_params`` is the training split's recorded parameters."""
    return stamp({
        "model": name,
        "kwargs": kwargs,
        "input_shape": list(input_shape),
        "representation": representation,
        "grid": spec.grid().as_dict(),
        "spec": spec_params,
    }, CHECKPOINT_KIND)  # fmt: skip


def spec_from_checkpoint(ckpt: dict) -> DatasetSpec:
    """The :class:`DatasetSpec` a checkpoint was trained on (its recorded parameters)."""
    params = ckpt["spec"]
    kw = {}
    for f in fields(DatasetSpec):
        if f.name in params:
            v = params[f.name]
            kw[f.name] = tuple(v) if isinstance(v, list) else v
    return DatasetSpec(**kw)


def physics_mismatch(trained: dict, physics: dict) -> tuple[str, object, object] | None:
    """The first ``physics.*`` key whose value differs between a checkpoint's recorded spec and
    ``physics`` (a mapping with the same keys), as (key, trained, given); ``None`` if all match."""
    for key in PHYSICS_KEYS:
        a, b = trained.get(key), physics.get(key)
        if a is not None and json.dumps(a) != json.dumps(b):
            return key, a, b
    return None


def read_localizer(path, device: torch.device | str = "cpu") -> tuple[dict, nn.Module]:
    """(checkpoint dict, its network in eval mode on ``device``) from ``path`` (written on any
    device, mapped to ``device``); ConfigError naming the file if it is missing, corrupt or not
    a localizer checkpoint."""
    ckpt = load_artifact(path, CHECKPOINT_KIND, map_location=device)
    grid = spec_from_checkpoint(ckpt).grid()
    model = build_model(ckpt["model"], input_shape=tuple(ckpt["input_shape"]),
                        n_classes=grid.n_classes, grid_shape=(grid.ny, grid.nx),
                        **ckpt["kwargs"])  # fmt: skip
    model.to(device)
    model.load_state_dict(ckpt["state_dict"])
    model.eval()
    return ckpt, model
