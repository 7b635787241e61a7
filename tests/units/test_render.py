"""Rendering: PNG, GIF and TensorBoard figure of an episode."""

from __future__ import annotations

import io

import torch
from PIL import Image

from tests.helpers import make
from uwmarl.envs import HeuristicTracker
from uwmarl.envs.config import TargetConfig
from uwmarl.envs.render import (
    episode_figure,
    episode_from_rollout,
    load_episode,
    render_episode,
    save_episode,
)


class FakeWriter:
    def __init__(self) -> None:
        self.calls = []

    def add_figure(self, tag, figure, global_step=None):
        self.calls.append((tag, figure, global_step))


def test_episode_extraction_stops_at_done():
    """Env 1 drives off the site at step k and is reset (auto-reset) while env 0 idles to the time
    limit: env 1's episode is frames 0..k (the reset frames after it are cut), env 0's all 21."""
    env = make(num_envs=2, n_agents=1, max_steps=20, auv_starts_m=[[20.0, 0.0]], obstacles_m=[],
               target=TargetConfig(motion="static"))  # fmt: skip

    def policy(td):  # env 0: no thrust; env 1: full ahead, out through the x = 25 m wall
        return td.set(("agents", "action"), torch.tensor([[[0.0, 0.0]], [[1.0, 0.0]]]))

    td = env.rollout(20, policy, break_when_any_done=False)
    done = td["next", "done"][1, :, 0]
    k = int(done.nonzero()[0])  # the step that terminates env 1's first episode
    assert 0 < k < 19 and td["next", "terminated"][1, k].item()
    ep = episode_from_rollout(td, env_index=1)
    assert ep["pose"].shape == (k + 2, 1, 3) and ep["target"].shape == (k + 2, 2)
    assert ep["pose"][0, 0, :2].tolist() == [20.0, 0.0]
    assert ep["pose"][-1, 0, 0] > 25.0  # the last frame is the exit, not the reset start
    poses = td["next", "agents", "info", "pose"][1, : k + 1].numpy()
    assert (ep["pose"][1:] == poses).all()
    ep0 = episode_from_rollout(td, env_index=0)
    assert ep0["pose"].shape == (21, 1, 3)
    assert ep0["pose"][0, :, :2].tolist() == env.config.auv_starts_m[:1]
    assert set(ep) == {"pose", "target", "estimate", "dist_target", "lambda2"}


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
    """A real SummaryWriter: the event file holds the episode image under the tag and step asked
    for (a writer creates its event file even when nothing is written)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from torch.utils.tensorboard import SummaryWriter

    env = make(num_envs=1, max_steps=5)
    td = env.rollout(5, HeuristicTracker(env))
    with SummaryWriter(tmp_path) as w:
        render_episode(td, env.scene(), writer=w, tag="eval/episode", global_step=3)
    acc = EventAccumulator(str(tmp_path), size_guidance={"images": 0})
    acc.Reload()
    assert acc.Tags()["images"] == ["eval/episode"]
    (img,) = acc.Images("eval/episode")
    assert img.step == 3 and (img.width, img.height) == (600, 600)
    assert Image.open(io.BytesIO(img.encoded_image_string)).size == (600, 600)


def test_saved_episode_redraws_the_same_figure(tmp_path):
    env = make(num_envs=1, max_steps=12)
    td = env.rollout(12, HeuristicTracker(env))
    ep = episode_from_rollout(td)
    save_episode(tmp_path / "ep.npz", ep, env.scene(), dt_s=0.2, title="t")
    ep2, scene, meta = load_episode(tmp_path / "ep.npz")
    assert meta == {"dt_s": 0.2, "title": "t"} and scene == env.scene()
    assert set(ep2) == set(ep) and all((ep2[k] == ep[k]).all() for k in ep)
    assert episode_figure(scene, ep2).axes[0].get_title() == episode_figure(
        env.scene(), ep).axes[0].get_title()
