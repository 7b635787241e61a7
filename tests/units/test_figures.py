"""Figs 6-7 statistics on synthetic histories with known answers."""

import numpy as np
import pytest

from uwmarl.rl.figures import convergence_epochs, last_epochs


def _runs(curves):
    return {"masac": [[{"epoch": i + 1, "train/team_reward": float(v),
                        "train/agent_reward": float(v) / 2} for i, v in enumerate(c)]
                      for c in curves]}  # fmt: skip


def test_convergence_epoch_of_a_ramp():
    # 0 for 10 epochs, then +10 per epoch up to 100 at epoch 20, flat after: 90 % of the way is 90,
    # reached by the 5-epoch moving average at epoch 22 (mean of 70, 80, 90, 100, 100 = 88 at 21,
    # of 80, 90, 100, 100, 100 = 94 at 22)
    ramp = [0] * 10 + list(range(10, 101, 10)) + [100] * 20
    out = convergence_epochs(_runs([ramp, ramp]))["masac"]
    assert out["epochs"] == [22, 22] and out["ci"] == 0
    # a flat curve is already at its final level: the first full 5-epoch window
    assert convergence_epochs(_runs([[0] * 20]))["masac"]["epochs"] == [5]
    # a seed that never gets there (a diverged, NaN curve) reports the run length
    out = convergence_epochs(_runs([ramp, [float("nan")] * 40]))["masac"]
    assert out["epochs"] == [22, 40]


def test_last_epochs_mean_and_variance():
    rng = np.random.default_rng(0)
    curves = [rng.normal(5.0, 2.0, 60) for _ in range(3)]
    s = last_epochs(_runs(curves), last=50)["masac"]
    want = np.mean([c[-50:].mean() for c in curves])
    assert s["mean"] == pytest.approx(want) and s["epochs"] == 50
    assert s["var"] == pytest.approx(np.mean([c[-50:].var(ddof=1) for c in curves]))
    per_auv = last_epochs(_runs(curves), last=50, key="train/agent_reward")["masac"]
    assert per_auv["mean"] == pytest.approx(want / 2)


def test_last_epochs_differences_against_the_first_algorithm():
    from uwmarl.rl.figures import last_epochs_differences
    from uwmarl.utils.stats import diff_ci

    rng = np.random.default_rng(1)
    masac = [rng.normal(5.0, 1.0, 60) for _ in range(3)]
    isac = [rng.normal(4.0, 1.0, 60) for _ in range(2)]
    runs = {**_runs(masac), "isac": _runs(isac)["masac"], "sac": _runs(isac[:1])["masac"]}
    out = last_epochs_differences(runs, last=50)
    want = diff_ci([c[-50:].mean() for c in masac], [c[-50:].mean() for c in isac])
    assert out["isac"]["vs"] == "masac" and (out["isac"]["diff"], out["isac"]["ci"]) == \
        pytest.approx(want)
    assert "sac" not in out  # one seed: no interval
    per_auv = last_epochs_differences(runs, last=50, key="train/agent_reward")
    assert per_auv["isac"]["diff"] == pytest.approx(want[0] / 2)


def test_wall_time_figure_has_a_panel_per_logged_key():
    from uwmarl.rl.figures import eval_vs_wall_time

    row = {"time/collect_s": 1.0, "time/learn_s": 2.0, "eval/track_ratio": 0.5,
           "eval/collisions": 0.1}
    plain = {"masac": [[{"epoch": 1, **row}, {"epoch": 2, **row}]]}
    assert len(eval_vs_wall_time(plain).axes) == 2
    selected = {"masac": [[{"epoch": 1, **row, "select/score": 0.4}]]}
    assert len(eval_vs_wall_time(selected).axes) == 3


def _write_run(folder, algorithm, n_epochs):
    import json

    folder.mkdir(parents=True)
    (folder / "run.json").write_text(json.dumps({"algorithm": algorithm}))
    (folder / "history.json").write_text(json.dumps(
        [{"epoch": i + 1, "train/team_reward": float(i)} for i in range(n_epochs)]))


def test_load_runs_cuts_every_run_to_one_budget(tmp_path):
    from uwmarl.rl.figures import load_runs
    from uwmarl.utils import ConfigError

    _write_run(tmp_path / "masac_s0", "masac", 200)  # trained on beyond the budget
    _write_run(tmp_path / "sac_s0", "sac", 150)
    whole = load_runs(tmp_path)
    assert (len(whole["masac"][0]), len(whole["sac"][0])) == (200, 150)
    cut = load_runs(tmp_path, epochs=150)
    assert [len(h) for h in cut["masac"] + cut["sac"]] == [150, 150]
    assert cut["masac"][0][-1]["epoch"] == 150  # the first 150 epochs, not the last
    # Fig 7's window then ends at epoch 150 for both: the mean of epochs 101-150 is 124.5
    assert last_epochs(cut, last=50)["masac"]["mean"] == pytest.approx(124.5)
    with pytest.raises(ConfigError, match=r"epochs=160: the run .*sac_s0 has 150 epochs"):
        load_runs(tmp_path, epochs=160)
