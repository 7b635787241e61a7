"""The separable head's factored loss is the cell softmax cross-entropy: the same value, the same
hits and the same gradients as the full (N, nx ny) logits (float64 to 1e-10, float32 to 1e-5),
and training with it refuses a dense head."""

from __future__ import annotations

import pytest
import torch

from uwmarl.localization.models import SeparableLogits
from uwmarl.localization.train import full_objective


@pytest.mark.parametrize("dtype, tol", [(torch.float64, 1e-10), (torch.float32, 1e-5)])
def test_factored_loss_equals_the_full_softmax(dtype, tol):
    torch.manual_seed(0)
    head = SeparableLogits(16, (7, 5)).to(dtype)  # ny = 7 rows, nx = 5 columns
    h = torch.randn(512, 16, dtype=dtype)
    labels = torch.randint(0, 35, (512,))  # ~15 hits of a random head: both kinds occur
    full_loss, full_hits = full_objective(head(h), labels)
    (grad_full,) = torch.autograd.grad(full_loss, head.linear.weight)
    with head.factored_outputs():
        ab = head(h)
    assert ab.shape == (512, 12) and head(h).shape == (512, 35)  # full logits again
    loss, hits = head.loss_and_hits(ab, labels)
    (grad,) = torch.autograd.grad(loss, head.linear.weight)
    assert torch.allclose(loss, full_loss, rtol=tol, atol=0)
    assert torch.equal(hits, full_hits) and 0 < int(hits.sum()) < 512
    assert torch.allclose(grad, grad_full, rtol=tol, atol=tol * grad_full.abs().max())


def test_factored_loss_needs_a_separable_head(tmp_path, make_plan):
    from uwmarl.localization.config import LocalizerConfig
    from uwmarl.localization.experiment import EvalOptions, train_run
    from uwmarl.localization.models import model_kwargs
    from uwmarl.utils import ConfigError

    loc = LocalizerConfig(head="dense", channels=[8] * 5, hidden=[32])
    with pytest.raises(ConfigError, match="factored_loss=true needs the separable"):
        train_run(make_plan(None, n_train=64, n_val=32, n_test=32), name="cnn",
                  model_kwargs=model_kwargs("cnn", loc), factored_loss=True, epochs=1,
                  batch_size=32, lr=1e-3, adam_eps=1e-8, lr_schedule="constant",
                  weight_decay=0.0, evaluation=EvalOptions(eval_batch_size=64, n_inversion=0,
                                                           n_crlb=0),
                  seed=0, out_dir=tmp_path, progress=False)  # fmt: skip


def test_training_on_the_factored_loss_leaves_a_full_logit_model(tmp_path, make_plan):
    from uwmarl.localization.config import LocalizerConfig
    from uwmarl.localization.experiment import EvalOptions, train_run
    from uwmarl.localization.models import model_kwargs

    loc = LocalizerConfig(channels=[8] * 5, hidden=[32])
    plan = make_plan(None, n_train=64, n_val=32, n_test=32)
    m = train_run(plan, name="cnn", model_kwargs=model_kwargs("cnn", loc), factored_loss=True,
                  epochs=1, batch_size=32, lr=1e-3, adam_eps=1e-8, lr_schedule="constant",
                  weight_decay=0.0, seed=0, out_dir=tmp_path, progress=False,
                  evaluation=EvalOptions(eval_batch_size=64, n_inversion=0, n_crlb=0))  # fmt: skip
    assert 0.0 <= m["test/accuracy"] <= 1.0 and m["test/n"] == 32
