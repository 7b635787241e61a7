"""MASAC training throughput on CPU at the default settings: frames/s, updates/s, time shares.

Runs the same pieces as ``uwmarl-train`` (``Collector`` over ``num_envs`` paper-scenario envs with
random starts, the MASAC learner of ``conf/algorithm/masac.yaml``: hidden 256, batch 256,
``updates_per_frame`` updates per frame) for ``--batches`` collector batches after the warm-up, and
times collection (env + policy) and learning (buffer + gradient updates) separately.

    python benchmarks/bench_train.py                     # 1 thread, defaults
    python benchmarks/bench_train.py --threads 2 --updates-per-frame 0.03
"""

from __future__ import annotations

import argparse
import platform
import time

import torch


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--steps-per-batch", type=int, default=50)
    ap.add_argument("--updates-per-frame", type=float, default=None)
    ap.add_argument("--batches", type=int, default=6)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    from torchrl.collectors import Collector

    from uwmarl.envs import AUVTrackingEnv, EnvConfig
    from uwmarl.rl.checkpoint import spec_sizes
    from uwmarl.rl.config import AlgorithmConfig
    from uwmarl.rl.registry import build_learner

    params = AlgorithmConfig()  # the schema defaults are conf/algorithm/masac.yaml's values
    if args.updates_per_frame is not None:
        params.updates_per_frame = args.updates_per_frame
    env = AUVTrackingEnv(EnvConfig(random_start=True), num_envs=args.num_envs, seed=0)
    obs_dim, spec = spec_sizes(env)
    learner = build_learner(params, obs_dim=obs_dim, action_spec=spec, n_agents=env.n_agents)
    fpb = args.num_envs * args.steps_per_batch
    warm = -(-params.warmup_frames // fpb) + 1
    col = Collector(env, learner.behaviour, frames_per_batch=fpb,
                    total_frames=fpb * (warm + args.batches))  # fmt: skip
    t_col = t_learn = 0.0
    frames = updates = 0
    t0 = time.perf_counter()
    for i, batch in enumerate(col):
        t1 = time.perf_counter()
        u0 = learner.updates
        learner.observe(batch)
        t2 = time.perf_counter()
        if i >= warm:
            t_col += t1 - t0
            t_learn += t2 - t1
            frames += batch.numel()
            updates += learner.updates - u0
        t0 = time.perf_counter()
    col.shutdown(close_env=False)
    total = t_col + t_learn
    print(f"machine: {platform.machine()} {platform.processor() or ''}, torch {torch.__version__},"
          f" {args.threads} thread(s); B = {args.num_envs}, {args.steps_per_batch} steps/batch, "
          f"{params.updates_per_frame} updates/frame, hidden {params.hidden}, batch "
          f"{params.batch_size}")  # fmt: skip
    print("| measure | value |\n|---|---|")
    print(f"| training frames/s (collection + updates) | {frames / total:.0f} |")
    print(f"| collection frames/s (env + policy) | {frames / t_col:.0f} |")
    print(f"| gradient updates/s | {updates / t_learn:.1f} |")
    print(f"| share of time collecting | {100 * t_col / total:.0f} % |")
    print(f"| share of time updating | {100 * t_learn / total:.0f} % |")


if __name__ == "__main__":
    main()
