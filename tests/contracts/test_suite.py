"""The evaluation suite: each scenario differs from the training procedure where it must (held out
by construction); layouts and seeds are valid, distinct and seeded; the suite runs the reference
policies in-process and gives the same numbers twice."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import RECIPES, compose
from uwmarl.config import to_object
from uwmarl.envs.config import EnvConfig
from uwmarl.rl.config import SuiteConfig
from uwmarl.rl.suite import (
    SCENARIOS,
    draw_layouts,
    layout_shift_m,
    reference_policy_under_test,
    run_suite,
    scenario_seed,
)
from uwmarl.rl.train import epoch_seed


def _training(recipe: str = "paper"):
    """The training procedure (env=train, as ``make run`` composes it, with ``recipe``) and the
    suite's base."""
    cfg = compose("env=train", f"recipe={recipe}")
    base = to_object(compose(config="uwmarl_eval").env)
    return cfg, to_object(cfg.env), base


@pytest.mark.parametrize("recipe", RECIPES)
def test_every_scenario_is_held_out_from_training(recipe):
    cfg, train_env, base = _training(recipe)
    s = SuiteConfig()
    assert train_env.capture_reset and train_env.random_start
    assert train_env.target.motion in ("random_waypoints", "evasive")
    # seeds: no suite batch replays an epoch stream of training seeds 0..9 over 1000 epochs, nor
    # the in-training evaluation seed
    train_seeds = {epoch_seed(seed, e) for seed in range(10) for e in range(1000)}
    train_seeds.add(int(to_object(cfg.eval).seed))
    seen = set()
    for name in SCENARIOS:
        batches = SCENARIOS[name](base, s)
        for b in batches:
            assert b.seed not in train_seeds, name
            assert b.seed not in seen, name  # every batch has its own stream
            seen.add(b.seed)
            env = b.env
            assert not env.capture_reset, name  # evaluation never respawns the target
            if name.startswith("table1"):
                # the scripted loop: a target path that training never runs
                assert env.target.motion == "scripted" and not env.random_start
                assert train_env.target.motion != "scripted"
            if name == "table1_disturbed":
                assert env.auv.current_mps != train_env.auv.current_mps
                assert env.auv.force_noise_std != train_env.auv.force_noise_std
                assert max(env.auv.force_noise_std) > max(train_env.auv.force_noise_std)
            if name == "evasive":
                assert env.target.motion == "evasive" and env.target.flee_fraction == 1.0
                if train_env.target.motion == "evasive":  # a recipe with fleeing targets: the
                    # suite's flee faster than any training target (held out in speed, seeds)
                    assert env.target.speed_mps > train_env.target.speed_mps, recipe
            if name == "layouts":
                assert layout_shift_m(env.obstacles_m, train_env.obstacles_m) >= 5.0
                assert len(env.obstacles_m) == len(train_env.obstacles_m)


def test_evasive_scenario_pins_its_own_target_behaviour():
    """A base config with a mixed evasive batch (``env.target.flee_fraction`` < 1) still gives
    the suite's evasive scenario: every target flees, at the suite's speed and radius."""
    base = to_object(compose("env.target.motion=evasive", "env.target.flee_fraction=0.5",
                             "env.target.speed_mps=1.0", config="uwmarl_eval").env)
    s = SuiteConfig()
    (b,) = SCENARIOS["evasive"](base, s)
    t = b.env.target
    assert (t.motion, t.flee_fraction) == ("evasive", 1.0)
    assert (t.speed_mps, t.flee_radius_m) == (s.evasive_speed_mps, s.flee_radius_m)


def test_layouts_are_valid_distinct_and_seeded():
    base = EnvConfig()
    s = SuiteConfig(n_layouts=6)
    lays = draw_layouts(base, s)
    assert lays == draw_layouts(base, s)  # a pure function of the suite seed
    assert lays != draw_layouts(base, SuiteConfig(n_layouts=6, seed=123))
    r = base.obstacle_radius_m
    for lay in lays:
        c = np.asarray(lay)
        assert c.shape == (4, 2)
        assert (np.abs(c) <= 25 - r - s.layout_min_gap_m + 1e-9).all()
        d = np.linalg.norm(c[:, None] - c[None], axis=-1) + np.eye(4) * 1e9
        assert d.min() >= 2 * r + s.layout_min_gap_m
        assert layout_shift_m(lay, base.obstacles_m) >= s.layout_min_shift_m
    assert len({tuple(map(tuple, x)) for x in lays}) == 6
    # the matching distance is permutation-free and zero on itself
    assert layout_shift_m(base.obstacles_m, base.obstacles_m[::-1]) == pytest.approx(0.0)


def test_scenario_seeds_are_distinct_streams():
    seeds = {scenario_seed(50_000, n, k) for n in SCENARIOS for k in range(8)}
    assert len(seeds) == len(SCENARIOS) * 8
    assert scenario_seed(1, "table1") != scenario_seed(2, "table1")


def test_suite_runs_reference_policies_with_cis():
    base = EnvConfig()
    s = SuiteConfig(episodes=4, horizon=15, n_layouts=2)
    rows, flat, rollouts = run_suite(reference_policy_under_test("heuristic", 2), base, s)
    assert [r["scenario"] for r in rows] == s.scenarios
    for r in rows:
        assert r["episodes"] == 4 and r["n_agents"] == 2
        assert 0.0 <= r["track_ratio_all"] <= r["track_ratio"] <= 1.0
        assert r["collisions_ci95"] is not None and r["collisions_ci95"] >= 0
    assert flat["random_starts/track_ratio"] == rows[2]["track_ratio"]
    # deterministic: the same suite gives the same numbers
    rows2, _, _ = run_suite(reference_policy_under_test("heuristic", 2), base, s)
    assert rows2 == rows
    # four AUVs from the fixed starts of the paper scenario
    rows4, _, _ = run_suite(reference_policy_under_test("heuristic", 4), base,
                            SuiteConfig(episodes=2, horizon=5, scenarios=["table1", "layouts"],
                                        n_layouts=1))  # fmt: skip
    assert all(r["n_agents"] == 4 for r in rows4)
    assert set(rollouts) == set(s.scenarios)


def test_suite_layouts_are_held_out_from_randomised_training_layouts():
    # env.obstacle_layout=random draws one layout per epoch seed: no suite layout (nor the Table I
    # layout of the table1 scenarios) is any of them, for seeds 0-2 over 100 epochs and the
    # in-training evaluation seed (mean centre shift under the best matching, >= 2 m)
    from uwmarl.envs import AUVTrackingEnv

    cfg = to_object(compose("env=train", "env.obstacle_layout=random").env)
    env = AUVTrackingEnv(cfg, num_envs=1)
    seeds = [epoch_seed(s, e) for s in range(3) for e in range(101)] + [10_000]
    training = [env.draw_layout(sd) for sd in seeds]
    assert len({tuple(map(tuple, lay)) for lay in training}) == len(seeds)
    base = to_object(compose(config="uwmarl_eval").env)
    for lay in draw_layouts(base, SuiteConfig()) + [base.obstacles_m]:
        assert min(layout_shift_m(lay, t) for t in training) >= 2.0


def test_suite_scenarios_keep_their_own_layouts_over_a_randomising_base():
    # a base env that draws a layout per seed (the training option) must not replace the suite's
    # layouts: the layouts scenario runs on draw_layouts(...), whatever the base says
    import dataclasses

    from uwmarl.rl.suite import run_scenario

    base = EnvConfig(random_start=True)
    s = SuiteConfig(episodes=2, horizon=5, n_layouts=1)
    policy = reference_policy_under_test("heuristic", 2)
    fixed_rows, (_, scene) = run_scenario(policy, "layouts", base, s)
    randomising = dataclasses.replace(base, obstacle_layout="random")
    rows, (_, scene_r) = run_scenario(policy, "layouts", randomising, s)
    assert rows == fixed_rows
    lay = draw_layouts(base, s)[0]
    assert np.allclose(np.asarray(scene_r["obstacles_m"]), np.asarray(lay), atol=1e-3)
