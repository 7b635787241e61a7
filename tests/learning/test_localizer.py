"""Every registered localizer learns: a short training on a 16-cell site beats chance (6 %) by a
wide margin."""

import pytest
import torch

from tests.helpers import train_small_localizer as _train
from uwmarl.localization.models import MODELS


@pytest.mark.parametrize("name", sorted(MODELS))
def test_quick_train_beats_chance_by_a_wide_margin(name, make_plan, tmp_path):
    # 16 cells: chance is 6 %; the field makes the cell easy to tell at 10 % noise
    torch.set_num_threads(1)
    m = _train(make_plan(None), name, tmp_path)
    assert m["test/accuracy"] > 0.6, m["test/accuracy"]
    assert m["test/err_mean_median_m"] < 60.0
    for k in ("test/top5_accuracy", "crlb/rmse_m", "inversion/err_median_m",
              "time/latency_b1_ms", "test/crlb_ratio_mean", "inversion/crlb_ratio"):
        assert k in m and m[k] == m[k]  # present and not NaN
