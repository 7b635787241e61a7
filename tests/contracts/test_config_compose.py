"""Every option of every config group composes with the root config and converts to its schema."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from uwmarl.cli._hydra import CONF_DIR
from uwmarl.config import register_all

CONF = Path(CONF_DIR)
GROUPS = sorted(p.name for p in CONF.iterdir() if p.is_dir() and p.name != "experiment")
OPTIONS = [(g, f.stem) for g in GROUPS for f in sorted((CONF / g).glob("*.yaml"))]


@pytest.fixture(scope="module", autouse=True)
def _store():
    register_all()


ROOT_GROUPS = {next(iter(d)) for d in OmegaConf.to_container(OmegaConf.load(CONF / "config.yaml"))[
    "defaults"] if isinstance(d, dict)}  # fmt: skip


@pytest.mark.parametrize("group, option", OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_group_option_composes(group, option):
    # groups the shared root does not select (e.g. suite, selected by uwmarl-eval) are appended
    override = f"{group}={option}" if group in ROOT_GROUPS else f"+{group}={option}"
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[override])
    for key in cfg:
        node = cfg[key]
        if OmegaConf.is_config(node) and OmegaConf.get_type(node) not in (dict, None):
            OmegaConf.to_object(node)  # the typed schema accepts the values


@pytest.mark.parametrize("exp", sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))
                         if (CONF / "experiment").is_dir() else [])
def test_experiment_composes(exp):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        compose(config_name="config", overrides=[f"+experiment={exp}"])


def test_quick_profile_composes():
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="config", overrides=["profile=quick"])
    assert cfg.field.n_sources < 401


@pytest.mark.parametrize("root", sorted(p.stem for p in CONF.glob("uwmarl_*.yaml")))
@pytest.mark.parametrize("profile", ["default", "quick"])
def test_command_roots_compose(root, profile):
    """Each command's own root (uwmarl-train, -eval, -pipeline) composes with both profiles."""
    import importlib

    importlib.import_module("uwmarl.cli.pipeline")  # registers the pipeline schema
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name=root, overrides=[f"profile={profile}"])
    assert "env" in cfg and "algorithm" in cfg
