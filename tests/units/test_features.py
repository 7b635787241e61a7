"""Input representations of the field readings: finite images of the documented shape; the
moment is a pure shift of the log-amplitudes."""

import math

import pytest
import torch

from uwmarl.localization.dataset import generate_split
from uwmarl.localization.features import REPRESENTATIONS, make_features


@pytest.mark.parametrize("rep", sorted(REPRESENTATIONS))
def test_representations_are_finite_images(rep, make_plan):
    tiny_plan = make_plan
    plan = tiny_plan(None, representation=rep, n_lines=2, sensors_per_line=4)
    clean = generate_split(plan.spec, split="test", n=20, seed=0, progress=False)
    x = make_features(plan.noisy(clean, "test"), representation=rep, n_lines=2,
                      sensors_per_line=4)
    assert x.shape == (20, REPRESENTATIONS[rep][0], 2, 4) and x.dtype == torch.float32
    assert torch.isfinite(x).all()
    # moment is a pure scale: log-amplitudes shift by ln(m), everything else is unchanged
    if rep == "logamp_phase":
        f = clean["field"].to(torch.complex128)
        y = make_features(2.0 * f, representation=rep, n_lines=2, sensors_per_line=4)
        x0 = make_features(f, representation=rep, n_lines=2, sensors_per_line=4)
        torch.testing.assert_close(y[:, :3] - x0[:, :3], torch.full_like(x0[:, :3], math.log(2)))
        torch.testing.assert_close(y[:, 3:], x0[:, 3:])
