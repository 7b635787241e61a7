"""Localizer speed on CPU: each registered network against the gradient inversion, one run.

Workload: the 4 km survey site (one line of 40 seafloor sensors, 100 m cells = 1600 classes,
10 % eq 16 noise), the models as configured in ``conf/localizer/*.yaml`` (weights untrained: speed
does not depend on them). Rows:

* each network: median latency of one forward pass at batch 1, throughput at batch 1024;
* gradient inversion (eqs 15, 17; multi-start Levenberg-Marquardt through the ``FieldTable``):
  wall time per sample, batched over ``--inv-samples`` samples and one sample at a time;
* the CNN's speed-up per sample over the inversion (batched inversion vs batch-1024 CNN);
* the Jacobian of the field in the source position at the refinement's starts, in closed form
  and by forward-mode AD;
* the refinement (``refine``: ``--refine-iters`` Levenberg-Marquardt steps (default: the
  ``localizer.refine_iters`` default) from two starts (plus the ``--refine-grid`` local scan), here
  the true cell's centre and a point 10 m off it, as a network that found the cell gives them;
  with ``--refine-gate`` > 0 (default: the config's) the second start and the scan serve only
  the samples the first pass leaves with a misfit noise does not explain), batched over
  ``--refine-samples``, and CNN + refinement per sample against the inversion.

Every time is the best of ``--repeats`` runs (networks: of 200 / 20 passes), so that other jobs on
a shared machine inflate neither side of the ratio.

    python benchmarks/bench_localizer.py [--threads 1] [--inv-samples 32] [--repeats 3] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from uwmarl.cli._hydra import CONF_DIR
from uwmarl.config import register_all, to_object
from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.evaluate import latency
from uwmarl.localization.experiment import DataPlan, nominal_table
from uwmarl.localization.inversion import (
    BoundForward,
    invert,
    jacobian_xy,
    refine,
    refine_gated,
    weights,
)
from uwmarl.localization.models import MODELS, build_model, model_kwargs
from uwmarl.physics import data_vector


def _plan(overrides: list[str]) -> tuple[DataPlan, object]:
    register_all()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    return DataPlan.from_config(to_object(cfg.data), to_object(cfg.physics)), cfg


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--inv-samples", type=int, default=32)
    ap.add_argument("--repeats", type=int, default=3, help="inversion runs (best is kept)")
    ap.add_argument("--refine-samples", type=int, default=1024)
    ap.add_argument("--refine-iters", type=int, default=LocalizerConfig.refine_iters)
    ap.add_argument("--refine-grid", type=int, default=LocalizerConfig.refine_grid)
    ap.add_argument("--refine-gate", type=float, default=LocalizerConfig.refine_gate)
    ap.add_argument("--refine-retry-iters", type=int, default=LocalizerConfig.refine_retry_iters)
    ap.add_argument("--out", default="outputs/bench/localizer.json")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    plan, _ = _plan(["data.n_test=1024", "data.cache_dir=null"])
    test = plan.split("test", progress=False)
    noisy = plan.noisy(test, "test")
    x = plan.inputs(noisy)
    grid = plan.spec.grid()
    rows: dict[str, float] = {}
    for name in sorted(MODELS):
        _, cfg = _plan([f"localizer={name}"])
        loc = to_object(cfg.localizer)
        model = build_model(name, input_shape=plan.input_shape, n_classes=grid.n_classes,
                            grid_shape=(grid.ny, grid.nx), **model_kwargs(name, loc))
        model.norm.fit(x)
        rows[f"{name}/latency_b1_ms"] = 1e3 * latency(model, x, batch_size=1, repeats=200,
                                                      best=True)
        rows[f"{name}/throughput_b1024_per_s"] = 1024 / latency(model, x, batch_size=1024,
                                                                repeats=20, best=True)
        rows[f"{name}/parameters"] = sum(p.numel() for p in model.parameters())
    table = nominal_table(plan)
    n = args.inv_samples
    d = data_vector(noisy[:n])
    w = weights(d, rel_err=plan.noise_eta, floor_v_per_m=plan.noise_floor_v_per_m)
    m, h = test["moment"][:n, None], test["heading"][:n, None]
    batched, alone = [], []
    k = min(n, 4)
    for _ in range(max(args.repeats, 1)):
        t0 = time.perf_counter()
        xy, _ = invert(lambda p: table(p, moment=m, heading=h), d, w, site_m=plan.spec.site_m)
        batched.append((time.perf_counter() - t0) / n)
        t0 = time.perf_counter()
        for i in range(k):
            invert(lambda p, i=i: table(p, moment=m[i : i + 1], heading=h[i : i + 1]),
                   d[i : i + 1], w[i : i + 1], site_m=plan.spec.site_m)
        alone.append((time.perf_counter() - t0) / k)
    rows["inversion/time_per_sample_batched_s"] = min(batched)
    rows["inversion/time_per_sample_b1_s"] = min(alone)
    err = (xy - test["xy"][:n]).norm(dim=-1)
    rows["inversion/err_median_m"] = float(err.median())
    nr = min(args.refine_samples, len(test["label"]))
    dr = data_vector(noisy[:nr])
    wr = weights(dr, rel_err=plan.noise_eta, floor_v_per_m=plan.noise_floor_v_per_m)
    mr, hr = test["moment"][:nr, None], test["heading"][:nr, None]
    cell = grid.centres()[test["label"][:nr]]  # the true cell: what a correct network gives
    starts = torch.stack([cell, cell + 10.0], 1)
    times = []
    for _ in range(max(args.repeats, 1)):
        t0 = time.perf_counter()
        scan = (args.refine_grid, float(plan.spec.cell_m), 2) if args.refine_grid else None
        forward = BoundForward(table, mr, hr)
        if args.refine_gate > 0:
            xy_r, _, _ = refine_gated(forward, dr, wr, starts[:, 0], starts[:, 1:],
                                      site_m=plan.spec.site_m, iters=args.refine_iters,
                                      gate=args.refine_gate, local_grid=scan,
                                      retry_iters=args.refine_retry_iters)  # fmt: skip
        else:
            xy_r, _ = refine(forward, dr, wr, starts, site_m=plan.spec.site_m,
                             iters=args.refine_iters, local_grid=scan)  # fmt: skip
        times.append((time.perf_counter() - t0) / nr)
    rows["refine/time_per_sample_batched_s"] = min(times)
    # the Jacobian every Levenberg-Marquardt step needs: closed form vs forward-mode AD (a plain
    # callable of the same forward takes the AD path), at the refinement's 1024 x 2 starts
    jac_t = {}
    for name, fwd in (("closed", forward), ("ad", lambda p: forward(p))):
        best = float("inf")
        for _ in range(max(args.repeats, 1)):
            t0 = time.perf_counter()
            jacobian_xy(fwd, starts)
            best = min(best, time.perf_counter() - t0)
        jac_t[name] = best
    rows["jacobian/closed_form_s"], rows["jacobian/forward_ad_s"] = jac_t["closed"], jac_t["ad"]
    rows["refine/err_median_m"] = float((xy_r - test["xy"][:nr]).norm(dim=-1).median())
    cnn_refine = 1.0 / rows["cnn/throughput_b1024_per_s"] + rows["refine/time_per_sample_batched_s"]
    rows["cnn_refine/speedup_vs_inversion_per_sample"] = (
        rows["inversion/time_per_sample_batched_s"] / cnn_refine)
    rows["cnn/speedup_vs_inversion_per_sample"] = (
        rows["inversion/time_per_sample_batched_s"] * rows["cnn/throughput_b1024_per_s"]
    )
    rows["cnn/speedup_b1_vs_inversion_b1"] = (
        rows["inversion/time_per_sample_b1_s"] / (rows["cnn/latency_b1_ms"] * 1e-3)
    )
    machine = f"{platform.processor() or platform.machine()}, torch {torch.__version__}, " \
              f"{args.threads} thread(s)"
    print(f"# localizer benchmark ({machine})")
    print(f"{'model':8s} {'latency b=1 (ms)':>17s} {'throughput b=1024 (/s)':>23s} {'params':>9s}")
    for name in sorted(MODELS):
        print(f"{name:8s} {rows[f'{name}/latency_b1_ms']:17.3f} "
              f"{rows[f'{name}/throughput_b1024_per_s']:23.0f} {rows[f'{name}/parameters']:9d}")
    print(f"inversion: {rows['inversion/time_per_sample_batched_s'] * 1e3:.1f} ms/sample batched "
          f"({n} samples), {rows['inversion/time_per_sample_b1_s'] * 1e3:.1f} ms/sample alone; "
          f"median error {rows['inversion/err_median_m']:.2f} m")
    print(f"CNN per-sample speed-up over the inversion: "
          f"{rows['cnn/speedup_vs_inversion_per_sample']:.0f}x (b=1024 vs batched), "
          f"{rows['cnn/speedup_b1_vs_inversion_b1']:.0f}x (b=1 vs alone)")
    print(f"refinement: {rows['refine/time_per_sample_batched_s'] * 1e3:.2f} ms/sample batched "
          f"({nr} samples, {args.refine_iters} LM steps, 2 starts, local scan "
          f"{args.refine_grid}, gate {args.refine_gate}, retry {args.refine_retry_iters} steps); "
          f"median error "
          f"{rows['refine/err_median_m']:.2f} m; CNN + refinement per-sample speed-up over the "
          f"inversion: {rows['cnn_refine/speedup_vs_inversion_per_sample']:.0f}x")
    print(f"Jacobian of the field at {starts.shape[0]} x {starts.shape[1]} positions x "
          f"{table.rec.shape[0]} sensors: closed form "
          f"{rows['jacobian/closed_form_s'] * 1e3:.1f} ms, forward-mode AD "
          f"{rows['jacobian/forward_ad_s'] * 1e3:.1f} ms")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": machine, **rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
