"""``uwmarl-pipeline`` end to end on the quick profile: localize, track, fuse."""

import json
import subprocess
import sys

import pytest


def _run(tmp_path, *overrides):
    return subprocess.run(
        [sys.executable, "-m", "uwmarl.cli.pipeline", "profile=quick", "eval.seeds=1",
         f"hydra.run.dir={tmp_path}", *overrides],
        capture_output=True, text=True, timeout=400,
    )


def test_pipeline_quick_writes_fused_metrics(tmp_path):
    res = _run(tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == str(tmp_path)
    m = json.loads((tmp_path / "metrics.json").read_text())
    for prefix in ("fused", "truth", "heuristic_fused", "heuristic_truth"):
        for scenario in ("table1", "table1_disturbed", "random_starts", "evasive", "layouts"):
            assert 0.0 <= m[f"{prefix}/{scenario}/track_ratio"] <= 1.0
            assert m[f"{prefix}/{scenario}/episodes"] == 2
    assert "localizer/test/accuracy" in m
    assert (tmp_path / "localizer" / "checkpoints" / "best.pt").is_file()
    # each stage's wall time, and the whole run (the stages back to back)
    stages = [m[f"time/{k}_s"] for k in ("localizer", "policy", "fuse")]
    assert all(t > 0 for t in stages) and m["time/total_s"] == pytest.approx(sum(stages))
    assert "wall time: localizer" in res.stdout + res.stderr
    # the policy stage is a full training run folder: it can be watched and resumed
    pol = tmp_path / "policy"
    for f in ("checkpoint.pt", "run.json", "history.json", "metrics.json"):
        assert (pol / f).is_file(), f
    assert list((pol / "tb").rglob("events.out.tfevents*"))
    # make run's default: fixes extrapolated between refreshes (pipeline.predict)
    assert "| table1 | masac (localizer, refresh 1, constant velocity) |" in (
        tmp_path / "suite.md").read_text()
    assert "fused_r10/table1/track_ratio" in m and m["train_source"] == "localizer"
    assert m["predict"] == "constant_velocity"
    assert (tmp_path / "trajectory.png").stat().st_size > 1000
    from uwmarl.envs.render import load_episode

    episode, scene, meta = load_episode(tmp_path / "trajectory.npz")  # Fig 8, redrawable
    assert meta["dt_s"] > 0 and "Fig 8" in meta["title"] and len(episode["estimate"]) > 1
    # reuse both checkpoints: no training, same fused evaluation
    again = tmp_path / "again"
    res2 = _run(again, f"pipeline.localizer_checkpoint={m['localizer_checkpoint']}",
                f"pipeline.policy_checkpoint={m['policy_checkpoint']}")
    assert res2.returncode == 0, res2.stderr[-2000:]
    m2 = json.loads((again / "metrics.json").read_text())
    assert m2["fused/table1/track_ratio"] == pytest.approx(m["fused/table1/track_ratio"])
    assert not (again / "policy").exists()
    assert m2["time/policy_s"] < m["time/policy_s"]  # reused: loading only


def test_pipeline_trains_on_the_true_position_on_request(tmp_path):
    res = _run(tmp_path, "pipeline.train_source=truth", "pipeline.extra_refresh=[]")
    assert res.returncode == 0, res.stderr[-2000:]
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["train_source"] == "truth" and "fused_r10/table1/track_ratio" not in m
    import torch

    ckpt = torch.load(tmp_path / "policy" / "checkpoint.pt", weights_only=False)
    assert ckpt["env"]["source"]["kind"] != "localizer"


def test_pipeline_site_mismatch_is_one_line(tmp_path):
    res = _run(tmp_path, "data=survey4km", "physics=sea50m")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "data.site_m" in lines[0]


def test_pipeline_trains_with_the_localizer_in_the_loop(tmp_path):
    # Algorithm 1 as written (the default): the policy trains on the localizer's estimate (every
    # 10 steps) and is evaluated at refresh 1 and 5; with checkpoint selection the fused
    # evaluation uses the selected checkpoint; extrapolated fixes (pipeline.predict) in training
    # and in every fused evaluation
    res = _run(tmp_path, "pipeline.extra_refresh=[5]", "train.select=safe_track",
               "pipeline.predict=constant_velocity")
    assert res.returncode == 0, res.stderr[-2000:]
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["train_source"] == "localizer" and m["train_refresh_every"] == 10
    assert m["policy_checkpoint"] == str(tmp_path / "policy" / "best.pt")
    for prefix in ("fused", "fused_r5", "heuristic_fused_r5", "truth"):
        assert 0.0 <= m[f"{prefix}/table1/track_ratio"] <= 1.0
    import torch

    ckpt = torch.load(tmp_path / "policy" / "checkpoint.pt", weights_only=False)
    src = ckpt["env"]["source"]
    assert src["kind"] == "localizer" and src["localizer"]["refresh_every"] == 10
    assert src["localizer"]["checkpoint"] == m["localizer_checkpoint"]
    assert src["localizer"]["predict"] == m["predict"] == "constant_velocity"
    table = (tmp_path / "suite.md").read_text()
    assert "| table1 | masac (localizer, refresh 5, constant velocity) |" in table
    assert "| table1 | heuristic (localizer, refresh 1, constant velocity) |" in table


@pytest.mark.parametrize(("override", "key"), [
    ("pipeline.train_source=oracle", "pipeline.train_source"),
    ("pipeline.extra_refresh=[5,0]", "pipeline.extra_refresh[1]"),
    ("pipeline.extra_refresh=[5,5]", "pipeline.extra_refresh"),
    ("pipeline.train_refresh_every=0", "pipeline.train_refresh_every"),
    ("pipeline.predict=kalman", "pipeline.predict"),
])
def test_pipeline_bad_fusion_settings_are_one_line(tmp_path, override, key):
    res = _run(tmp_path, override)
    assert res.returncode == 2, res.stderr[-2000:]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0]


@pytest.mark.slow
def test_pipeline_continues_an_interrupted_policy_stage(tmp_path):
    """A pipeline stopped after its first policy epoch, continued with ``pipeline.policy_resume``,
    trains the same policy as an uninterrupted two-epoch pipeline (same history, same fused
    table), reusing the first run's localizer."""
    short, cont, straight = tmp_path / "short", tmp_path / "cont", tmp_path / "straight"
    res = _run(short, "train.epochs=1", "pipeline.extra_refresh=[]")
    assert res.returncode == 0, res.stderr[-2000:]
    loc = json.loads((short / "metrics.json").read_text())["localizer_checkpoint"]
    reuse = (f"pipeline.localizer_checkpoint={loc}", "pipeline.extra_refresh=[]", "train.epochs=2")
    res = _run(cont, f"pipeline.policy_resume={short / 'policy' / 'checkpoint.pt'}", *reuse)
    assert res.returncode == 0, res.stderr[-2000:]
    res = _run(straight, *reuse)
    assert res.returncode == 0, res.stderr[-2000:]
    h_short, h_cont, h_straight = (json.loads((d / "policy" / "history.json").read_text())
                                   for d in (short, cont, straight))  # fmt: skip
    assert len(h_cont) == len(h_straight) == 2 and h_cont[0] == h_short[0]
    # wall-clock columns differ between any two runs; the interrupted run also evaluated (and
    # selected) after its last epoch, epoch 1, where the straight run only trained
    for a, b, drop in zip(h_cont, h_straight, (("time/", "eval/", "select/"), ("time/",))):
        assert {k: v for k, v in a.items() if not k.startswith(drop)} == {
            k: v for k, v in b.items() if not k.startswith(drop)}
    m_cont, m_straight = (json.loads((d / "metrics.json").read_text()) for d in (cont, straight))
    assert m_cont["fused/table1/track_ratio"] == m_straight["fused/table1/track_ratio"]
    key = "fused/random_starts/team_reward"
    assert m_cont[key] == m_straight[key]


def test_pipeline_reuse_and_resume_of_the_policy_exclude_each_other(tmp_path):
    res = _run(tmp_path, "pipeline.policy_checkpoint=a.pt", "pipeline.policy_resume=b.pt")
    assert res.returncode == 2, res.stderr[-2000:]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "pipeline.policy_resume" in lines[0]


def test_policy_resume_continues_the_policy_run(tmp_path, monkeypatch):
    """``pipeline.policy_resume`` reaches the policy stage's training run as its ``resume``
    (the end-to-end equality with an uninterrupted pipeline is the slow test above)."""
    from types import SimpleNamespace

    import uwmarl.rl.train as train_mod
    from uwmarl.fusion.config import PipelineConfig
    from uwmarl.fusion.pipeline import train_policy

    seen = []
    monkeypatch.setattr(train_mod, "train_run", lambda *a, **kw: seen.append(kw["resume"]))
    for resume in (None, str(tmp_path / "policy" / "checkpoint.pt")):
        pipe = PipelineConfig(policy_resume=resume)
        train_policy(pipe, None, None, SimpleNamespace(select=None, average_from=None), None,
                     seed=0, out=tmp_path / "p")  # fmt: skip
    assert seen == [None, str(tmp_path / "policy" / "checkpoint.pt")]
