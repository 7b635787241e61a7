"""``uwmarl-pipeline``: the fusion algorithm end to end (Algorithm 1, Fig 8).

1. **Localize.** Train the tracking-site localizer (``data`` / ``physics`` / ``localizer`` groups;
   default ``data=tracking50m physics=shallow20m localizer=cnn``) into ``localizer/``, or reuse
   ``pipeline.localizer_checkpoint``.
2. **Track.** Train the tracking policy (``algorithm`` / ``train`` / ``env`` groups; default MASAC
   on ``env=train``) into ``policy/``, reuse ``pipeline.policy_checkpoint``, or continue an
   interrupted policy stage (``pipeline.policy_resume``, exact resume).
3. **Fuse.** Run the evaluation suite (``suite`` group, :mod:`uwmarl.rl.suite`) on the paper
   scenario (``pipeline_eval_env``) with the target position from the trained localizer (the
   field of the true target at the same seafloor sensors, eq 16 noise, the network's estimate
   every ``pipeline.refresh_every`` steps), next to the same policy on the true position and the
   heuristic tracker on both.

Writes into the run folder: ``policy/`` (a full ``uwmarl-train`` run folder: ``run.json``,
``tb/``, ``history.json``, ``checkpoint.pt``), ``localizer/``, ``suite.md`` (the table),
``metrics.json`` (flat: ``localizer/...``, ``<variant>/<scenario>/<metric>`` for the variants
``fused``, ``truth``, ``heuristic_fused``, ``heuristic_truth``, and ``fused_r<k>`` /
``heuristic_fused_r<k>`` for each ``pipeline.extra_refresh`` k), ``trajectory.png`` (the fused
Table I episode, as Fig 8; the episode itself in ``trajectory.npz``) and ``trajectory.gif``.

    uwmarl-pipeline                                  # ~45-60 min on 2 CPU cores
    uwmarl-pipeline profile=quick                    # smoke run, ~1 min
    uwmarl-pipeline pipeline.localizer_checkpoint=PATH pipeline.policy_checkpoint=PATH
    uwmarl-pipeline pipeline.localizer_checkpoint=PATH pipeline.policy_resume=PATH  # continue
    uwmarl-pipeline pipeline.train_source=localizer pipeline.extra_refresh=[5,10]   # Algorithm 1
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.fusion.config import PipelineConfig  # noqa: F401 - registers the pipeline schema
from uwmarl.utils.device import resolve_device


def task(cfg: DictConfig) -> None:
    from uwmarl.fusion.pipeline import run_fusion

    device = resolve_device(cfg.device)
    pipe = to_object(cfg.pipeline)
    torch.set_num_threads(pipe.threads)
    run_fusion(pipe=pipe, suite=to_object(cfg.suite), loc=to_object(cfg.localizer),
               data=to_object(cfg.data), physics=to_object(cfg.physics),
               algorithm=to_object(cfg.algorithm), env=to_object(cfg.env),
               train=to_object(cfg.train), evaluation=to_object(cfg.eval),
               eval_env=to_object(cfg.pipeline_eval_env), seed=int(cfg.seed), out=run_dir(),
               log=print, device=device)  # fmt: skip


main = cli(task, config_name="uwmarl_pipeline")

if __name__ == "__main__":
    main()
