"""A trained localizer as the tracking env's target estimator (Algorithm 1, lines 4-6).

``TrainedLocalizer(path)`` rebuilds a network from a ``uwmarl-localize`` checkpoint and maps noisy
sensor readings to a target position: complex ``(B, R, 3)`` V/m -> float64 ``(B, 2)`` m, using
the softmax-weighted mean of the cell centres (or the most probable cell's centre). The
checkpoint records the sensor layout it was trained on; the env's sensors must be the same, or the
network's input image would mean nothing (one-line ``ConfigError``).
"""

from __future__ import annotations

import torch

from uwmarl.localization.checkpoint import (
    PHYSICS_KEYS,
    physics_mismatch,
    read_localizer,
    spec_from_checkpoint,
)
from uwmarl.localization.evaluate import position_estimates
from uwmarl.localization.features import make_features
from uwmarl.utils.errors import ConfigError

ESTIMATES = ("mean", "centre")


class TrainedLocalizer:
    """Readings -> position with a trained stage-1 network.

    Args:
        path: ``checkpoints/best.pt`` of a ``uwmarl-localize`` run.
        sensors_xyz: (R, 3) m sensor positions of the caller; checked against the checkpoint's.
        estimate: ``mean`` (softmax-weighted mean of cell centres) or ``centre`` (argmax cell).
    """

    def __init__(self, path: str, *, sensors_xyz: torch.Tensor | None = None,
                 estimate: str = "mean", physics=None):
        if estimate not in ESTIMATES:
            raise ConfigError(f"localizer estimate must be one of {ESTIMATES}, got '{estimate}'")
        ckpt, self.model = read_localizer(path)
        self.spec = spec_from_checkpoint(ckpt)
        self.grid = self.spec.grid()
        self.representation = ckpt["representation"]
        sensors = self.spec.sensors()
        if sensors_xyz is not None:
            theirs = torch.as_tensor(sensors_xyz, dtype=torch.float64).cpu()
            if theirs.shape != sensors.shape or not torch.allclose(theirs, sensors, atol=1e-6):
                raise ConfigError(
                    f"checkpoint {path} was trained on {self.spec.n_lines} x "
                    f"{self.spec.sensors_per_line} sensors at z = {self.spec.seafloor_m} m over "
                    f"{list(self.spec.site_m)}; the env's sensor layout differs "
                    "(env.source.localizer.n_lines / sensors_per_line / physics.depth_m)"
                )
        if physics is not None:  # the env's earth model must be the one it was trained on
            given = {k: (list(v) if isinstance(v, (list, tuple)) else float(v))
                     for k in PHYSICS_KEYS if (v := getattr(physics, k, None)) is not None}
            bad = physics_mismatch(ckpt.get("spec", {}), given)
            if bad is not None:
                key, theirs, mine = bad
                raise ConfigError(f"checkpoint {path} was trained with physics.{key}={theirs}; "
                                  f"env.source.localizer.physics.{key}={mine}")  # fmt: skip
        self.estimate = estimate
        self.name = ckpt["model"]

    @torch.no_grad()
    def __call__(self, readings: torch.Tensor) -> torch.Tensor:
        """Noisy readings complex (B, R, 3) V/m -> estimated target positions float64 (B, 2) m."""
        x = make_features(readings.cpu(), representation=self.representation,
                          n_lines=self.spec.n_lines, sensors_per_line=self.spec.sensors_per_line)
        centre, mean = position_estimates(self.model(x), self.grid)
        out = mean if self.estimate == "mean" else centre
        return out.to(readings.device)
