"""Localizer pieces: the fitted input normalisation, the separable head, the Table I CNN kernels."""

import pytest
import torch

from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.models import MODELS, build_model, model_kwargs


@pytest.mark.parametrize("name", sorted(MODELS))
def test_input_norm_is_fitted_and_saved(name):
    cfg = LocalizerConfig(name=name, channels=[4] * 5, hidden=[8], rnn_hidden=8)
    model = build_model(name, input_shape=(3, 1, 8), n_classes=4, grid_shape=(2, 2),
                        **model_kwargs(name, cfg))
    x = torch.randn(100, 3, 1, 8) * torch.tensor([1.0, 10.0, 100.0]).view(1, 3, 1, 1) + 5
    model.norm.fit(x)
    z = model.norm(x)
    torch.testing.assert_close(z.mean(dim=(0, 2, 3)), torch.zeros(3), atol=1e-4, rtol=0)
    torch.testing.assert_close(z.std(dim=(0, 2, 3)), torch.ones(3), atol=1e-3, rtol=0)
    assert "norm.mean" in model.state_dict() and "norm.std" in model.state_dict()


def test_separable_head_factorises_the_softmax():
    from uwmarl.localization.models import SeparableLogits

    head = SeparableLogits(4, (3, 5))  # ny = 3, nx = 5
    z = head(torch.randn(2, 4))
    q = torch.softmax(z, -1).view(2, 3, 5)
    torch.testing.assert_close(q, q.sum(2, keepdim=True) * q.sum(1, keepdim=True))
    ab = head.linear(torch.zeros(1, 4))[0]  # class iy * nx + ix gets a[ix] + b[iy]
    torch.testing.assert_close(head(torch.zeros(1, 4))[0, 2 * 5 + 1], ab[1] + ab[5 + 2])


def test_cnn_kernels_follow_table_1_and_clip_to_the_image():
    cfg = LocalizerConfig()
    model = build_model("cnn", input_shape=(9, 8, 40), n_classes=4, grid_shape=(2, 2),
                        **model_kwargs("cnn", cfg))
    convs = [m for m in model.features if isinstance(m, torch.nn.Conv2d)]
    assert [c.kernel_size for c in convs] == [(4, 4), (4, 4), (4, 8), (4, 8), (2, 8)]
    one_line = build_model("cnn", input_shape=(9, 1, 40), n_classes=4, grid_shape=(2, 2),
                           **model_kwargs("cnn", cfg))
    convs = [m for m in one_line.features if isinstance(m, torch.nn.Conv2d)]
    assert [c.kernel_size for c in convs] == [(1, 4), (1, 4), (1, 8), (1, 8), (1, 8)]
