"""``uwmarl-eval``: deterministic episodes of a trained policy or a reference policy.

    uwmarl-eval checkpoint=outputs/train/<time>/checkpoint.pt
    uwmarl-eval checkpoint=PATH env.random_start=true env.target.motion=evasive eval.seeds=5
    uwmarl-eval policy=heuristic                        # reference rows, same metrics
    uwmarl-eval policy=random env.n_agents=1
    uwmarl-eval suite=default checkpoint=PATH           # the held-out evaluation suite
    uwmarl-eval suite=default policy=heuristic          # its reference rows
    uwmarl-eval suite=default checkpoint=PATH actor=learned   # the trained actor, not its average

Any ``env.*`` override applies (obstacles, starts, target motion, target source); the AUV count of
a checkpoint is the one it was trained with. Episodes run without target respawns
(``capture_reset=False``), ``eval.episodes`` per seed over ``eval.seeds`` seeds from ``eval.seed``.
Writes ``metrics.json`` (flat means over all episodes, see :mod:`uwmarl.rl.metrics`),
``episodes.json`` (one row per episode) and ``trajectory.png`` (first episode).

With ``suite=<name>`` (``conf/suite/``) it runs the suite's scenarios on the ``env`` base config
(default ``env=paper``, Table I) instead, see :mod:`uwmarl.rl.suite`, and writes ``suite.md`` (the
table), ``suite.json`` (flat, ``<scenario>/<metric>`` and ``<scenario>/<metric>_ci95``),
``suite_rows.json`` and ``trajectory_<scenario>.png`` (its episode in ``trajectory_<scenario>.npz``,
:func:`uwmarl.envs.render.load_episode`). ``checkpoints=[A,B,C]`` (one checkpoint per
training seed) runs the suite for each and adds, per scenario, the mean and 95 % CI over seeds;
checkpoints of several algorithms are grouped by algorithm, each later group compared with the
first by a difference row with its Welch 95 % CI (:func:`uwmarl.rl.suite.seeds_report`).
``actor=learned`` evaluates the actor the updates trained instead of the deployed policy (they
differ only in a run with ``algorithm.actor_ema``, whose deployed policy is the weight average).
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.rl.evaluate import evaluate_report
from uwmarl.rl.suite import named_policy_under_test, seeds_report, suite_report
from uwmarl.utils.device import resolve_device


def policy_under_test(cfg: DictConfig, n_agents: int, device="cpu"):
    """The ``policy`` / ``checkpoint`` keys as a policy to evaluate (a checkpoint's actor on
    ``device``)."""
    return named_policy_under_test(str(cfg.policy), cfg.get("checkpoint"), n_agents,
                                   device=device, actor=str(cfg.actor))  # fmt: skip


def task(cfg: DictConfig) -> None:
    device = resolve_device(cfg.device)
    env_cfg, ecfg = to_object(cfg.env), to_object(cfg.eval)
    torch.set_num_threads(int(cfg.train.threads))
    if cfg.get("suite") is not None:
        s = to_object(cfg.suite)
        paths = list(cfg.get("checkpoints") or [])
        if paths:  # several training seeds: every seed's rows and the mean +- CI over seeds
            print(seeds_report(paths, env_cfg, s, run_dir(), log=print, device=device,
                               actor=str(cfg.actor)), end="")  # fmt: skip
        else:
            pol = policy_under_test(cfg, s.n_agents or env_cfg.n_agents, device)
            print(suite_report(pol, env_cfg, s, run_dir(), log=print, device=device), end="")
        return
    metrics = evaluate_report(policy_under_test(cfg, env_cfg.n_agents, device), env_cfg, ecfg,
                              run_dir(), device=device)  # fmt: skip
    print(f"{metrics['policy']}: {int(metrics['episodes'])} episodes, team reward "
          f"{metrics['team_reward']:.4g}, track ratio {metrics['track_ratio']:.3f} (all "
          f"{metrics['track_ratio_all']:.3f}), collisions/episode "
          f"{metrics['collisions']:.2f}")  # fmt: skip


main = cli(task, config_name="uwmarl_eval")

if __name__ == "__main__":
    main()
