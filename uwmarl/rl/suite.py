"""The evaluation suite: named scenarios, held out from training by construction.

A suite runs one policy (a training checkpoint or a reference policy) over every scenario it lists
and reports, per scenario, the means and 95 % CI half-widths over its episodes (deterministic
policy, no target respawns, first episode per env; :mod:`uwmarl.rl.metrics`).

Scenarios (``SCENARIOS``; each takes the base env config, the default ``env=paper`` = Table I, and
changes only what it is about):

=====================  ==========================================================================
``table1``             the paper's scenario as configured: fixed starts, scripted target loop
``table1_disturbed``   the same plus a current and random forces that training never uses
``random_starts``      random start point O and target, random-waypoint target, no respawn
``evasive``            random starts, the target flees the nearest AUV (faster than in training)
``layouts``            random starts and waypoints among obstacle layouts drawn from the suite seed
=====================  ==========================================================================

How each is held out from the training procedure (``env=train``: random starts, random waypoints,
respawn on approach, the Table I layout, seeds ``epoch_seed(seed, epoch)``): every scenario's
seed comes from ``suite.seed`` through its own ``SeedSequence`` stream (tag ``SUITE_TAG``), never
from the training streams, so no start, waypoint or force sequence of training is replayed;
``table1*`` use the scripted loop, which training never runs; ``table1_disturbed`` uses a
current and force level that differ from training's; ``evasive`` a target behaviour training does
not see; ``layouts`` obstacle layouts at least ``suite.layout_min_shift_m`` from the training
layout (and, when training draws a layout per epoch, ``env.obstacle_layout=random``, none of
those). ``tests/contracts/test_suite.py`` checks each of these against the composed training
config.
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment

from uwmarl.envs import AUVTrackingEnv, scenario
from uwmarl.envs.config import EnvConfig
from uwmarl.envs.scene import OBS_LAYOUT_KEYS
from uwmarl.rl.checkpoint import load_checkpoint, spec_sizes, trained_action_space
from uwmarl.rl.config import SuiteConfig
from uwmarl.rl.evaluate import REFERENCE_POLICIES, episode_rows, eval_env_config
from uwmarl.rl.metrics import ci95, summarise
from uwmarl.rl.registry import build_learner
from uwmarl.utils import ConfigError
from uwmarl.utils.io import json_safe

SUITE_TAG = 0x5017E  # separates suite seed streams from training's (rl.train.epoch_seed)
ROWS = "suite_rows.json"
"""The rows a suite report writes: a list (one policy), or ``{"checkpoints", "rows"}`` for one
checkpoint per training seed, each seed's rows labelled by :func:`seed_label`."""


def seed_label(label: str, i: int) -> str:
    """The ``policy`` of the rows of checkpoint ``i`` in a :func:`seeds_report`."""
    return f"{label} #{i}"


def checkpoint_index(policy: str) -> int | None:
    """The checkpoint index of a :func:`seeds_report` row's ``policy`` (``None``: the mean)."""
    head, sep, tail = policy.rpartition(" #")
    return int(tail) if sep and tail.isdigit() else None




# ---------------------------------------------------------------------------------- scenarios


@dataclass(frozen=True)
class Batch:
    """One batch of parallel episodes: its env config, number of envs and generator seed."""

    env: EnvConfig
    episodes: int
    seed: int


def scenario_seed(suite_seed: int, name: str, k: int = 0) -> int:
    """Seed of batch ``k`` of scenario ``name``: its own stream, disjoint from training's."""
    ss = np.random.SeedSequence([int(suite_seed), zlib.crc32(name.encode()), int(k), SUITE_TAG])
    return int(ss.generate_state(1)[0])


def _random_start(base: EnvConfig, motion: str = "random_waypoints", **target) -> EnvConfig:
    return dataclasses.replace(base, random_start=True, capture_reset=False,
                               target=dataclasses.replace(base.target, motion=motion, **target))


def _one(env: EnvConfig, s: SuiteConfig, name: str) -> list[Batch]:
    return [Batch(env, s.episodes, scenario_seed(s.seed, name))]


def _table1(base: EnvConfig, s: SuiteConfig) -> list[Batch]:
    return _one(dataclasses.replace(base, capture_reset=False), s, "table1")


def _table1_disturbed(base: EnvConfig, s: SuiteConfig) -> list[Batch]:
    auv = dataclasses.replace(base.auv, current_mps=list(s.current_mps),
                              force_noise_std=list(s.force_noise_std))
    return _one(dataclasses.replace(base, capture_reset=False, auv=auv), s, "table1_disturbed")


def _random_starts(base: EnvConfig, s: SuiteConfig) -> list[Batch]:
    return _one(_random_start(base), s, "random_starts")


def _evasive(base: EnvConfig, s: SuiteConfig) -> list[Batch]:
    env = _random_start(base, "evasive", speed_mps=s.evasive_speed_mps,
                        flee_radius_m=s.flee_radius_m, flee_fraction=1.0)
    return _one(env, s, "evasive")


def layout_shift_m(a: list[list[float]], b: list[list[float]]) -> float:
    """Mean centre distance between two layouts of K obstacles under the best matching (m)."""
    d = np.linalg.norm(np.asarray(a, float)[:, None] - np.asarray(b, float)[None], axis=-1)
    rows, cols = linear_sum_assignment(d)
    return float(d[rows, cols].mean())


def draw_layouts(base: EnvConfig, s: SuiteConfig) -> list[list[list[float]]]:
    """``s.n_layouts`` obstacle layouts of the base layout's size, from the suite seed: centres
    inside the site with ``layout_min_gap_m`` to the walls and between surfaces, each at least
    ``layout_min_shift_m`` from the base layout (rejection sampling)."""
    k, r = len(base.obstacles_m), float(base.obstacle_radius_m)
    if k == 0:
        return [[] for _ in range(s.n_layouts)]
    if scenario.layout_margin_m(r, base.site_m, s.layout_min_gap_m) is None:
        raise ConfigError(f"suite.layout_min_gap_m={s.layout_min_gap_m} leaves no room for "
                          f"obstacles in env.site_m={list(base.site_m)}")  # fmt: skip
    rng = np.random.default_rng(scenario_seed(s.seed, "layouts_draw"))
    layouts: list[list[list[float]]] = []
    for _ in range(100_000):
        if len(layouts) == s.n_layouts:
            return layouts
        c = scenario.draw_layout(rng, k, r, base.site_m, s.layout_min_gap_m)
        if c is None:
            continue
        cand = scenario.rounded_layout(c)
        if layout_shift_m(cand, base.obstacles_m) < s.layout_min_shift_m:
            continue
        layouts.append(cand)
    raise ConfigError(f"suite: could not draw {s.n_layouts} obstacle layouts with "
                      f"suite.layout_min_gap_m={s.layout_min_gap_m} in env.site_m="
                      f"{list(base.site_m)}; lower the gap")  # fmt: skip


def _layouts(base: EnvConfig, s: SuiteConfig) -> list[Batch]:
    if s.n_layouts < 1:
        raise ConfigError(f"suite.n_layouts={s.n_layouts} must be >= 1")
    n = min(s.n_layouts, s.episodes)  # the episodes are split as evenly as they go
    sizes = [s.episodes // n + (i < s.episodes % n) for i in range(n)]
    lays = draw_layouts(base, dataclasses.replace(s, n_layouts=n))
    return [Batch(dataclasses.replace(_random_start(base), obstacles_m=lay), m,
                  scenario_seed(s.seed, "layouts", i))
            for i, (lay, m) in enumerate(zip(lays, sizes))]  # fmt: skip


SCENARIOS: dict[str, Callable[[EnvConfig, SuiteConfig], list[Batch]]] = {
    "table1": _table1,
    "table1_disturbed": _table1_disturbed,
    "random_starts": _random_starts,
    "evasive": _evasive,
    "layouts": _layouts,
}


def validate_suite(s: SuiteConfig) -> None:
    """One-line ConfigError naming the ``suite.*`` key."""
    for name in s.scenarios:
        if name not in SCENARIOS:
            raise ConfigError(f"suite.scenarios: unknown scenario {name!r}; choose from "
                              f"{sorted(SCENARIOS)}")  # fmt: skip
    if not s.scenarios:
        raise ConfigError("suite.scenarios must list at least one scenario")
    if not isinstance(s.episodes, int) or s.episodes < 2:
        raise ConfigError(f"suite.episodes={s.episodes} must be an integer >= 2 (for a CI)")
    if s.horizon is not None and s.horizon < 1:
        raise ConfigError(f"suite.horizon={s.horizon} must be >= 1")
    if s.n_agents is not None and s.n_agents < 1:
        raise ConfigError(f"suite.n_agents={s.n_agents} must be >= 1")
    for key in ("evasive_speed_mps", "flee_radius_m", "layout_min_gap_m"):
        v = getattr(s, key)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ConfigError(f"suite.{key}={v} must be a finite number > 0")
    if not (math.isfinite(s.layout_min_shift_m) and s.layout_min_shift_m >= 0):
        raise ConfigError(f"suite.layout_min_shift_m={s.layout_min_shift_m} must be >= 0")
    for key, n in (("current_mps", 2), ("force_noise_std", 3)):
        v = getattr(s, key)
        if len(v) != n or not all(math.isfinite(float(x)) for x in v):
            raise ConfigError(f"suite.{key}={list(v)} must be {n} finite numbers")
    if any(float(x) < 0 for x in s.force_noise_std):
        raise ConfigError(f"suite.force_noise_std={list(s.force_noise_std)} must be >= 0")


# ---------------------------------------------------------------------------------- policies


@dataclass
class PolicyUnderTest:
    """A policy to evaluate: its label, AUV count, action space and ``make(env) -> policy``."""

    label: str
    n_agents: int
    make: Callable[[AUVTrackingEnv], Callable]
    action_mode: str = "direct"
    residual_scale: float | None = None
    n_obstacles: int | None = None  # a checkpoint's trained obstacle count (observation size)
    source: str = ""
    obs_layout: dict | None = None  # a checkpoint's OBS_LAYOUT_KEYS settings (None: the env's)


#: ``actor=<name>``: which of a checkpoint's actors to evaluate. ``deployed`` is the policy the run
#: deploys (with ``algorithm.actor_ema`` the weight average, otherwise the learned actor);
#: ``learned`` the actor the gradient updates train (the same network without an average)
ACTORS = ("deployed", "learned")


def check_actor(actor: str) -> None:
    """ConfigError naming ``actor=`` unless it is one of :data:`ACTORS`."""
    if actor not in ACTORS:
        raise ConfigError(f"actor={actor!r}: use {' or '.join(ACTORS)}")


def checkpoint_policy_under_test(path, device: torch.device | str = "cpu",
                                 actor: str = "deployed") -> PolicyUnderTest:
    """A training checkpoint's deterministic actor on ``device`` (the checkpoint, written on any
    device, is mapped there), with its AUV count and action space; ``actor`` one of
    :data:`ACTORS`."""
    return state_policy_under_test(load_checkpoint(path, device=device), str(path),
                                   device=device, actor=actor)  # fmt: skip


def state_policy_under_test(state: dict, source: str, device: torch.device | str = "cpu",
                            actor: str = "deployed") -> PolicyUnderTest:
    """As :func:`checkpoint_policy_under_test`, for a checkpoint already loaded (on ``device``)
    from ``source``."""
    check_actor(actor)
    trained = state["env"]
    n, k = trained["n_agents"], len(trained["obstacles_m"])
    mode, scale = trained_action_space(state)
    from uwmarl.rl.config import AlgorithmConfig

    algo = AlgorithmConfig(**state["algorithm"])
    cache: dict = {}

    def make(env: AUVTrackingEnv):
        if "actor" not in cache:
            obs_dim, action_spec = spec_sizes(env)
            learner = build_learner(algo, obs_dim=obs_dim, action_spec=action_spec, n_agents=n,
                                    device=device)  # fmt: skip
            learner.load_policy_state(state["learner"])
            cache["actor"] = learner.actor if actor == "learned" else learner.policy
        return cache["actor"]

    layout = {key: trained.get(key, default) for key, default in OBS_LAYOUT_KEYS.items()}
    # the learned actor of a run with a weight average is another policy: its rows say so
    label = f"{algo.name} (learned)" if actor == "learned" and algo.actor_ema else algo.name
    return PolicyUnderTest(label, n, make, mode, scale, n_obstacles=k, source=source,
                           obs_layout=layout)


def reference_policy_under_test(name: str, n_agents: int) -> PolicyUnderTest:
    if name not in REFERENCE_POLICIES:
        raise ConfigError(f"policy={name!r}: use checkpoint, {', '.join(REFERENCE_POLICIES)}")
    return PolicyUnderTest(name, n_agents, lambda env: REFERENCE_POLICIES[name](env, 0))


def policy_env(policy: PolicyUnderTest, env_cfg: EnvConfig, num_envs: int, seed: int = 0,
               device: torch.device | str = "cpu") -> AUVTrackingEnv:
    """The evaluation env of ``env_cfg`` for ``policy`` on ``device`` (a checkpoint's actor must
    have been built for the same device): its AUV count, observation layout and action space,
    no respawns. ConfigError if a checkpoint's obstacle count does not fit ``env_cfg``."""
    if policy.n_obstacles is not None and len(env_cfg.obstacles_m) != policy.n_obstacles:
        raise ConfigError(
            f"checkpoint {policy.source} was trained with {policy.n_obstacles} obstacles; "
            f"env.obstacles_m has {len(env_cfg.obstacles_m)}")
    cfg = eval_env_config(env_cfg, n_agents=policy.n_agents, action_mode=policy.action_mode,
                          residual_scale=policy.residual_scale)
    if policy.obs_layout is not None:  # the observation layout the policy was trained on
        cfg = dataclasses.replace(cfg, **policy.obs_layout)
    if not cfg.random_start and len(cfg.auv_starts_m) < policy.n_agents:
        raise ConfigError(f"env.auv_starts_m has {len(cfg.auv_starts_m)} starts; the policy "
                          f"has {policy.n_agents} AUVs")  # fmt: skip
    return AUVTrackingEnv(cfg, num_envs=num_envs, seed=seed, device=device)


# ---------------------------------------------------------------------------------- running

#: columns of the suite table: (metric key, header, format)
TABLE = (
    ("track_ratio", "track ratio (any)", ".3f"),
    ("track_ratio_all", "track ratio (all)", ".3f"),
    ("collisions", "contacts / episode", ".2f"),
    ("obstacle_contacts", "with obstacles", ".2f"),
    ("exits", "site exits / episode", ".2f"),
    ("time_to_contact_s", "first contact (s)", ".1f"),
    ("mean_distance_m", "nearest distance (m)", ".2f"),
    ("team_reward", "team reward", ".3g"),
    ("agent_reward", "per-AUV reward", ".3g"),
    ("connected", "connected", ".2f"),
)


def run_scenario(policy: PolicyUnderTest, name: str, base: EnvConfig, s: SuiteConfig,
                 device: torch.device | str = "cpu"):
    """Per-episode metric rows of ``policy`` on scenario ``name`` (envs on ``device``) and the
    first rollout."""
    rows, first = [], None
    # every scenario sets the obstacles itself (the Table I layout or the suite's draws): a
    # per-seed training draw (env.obstacle_layout=random) must not replace them
    base = dataclasses.replace(base, obstacle_layout="fixed")
    for batch in SCENARIOS[name](base, s):
        env = policy_env(policy, batch.env, batch.episodes, batch.seed, device=device)
        horizon = s.horizon or batch.env.max_steps
        r, td = episode_rows(env, policy.make(env), horizon=horizon, seed=batch.seed)
        rows += r
        first = (td, env.scene()) if first is None else first
    return rows, first


def run_suite(policy: PolicyUnderTest, base: EnvConfig, s: SuiteConfig, *, log=None,
              device: torch.device | str = "cpu"):
    """Run every scenario of ``s`` on ``device``: ``(summary rows, flat dict, first rollouts)``.

    A summary row holds the scenario, policy, AUV count, episodes and each metric's mean and
    ``<metric>_ci95``; the flat dict keys them ``<scenario>/<metric>``.
    """
    validate_suite(s)
    torch.manual_seed(s.seed)
    out_rows, flat, rollouts = [], {}, {}
    for name in s.scenarios:
        rows, first = run_scenario(policy, name, base, s, device=device)
        row = {"scenario": name, "policy": policy.label, "n_agents": policy.n_agents,
               **summarise(rows), **ci95(rows)}  # fmt: skip
        row = json_safe(row)
        out_rows.append(row)
        flat.update({f"{name}/{k}": v for k, v in row.items() if k not in ("scenario",)})
        rollouts[name] = first
        if log is not None:
            log(f"{name:18s} track ratio {row['track_ratio']:.3f} "
                f"(all {row['track_ratio_all']:.3f}), contacts/episode {row['collisions']:.2f}")
    return out_rows, flat, rollouts


def across_seeds(per_seed: list[list[dict]], label: str) -> list[dict]:
    """One row per scenario: the mean over seeds of each metric's per-seed mean, and
    ``<metric>_ci95`` its 95 % CI half-width over seeds (Student t; 0 for one seed)."""
    from uwmarl.utils.stats import mean_ci

    out = []
    for rows in zip(*per_seed):
        row = {"scenario": rows[0]["scenario"], "policy": label, "n_agents": rows[0]["n_agents"],
               "episodes": sum(r["episodes"] for r in rows), "seeds": len(rows)}  # fmt: skip
        for key, vals in _per_seed_values(rows):
            if vals is None:
                row[key] = row[f"{key}_ci95"] = None
                continue
            m, h = mean_ci(vals)
            row[key], row[f"{key}_ci95"] = float(m), float(h)
        out.append(row)
    return out


def _per_seed_values(rows: list[dict]):
    """(metric, the finite per-seed values or ``None`` when there are none) for each TABLE
    metric of one scenario's per-seed rows."""
    for key, _, _ in TABLE:
        vals = np.array([np.nan if r.get(key) is None else r[key] for r in rows], float)
        vals = vals[~np.isnan(vals)]
        yield key, (vals if vals.size else None)


def difference_across_seeds(a: list[list[dict]], b: list[list[dict]], label: str) -> list[dict]:
    """One row per scenario: the difference of two groups' means over seeds (``a`` minus
    ``b``, each a list of per-seed suite rows) and ``<metric>_ci95`` its 95 % CI half-width
    (Welch's t); a metric with fewer than two values in a group is left empty. A CI that
    excludes 0 says the groups differ at the 5 % level."""
    from uwmarl.utils.stats import diff_ci

    out = []
    for rows_a, rows_b in zip(zip(*a), zip(*b)):
        na, nb = rows_a[0]["n_agents"], rows_b[0]["n_agents"]
        row = {"scenario": rows_a[0]["scenario"], "policy": label,
               "n_agents": na if na == nb else f"{na} vs {nb}",
               "episodes": sum(r["episodes"] for r in (*rows_a, *rows_b)),
               "seeds": len(rows_a) + len(rows_b)}  # fmt: skip
        for (key, va), (_, vb) in zip(_per_seed_values(rows_a), _per_seed_values(rows_b)):
            if va is None or vb is None or va.size < 2 or vb.size < 2:
                row[key] = row[f"{key}_ci95"] = None
                continue
            row[key], row[f"{key}_ci95"] = diff_ci(va, vb)
        out.append(row)
    return out


def _cell(row: dict, key: str, fmt: str) -> str:
    m, h = row.get(key), row.get(f"{key}_ci95")
    if m is None:
        return "—"
    if h is None or h == 0:
        return format(m, fmt)
    return f"{format(m, fmt)} ± {format(h, fmt)}"


def markdown_table(rows: list[dict]) -> str:
    """The suite table: one line per (scenario, policy), mean ± 95 % CI over episodes."""
    head = ["scenario", "policy", "N", "episodes", *(h for _, h, _ in TABLE)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["scenario"], r["policy"], str(r["n_agents"]), str(int(r["episodes"])),
                 *(_cell(r, k, f) for k, _, f in TABLE)]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------- reports


def named_policy_under_test(name: str, checkpoint: str | None, n_agents: int,
                            device: torch.device | str = "cpu",
                            actor: str = "deployed") -> PolicyUnderTest:
    """``policy=<name>`` (``checkpoint`` with ``checkpoint=PATH``, its ``actor`` on ``device``,
    or a reference policy) as a policy to evaluate; ConfigError naming the key otherwise."""
    check_actor(actor)
    if name == "checkpoint":
        if not checkpoint:
            raise ConfigError("checkpoint= is required with policy=checkpoint "
                              f"(or policy={'|'.join(REFERENCE_POLICIES)})")  # fmt: skip
        return checkpoint_policy_under_test(checkpoint, device=device, actor=actor)
    if actor != "deployed":
        raise ConfigError(f"actor={actor!r} picks a checkpoint's actor: it needs "
                          f"policy=checkpoint (policy={name!r})")  # fmt: skip
    if name in REFERENCE_POLICIES:
        return reference_policy_under_test(name, n_agents)
    raise ConfigError(f"policy={name!r}: use checkpoint, {', '.join(REFERENCE_POLICIES)}")


def suite_report(policy: PolicyUnderTest, env_cfg: EnvConfig, s: SuiteConfig, out,
                 log=print, device: torch.device | str = "cpu") -> str:
    """Every scenario of the suite for one policy (envs on ``device``, the policy's), written
    into the folder ``out``: ``suite.md`` (the table, also returned), ``suite.json`` (flat),
    ``suite_rows.json``, ``trajectory_<scenario>.png`` and its episode
    ``trajectory_<scenario>.npz``."""
    from uwmarl.envs.render import episode_from_rollout, render_episode, save_episode
    from uwmarl.utils.io import atomic_write_json, atomic_write_text

    rows, flat, rollouts = run_suite(policy, env_cfg, s, log=log, device=device)
    meta = {"suite": s.name, "policy": policy.label, "source": policy.source,
            "n_agents": policy.n_agents, "seed": s.seed}  # fmt: skip
    atomic_write_json(out / "suite.json", {**meta, **flat})
    atomic_write_json(out / ROWS, rows)
    table = markdown_table(rows)
    atomic_write_text(out / "suite.md", table)
    for name, (td, scene) in rollouts.items():
        render_episode(td, scene, png=out / f"trajectory_{name}.png")
        save_episode(out / f"trajectory_{name}.npz", episode_from_rollout(td), scene)
    return table


def seeds_report(paths: list[str], env_cfg: EnvConfig, s: SuiteConfig, out, log=print,
                 device: torch.device | str = "cpu", actor: str = "deployed") -> str:
    """The suite for one checkpoint per training seed (actors and envs on ``device``), written
    into the folder ``out`` (``suite_rows.json``, ``suite.md``; the table returned).

    The checkpoints are grouped by algorithm (their policy label, in order of first
    appearance): per scenario, every seed's rows (``<label> #<i>``, ``i`` its place in
    ``paths``), each group's mean and 95 % CI over its seeds, and, for every later group with at
    least two seeds when the first has two, the difference ``<first> − <other>`` with its Welch
    95 % CI (:func:`difference_across_seeds`)."""
    from uwmarl.utils.io import atomic_write_json, atomic_write_text

    groups: dict[str, list[list[dict]]] = {}
    for i, path in enumerate(paths):
        pol = checkpoint_policy_under_test(path, device=device, actor=actor)
        log(f"-- {path}")
        rows, _, _ = run_suite(pol, env_cfg, s, log=log, device=device)
        for r in rows:
            r["policy"] = seed_label(pol.label, i)
        groups.setdefault(pol.label, []).append(rows)
    blocks = []  # per group: its seeds' rows and its mean, scenario by scenario
    for label, per_seed in groups.items():
        k = len(per_seed)
        blocks += [*per_seed, across_seeds(per_seed, f"{label}, {k} seed{'s' * (k != 1)}")]
    (first, ref), *others = groups.items()
    for label, per_seed in others:
        if len(ref) >= 2 and len(per_seed) >= 2:
            blocks.append(difference_across_seeds(ref, per_seed, f"{first} − {label}"))
    rows = [r for scenario_rows in zip(*blocks) for r in scenario_rows]
    atomic_write_json(out / ROWS, {"checkpoints": paths, "actor": actor, "rows": rows})
    table = markdown_table(rows)
    atomic_write_text(out / "suite.md", table)
    return table
