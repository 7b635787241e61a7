"""Forward-model speed: uwmarl's fast path against empymod, same configuration, one run.

Workload: 10,000 sources at one depth x 40 seafloor receivers x (Ex, Ey, Ez), 5 Hz, 50 m of
water (air 1e8 Ohm m, sea 3.33 S/m, seabed 1 S/m), the 4 km survey site (sources uniform over it,
receivers on one line along x).

Rows:
* empymod standard (201-pt filter per offset): timed on a subset, extrapolated linearly.
* empymod lagged convolution (``htarg={'pts_per_dec': -1}``): all sources.
* uwmarl ``FieldTable`` cold (build the table + evaluate) and warm (evaluate only).

Accuracy: max relative error wherever |E| > 1e-6 max|E| over the subset, against empymod's
standard mode with Key's 401-point filter (its default 201-point filter is itself off by up to
~4e-5 at the smallest offsets, see tests/physics/_empymod_ref.py).

    python benchmarks/bench_efield.py [--sources 10000] [--subset 200] [--threads 2]
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import torch

from uwmarl.physics import FieldTable

DEPTH = (0.0, 50.0)
COND = (1e-8, 3.33, 1.0)
FREQ = 5.0
ZS = 5.0


def empymod_fields(src_xy: np.ndarray, rec: np.ndarray, htarg: dict | None) -> np.ndarray:
    """(S, 2) sources, (R, 3) receivers -> (S, R, 3) complex."""
    import empymod

    out = []
    for azimuth, dip in ((0.0, 0.0), (90.0, 0.0), (0.0, 90.0)):
        e = empymod.bipole(
            src=[src_xy[:, 0], src_xy[:, 1], ZS, 0.0, 0.0],
            rec=[rec[:, 0], rec[:, 1], rec[:, 2], azimuth, dip],
            depth=list(DEPTH), res=[1 / c for c in COND], freqtime=FREQ, verb=0, strength=0,
            htarg=htarg or {},
        )
        out.append(np.asarray(e).reshape(len(rec), len(src_xy)).T)
    return np.stack(out, -1)


def rel_err(got: np.ndarray, ref: np.ndarray) -> float:
    mask = np.abs(ref) > 1e-6 * np.abs(ref).max()
    return float((np.abs(got - ref)[mask] / np.abs(ref)[mask]).max())


def best_of(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sources", type=int, default=10_000)
    ap.add_argument("--receivers", type=int, default=40)
    ap.add_argument("--subset", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    import empymod

    rng = np.random.default_rng(0)
    src = rng.uniform(-2000, 2000, size=(args.sources, 2))
    rec = np.c_[np.linspace(-1950, 1950, args.receivers), np.zeros(args.receivers),
                np.full(args.receivers, DEPTH[1])]
    rec_t = torch.tensor(rec)
    src_t = torch.tensor(src)
    r_max = 6000.0  # the site's diagonal plus margin

    def uw_cold():
        return FieldTable(rec_t, source_depth=ZS, freq=FREQ, depth=DEPTH, conductivity=COND,
                          r_max=r_max)(src_t)

    FieldTable(rec_t, source_depth=ZS, freq=FREQ, depth=DEPTH, conductivity=COND)  # warm caches
    t_cold, e_uw = best_of(uw_cold, args.repeat)
    table = FieldTable(rec_t, source_depth=ZS, freq=FREQ, depth=DEPTH, conductivity=COND,
                       r_max=r_max)
    t_warm, _ = best_of(lambda: table(src_t), args.repeat)
    e_uw = e_uw.numpy()

    t_lag, e_lag = best_of(lambda: empymod_fields(src, rec, {"pts_per_dec": -1}), args.repeat)
    sub = slice(0, args.subset)
    t_std_sub, e_std = best_of(lambda: empymod_fields(src[sub], rec, None), 1)
    t_std = t_std_sub * args.sources / args.subset
    e_ref = empymod_fields(src[sub], rec, {"dlf": "key_401_2009"})

    rows = [
        ("empymod standard (extrapolated)", t_std, rel_err(e_std, e_ref)),
        ("empymod lagged convolution", t_lag, rel_err(e_lag[sub], e_ref)),
        ("uwmarl FieldTable, cold (build + eval)", t_cold, rel_err(e_uw[sub], e_ref)),
        ("uwmarl FieldTable, warm (eval only)", t_warm, rel_err(e_uw[sub], e_ref)),
    ]
    print(f"{args.sources} sources x {args.receivers} receivers x 3 components, "
          f"{args.threads} threads, torch {torch.__version__}, empymod {empymod.__version__}, "
          f"{platform.processor() or platform.machine()}")
    print(f"| {'method':42s} | {'time (s)':>9s} | {'vs lagged':>9s} | {'max rel err':>11s} |")
    print(f"|{'-' * 44}|{'-' * 11}|{'-' * 11}|{'-' * 13}|")
    for name, t, err in rows:
        print(f"| {name:42s} | {t:9.4f} | {t_lag / t:8.1f}x | {err:11.2e} |")
    print(f"max rel err: against empymod standard with key_401_2009 on {args.subset} sources.")


if __name__ == "__main__":
    main()
