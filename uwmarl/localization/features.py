"""Network inputs built from the (noisy) complex field, as a sensor-array image.

Every representation maps ``E`` (complex ``(N, R, 3)`` V/m, R = n_lines * sensors_per_line,
components Ex, Ey, Ez) to float32 ``(N, C, n_lines, sensors_per_line)``: channels are field
features, rows are sensor lines (y), columns are sensors along a line (x). Models standardise the
channels themselves (statistics of the training split, stored with the weights).

* ``logamp_phase`` (C = 9): ln|E_c|, cos arg E_c, sin arg E_c per component. Eq 16 noise is
  relative, so it is a near-constant additive error in ln|E| across the field's many decades.
* ``complex`` (C = 7): Re E_c, Im E_c divided by the sample's largest |E|, plus a constant channel
  holding ln of that scale (the absolute level carries range information).
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from uwmarl.utils.errors import ConfigError

# |E| below this fraction of the sample's largest |E| is clamped before the log: such values are
# dominated by any realistic noise floor and would otherwise give -inf (e.g. Ey right on the line).
REL_FLOOR = 1e-8


def _scale(field: torch.Tensor) -> torch.Tensor:
    """Largest |E| of each sample, ``(N, 1, 1)`` real, > 0."""
    amp = field.abs()
    return amp.flatten(1).amax(dim=1).clamp_min(1e-300).view(-1, 1, 1)


def logamp_phase(field: torch.Tensor) -> torch.Tensor:
    """``(N, R, 3)`` complex -> ``(N, 9, R)``: ln|E_c|, cos and sin of the phase per component."""
    amp = field.abs()
    la = torch.log(torch.maximum(amp, REL_FLOOR * _scale(field)))
    ph = torch.angle(field)
    feats = torch.cat([la, torch.cos(ph), torch.sin(ph)], dim=-1)  # (N, R, 9)
    return feats.transpose(1, 2)


def complex_parts(field: torch.Tensor) -> torch.Tensor:
    """``(N, R, 3)`` complex -> ``(N, 7, R)``: Re, Im over the sample's max |E|, ln of that max."""
    s = _scale(field)
    z = field / s
    logs = torch.log(s).expand(-1, field.shape[1], 1)
    feats = torch.cat([z.real, z.imag, logs], dim=-1)
    return feats.transpose(1, 2)


REPRESENTATIONS: dict[str, tuple[int, Callable[[torch.Tensor], torch.Tensor]]] = {
    "logamp_phase": (9, logamp_phase),
    "complex": (7, complex_parts),
}


def n_channels(representation: str) -> int:
    if representation not in REPRESENTATIONS:
        raise ConfigError(
            f"unknown data.representation '{representation}'; choose from {sorted(REPRESENTATIONS)}"
        )
    return REPRESENTATIONS[representation][0]


def make_features(
    field: torch.Tensor, *, representation: str, n_lines: int, sensors_per_line: int
) -> torch.Tensor:
    """Noisy field ``(N, R, 3)`` complex -> float32 ``(N, C, n_lines, sensors_per_line)``."""
    n_channels(representation)
    feats = REPRESENTATIONS[representation][1](field.to(torch.complex128))
    n = feats.shape[0]
    return feats.reshape(n, feats.shape[1], n_lines, sensors_per_line).to(torch.float32)
