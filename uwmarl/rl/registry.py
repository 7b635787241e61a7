"""The algorithm registry: name -> how to build its learner from an ``AlgorithmConfig``.

``conf/algorithm/<name>.yaml`` <-> registry key ``<name>`` <-> a ``register_algorithm("<name>")``
in :mod:`uwmarl.rl.algorithms`. The algorithm modules import this one (never the reverse), and
``uwmarl.rl`` imports :mod:`uwmarl.rl.algorithms`, so the registry is complete on import;
:func:`build_learner` is the single place where a config becomes a learner (plain keyword
arguments from there on).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from uwmarl.utils import ConfigError


@dataclass(frozen=True)
class AlgorithmSpec:
    """``factory(params, obs_dim=, action_spec=, n_agents=, device=)`` builds the learner."""

    factory: Callable
    single_agent: bool
    off_policy: bool
    doc: str


ALGORITHMS: dict[str, AlgorithmSpec] = {}


def register_algorithm(name: str, *, single_agent: bool = False, off_policy: bool = True,
                       doc: str = ""):
    """Decorator: register ``factory`` under ``name`` (``off_policy``: a replay-buffer learner
    with a warm-up phase, see :data:`uwmarl.rl.evaluate.WARMUP`)."""

    def deco(factory: Callable) -> Callable:
        ALGORITHMS[name] = AlgorithmSpec(factory, single_agent, off_policy, doc)
        return factory

    return deco


def algorithm_spec(name: str) -> AlgorithmSpec:
    if name not in ALGORITHMS:
        raise ConfigError(
            f"algorithm.name={name!r} is not registered; choose one of {sorted(ALGORITHMS)}"
        )
    return ALGORITHMS[name]


def resolve_n_agents(name: str, algo_n_agents: int | None, env_n_agents: int) -> int:
    """AUV count of a run: the algorithm's if it sets one, else the env's. Single-agent
    algorithms refuse N > 1 (ConfigError naming ``algorithm.n_agents``)."""
    spec = algorithm_spec(name)
    n = env_n_agents if algo_n_agents is None else algo_n_agents
    if spec.single_agent and n != 1:
        key = "algorithm.n_agents" if algo_n_agents is not None else "env.n_agents"
        raise ConfigError(f"{key}={n}: {name} trains a single AUV (set algorithm.n_agents=1)")
    if n < 1:
        raise ConfigError(f"algorithm.n_agents={n} must be >= 1")
    return n


def build_learner(params, *, obs_dim: int, action_spec, n_agents: int, device="cpu"):
    """Learner of the registered algorithm ``params.name`` for the given spec sizes, its
    networks, loss and optimisers on ``device``."""
    spec = algorithm_spec(params.name)
    return spec.factory(params, obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                        device=device)
