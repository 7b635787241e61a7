"""One source of truth for every setting.

The dataclass defaults of the typed schemas are the values the default CLI run uses; a YAML file
in ``conf/`` states only its deltas from them. Checked here:

(a) each command's root config, composed without overrides, equals the dataclass default of every
    typed node, except the deltas listed (with their reason) in :data:`DELIBERATE`;
(b) no YAML file in ``conf/`` restates a value that its defaults already give: a group file
    against its schema and the options its defaults list inherits, a ``_global_`` file (profile,
    recipe, experiment) or a root file against the option it selects for each group it sets
    (the schema default where it selects none); a profile may restate a default that a recipe
    changes (it applies after the recipes);
(c) both checks report a planted restatement / delta.
"""

from __future__ import annotations

import importlib
import shutil
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf

from tests.helpers import CONF
from uwmarl.config import register_all

ROOTS = ["config"] + sorted(p.stem for p in CONF.glob("uwmarl_*.yaml"))

# Deliberate deltas of a root config from the dataclass defaults: root -> {key: where it is set}.
# The other roots (config, uwmarl_train, uwmarl_eval, uwmarl_train_figures) have none.
DELIBERATE: dict[str, dict[str, str]] = {
    # the short keys of uwmarl-localize (`mode=eval checkpoint=PATH`): localizer.* interpolate them
    "uwmarl_localize": {f"localizer.{k}": "uwmarl_localize.yaml" for k in
                        ("mode", "checkpoint", "runs")},
    "uwmarl_localize_figures": {f"localizer.{k}": "uwmarl_localize.yaml" for k in
                                ("mode", "checkpoint", "runs")},
    # suite=validation: the selection's scenarios on a suite seed of their own (validation=suite)
    "uwmarl_select": {f"suite.{k}": "suite=validation" for k in ("name", "scenarios", "seed")},
    "uwmarl_pipeline": {
        # data=tracking50m: the 50 m x 50 m tracking site of Table I, 1 m cells, one fixed set
        "data.name": "data=tracking50m",
        "data.site_m": "data=tracking50m",
        "data.cell_m": "data=tracking50m",
        "data.resample_positions": "data=tracking50m",
        # physics=shallow20m: 20 m of water at the tracking site
        "physics.depth_m": "physics=shallow20m",
        # the root's own line: the dense softmax head of the tracking-site recipe
        "localizer.head": "uwmarl_pipeline.yaml",
        # env=train: the paper's training procedure
        "env.random_start": "env=train",
        "env.capture_reset": "env=train",
        "env.auv.current_mps": "env=train",
        "env.auv.force_noise_std": "env=train",
        # recipe=scratch: the from-scratch MASAC recipe
        "env.obs_near_m": "recipe=scratch",
        "env.reward.variant": "recipe=scratch",
        "env.reward.exploration_scale": "recipe=scratch",
        "env.reward.collision_scale": "recipe=scratch",
        "algorithm.reward_scale": "recipe=scratch",
        "algorithm.alpha_auto": "recipe=scratch",
        "train.num_envs": "recipe=scratch",
        # recipe=scratch_v2: the second version on top of it
        "env.obs_mate_velocity": "recipe=scratch_v2",
        "env.obs_obstacles_sorted": "recipe=scratch_v2",
        "env.obstacle_layout": "recipe=scratch_v2",
        "algorithm.share_actor_params": "recipe=scratch_v2",
        "algorithm.share_critic_params": "recipe=scratch_v2",
        "algorithm.fast_update": "recipe=scratch_v2",
        "train.eval_every": "recipe=scratch_v2",
        "train.eval_seeds": "recipe=scratch_v2",
        # recipe=scratch_v3: the third version on top of it
        "algorithm.hidden": "recipe=scratch_v3",
        "algorithm.updates_per_frame": "recipe=scratch_v3",
        # recipe=scratch_v4: the fourth version on top of it
        "env.capture_hold_steps": "recipe=scratch_v4",
        "env.reward.mate_margin_m": "recipe=scratch_v4",
        "env.reward.wall_margin_m": "recipe=scratch_v4",
        "env.target.motion": "recipe=scratch_v4",
        "env.target.flee_fraction": "recipe=scratch_v4",
        # recipe=scratch_v5: the fifth version on top of it
        "algorithm.actor_own_critic": "recipe=scratch_v5",
        # recipe=scratch_v7: the seventh on top of scratch_v5 (it sets train.select back to
        # the default, so scratch_v2's selection is no delta here)
        "algorithm.actor_ema": "recipe=scratch_v7",
        "train.epochs": "recipe=scratch_v7",
        "train.snapshot_every": "recipe=scratch_v7",
        # recipe=scratch_v8: make run's recipe, scratch_v7 deploying its last snapshots' average
        "train.average_from": "recipe=scratch_v8",
        # the root's own line: fixes extrapolated between refreshes
        "pipeline.predict": "uwmarl_pipeline.yaml",
    },
}


@pytest.fixture(scope="module", autouse=True)
def _store():
    register_all()
    importlib.import_module("uwmarl.cli.pipeline")  # registers the pipeline schema
    from hydra.core.plugins import Plugins

    Plugins.instance()  # imports the launcher plugins, which register their schemas


# --- helpers ------------------------------------------------------------------------------------


def _same(a: object, b: object) -> bool:
    """Equal as config values: numbers by value (1 == 1.0), but a bool is not a number."""
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def diff_paths(value: dict, default: dict, prefix: str = "") -> list[str]:
    """Dotted keys where two plain config containers differ."""
    out = []
    for k in sorted(set(value) | set(default), key=str):
        key = f"{prefix}{k}"
        a, b = value.get(k, "<missing>"), default.get(k, "<missing>")
        if isinstance(a, dict) and isinstance(b, dict):
            out += diff_paths(a, b, key + ".")
        elif not _same(a, b):
            out.append(key)
    return out


def restatements(values: dict, reference: dict, prefix: str = "") -> list[str]:
    """Dotted keys of ``values`` whose value equals the one ``reference`` already gives."""
    out = []
    for k, v in values.items():
        if k not in reference:
            continue  # an unknown key is Hydra's to reject
        key, ref = f"{prefix}{k}", reference[k]
        if isinstance(v, dict) and isinstance(ref, dict):
            out += restatements(v, ref, key + ".")
        elif _same(v, ref):
            out.append(key)
    return out


def _stored(path: str) -> DictConfig | None:
    """The node Hydra's ConfigStore holds at ``<group>/<name>``, or None."""
    try:
        node = ConfigStore.instance().load(f"{path}.yaml").node
    except Exception:  # noqa: BLE001 - not in the store
        return None
    return OmegaConf.structured(node) if not isinstance(node, DictConfig) else node


def _split(path: Path) -> tuple[list, dict, bool]:
    """(defaults list, own values, is a ``_global_`` package) of one YAML file."""
    text = path.read_text()
    values = OmegaConf.to_container(OmegaConf.load(path), resolve=False) or {}
    defaults = values.pop("defaults", [])
    header = [ln for ln in text.splitlines() if ln.startswith("#")][:1]
    return defaults, values, header == ["# @package _global_"]


def option_reference(conf: Path, group: str, defaults: list) -> DictConfig:
    """What a group file's defaults list gives before its own values: the schema merged with the
    same-group options it inherits (in order)."""
    ref = OmegaConf.create()
    for i, entry in enumerate(defaults):
        assert isinstance(entry, str), f"{group}: defaults entry {entry!r}"
        if entry == "_self_":
            assert i == len(defaults) - 1, f"{group}: _self_ must come last"
            continue
        stored = _stored(f"{group}/{entry}")
        if stored is None:
            sub_defaults, sub_values, _ = _split(conf / group / f"{entry}.yaml")
            stored = OmegaConf.merge(option_reference(conf, group, sub_defaults), sub_values)
        ref = OmegaConf.merge(ref, stored)
    return ref


def option_values(conf: Path, group: str, option: str) -> dict:
    """The full composed content of option ``group/option``."""
    defaults, values, _ = _split(conf / group / f"{option}.yaml")
    merged = OmegaConf.merge(option_reference(conf, group, defaults), values)
    return OmegaConf.to_container(merged, resolve=False)


def _selected(defaults: list) -> dict[str, str]:
    """{group: option} that a root / global defaults list selects (``override /g: o``, ``g: o``)."""
    out = {}
    for entry in defaults:
        if isinstance(entry, dict):
            for k, v in entry.items():
                g = k.removeprefix("override ").lstrip("/")
                if isinstance(v, str) and "@" not in g and (CONF / g).is_dir():
                    out[g] = v
    return out


def global_inherited(conf: Path, group: str, defaults: list) -> dict:
    """What a ``_global_`` group option's same-group defaults (``recipe/scratch_v7``'s
    ``scratch_v5``, in turn its ``scratch_v4``, ...) set before its own values, merged in order."""
    ref = OmegaConf.create()
    for entry in defaults:
        if isinstance(entry, str) and entry != "_self_":
            sub_defaults, sub_values, _ = _split(conf / group / f"{entry}.yaml")
            ref = OmegaConf.merge(ref, global_inherited(conf, group, sub_defaults), sub_values)
    return OmegaConf.to_container(ref, resolve=False)


def _dotted(values: dict, prefix: str = "") -> set[str]:
    out = set()
    for k, v in values.items():
        out |= _dotted(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}"}
    return out


def recipe_keys(conf: Path) -> set[str]:
    """Every dotted key some recipe sets: a profile applies after the recipes, so its value for
    such a key is a delta even where it equals the schema default."""
    return set().union(*(_dotted(_split(p)[1]) for p in (conf / "recipe").glob("*.yaml")))


def conf_restatements(conf: Path) -> list[str]:
    """``file:key`` for every value a YAML file under ``conf`` restates (see the module doc)."""
    found = []
    undone = recipe_keys(conf)
    for path in sorted(conf.rglob("*.yaml")):
        rel = path.relative_to(conf)
        defaults, values, is_global = _split(path)
        if len(rel.parts) > 1 and not is_global:  # a group option
            group = str(rel.parent)
            reference = option_reference(conf, group, defaults)
            if not OmegaConf.to_container(reference):
                raise AssertionError(f"{rel}: no schema found in its defaults list {defaults}")
            keys = restatements(values, OmegaConf.to_container(reference, resolve=False))
        else:  # a root or a _global_ file: each group key against the option it selects
            chosen, keys = _selected(defaults), []
            grouped = len(rel.parts) > 1
            inherited = global_inherited(conf, str(rel.parent), defaults) if grouped else {}
            for g, sub in values.items():
                if g == "hydra" or not isinstance(sub, dict) or not (conf / g).is_dir():
                    continue
                if g in chosen:
                    reference = option_values(conf, g, chosen[g])
                else:
                    stored = _stored(f"{g}/{g}_schema")
                    if stored is None:
                        continue
                    reference = OmegaConf.to_container(stored, resolve=False)
                if g in inherited:  # a parent recipe's value is the one to restate
                    reference = OmegaConf.to_container(
                        OmegaConf.merge(reference, inherited[g]), resolve=False)
                keys += restatements(sub, reference, f"{g}.")
            if rel.parts[0] == "profile":
                keys = [k for k in keys if k not in undone]
        found += [f"{rel}:{k}" for k in keys]
    return found


def _root_deltas(root: str, conf: Path = CONF) -> list[str]:
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        cfg = compose(config_name=root)
    out = []
    for key in cfg:
        node = cfg[key]
        if not OmegaConf.is_config(node) or OmegaConf.get_type(node) in (dict, list, None):
            continue
        default = OmegaConf.to_container(OmegaConf.structured(OmegaConf.get_type(node)))
        out += diff_paths(OmegaConf.to_container(node, resolve=False), default, f"{key}.")
    return out


# --- (a) ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("root", ROOTS)
def test_default_options_compose_to_the_dataclass_defaults(root):
    found, listed = set(_root_deltas(root)), set(DELIBERATE.get(root, {}))
    extra, stale = sorted(found - listed), sorted(listed - found)
    assert not extra, f"{root}: deltas from the dataclass defaults, not in DELIBERATE: {extra}"
    assert not stale, f"{root}: DELIBERATE lists deltas that are no longer any: {stale}"


# --- (b) ----------------------------------------------------------------------------------------


def test_no_yaml_restates_a_default():
    found = conf_restatements(CONF)
    assert not found, "restated defaults (delete these lines):\n" + "\n".join(found)


# --- (c) ----------------------------------------------------------------------------------------


def test_the_checkers_report_planted_values(tmp_path):
    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    with (conf / "algorithm" / "isac.yaml").open("a") as f:
        f.write("hidden: 256\n")  # the schema default
    with (conf / "env" / "evasive.yaml").open("a") as f:
        f.write("random_start: true\nauv:\n  mass_kg: 30.48\n")  # inherited from train; default
    with (conf / "recipe" / "paper.yaml").open("a") as f:
        f.write("algorithm:\n  gamma: 0.99\n")  # a _global_ file restating the schema default
    with (conf / "recipe" / "scratch_v5.yaml").open("a") as f:
        f.write("train:\n  select: safe_track\n")  # restating scratch_v2's value (inherited)
    # a profile restating defaults: one no recipe changes (reported), one a recipe changes
    (conf / "profile" / "planted.yaml").write_text(
        "# @package _global_\ntrain:\n  threads: 1\n  epochs: 100\n")
    assert conf_restatements(conf) == [
        "algorithm/isac.yaml:hidden",
        "env/evasive.yaml:random_start",
        "env/evasive.yaml:auv.mass_kg",
        "profile/planted.yaml:train.threads",
        "recipe/paper.yaml:algorithm.gamma",
        "recipe/scratch_v5.yaml:train.select",
    ]
    (conf / "recipe" / "paper.yaml").write_text("# @package _global_\nalgorithm:\n  gamma: 0.9\n")
    assert _root_deltas("uwmarl_train", conf) == ["algorithm.gamma"]


def test_diff_and_restatement_helpers():
    a = {"x": 1, "y": {"z": [1.0, 2.0], "w": True}, "v": None}
    assert diff_paths(a, {"x": 1.0, "y": {"z": [1, 2], "w": 1}, "v": None}) == ["y.w"]
    assert restatements({"x": 2, "y": {"z": [1, 2]}, "u": 0}, a) == ["y.z"]
