"""Pictures of the tracking site and of episodes (matplotlib, no display needed).

* :func:`draw_site` draws one frame on an ``Axes``: site, obstacles (with the safe distance), each
  AUV with its sonar detection range and acoustic link range, the links that are up, the target with
  its capture distance, the broadcast estimate, and the trajectories so far.
* :func:`episode_from_rollout` pulls one env's trajectory out of a rollout tensordict.
* :func:`render_episode` writes an episode as a PNG (last frame), a GIF (every ``every`` steps)
  and/or a TensorBoard figure (``writer.add_figure``, e.g. a
  ``torch.utils.tensorboard.SummaryWriter``).
* :func:`save_episode` / :func:`load_episode` keep an episode and its scene as ``.npz`` so that
  its figures can be redrawn without running it again (``make figures``).

Typical use::

    rollout = env.rollout(300, policy)
    render_episode(rollout, env.scene(), png="episode.png", gif="episode.gif")
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import torch
from matplotlib.figure import Figure
from matplotlib.patches import Circle

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
            "tab:olive", "tab:cyan")  # fmt: skip


def episode_from_rollout(rollout, env_index: int = 0) -> dict[str, np.ndarray]:
    """One env's episode from ``env.rollout(...)`` output (batch dims (B, T) or (T,)).

    Returns numpy arrays: ``pose`` (T+1, N, 3), ``target`` (T+1, 2), ``estimate`` (T+1, 2),
    ``dist_target`` (T+1, N), ``lambda2`` (T+1,). The episode stops at the first done step.
    """
    td = rollout if rollout.batch_dims == 1 else rollout[env_index]

    def both(key):
        first = td.get(key)[:1]
        nxt = td.get(("next", *key))
        return torch.cat([first, nxt], 0).detach().cpu().numpy()

    done = td.get(("next", "done")).reshape(-1).cpu().numpy()
    end = int(np.argmax(done)) + 1 if done.any() else len(done)
    out = {
        "pose": both(("agents", "info", "pose")),
        "target": both(("info", "target_position")),
        "estimate": both(("info", "target_estimate")),
        "dist_target": both(("agents", "info", "dist_target"))[..., 0],
        "lambda2": both(("info", "lambda2"))[..., 0],
    }
    return {k: v[: end + 1] for k, v in out.items()}


def save_episode(path: str | Path, episode: dict[str, np.ndarray], scene: dict, **meta) -> None:
    """Write one episode (:func:`episode_from_rollout`), its ``scene`` and JSON-able ``meta``
    (e.g. ``dt_s``, ``title``) atomically as ``.npz`` (no pickles)."""
    from uwmarl.utils import atomic_write_bytes

    arrays = {f"episode_{k}": np.asarray(v) for k, v in episode.items()}
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays, scene=np.array(json.dumps(scene)),
                        meta=np.array(json.dumps(meta)))  # fmt: skip
    atomic_write_bytes(path, buf.getvalue())


def load_episode(path: str | Path) -> tuple[dict[str, np.ndarray], dict, dict]:
    """(episode, scene, meta) written by :func:`save_episode`."""
    with np.load(path, allow_pickle=False) as z:
        episode = {k[len("episode_"):]: z[k] for k in z.files if k.startswith("episode_")}
        return episode, json.loads(str(z["scene"])), json.loads(str(z["meta"]))


def draw_site(ax, scene: dict, episode: dict[str, np.ndarray], t: int | None = None) -> None:
    """Draw the site and the episode up to step ``t`` (default: the last) on ``ax``."""
    t = len(episode["target"]) - 1 if t is None else t
    x0, x1, y0, y1 = scene["site_m"]
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    r_obs = scene["obstacle_radius_m"]
    for cx, cy in scene["obstacles_m"]:
        ax.add_patch(Circle((cx, cy), r_obs, color="0.35"))
        ax.add_patch(
            Circle((cx, cy), r_obs + scene["safe_distance_m"], fill=False, ls=":", ec="0.5")
        )

    pose = episode["pose"]
    xy = pose[t, :, :2]
    n = pose.shape[1]
    for i in range(n):
        j = i + 1
        while j < n:
            if math.dist(xy[i], xy[j]) <= scene["link_range_m"]:
                ax.plot(*zip(xy[i], xy[j], strict=True), color="tab:green", lw=1, alpha=0.7)
            j += 1
    for i in range(n):
        c = _COLOURS[i % len(_COLOURS)]
        ax.plot(pose[: t + 1, i, 0], pose[: t + 1, i, 1], color=c, lw=1)
        ax.add_patch(Circle(xy[i], scene["detection_range_m"], fill=False, ec=c, ls="--", lw=0.8))
        ax.add_patch(Circle(xy[i], scene["link_range_m"], fill=False, ec=c, ls=":", lw=0.5))
        th = pose[t, i, 2]
        ax.arrow(xy[i, 0], xy[i, 1], 1.2 * math.cos(th), 1.2 * math.sin(th), color=c,
                 head_width=0.6, length_includes_head=True)  # fmt: skip
    tgt = episode["target"]
    ax.plot(tgt[: t + 1, 0], tgt[: t + 1, 1], color="tab:red", lw=1, ls="-.")
    ax.plot(*tgt[t], marker="*", color="tab:red", ms=12, ls="none", label="target")
    ax.add_patch(Circle(tgt[t], scene["target_distance_m"], fill=False, ec="tab:red", lw=0.8))
    ax.plot(*episode["estimate"][t], marker="x", color="k", ms=7, ls="none", label="estimate")
    d = episode["dist_target"][t].min()
    ax.set_title(
        f"step {t}   min distance to target {d:.1f} m   lambda2 {episode['lambda2'][t]:.0f}"
    )
    ax.legend(loc="upper right", fontsize=7)


def episode_figure(scene: dict, episode: dict[str, np.ndarray], t: int | None = None) -> Figure:
    """A new ``Figure`` with :func:`draw_site` of step ``t``."""
    fig = Figure(figsize=(6, 6), dpi=100)
    draw_site(fig.add_subplot(1, 1, 1), scene, episode, t)
    fig.tight_layout()
    return fig


def fig8_figure(scene: dict, episode: dict[str, np.ndarray], *, dt_s: float,
                title: str = "Fig 8: fused localization and tracking") -> Figure:
    """Fig 8: the whole episode (true target path, the broadcast estimates, every AUV, the
    obstacles) and, below, the estimate's error and the nearest AUV's distance over time."""
    fig = Figure(figsize=(6.4, 8.6), dpi=100)
    gs = fig.add_gridspec(2, 1, height_ratios=[3, 1.1])
    ax = fig.add_subplot(gs[0])
    draw_site(ax, scene, episode)
    est = episode["estimate"]
    ax.plot(est[:, 0], est[:, 1], ls="none", marker=".", ms=2, color="k", alpha=0.4,
            label="estimates")  # fmt: skip
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(title, fontsize=10)
    t = np.arange(len(est)) * dt_s
    err = np.linalg.norm(est - episode["target"], axis=-1)
    bx = fig.add_subplot(gs[1])
    bx.plot(t, err, color="k", lw=1, label="|estimate - target| (m)")
    bx.plot(t, episode["dist_target"].min(-1), color="tab:blue", lw=1,
            label="nearest AUV to target (m)")  # fmt: skip
    bx.axhline(scene["target_distance_m"], color="tab:red", ls=":", lw=0.8,
               label="target distance")  # fmt: skip
    bx.set_xlabel("time (s)")
    bx.set_ylabel("m")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def png_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def render_episode(
    rollout,
    scene: dict,
    *,
    env_index: int = 0,
    png: str | Path | None = None,
    gif: str | Path | None = None,
    writer=None,
    tag: str = "eval/episode",
    global_step: int = 0,
    every: int = 5,
    fps: int = 10,
) -> Figure:
    """Write one env's episode as a PNG, a GIF and/or a TensorBoard figure; return the last frame.

    ``writer`` is anything with ``add_figure(tag, figure, global_step)``, e.g. a
    ``torch.utils.tensorboard.SummaryWriter``.
    """
    from PIL import Image

    from uwmarl.utils import atomic_write_bytes

    episode = episode_from_rollout(rollout, env_index)
    last = episode_figure(scene, episode)
    if png is not None:
        atomic_write_bytes(png, png_bytes(last))
    if gif is not None:
        steps = list(range(0, len(episode["target"]), max(1, every)))
        if steps[-1] != len(episode["target"]) - 1:
            steps.append(len(episode["target"]) - 1)
        frames = [
            Image.open(io.BytesIO(png_bytes(episode_figure(scene, episode, t)))) for t in steps
        ]
        buf = io.BytesIO()
        frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:],
                       duration=int(1000 / fps), loop=0)  # fmt: skip
        atomic_write_bytes(gif, buf.getvalue())
    if writer is not None:
        writer.add_figure(tag, last, global_step=global_step)
    return last
