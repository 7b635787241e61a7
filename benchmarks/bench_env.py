"""Random-action throughput of ``AUVTrackingEnv`` against VMAS ``navigation`` (2 agents), on CPU.

Both envs run through TorchRL (``env.rollout(T, break_when_any_done=False)`` with random actions
from the action spec, auto-resetting finished envs) at the same batch sizes in the same process, so
TorchRL's own per-step overhead is paid by both. Env-steps/s = B * T / wall time, best of
``--repeats``, the two envs timed in alternation.

    python benchmarks/bench_env.py                 # B in {1, 64, 1024, 4096}, 1 thread
    python benchmarks/bench_env.py --threads 2 --localizer
    python benchmarks/bench_env.py --batch 1024 4096 --merge --no-compile  # the reset short-cut
    python benchmarks/bench_env.py --batch 1024 --where   # where a step's time goes

Random actions crash AUVs into obstacles every few steps, so the default env resets constantly
(partial resets through ``"_reset"``), while VMAS ``navigation`` never ends an episode; the
"no-termination" column (``terminate_on_collision = terminate_on_exit = False``) times the same
regime as VMAS, without resets.

``--localizer`` adds the ``localizer`` target source (field at 4 x 10 seafloor sensors, eq 16
noise, grid-match estimator, refreshed every 10 steps: the setting the README's numbers were timed
with, set here explicitly); it needs the physics stage (``uwmarl.physics``).
VMAS is a benchmark-only extra: ``pip install -e '.[bench]'``.
"""

from __future__ import annotations

import argparse
import platform
import time

import torch


def _time_once(env, steps: int) -> float:
    t0 = time.perf_counter()
    env.rollout(steps, break_when_any_done=False)
    return time.perf_counter() - t0


def _compare(envs: dict, steps: int, repeats: int) -> dict[str, float]:
    """Best-of-``repeats`` env-steps/s per env, the envs timed in alternation (fair under load)."""
    for env in envs.values():
        env.rollout(3, break_when_any_done=False)  # warm-up
    best = dict.fromkeys(envs, float("inf"))
    for _ in range(repeats):
        for name, env in envs.items():
            best[name] = min(best[name], _time_once(env, steps))
    return {name: envs[name].batch_size[0] * steps / t for name, t in best.items()}


def _steps_for(b: int) -> int:
    return {1: 300, 64: 200, 1024: 60, 4096: 20}.get(b, 50)


def make_uwmarl(b: int, source: str = "truth", terminate: bool = True, compile: bool = False):
    from uwmarl.envs import AUVTrackingEnv, EnvConfig
    from uwmarl.envs.config import LocalizerFeedConfig, SourceConfig, TargetConfig

    loc = LocalizerFeedConfig(n_lines=4, sensors_per_line=10, refresh_every=10)

    cfg = EnvConfig(
        n_agents=2,
        random_start=True,
        capture_reset=True,
        target=TargetConfig(motion="random_waypoints"),
        source=SourceConfig(kind=source, localizer=loc),
        terminate_on_collision=terminate,
        terminate_on_exit=terminate,
        compile=compile,
    )
    return AUVTrackingEnv(cfg, num_envs=b, seed=0)


def torchrl_merge(env):
    """``env`` with TorchRL's generic partial-reset merge forced (the env's short-cut off): the
    "before" column of the reset short-cut, ``AUVTrackingEnv._reset_proc_data``."""
    from torchrl.envs import EnvBase

    env._reset_proc_data = lambda td, tdr: EnvBase._reset_proc_data(env, td, tdr)
    return env


def make_vmas(b: int):
    from torchrl.envs.libs.vmas import VmasEnv

    return VmasEnv(
        "navigation", num_envs=b, n_agents=2, continuous_actions=True, device="cpu", seed=0
    )


#: the env's own stages of a step, timed by ``--where`` (``_advance`` holds the first five)
STAGES = ("_integrate", "_geometry", "_observe", "_respawn_captured", "_reward", "_advance",
          "_reset")  # fmt: skip


def where_time_goes(b: int, steps: int = 100) -> dict[str, float]:
    """ms per step of a ``rollout(steps)`` of the default env at batch ``b``: the whole step, each
    of :data:`STAGES` (wall time inside the method, nested calls included), and TorchRL's share
    (random actions, ``step_mdp``, the reset merge, the rollout's stack: the rest)."""
    from uwmarl.envs.env import AUVTrackingEnv

    env = make_uwmarl(b)
    env.rollout(3, break_when_any_done=False)  # warm-up
    spent = dict.fromkeys(STAGES, 0.0)

    def timed(name, fn):
        def call(*a, **kw):
            t0 = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                spent[name] += time.perf_counter() - t0

        return call

    originals = {name: getattr(AUVTrackingEnv, name) for name in STAGES}
    try:
        for name, fn in originals.items():
            setattr(AUVTrackingEnv, name, timed(name, fn))
        total = _time_once(env, steps)
    finally:
        for name, fn in originals.items():
            setattr(AUVTrackingEnv, name, fn)
    rest = total - spent["_advance"] - spent["_reset"]
    out = {"step": total, **spent, "TorchRL (the rest)": rest,
           "an env of the same specs that simulates nothing": _time_once(specs_only(env), steps)}
    return {k: v / steps * 1e3 for k, v in out.items()}


def specs_only(ref):
    """A TorchRL env with ``ref``'s specs that simulates nothing (each step and reset hands out
    fresh zeros, nothing ends): what TorchRL's per-step work costs any env of this spec tree."""
    from torchrl.envs import EnvBase

    class SpecsOnly(EnvBase):
        def __init__(self):
            super().__init__(batch_size=ref.batch_size)
            self.observation_spec = ref.observation_spec.clone()
            self.action_spec = ref.action_spec.clone()
            self.reward_spec = ref.reward_spec.clone()
            self.done_spec = ref.done_spec.clone()
            self._out = self.observation_spec.zero().update(self.full_done_spec.zero())
            self._rew = self.full_reward_spec.zero()

        def _reset(self, td=None, **kwargs):
            return self._out.clone()

        def _step(self, td):
            return self._out.clone().update(self._rew.clone())

        def _set_seed(self, seed):
            return None

    env = SpecsOnly()
    env.rollout(3, break_when_any_done=False)  # warm-up
    return env


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, nargs="+", default=[1, 64, 1024, 4096])
    p.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (default 1)")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--localizer", action="store_true", help="also time the localizer source")
    p.add_argument("--no-vmas", action="store_true")
    p.add_argument("--no-compile", action="store_true", help="skip the env.compile=true column")
    p.add_argument("--merge", action="store_true",
                   help="also time the default env with TorchRL's generic reset merge")
    p.add_argument("--where", action="store_true",
                   help="only where a step of the default env spends its time (ms per step)")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    print(
        f"# {platform.processor() or platform.machine()}, torch {torch.__version__}, "
        f"threads={torch.get_num_threads()}, CPU"
    )
    if args.where:
        for b in args.batch:
            ms = where_time_goes(b)
            print(f"| B = {b} | ms per step |\n|---|---|")
            for name, v in ms.items():
                print(f"| {name} | {v:.2f} |")
        return
    cols = ["B", "uwmarl steps/s"]
    if not args.no_vmas:
        cols += ["VMAS navigation steps/s", "ratio", "uwmarl no-termination steps/s", "ratio"]
    if not args.no_compile:
        cols += ["uwmarl compiled steps/s"] + ([] if args.no_vmas else ["ratio"])
    if args.merge:
        cols += ["uwmarl, TorchRL's reset merge steps/s", "short-cut gain"]
    if args.localizer:
        cols += ["uwmarl + localizer steps/s"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for b in args.batch:
        envs = {"uwmarl": make_uwmarl(b)}
        if not args.no_vmas:
            envs["vmas"] = make_vmas(b)
            envs["noterm"] = make_uwmarl(b, terminate=False)
        if not args.no_compile:
            envs["compiled"] = make_uwmarl(b, compile=True)
        if args.merge:
            envs["merge"] = torchrl_merge(make_uwmarl(b))
        if args.localizer:
            envs["localizer"] = make_uwmarl(b, "localizer")
        sps = _compare(envs, _steps_for(b), args.repeats)
        row = [str(b), f"{sps['uwmarl']:,.0f}"]
        if not args.no_vmas:
            row += [f"{sps['vmas']:,.0f}", f"{sps['uwmarl'] / sps['vmas']:.2f}x",
                    f"{sps['noterm']:,.0f}", f"{sps['noterm'] / sps['vmas']:.2f}x"]
        if not args.no_compile:
            row += [f"{sps['compiled']:,.0f}"]
            if not args.no_vmas:
                row += [f"{sps['compiled'] / sps['vmas']:.2f}x"]
        if args.merge:
            row += [f"{sps['merge']:,.0f}", f"{sps['uwmarl'] / sps['merge']:.2f}x"]
        if args.localizer:
            row += [f"{sps['localizer']:,.0f}"]
        print("| " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
