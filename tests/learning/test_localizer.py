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


def test_dipole_refinement_localizes_a_source_of_unknown_heading_and_moment(make_plan, tmp_path):
    """Heading and moment drawn per sample: the small network finds the cell about half the time;
    the refinement with the moment vector unknown (the plain one is handed the true heading and
    moment) puts the typical sample within a small factor of its bound, corrects most cells,
    and estimates heading and moment. (Samples whose start lies outside eq 15's basin keep the
    RMSE high on this tiny network, so the check is on the median.)"""
    from dataclasses import replace

    from tests.helpers import SMALL_LOCALIZERS
    from uwmarl.localization.experiment import EvalOptions, train_run
    from uwmarl.localization.models import model_kwargs

    torch.set_num_threads(1)
    plan = make_plan(None, heading_range_rad=(-3.14159, 3.14159), moment_range_am=(0.3, 3.0))
    cfg = SMALL_LOCALIZERS["cnn"]
    m = train_run(plan, name="cnn", model_kwargs=model_kwargs("cnn", cfg), epochs=12,
                  batch_size=64, lr=3e-3, adam_eps=1e-8, lr_schedule="cosine", weight_decay=0.0,
                  evaluation=EvalOptions(eval_batch_size=512, n_inversion=0, n_crlb=60,
                                         n_refine=60, refine_dipole=True),
                  seed=0, out_dir=tmp_path, progress=False)  # fmt: skip
    assert m["crlb_dipole/rmse_m"] >= m["refined/crlb_rmse_m"] * (1 - 1e-9)
    assert m["refined_dipole/err_median_m"] < 1.5 * m["crlb_dipole/rmse_m"]
    assert m["refined_dipole/accuracy"] > m["refined/cnn_accuracy"] + 0.2
    assert m["refined_dipole/heading_err_deg_median"] < 5.0
    assert m["refined_dipole/moment_rel_err_median"] < 0.05
    assert replace(EvalOptions(), refine_dipole=True).refine_dipole_iters >= 8


def test_refinement_with_the_seabed_unknown(make_plan, tmp_path):
    """Data over seabeds of 0.5-2 S/m (heading and moment unknown too): the refinement that
    estimates the seabed conductivity (5 nodes over 0.4-2.5 S/m) finds it to a few percent and
    lands closer to the targets than the one that assumes the nominal 1 S/m."""
    from dataclasses import replace

    from tests.helpers import SMALL_LOCALIZERS
    from uwmarl.localization.experiment import EvalOptions, eval_run, train_run
    from uwmarl.localization.models import model_kwargs

    torch.set_num_threads(1)
    plan = make_plan(None, heading_range_rad=(-3.14159, 3.14159), moment_range_am=(0.3, 3.0),
                     seabed_conductivity_range_s_per_m=(0.5, 2.0))  # fmt: skip
    cfg = SMALL_LOCALIZERS["cnn"]
    opts = EvalOptions(eval_batch_size=512, n_inversion=0, n_crlb=0, n_refine=60,
                       refine_dipole=True)  # fmt: skip
    m = train_run(plan, name="cnn", model_kwargs=model_kwargs("cnn", cfg), epochs=12,
                  batch_size=64, lr=3e-3, adam_eps=1e-8, lr_schedule="cosine", weight_decay=0.0,
                  evaluation=replace(opts, refine_seabed_nodes=5), seed=0, out_dir=tmp_path,
                  progress=False)  # fmt: skip
    nominal = eval_run(plan, checkpoint=str(tmp_path / "checkpoints" / "best.pt"), name="cnn",
                       evaluation=opts, progress=False)  # the same network and test split
    assert m["refined_dipole/seabed_log_err_median"] < 0.05
    assert m["refined_dipole/err_median_m"] < 0.5 * nominal["refined_dipole/err_median_m"]
    assert m["refined_dipole/accuracy"] >= nominal["refined_dipole/accuracy"]
