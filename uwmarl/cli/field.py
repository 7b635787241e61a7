"""``uwmarl-field``: the shaft-rate field a target makes at the survey's seafloor sensors.

The target (a horizontal electric dipole at ``physics.source_depth_m``) crosses the site along the
x-axis, ``TRACK_OFFSET_M`` beside the (first) line of sensors; the command computes all three
field components at every sensor with the fast path, checks the fast path against the exact one
on a few positions, and writes ``field.npz``, ``field_profile.png`` and ``metrics.json`` into the
run folder.

    uwmarl-field                                   # paper survey, 5 Hz, 50 m of water
    uwmarl-field physics.freq_hz=2 physics=shallow20m data.sensors_per_line=20
"""

from __future__ import annotations

import io
import time

import numpy as np
import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.localization.layout import check_site, sensor_positions
from uwmarl.physics import FieldTable, hed_field
from uwmarl.utils import ConfigError
from uwmarl.utils.device import resolve_device
from uwmarl.utils.io import atomic_write_bytes, atomic_write_json

TRACK_OFFSET_M = 50.0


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


def task(cfg: DictConfig) -> None:
    device = resolve_device(cfg.device)
    phys, data, fcfg = to_object(cfg.physics), to_object(cfg.data), to_object(cfg.field)
    res = field_profile(phys, data, fcfg.n_sources, device)
    out = run_dir()
    buf = io.BytesIO()
    np.savez_compressed(buf, target_x_m=res["xs"], sensors_m=res["rec"], field_v_per_m=res["field"])
    atomic_write_bytes(out / "field.npz", buf.getvalue())
    if fcfg.plot:
        atomic_write_bytes(out / "field_profile.png", profile_png(res))
    metrics = {
        "n_sources": int(len(res["xs"])),
        "n_sensors": int(res["rec"].shape[0]),
        "max_abs_e_v_per_m": float(np.abs(res["field"]).max()),
        "fast_path_seconds": res["t_fast"],
        "fast_vs_exact_max_rel_err": res["check"],
    }
    atomic_write_json(out / "metrics.json", metrics)
    print(f"{metrics['n_sources']} target positions x {metrics['n_sensors']} sensors in "
          f"{res['t_fast']:.3f} s; fast vs exact max rel err {res['check']:.2e}")


main = cli(task)

if __name__ == "__main__":
    main()
