"""``uwmarl-field``: the shaft-rate field a target makes at the survey's seafloor sensors.

The target (a horizontal electric dipole at ``physics.source_depth_m``) crosses the site along the
x-axis, ``TRACK_OFFSET_M`` (:mod:`uwmarl.localization.field_profile`) beside the (first) line of
sensors; the command computes all three field components at every sensor with the fast path,
checks the fast path against the exact one on a few positions, and writes ``field.npz``,
``field_profile.png`` and ``metrics.json`` into the run folder.

    uwmarl-field                                   # paper survey, 5 Hz, 50 m of water
    uwmarl-field physics.freq_hz=2 physics=shallow20m data.sensors_per_line=20
"""

from __future__ import annotations

import io

import numpy as np
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.localization.field_profile import field_profile, profile_png
from uwmarl.utils.device import resolve_device
from uwmarl.utils.io import atomic_write_bytes, atomic_write_json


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
