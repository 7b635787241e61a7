"""Several training seeds on the suite: the Welch difference CI, and the per-algorithm groups
and difference rows of ``uwmarl-eval suite=... checkpoints=[...]`` (``seeds_report``)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats

from uwmarl.utils.stats import diff_ci


def test_diff_ci_is_welchs_interval():
    rng = np.random.default_rng(3)
    for na, nb in ((3, 3), (3, 5), (8, 4)):
        a, b = rng.normal(0.9, 0.05, na), rng.normal(0.8, 0.2, nb)
        m, h = diff_ci(a, b)
        lo, hi = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
        assert m == pytest.approx(a.mean() - b.mean(), rel=1e-12)
        assert (m - h, m + h) == pytest.approx((lo, hi), rel=1e-9)
    # hand value: a = (1, 2, 3), b = (2, 4, 6): var/n = 1/3 and 4/3, se = sqrt(5/3),
    # dof = (5/3)^2 / ((1/3)^2 / 2 + (4/3)^2 / 2) = 25/9 / (17/18) = 50/17
    m, h = diff_ci([1, 2, 3], [2, 4, 6])
    assert m == -2.0 and h == pytest.approx(stats.t.ppf(0.975, 50 / 17) * np.sqrt(5 / 3))
    assert diff_ci([0.99] * 3, [0.5] * 3) == (pytest.approx(0.49), 0.0)  # no spread: exact
    with pytest.raises(ValueError, match="2 values"):
        diff_ci([1.0], [1.0, 2.0])


def _fake_suite(monkeypatch, values: dict[str, tuple[str, int, float]]):
    """``seeds_report`` over fake checkpoints: path -> (algorithm label, N, track ratio on
    scenario ``a``; scenario ``b`` gets the ratio / 2)."""
    from uwmarl.rl import suite

    def policy(path, device="cpu", actor="deployed"):
        label, n, _ = values[path]
        return SimpleNamespace(label=label, n_agents=n, path=path)

    def run(pol, base, s, log=None, device="cpu"):
        _, n, v = values[pol.path]
        return [{"scenario": sc, "policy": pol.label, "n_agents": n, "episodes": 24,
                 "track_ratio": v * f, "collisions": None} for sc, f in (("a", 1), ("b", 0.5))], \
            {}, {}  # fmt: skip

    monkeypatch.setattr(suite, "checkpoint_policy_under_test", policy)
    monkeypatch.setattr(suite, "run_suite", run)
    return suite


def test_seeds_report_groups_by_algorithm_and_adds_difference_rows(tmp_path, monkeypatch):
    values = {"m0": ("masac", 2, 0.98), "i0": ("isac", 2, 0.90), "m1": ("masac", 2, 0.96),
              "i1": ("isac", 2, 0.80), "m2": ("masac", 2, 0.97), "s0": ("sac", 1, 0.5)}
    suite = _fake_suite(monkeypatch, values)
    table = suite.seeds_report(list(values), None, None, tmp_path, log=lambda *_: None)
    data = json.loads((tmp_path / suite.ROWS).read_text())
    assert data["checkpoints"] == list(values)
    labels = [r["policy"] for r in data["rows"]]
    # per scenario: each group's seeds (#i = its place in checkpoints) and mean, then masac - isac
    # (sac has one seed: no difference row); the groups are never pooled
    block = ["masac #0", "masac #2", "masac #4", "masac, 3 seeds", "isac #1", "isac #3",
             "isac, 2 seeds", "sac #5", "sac, 1 seed", "masac − isac"]
    assert labels == block * 2
    rows = {(r["scenario"], r["policy"]): r for r in data["rows"]}
    m = rows["a", "masac, 3 seeds"]
    assert m["track_ratio"] == pytest.approx(0.97) and m["seeds"] == 3 and m["episodes"] == 72
    assert rows["a", "isac, 2 seeds"]["track_ratio"] == pytest.approx(0.85)
    d = rows["a", "masac − isac"]
    want = diff_ci([0.98, 0.96, 0.97], [0.90, 0.80])
    assert (d["track_ratio"], d["track_ratio_ci95"]) == pytest.approx(want)
    assert d["n_agents"] == 2 and d["seeds"] == 5 and d["collisions"] is None
    assert rows["b", "masac − isac"]["track_ratio"] == pytest.approx(want[0] / 2)
    assert "| a | masac − isac | 2 | 120 | 0.120 ± " in table
    # a single algorithm keeps the one-group layout
    suite.seeds_report(["m0", "m1"], None, None, tmp_path, log=lambda *_: None)
    labels = [r["policy"] for r in json.loads((tmp_path / suite.ROWS).read_text())["rows"]]
    assert labels == ["masac #0", "masac #1", "masac, 2 seeds"] * 2


def test_difference_between_team_sizes_names_both(tmp_path, monkeypatch):
    values = {"m0": ("masac", 2, 0.9), "m1": ("masac", 2, 0.8), "s0": ("sac", 1, 0.7),
              "s1": ("sac", 1, 0.6)}
    suite = _fake_suite(monkeypatch, values)
    suite.seeds_report(list(values), None, None, tmp_path, log=lambda *_: None)
    rows = json.loads((tmp_path / suite.ROWS).read_text())["rows"]
    d = next(r for r in rows if r["policy"] == "masac − sac")
    assert d["n_agents"] == "2 vs 1" and d["track_ratio"] == pytest.approx(0.2)
