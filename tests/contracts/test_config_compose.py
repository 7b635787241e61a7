"""Every option of every config group composes with the root config and converts to its schema
(the experiments, with their sweeps: ``test_localization_config.py``)."""

import pytest
from omegaconf import OmegaConf

from tests.helpers import CONF, RECIPES, compose

GROUPS = sorted(p.name for p in CONF.iterdir() if p.is_dir() and p.name != "experiment")
OPTIONS = [(g, f.stem) for g in GROUPS for f in sorted((CONF / g).glob("*.yaml"))]


ROOT_GROUPS = {next(iter(d)) for d in OmegaConf.to_container(OmegaConf.load(CONF / "config.yaml"))[
    "defaults"] if isinstance(d, dict)}  # fmt: skip


@pytest.mark.parametrize("group, option", OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_group_option_composes(group, option):
    # groups the shared root does not select (e.g. suite, selected by uwmarl-eval) are appended
    override = f"{group}={option}" if group in ROOT_GROUPS else f"+{group}={option}"
    cfg = compose(override, config="config", profile=None)
    for key in cfg:
        node = cfg[key]
        if OmegaConf.is_config(node) and OmegaConf.get_type(node) not in (dict, None):
            OmegaConf.to_object(node)  # the typed schema accepts the values


def test_quick_profile_composes():
    cfg = compose(config="config", profile="quick")
    assert cfg.field.n_sources < 401


@pytest.mark.parametrize("root", sorted(p.stem for p in CONF.glob("uwmarl_*.yaml")))
@pytest.mark.parametrize("profile", ["default", "quick"])
def test_command_roots_compose(root, profile):
    """Each command's own root (uwmarl-train, -eval, -pipeline) composes with both profiles."""
    import importlib

    importlib.import_module("uwmarl.cli.pipeline")  # registers the pipeline schema
    cfg = compose(config=root, profile=profile)
    assert "env" in cfg and "algorithm" in cfg


ALGORITHMS = sorted(f.stem for f in (CONF / "algorithm").glob("*.yaml"))


@pytest.mark.parametrize("recipe", RECIPES)
@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_every_recipe_builds_every_algorithms_learner(recipe, algorithm):
    """The Figs 6-7 sweep runs every algorithm under one recipe: each pairing composes and builds
    its env and learner, so no key a recipe sets is refused by an algorithm it was not tuned on
    (a recipe sharing critics once stopped ``isac`` and ``sac`` before their first epoch)."""
    import dataclasses

    from uwmarl.config import to_object
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.rl.checkpoint import spec_sizes
    from uwmarl.rl.registry import build_learner, resolve_n_agents

    cfg = compose(f"recipe={recipe}", f"algorithm={algorithm}", "env=train", profile="default")
    algo, env_cfg = to_object(cfg.algorithm), to_object(cfg.env)
    n = resolve_n_agents(algo.name, algo.n_agents, env_cfg.n_agents)
    env = AUVTrackingEnv(dataclasses.replace(env_cfg, n_agents=n), num_envs=2, seed=0)
    obs_dim, spec = spec_sizes(env)
    learner = build_learner(algo, obs_dim=obs_dim, action_spec=spec, n_agents=n)
    assert learner.n_agents == n == (1 if algorithm in ("sac", "ppo") else env_cfg.n_agents)


@pytest.mark.parametrize("root", ["uwmarl_train", "uwmarl_pipeline"])
def test_the_quick_profile_shrinks_a_recipes_budgets(root):
    """The profile comes after the recipe: ``profile=quick`` shrinks what a recipe sets (the
    headline recipe's 150 epochs, its networks and envs), so a smoke run stays one."""
    import importlib

    importlib.import_module("uwmarl.cli.pipeline")  # registers the pipeline schema
    quick_only = compose(config="config", profile="quick")
    full = compose("recipe=scratch_v7", config=root, profile="default")
    quick = compose("recipe=scratch_v7", config=root, profile="quick")
    assert (full.train.epochs, full.algorithm.hidden, full.train.num_envs) == (150, 128, 8)
    for key in ("epochs", "num_envs", "steps_per_epoch"):
        assert quick.train[key] == quick_only.train[key], key
    assert quick.algorithm.hidden == quick_only.algorithm.hidden
    assert quick.algorithm.actor_ema == 1e-4  # what the profile does not budget stays the recipe's


@pytest.mark.parametrize("root", ["uwmarl_train", "uwmarl_pipeline"])
@pytest.mark.parametrize("profile", ["default", "quick"])
@pytest.mark.parametrize("recipe", RECIPES)
def test_every_recipe_passes_the_entry_checks(recipe, profile, root):
    """``uwmarl-train`` and ``make run`` accept every recipe at full budget and as a smoke run
    (``profile=quick`` shrinks the epochs, so it also drops an averaging window beyond them)."""
    import importlib

    from uwmarl.cli._hydra import precheck

    importlib.import_module("uwmarl.cli.pipeline")  # registers the pipeline schema
    assert precheck(root, [f"profile={profile}", f"recipe={recipe}", "env=train"]) is None



STACKED = [r for r in RECIPES
           if "defaults" in OmegaConf.load(CONF / "recipe" / f"{r}.yaml")]  # fmt: skip


@pytest.mark.parametrize("recipe", STACKED)
def test_each_line_of_a_recipe_is_a_difference_from_its_base(recipe):
    """A recipe built on another one (``defaults: [<base>, _self_]``, "each line is a difference
    from recipe=<base>") composes to its base's config with exactly the keys its own file sets
    changed, each to the file's value: no line restates the base, nothing else moves."""
    own = OmegaConf.to_container(OmegaConf.load(CONF / "recipe" / f"{recipe}.yaml"))
    base = next(d for d in own.pop("defaults") if d != "_self_")
    assert f"recipe={base}" in (CONF / "recipe" / f"{recipe}.yaml").read_text()
    from uwmarl.rl.train import _flat_hparams as leaves  # nested config -> {dotted key: value}

    cfg = leaves(OmegaConf.to_container(compose(f"recipe={recipe}", "env=train",
                                                profile="default"), resolve=True))
    ref = leaves(OmegaConf.to_container(compose(f"recipe={base}", "env=train",
                                                profile="default"), resolve=True))
    changed = {k for k in cfg.keys() | ref.keys() if cfg.get(k) != ref.get(k)}
    stated = leaves(own)
    assert changed == set(stated)
    assert all(cfg[k] == v for k, v in stated.items())
