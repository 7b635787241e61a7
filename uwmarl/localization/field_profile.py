"""The field profile of ``uwmarl-field``: the HED field at a survey line's sensors, exact vs the
fast table (stage 1a's forward model on the stage-1 sensor layout), and its figure."""

from __future__ import annotations

import io
import time

import numpy as np
import torch

from uwmarl.localization.layout import check_site, sensor_positions
from uwmarl.physics import FieldTable, hed_field
from uwmarl.utils import ConfigError

TRACK_OFFSET_M = 50.0  # the source track runs this far beside the (first) sensor line


def field_profile(phys, data, n_sources: int, device="cpu") -> dict:
    """Field at the sensors for ``n_sources`` target positions along x (plain arguments): the
    table is queried with positions on ``device`` (it computes on the CPU and answers on the
    caller's device; the timing includes the transfers), the results come back as NumPy."""
    if n_sources < 2:
        raise ConfigError(f"field.n_sources must be >= 2, got {n_sources}")
    x0, x1, y0, y1 = check_site(data.site_m)
    rec = sensor_positions(site_m=data.site_m, n_lines=data.n_lines,
                           sensors_per_line=data.sensors_per_line, line_y_m=data.line_y_m,
                           seafloor_m=phys.depth_m[1])
    xs = torch.linspace(x0, x1, n_sources, dtype=torch.float64)
    xy = torch.stack([xs, torch.full_like(xs, float(rec[0, 1]) + TRACK_OFFSET_M)], -1)
    kw = phys.field_kwargs()
    diag = float(np.hypot(x1 - x0, y1 - y0))
    t0 = time.perf_counter()
    table = FieldTable(rec, source_depth=phys.source_depth_m, r_max=1.05 * diag, **kw)
    e = table(xy.to(device), moment=phys.moment_am, heading=phys.heading_rad).cpu()
    t_fast = time.perf_counter() - t0
    pick = torch.linspace(0, n_sources - 1, 5).round().long()
    src = torch.cat([xy[pick], torch.full((len(pick), 1), phys.source_depth_m,
                                          dtype=torch.float64)], -1)
    exact = hed_field(src, rec, moment=phys.moment_am, heading=phys.heading_rad, **kw)
    ref, got = exact.numpy(), e[pick].numpy()
    mask = np.abs(ref) > 1e-6 * np.abs(ref).max()
    check = float((np.abs(got - ref)[mask] / np.abs(ref)[mask]).max())
    return dict(xs=xs.numpy(), rec=rec.numpy(), field=e.numpy(), t_fast=t_fast, check=check)


def profile_png(res: dict) -> bytes:
    """``field_profile.png``: |Ex|, |Ey|, |Ez| against the target's x at the first, middle and last
    sensor, from ``xs`` (S,), ``rec`` (R, 3) and ``field`` (S, R, 3) (also ``field.npz``'s
    ``target_x_m``, ``sensors_m``, ``field_v_per_m``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharex=True)
    mid = res["rec"].shape[0] // 2
    for k, (ax, name) in enumerate(zip(axes, ("|Ex|", "|Ey|", "|Ez|"))):
        for s in sorted({0, mid, res["rec"].shape[0] - 1}):
            ax.semilogy(res["xs"], np.abs(res["field"][:, s, k]) + 1e-30,
                        label=f"sensor x = {res['rec'][s, 0]:.0f} m")
        ax.set_title(f"{name} (V/m)")
        ax.set_xlabel("target x (m)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
