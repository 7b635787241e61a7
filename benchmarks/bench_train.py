"""MASAC training throughput on CPU: the update against TorchRL's stock composition, and the
whole training loop (frames/s, updates/s, time shares).

``--updates`` (the default part): gradient updates/s at Table I sizes (hidden 256, batch 256, 2
AUVs, the env's observation size, auto alpha) of three learners side by side in one process, on
the same replay contents, timed in alternation, best of ``--rounds``, at each of ``--threads-list``:

* ``stock``: TorchRL's stock MASAC composition, the named peer: ``MultiAgentMLP`` actor and
  centralised twin critics, ``SACLoss`` (TD0), ``SoftUpdate``, one Adam, a uniform
  ``TensorDictReplayBuffer``; no reward scaling, clipping or checks;
* ``masac``: the project's learner (``OffPolicyLearner``, the default update);
* ``masac fast_update``: the same learner with ``algorithm.fast_update=true``;
* ``masac fast_update + fused critics``: also ``algorithm.fused_critics=true`` (both twin
  critics in one batched call instead of SACLoss's vmap over them);
* ``masac fast_update + compile`` (with ``--compile``): also ``algorithm.compile=true`` (the
  first updates compile, about a minute on a CPU, before any timing);
* ``masac fast_update + medium`` and ``stock + medium`` (with ``--precision medium``): the fast
  update with ``algorithm.matmul_precision=medium`` (bfloat16 products on CPUs with AMX), and the
  stock composition under the same precision as its peer.

``--loop``: the same pieces as ``uwmarl-train`` (``Collector`` over ``num_envs`` paper-scenario
envs with random starts, the MASAC learner of ``conf/algorithm/masac.yaml``,
``updates_per_frame`` updates per frame) for ``--batches`` collector batches after the warm-up,
timing collection (env + policy) and learning (buffer + gradient updates) separately.

    python benchmarks/bench_train.py                     # update rates at 1 and 2 threads
    python benchmarks/bench_train.py --hidden 128        # the same with 128-unit networks
    python benchmarks/bench_train.py --hidden 128 --shared   # the recipes' networks
    python benchmarks/bench_train.py --compile --threads-list 1   # also the compiled update
    python benchmarks/bench_train.py --precision medium  # also bfloat16 matmuls (AMX CPUs)
    python benchmarks/bench_train.py --profile           # where the stock update's time goes
    python benchmarks/bench_train.py --loop --threads 2 --updates-per-frame 0.03
"""

from __future__ import annotations

import argparse
import platform
import time

import torch


def _transitions(n: int, n_agents: int, obs_dim: int, act_dim: int):
    from tensordict import TensorDict

    from uwmarl.keys import ACTION, DONE, OBS, REWARD, TERMINATED

    g = torch.Generator().manual_seed(0)
    done = torch.rand(n, 1, 1, generator=g) < 0.01
    return TensorDict({
        OBS: torch.randn(n, n_agents, obs_dim, generator=g),
        ACTION: torch.rand(n, n_agents, act_dim, generator=g) * 2 - 1,
        ("next", *OBS): torch.randn(n, n_agents, obs_dim, generator=g),
        ("next", *REWARD): torch.randn(n, n_agents, 1, generator=g),
        ("next", *DONE): done.expand(n, n_agents, 1).clone(),
        ("next", *TERMINATED): done.expand(n, n_agents, 1).clone(),
    }, [n])  # fmt: skip


def stock_masac(*, obs_dim: int, spec, n_agents: int, hidden: int, batch_size: int,
                buffer_size: int, lr: float, gamma: float, tau: float):
    """TorchRL's stock MASAC composition; returns ``(update, buffer)``."""
    from tensordict.nn import NormalParamExtractor, TensorDictModule
    from torch import nn
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
    from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal, ValueOperator
    from torchrl.objectives import SACLoss, SoftUpdate, ValueEstimators

    from uwmarl.keys import ACTION, DONE, LOC, LOG_PROB, OBS, Q_VALUE, REWARD, SCALE, TERMINATED

    act_dim = spec.shape[-1]
    body = nn.Sequential(MultiAgentMLP(n_agent_inputs=obs_dim, n_agent_outputs=2 * act_dim,
                                       n_agents=n_agents, centralised=False, share_params=False,
                                       depth=2, num_cells=hidden, activation_class=nn.ReLU),
                         NormalParamExtractor())  # fmt: skip
    actor = ProbabilisticActor(TensorDictModule(body, in_keys=[OBS], out_keys=[LOC, SCALE]),
                               spec=spec, in_keys=[LOC, SCALE], out_keys=[ACTION],
                               distribution_class=TanhNormal,
                               distribution_kwargs={"low": spec.space.low,
                                                    "high": spec.space.high},
                               return_log_prob=True, log_prob_key=LOG_PROB)  # fmt: skip

    class Critic(nn.Module):
        def __init__(self):
            super().__init__()
            self.mlp = MultiAgentMLP(n_agent_inputs=obs_dim + act_dim, n_agent_outputs=1,
                                     n_agents=n_agents, centralised=True, share_params=False,
                                     depth=2, num_cells=hidden, activation_class=nn.ReLU)

        def forward(self, obs, action):
            return self.mlp(torch.cat([obs, action], -1))

    qvalue = ValueOperator(Critic(), in_keys=[OBS, ACTION], out_keys=[Q_VALUE])
    loss = SACLoss(actor_network=actor, qvalue_network=qvalue, num_qvalue_nets=2,
                   alpha_init=0.2, fixed_alpha=False, target_entropy=-float(act_dim),
                   delay_qvalue=True, action_spec=spec)  # fmt: skip
    loss.set_keys(state_action_value=Q_VALUE, action=ACTION, reward=REWARD, done=DONE,
                  terminated=TERMINATED)  # fmt: skip
    loss.make_value_estimator(ValueEstimators.TD0, gamma=gamma)
    target = SoftUpdate(loss, tau=tau)
    opt = torch.optim.Adam(loss.parameters(), lr=lr)
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(buffer_size), batch_size=batch_size)

    def update():
        out = loss(buffer.sample())
        (out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]).backward()
        opt.step()
        opt.zero_grad()
        target.step()

    return update, buffer


def update_rates(threads_list: list[int], rounds: int, n_updates: int,
                 hidden: int | None = None, compile: bool = False,
                 precision: str | None = None, shared: bool = False) -> None:
    """Updates/s of the stock composition, the project's learner and its fast update, with
    ``hidden`` units per layer (default: Table I's 256) in every network of all three; with
    ``precision`` also the fast update and the stock composition under that float32 matmul
    precision (``algorithm.matmul_precision``). ``shared``: the project's learners with the
    recipes' networks (one actor shared by the AUVs, the shared ego-ordered centralised critic,
    own-action gradients), which have no stock form: the stock peer is left out and the fused
    critics are compared with the fast update."""
    from uwmarl.envs import AUVTrackingEnv, EnvConfig
    from uwmarl.rl.checkpoint import spec_sizes
    from uwmarl.rl.config import AlgorithmConfig
    from uwmarl.rl.registry import build_learner
    from uwmarl.utils import matmul_precision

    env = AUVTrackingEnv(EnvConfig(random_start=True), num_envs=1, seed=0)
    obs_dim, spec = spec_sizes(env)
    n = env.n_agents
    params = AlgorithmConfig(alpha_auto=True)
    if hidden is not None:
        params.hidden = hidden
    if shared:
        params.share_actor_params = params.share_critic_params = params.actor_own_critic = True
    data = _transitions(20_000, n, obs_dim, spec.shape[-1])
    learners = {}
    if not shared:
        torch.manual_seed(0)
        upd, buf = stock_masac(obs_dim=obs_dim, spec=spec, n_agents=n, hidden=params.hidden,
                               batch_size=params.batch_size, buffer_size=params.buffer_size,
                               lr=params.lr, gamma=params.gamma, tau=params.tau)  # fmt: skip
        buf.extend(data)
        learners["stock"] = upd
    variants = [("masac", False, False, False, "highest"),
                ("masac fast_update", True, False, False, "highest"),
                ("masac fast_update + fused critics", True, True, False, "highest")]
    if compile:
        variants.append(("masac fast_update + compile", True, False, True, "highest"))
    if precision is not None:
        variants.append((f"masac fast_update + {precision}", True, False, False, precision))
    for name, fast, fused, compiled, prec in variants:
        params.fast_update, params.fused_critics = fast, fused
        params.compile, params.matmul_precision = compiled, prec
        torch.manual_seed(0)
        learner = build_learner(params, obs_dim=obs_dim, action_spec=spec, n_agents=n)
        learner.buffer.extend(data)
        learners[name] = learner.update
    if precision is not None and not shared:  # the peer under the same precision
        def stock_at_precision():
            with matmul_precision(precision):
                upd()

        learners[f"stock + {precision}"] = stock_at_precision
    print(f"machine: {platform.machine()} {platform.processor() or ''}, torch {torch.__version__};"
          f" update rates, N = {n}, D_obs = {obs_dim}, hidden {params.hidden}, batch "
          f"{params.batch_size}, best of {rounds} rounds of {n_updates} updates")  # fmt: skip
    ratios = ({"fused critics / fast_update": ("masac fast_update + fused critics",
                                               "masac fast_update")} if shared else
              {f"{k} / stock": (k, "stock") for k in learners if k.startswith("masac fast")})
    if precision is not None and not shared:
        ratios[f"stock + {precision} / stock"] = (f"stock + {precision}", "stock")
    print("| threads | " + " | ".join(f"{k} updates/s" for k in learners) + " | "
          + " | ".join(ratios) + " |")
    print("|---" * (len(learners) + len(ratios) + 1) + "|")
    for threads in threads_list:
        torch.set_num_threads(threads)
        best = dict.fromkeys(learners, 0.0)
        for _ in range(rounds):
            for name, update in learners.items():
                for _ in range(3):  # warm
                    update()
                t0 = time.perf_counter()
                for _ in range(n_updates):
                    update()
                best[name] = max(best[name], n_updates / (time.perf_counter() - t0))
        row = " | ".join(f"{v:.1f}" for v in best.values())
        cols = " | ".join(f"{best[a] / best[b]:.2f}x" for a, b in ratios.values())
        print(f"| {threads} | {row} | {cols} |")


def profile_stock(n_updates: int) -> None:
    """Where the stock update's time goes at one thread: the torch profiler's self CPU time of
    the batched matrix products against the whole update."""
    from torch.profiler import ProfilerActivity, profile

    from uwmarl.envs import AUVTrackingEnv, EnvConfig
    from uwmarl.rl.checkpoint import spec_sizes
    from uwmarl.rl.config import AlgorithmConfig

    torch.set_num_threads(1)
    env = AUVTrackingEnv(EnvConfig(random_start=True), num_envs=1, seed=0)
    obs_dim, spec = spec_sizes(env)
    p = AlgorithmConfig()
    torch.manual_seed(0)
    update, buf = stock_masac(obs_dim=obs_dim, spec=spec, n_agents=env.n_agents, hidden=p.hidden,
                              batch_size=p.batch_size, buffer_size=p.buffer_size, lr=p.lr,
                              gamma=p.gamma, tau=p.tau)  # fmt: skip
    buf.extend(_transitions(20_000, env.n_agents, obs_dim, spec.shape[-1]))
    for _ in range(10):
        update()
    t0 = time.perf_counter()
    for _ in range(n_updates):
        update()
    wall = (time.perf_counter() - t0) / n_updates
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(n_updates):
            update()
    self_ms = {e.key: e.self_cpu_time_total / n_updates / 1e3 for e in prof.key_averages()}
    mm = sum(v for k, v in self_ms.items() if k in ("aten::mm", "aten::addmm", "aten::bmm",
                                                     "aten::baddbmm"))  # fmt: skip
    top = sorted(self_ms.items(), key=lambda kv: -kv[1])[:6]
    print(f"stock update, 1 thread: {wall * 1e3:.1f} ms per update unprofiled; profiled self CPU "
          f"time per update: matrix products {mm:.1f} ms, all operators "
          f"{sum(self_ms.values()):.1f} ms; largest: "
          + ", ".join(f"{k} {v:.2f} ms" for k, v in top))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--loop", action="store_true", help="time the whole training loop instead")
    ap.add_argument("--profile", action="store_true",
                    help="profile the stock update's operators (1 thread) instead")
    ap.add_argument("--threads-list", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--updates", type=int, default=40)
    ap.add_argument("--hidden", type=int, default=None,
                    help="units per hidden layer of every network (default 256, Table I)")
    ap.add_argument("--compile", action="store_true",
                    help="also time the update with algorithm.compile=true")
    ap.add_argument("--precision", choices=["high", "medium"], default=None,
                    help="also time the fast update and the stock composition under this float32 "
                         "matmul precision (algorithm.matmul_precision)")
    ap.add_argument("--shared", action="store_true",
                    help="the recipes' shared networks (the stock peer left out)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--steps-per-batch", type=int, default=50)
    ap.add_argument("--updates-per-frame", type=float, default=None)
    ap.add_argument("--batches", type=int, default=6)
    args = ap.parse_args()
    if args.profile:
        profile_stock(args.updates)
        return
    if not args.loop:
        update_rates(args.threads_list, args.rounds, args.updates, args.hidden, args.compile,
                     args.precision, args.shared)
        return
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
