"""Bad input is one line, ``error: <key>...``, exit status 2, before any work: the reference list.

Each case is (command root, argv, text the one-line message must contain). They run in-process
through the entry points' own check (:func:`uwmarl.cli._hydra.precheck`, the composition and
schema validation every command runs before any work); a few run as real subprocesses to prove
the wiring (exit 2, one line on stderr, no traceback).
"""

from __future__ import annotations

import subprocess
import sys

import pytest

import uwmarl.cli.pipeline  # noqa: F401 - registers the pipeline schema
from uwmarl.cli._hydra import CONF_DIR, precheck, sweep_combinations

T, E, L, P, F, FI, S = ("uwmarl_train", "uwmarl_eval", "uwmarl_localize", "uwmarl_pipeline",
                        "config", "uwmarl_train_figures", "uwmarl_select")  # fmt: skip
CASES = [
    # device (every command)
    (T, ["device=gpu"], "device=gpu: must be cpu, cuda, cuda:N or auto"),
    (E, ["device=gpu"], "device=gpu"),
    (S, ["device=gpu"], "device=gpu"),
    (S, ["eval.seeds=0"], "eval.seeds=0"),
    (L, ["device=cuda:x"], "device=cuda:x"),
    (P, ["device=gpu"], "device=gpu"),
    (F, ["device=tpu"], "device=tpu"),
    # algorithm (uwmarl-train)
    (T, ["algorithm.batch_size=0"], "algorithm.batch_size=0: must be >= 1"),
    (T, ["algorithm.hidden=0"], "algorithm.hidden=0"),
    (T, ["algorithm.depth=0"], "algorithm.depth=0"),
    (T, ["algorithm.lr=-1e-3"], "algorithm.lr=-0.001: must be > 0"),
    (T, ["algorithm.lr=0"], "algorithm.lr=0"),
    (T, ["algorithm.tau=2"], "algorithm.tau=2"),
    (T, ["algorithm.tau=0"], "algorithm.tau=0"),
    (T, ["algorithm.alpha=-1"], "algorithm.alpha=-1"),
    (T, ["algorithm.gamma=1.5"], "algorithm.gamma=1.5"),
    (T, ["algorithm.gamma=nan"], "algorithm.gamma=nan: must be a finite number"),
    (T, ["algorithm.gamma=inf"], "algorithm.gamma=inf"),
    (T, ["algorithm.buffer_size=0"], "algorithm.buffer_size=0"),
    (T, ["algorithm.updates_per_frame=-1"], "algorithm.updates_per_frame=-1"),
    (T, ["algorithm.warmup_frames=-5"], "algorithm.warmup_frames=-5"),
    (T, ["algorithm.grad_clip=0"], "algorithm.grad_clip=0"),
    (T, ["algorithm.reward_scale=0"], "algorithm.reward_scale=0"),
    (T, ["algorithm.n_agents=0"], "algorithm.n_agents=0"),
    (T, ["algorithm.n_agents=9"], "algorithm.n_agents=9"),
    (T, ["algorithm=ppo", "algorithm.gae_lambda=2"], "algorithm.gae_lambda=2"),
    (T, ["algorithm=ppo", "algorithm.ppo_epochs=0"], "algorithm.ppo_epochs=0"),
    (T, ["algorithm=ppo", "algorithm.clip_epsilon=-0.1"], "algorithm.clip_epsilon=-0.1"),
    (T, ["algorithm.lr=abc"], "algorithm.lr=abc"),
    (T, ["algorithm.matmul_precision=low"], "algorithm.matmul_precision='low': must be one of"),
    (P, ["algorithm.matmul_precision=bf16"], "algorithm.matmul_precision='bf16'"),
    (T, ["algorithm.loss_function=l1"], "algorithm.loss_function='l1': use l2 or smooth_l1"),
    (T, ["algorithm.batch_size=1.5"], "algorithm.batch_size=1.5"),
    (T, ["algorithm.foo=1"], "algorithm.foo"),
    (T, ["algorithm=nope"], "algorithm/nope"),
    # train / eval
    (T, ["train.threads=0"], "train.threads=0"),
    (T, ["train.num_envs=0"], "train.num_envs=0"),
    (T, ["train.epochs=0"], "train.epochs=0"),
    (T, ["train.steps_per_epoch=0"], "train.steps_per_epoch=0"),
    (T, ["train.steps_per_batch=-1"], "train.steps_per_batch=-1"),
    (T, ["train.eval_every=-1"], "train.eval_every=-1"),
    (T, ["train.eval_seeds=0"], "train.eval_seeds=0"),
    (T, ["algorithm.actor_ema=0"], "algorithm.actor_ema=0"),
    (T, ["train.select=best"], "train.select='best'"),
    (T, ["train.select=track", "train.eval_every=0"], "train.select=track"),
    (T, ["train.figure_every=-2"], "train.figure_every=-2"),
    (T, ["train.warmup_noise=-0.1"], "train.warmup_noise=-0.1"),
    (T, ["train=nope"], "train/nope"),
    (E, ["eval.max_steps=-5"], "eval.max_steps=-5"),
    (E, ["eval.episodes=0"], "eval.episodes=0"),
    (E, ["eval.seeds=0"], "eval.seeds=0"),
    (E, ["eval.seed=-1"], "eval.seed=-1"),
    # suite
    (E, ["suite=nope"], "suite/nope"),
    (E, ["suite=default", "suite.episodes=1"], "suite.episodes=1"),
    (E, ["suite=default", "suite.scenarios=[table1,moon]"], "'moon'"),
    (E, ["suite=default", "suite.n_layouts=0"], "suite.n_layouts=0"),
    (E, ["suite=default", "suite.evasive_speed_mps=-1"], "suite.evasive_speed_mps=-1"),
    (E, ["suite=default", "suite.force_noise_std=[1,-1,0]"], "suite.force_noise_std[1]=-1"),
    (E, ["suite=default", "suite.current_mps=[nan,0]"], "suite.current_mps[0]=nan"),
    # env
    (T, ["env.n_agents=0"], "env.n_agents"),
    (T, ["env.max_steps=0"], "env.max_steps"),
    (T, ["env.site_m=[1,0,0,1]"], "env.site_m"),
    (T, ["env.obstacle_radius_m=-1"], "env.obstacle_radius_m"),
    (T, ["env.safe_distance_m=0"], "env.safe_distance_m"),
    (T, ["env.target.speed_mps=5"], "env.target.speed_mps"),
    (T, ["env.target.motion=teleport"], "env.target.motion"),
    (T, ["env.reward.variant=nope"], "env.reward.variant"),
    (T, ["env.reward.exploration_mode=nope"], "env.reward.exploration_mode"),
    (T, ["env.auv.dt_s=0"], "env.auv.dt_s"),
    (T, ["env.auv.mass_kg=-3"], "env.auv.mass_kg"),
    (T, ["env.auv.current_mps=[nan,0]"], "env.auv.current_mps[0]=nan"),
    (T, ["env.auv_starts_m=[[0.0,0.0],[0.2,0.0]]"], "env.auv_starts_m[1]"),
    (T, ["env.capture_hold_steps=0"], "env.capture_hold_steps"),
    (T, ["env.obs_near_m=-1"], "env.obs_near_m"),
    (T, ["env.nonfinite_action=ignore"], "env.nonfinite_action"),
    (T, ["env.action_mode=nope"], "env.action_mode"),
    (T, ["env.source.kind=oracle"], "env.source.kind"),
    (T, ["env=nope"], "env/nope"),
    # physics / data / localizer (uwmarl-localize, uwmarl-field)
    (L, ["physics.freq_hz=0"], "physics.freq_hz=0"),
    (L, ["physics.moment_am=-1"], "physics.moment_am=-1"),
    (L, ["physics.conductivity_s_per_m=[1e-8,-3,1]"], "physics.conductivity_s_per_m[1]=-3"),
    (L, ["physics.source_depth_m=nan"], "physics.source_depth_m=nan"),
    (L, ["physics=nope"], "physics/nope"),
    (L, ["data.n_train=0"], "data.n_train=0"),
    (L, ["data.noise_eta=-0.1"], "data.noise_eta=-0.1"),
    (L, ["data.cell_m=0"], "data.cell_m=0"),
    (L, ["data.n_lines=0"], "data.n_lines=0"),
    (L, ["data.moment_range_am=[0,2]"], "data.moment_range_am[0]=0"),
    (L, ["localizer.epochs=0"], "localizer.epochs=0"),
    (L, ["localizer.lr=-1"], "localizer.lr=-1"),
    (L, ["localizer.batch_size=0"], "localizer.batch_size=0"),
    (L, ["localizer.kernels=[4,0]"], "localizer.kernels[1]=0"),
    (L, ["localizer.num_threads=-1"], "localizer.num_threads=-1"),
    (L, ["localizer.factored_loss=true", "localizer.head=dense"], "localizer.factored_loss"),
    (L, ["localizer.refine_dipole=true", "localizer.refine_seabed_nodes=2"],
     "localizer.refine_seabed_nodes=2"),
    (L, ["localizer.refine_seabed_nodes=5"], "localizer.refine_seabed_nodes needs"),
    (L, ["localizer.refine_dipole=true", "localizer.refine_water_depth_nodes=3",
         "localizer.refine_water_depth_range_m=[0,50]"], "localizer.refine_water_depth_range_m"),
    (L, ["localizer.refine_dipole=true", "localizer.refine_source_depth_nodes=3",
         "localizer.refine_source_depths=[3,5]"], "localizer.refine_source_depth_nodes and"),
    (L, ["localizer.refine_dipole=true", "localizer.refine_seabed_nodes=5",
         "localizer.refine_seabed_range_s_per_m=[2,1]"], "localizer.refine_seabed_range_s_per_m"),
    (L, ["localizer=nope"], "localizer/nope"),
    (F, ["field.n_sources=1"], "field.n_sources=1"),
    (L, ["+experiment=nope"], "experiment/nope"),
    # pipeline
    (P, ["pipeline.refresh_every=0"], "pipeline.refresh_every=0"),
    (P, ["pipeline.localizer_epochs=0"], "pipeline.localizer_epochs=0"),
    (P, ["pipeline.threads=0"], "pipeline.threads=0"),
    (P, ["pipeline.suite_episodes=1"], "pipeline.suite_episodes=1"),
    (P, ["pipeline_eval_env.max_steps=0"], "max_steps"),
    # override syntax and sweeps (every combination is checked before any job starts)
    (T, ["env.obstacles_m=[[0,0"], "no viable alternative"),
    (T, ["seed=0,1"], "Ambiguous value"),
    (T, ["-m", "algorithm=masac,nope"], "algorithm/nope"),
    (T, ["-m", "seed=0,1", "algorithm.lr=1e-3,-1"], "algorithm.lr=-1"),
    (FI, ["last_epochs=abc", "foo=1"], "foo"),
]


def test_table_has_at_least_sixty_cases():
    assert len(CASES) >= 60


@pytest.mark.parametrize("root, argv, expect", CASES, ids=[" ".join(c[1]) for c in CASES])
def test_bad_input_is_one_line_naming_the_key(root, argv, expect):
    msg = precheck(root, ["profile=quick", *argv])
    assert msg is not None, argv
    assert "\n" not in msg and expect in msg, msg


def test_good_input_passes():
    for root in (T, E, L, P, FI):
        assert precheck(root, ["profile=quick"]) is None
    assert precheck(T, ["-m", "profile=quick", "seed=0,1", "algorithm=masac,sac"]) is None


def test_a_sweep_declared_by_a_config_is_checked_job_by_job(tmp_path):
    """``+experiment=...`` sweeps come from the config (``hydra.sweeper.params``): each of its jobs
    is composed and validated too, in Hydra's job order (the command line wins for a key)."""
    from hydra import initialize_config_dir

    exp = tmp_path / "experiment"
    exp.mkdir()
    (exp / "badsweep.yaml").write_text(
        "# @package _global_\nhydra:\n  sweeper:\n    params:\n      data.noise_eta: 0.1,-1\n")
    extra = [f"hydra.searchpath=[file://{tmp_path}]"]
    assert "data.noise_eta=-1" in precheck(L, ["-m", "+experiment=badsweep", *extra])
    assert precheck(L, ["-m", "+experiment=badsweep", "data.noise_eta=0.2", *extra]) is None
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        assert [j[0] for j in sweep_combinations(L, ["-m", "+experiment=fig3"])] == [
            "localizer=cnn", "localizer=elman", "localizer=bp"]
        assert sweep_combinations(L, ["-m", "+experiment=fig3", "localizer=bp"]) == [
            ["localizer=bp", "+experiment=fig3"]]
        jobs = sweep_combinations(T, ["-m", "algorithm=masac,isac,sac,ppo", "seed=0,1,2"])
        assert len(jobs) == 12 and jobs[6] == ["algorithm=sac", "seed=0"]
        assert sweep_combinations(T, ["seed=0,1"]) == [["seed=0,1"]]  # no -m: one job


@pytest.mark.parametrize("module, argv, expect", [
    ("uwmarl.cli.train", ["algorithm.batch_size=0"], "algorithm.batch_size=0"),
    ("uwmarl.cli.eval", ["suite=nope"], "suite/nope"),
    ("uwmarl.cli.localize", ["physics.freq_hz=0"], "physics.freq_hz=0"),
    ("uwmarl.cli.train", ["-m", "algorithm=masac,nope"], "algorithm/nope"),
])  # fmt: skip
def test_entry_points_exit_2_with_one_line(tmp_path, module, argv, expect):
    res = subprocess.run([sys.executable, "-m", module, "profile=quick", *argv], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert lines[0].startswith("error: ") and expect in lines[0]
    assert not (tmp_path / "outputs").exists()  # nothing was started
