"""Checkpoint selection after training: every policy snapshot of a run scored again on its own
validation episodes, as many as wanted (``uwmarl-select``).

In training, ``train.select`` scores each in-training evaluation (``eval.episodes`` x
``train.eval_seeds`` episodes of the training scenario without respawns, seeds from ``eval.seed``)
and keeps the best epoch as ``best.pt``. With 24 episodes that score is noisy (a contact rate of
0.1 per episode is 2-3 episodes), and the policy changes from one evaluation to the next as much
as between seeds. With ``train.snapshot_every=k`` a run keeps every k-th epoch's policy, so the
selection can be made again afterwards on a larger validation set, without training again:

* the validation env is the run's own training env config (read from each snapshot), with the
  respawn on approach off (:func:`uwmarl.rl.evaluate.eval_env_config`), the policy's AUV count,
  observation layout and action space;
* ``episodes`` parallel episodes per seed, ``seeds`` seeds from ``seed`` (``eval.*``; the
  defaults repeat the in-training validation of ``recipe=scratch_v2``: 8 x 3 from 10000, which
  reproduces its scores exactly), the deterministic policy, the score a
  :data:`uwmarl.rl.train.SELECTION` rule;
* the best snapshot (the earliest of equal scores, as in training) is copied as ``best.pt``.

Validation seeds are the evaluation's (``eval.seed``), so neither a training stream nor a suite
stream is used: the suite stays held out from the selection.

``validation=suite`` scores each snapshot on suite scenarios instead (:mod:`uwmarl.rl.suite`,
default ``conf/suite/validation.yaml``: random starts, the evasive target, other obstacle layouts)
on the streams of a suite seed of its own, so the scenario *kinds* the suite reports on are
validated without any of its episodes: the score is the mean of the rule over the scenarios. The
scripted Table I loop (``table1``, ``table1_disturbed``) runs the same target path whatever the
seed, so it is refused there, and so is the reported suite's seed (``SuiteConfig.seed``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import torch
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from uwmarl.envs.config import EnvConfig
from uwmarl.rl.checkpoint import load_checkpoint, snapshot_files
from uwmarl.rl.config import EvalConfig, SuiteConfig
from uwmarl.rl.evaluate import seeded_episode_rows
from uwmarl.rl.metrics import summarise
from uwmarl.rl.suite import policy_env, run_scenario, state_policy_under_test, validate_suite
from uwmarl.rl.train import BEST, SELECTION
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_torch_save, atomic_write_json, atomic_write_text

#: columns of ``selection.md``: (metric key, header, format)
COLUMNS = (("track_ratio", "track ratio (any)", ".3f"), ("track_ratio_all", "(all)", ".3f"),
           ("collisions", "contacts / ep.", ".3f"), ("exits", "site exits / ep.", ".3f"))


def training_env_config(state: dict, path) -> EnvConfig:
    """The env config a checkpoint was trained on, as the schema types it."""
    try:
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(EnvConfig),
                                                   state["env"]))  # fmt: skip
    except OmegaConfBaseException as exc:
        first = str(exc).splitlines()[0]
        raise ConfigError(f"{path}: its env config does not fit this version ({first})") from exc


def run_rule(run: Path) -> str | None:
    """``train.select`` of a run (its ``run.json``), or None."""
    try:
        hp = json.loads((run / "run.json").read_text())["hparams"]
    except (OSError, ValueError, KeyError):
        return None
    rule = hp.get("train.select")
    return None if rule in (None, "None", "") else str(rule)


@dataclass(frozen=True)
class TrainingValidation:
    """The run's own training scenario without respawns: ``episodes`` parallel episodes per seed,
    ``seeds`` seeds from ``seed``."""

    episodes: int
    seed: int
    seeds: int
    horizon: int | None = None
    name = "training"

    def metrics(self, state: dict, path: Path, device) -> dict:
        policy = state_policy_under_test(state, str(path), device=device)
        env_cfg = training_env_config(state, path)
        env = policy_env(policy, env_cfg, self.episodes, self.seed, device=device)
        rows, _ = seeded_episode_rows(env, policy.make(env), seed=self.seed, seeds=self.seeds,
                                      horizon=self.horizon or env_cfg.max_steps)  # fmt: skip
        return summarise(rows)

    def settings(self) -> dict:
        return {"episodes": self.episodes * self.seeds, "seed": self.seed, "seeds": self.seeds,
                "horizon": self.horizon}  # fmt: skip


#: suite scenarios that run the scripted Table I target loop: the same path for every seed
FIXED_PATH_SCENARIOS = ("table1", "table1_disturbed")


@dataclass(frozen=True)
class SuiteValidation:
    """Suite scenarios (``suite.scenarios`` on the ``base`` env config) on a suite seed of their
    own; metrics are the means over the scenarios, each scenario's also kept as
    ``<scenario>/<metric>``."""

    suite: SuiteConfig
    base: EnvConfig
    name = "suite"

    def __post_init__(self) -> None:
        s = self.suite
        validate_suite(s)
        fixed = [n for n in s.scenarios if n in FIXED_PATH_SCENARIOS]
        if fixed:
            raise ConfigError(f"suite.scenarios: {', '.join(fixed)} run the reported suite's "
                              "target path whatever the seed; validation=suite cannot use them")
        if s.seed == SuiteConfig().seed:
            raise ConfigError(f"suite.seed={s.seed} is the reported suite's seed; "
                              "validation=suite needs streams of its own")  # fmt: skip

    def metrics(self, state: dict, path: Path, device) -> dict:
        policy = state_policy_under_test(state, str(path), device=device)
        per = {}
        for name in self.suite.scenarios:
            rows, _ = run_scenario(policy, name, self.base, self.suite, device=device)
            per[name] = summarise(rows)
        means = {k: _mean(v[k] for v in per.values()) for k in next(iter(per.values()))}
        means["episodes"] = sum(v["episodes"] for v in per.values())
        return {**means, **{f"{n}/{k}": v for n, m in per.items() for k, v in m.items()}}

    def settings(self) -> dict:
        s = self.suite
        return {"episodes": s.episodes * len(s.scenarios), "seed": s.seed,
                "scenarios": list(s.scenarios), "horizon": s.horizon}  # fmt: skip


def _mean(values) -> float:
    vals = [v for v in values if not math.isnan(v)]
    return sum(vals) / len(vals) if vals else math.nan


Validation = TrainingValidation | SuiteValidation

#: ``validation=<name>``: how the snapshots are scored, from (eval, suite, base env) configs
VALIDATIONS: dict[str, Callable[[EvalConfig, SuiteConfig, EnvConfig], Validation]] = {
    "training": lambda e, s, base: TrainingValidation(e.episodes, e.seed, e.seeds, e.max_steps),
    "suite": lambda e, s, base: SuiteValidation(s, base),
}


def make_validation(name: str, eval_cfg: EvalConfig, suite: SuiteConfig,
                    base: EnvConfig) -> Validation:
    if name not in VALIDATIONS:
        raise ConfigError(f"validation={name!r}: use {' or '.join(VALIDATIONS)}")
    return VALIDATIONS[name](eval_cfg, suite, base)


def score_snapshot(path: Path, validation: Validation, *, rule: str,
                   device: torch.device | str = "cpu") -> dict:
    """One snapshot's validation metrics (un-prefixed means, :func:`uwmarl.rl.metrics.summarise`),
    its ``epoch`` and ``score``."""
    state = load_checkpoint(path, device=device)
    metrics = validation.metrics(state, path, device)
    return {"epoch": int(state["epoch"]), "score": float(SELECTION[rule](metrics)), **metrics}


def _history_scores(run: Path) -> dict[int, float]:
    try:
        history = json.loads((run / "history.json").read_text())
    except (OSError, ValueError):
        return {}
    return {int(r["epoch"]): float(r["select/score"]) for r in history if "select/score" in r}


def markdown(rows: list[dict], best: int, trained: dict[int, float],
             scenarios: tuple[str, ...] = ()) -> str:
    """One line per snapshot: score, the :data:`COLUMNS` means, each validation scenario's
    track ratio (``validation=suite``) and the in-training score."""
    cols = [*COLUMNS, *((f"{n}/track_ratio", f"{n} track", ".3f") for n in scenarios)]
    head = ["epoch", "score", *(h for _, h, _ in cols), "in-training score"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        mark = " (best)" if r["epoch"] == best else ""
        t = trained.get(r["epoch"])
        cells = [f"{r['epoch']}{mark}", f"{r['score']:.3f}",
                 *(format(r[k], f) for k, _, f in cols),
                 "—" if t is None else f"{t:.3f}"]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def reselect(run: str | Path, out: str | Path, validation: Validation, *, rule: str | None,
             first_epoch: int = 1, log=print, device: torch.device | str = "cpu") -> dict:
    """Score every snapshot of ``run`` (from ``first_epoch``) and write into ``out``:
    ``selection.json`` (settings and one row per snapshot), ``selection.md`` (the table, with
    the in-training score where the run has one), ``best.pt`` (the best snapshot) and
    ``metrics.json`` (``best_epoch``, ``best_score``, ``snapshots``, ``episodes``). Nothing in
    ``run`` is changed. Returns the metrics."""
    run, out = Path(run), Path(out)
    files = snapshot_files(run, first_epoch)
    if rule is None and (rule := run_rule(run)) is None:
        raise ConfigError(f"select= is needed: run={run} was trained without train.select "
                          f"(use {' or '.join(SELECTION)})")  # fmt: skip
    if rule not in SELECTION:
        raise ConfigError(f"select={rule!r}: use {' or '.join(SELECTION)}")
    if out.resolve() == run.resolve():
        raise ConfigError(f"hydra.run.dir={out} is the run folder itself; the selection writes "
                          "its own folder")  # fmt: skip
    rows, best = [], None
    for path in files:
        row = score_snapshot(path, validation, rule=rule, device=device)
        rows.append(row)
        if best is None or row["score"] > best[1]["score"]:  # the earliest of equal scores
            best = (path, row)
        log(f"epoch {row['epoch']:4d}  score {row['score']:+.3f}  track ratio "
            f"{row['track_ratio']:.3f}  contacts/ep {row['collisions']:.3f}")
    best_epoch, best_score = best[1]["epoch"], best[1]["score"]
    atomic_torch_save(load_checkpoint(best[0], device="cpu"), out / BEST)
    settings = {"run": str(run), "select": rule, "validation": validation.name,
                **validation.settings(), "first_epoch": first_epoch}
    atomic_write_json(out / "selection.json", {**settings, "best_epoch": best_epoch,
                                               "rows": rows})  # fmt: skip
    scenarios = tuple(settings.get("scenarios", ()))
    atomic_write_text(out / "selection.md",
                      markdown(rows, best_epoch, _history_scores(run), scenarios))
    metrics = {"best_epoch": best_epoch, "best_score": best_score, "snapshots": len(rows),
               "episodes": settings["episodes"], "select": rule,
               "validation": validation.name}  # fmt: skip
    atomic_write_json(out / "metrics.json", metrics)
    return metrics
