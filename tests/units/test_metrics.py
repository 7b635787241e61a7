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
