"""Episode-metric summaries: the 95 % confidence half-widths of ``uwmarl-eval``'s metrics.json."""

import math

import pytest

from uwmarl.rl.metrics import ci95, summarise


def test_ci95_is_the_student_t_half_width_over_episodes():
    rows = [{"track_ratio": v, "time_to_contact_s": t}
            for v, t in zip([1.0, 2.0, 3.0, 4.0], [1.0, math.nan, 3.0, 5.0])]  # fmt: skip
    out = ci95(rows)
    # n = 4: t(0.975, 3) = 3.18245, sd = sqrt(5/3), half = t sd / 2
    assert out["track_ratio_ci95"] == pytest.approx(3.18245 * math.sqrt(5 / 3) / 2, rel=1e-5)
    # NaN episodes are left out, as in summarise: n = 3, sd = 2, t(0.975, 2) = 4.30265
    assert out["time_to_contact_s_ci95"] == pytest.approx(4.30265 * 2 / math.sqrt(3), rel=1e-5)
    assert summarise(rows)["time_to_contact_s"] == pytest.approx(3.0)


def test_ci95_of_identical_or_single_episodes():
    same = [{"track_ratio": 0.99}] * 24  # a deterministic scenario: no spread, exactly 0
    assert ci95(same)["track_ratio_ci95"] == 0.0
    assert math.isnan(ci95([{"track_ratio": 0.5}])["track_ratio_ci95"])
    assert ci95([]) == {}


def test_contacts_are_split_by_kind_and_exits_counted_apart():
    """Three one-step episodes of 2 AUVs (hull radius 0.5 m): an obstacle contact (0.4 m from a
    surface), a team-mate contact (hulls 0.9 m apart) and a termination with neither (a site
    exit); each is one contact of its kind, the exit is not a contact."""
    import torch
    from tensordict import TensorDict

    from uwmarl.rl.metrics import EpisodeStats

    b, n = 3, 2
    obstacle = torch.tensor([[0.4, 5.0], [5.0, 5.0], [5.0, 5.0]])
    mate = torch.tensor([[3.0, 3.0], [0.9, 0.9], [3.0, 3.0]])
    nxt = TensorDict({
        "agents": TensorDict({
            "reward": torch.zeros(b, n, 1),
            "info": TensorDict({"dist_target": torch.full((b, n, 1), 9.0),
                                "min_dist_obstacle": obstacle[..., None],
                                "min_dist_teammate": mate[..., None]}, batch_size=(b, n)),
        }, batch_size=(b, n)),
        "info": TensorDict({"lambda2": torch.ones(b, 1), "captures": torch.zeros(b, 1)},
                           batch_size=(b,)),
        "terminated": torch.ones(b, 1, dtype=torch.bool),
        "done": torch.ones(b, 1, dtype=torch.bool),
    }, batch_size=(b,))  # fmt: skip
    stats = EpisodeStats(b, n, target_distance_m=2.5, radius_m=0.5, dt_s=0.2)
    stats.step(TensorDict({"next": nxt}, batch_size=(b,)))
    got = [(r["collisions"], r["obstacle_contacts"], r["mate_contacts"], r["exits"])
           for r in stats.rows]  # fmt: skip
    assert got == [(1.0, 1.0, 0.0, 0.0), (1.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0)]
