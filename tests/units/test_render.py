"""Rendering: PNG, GIF and TensorBoard figure of an episode."""

from __future__ import annotations

import torch
from PIL import Image

from tests.helpers import make
from uwmarl.envs import HeuristicTracker
from uwmarl.envs.render import episode_from_rollout, render_episode


class FakeWriter:
    def __init__(self) -> None:
        self.calls = []

    def add_figure(self, tag, figure, global_step=None):
        self.calls.append((tag, figure, global_step))


def test_episode_extraction_stops_at_done():
    env = make(num_envs=2, max_steps=20)
    td = env.rollout(20, HeuristicTracker(env))
    ep = episode_from_rollout(td, env_index=1)
    assert ep["pose"].shape == (21, 2, 3) and ep["target"].shape == (21, 2)
    assert ep["pose"][0, :, :2].tolist() == env.config.auv_starts_m[:2]


def test_render_png_gif_and_tensorboard(tmp_path):
    env = make(num_envs=1, max_steps=30)
    td = env.rollout(30, HeuristicTracker(env))
    writer = FakeWriter()
    fig = render_episode(td, env.scene(), png=tmp_path / "ep.png", gif=tmp_path / "ep.gif",
                         writer=writer, global_step=7, every=10)  # fmt: skip
    png = Image.open(tmp_path / "ep.png")
    assert png.size == (600, 600)
    gif = Image.open(tmp_path / "ep.gif")
    assert gif.n_frames == 4  # steps 0, 10, 20, 30
    assert writer.calls and writer.calls[0][0] == "eval/episode" and writer.calls[0][2] == 7
    ax = fig.axes[0]
    assert ax.get_xlim() == (-25.0, 25.0) and "step 30" in ax.get_title()
    # obstacles, safe rings, per-AUV detection and link circles, target ring
    assert len(ax.patches) >= 2 * 4 + 2 * 2 + 1


def test_tensorboard_summary_writer(tmp_path):
    from torch.utils.tensorboard import SummaryWriter

    env = make(num_envs=1, max_steps=5)
    td = env.rollout(5, HeuristicTracker(env))
    with SummaryWriter(tmp_path) as w:
        render_episode(td, env.scene(), writer=w)
    assert any(p.name.startswith("events.out") for p in tmp_path.iterdir())
    assert torch.is_tensor(td["next", "info", "lambda2"])
