"""Figs 6-7 and the results table from training run folders (``history.json`` per run).

* Fig 6: mean total reward per epoch for each algorithm, team reward (summed over AUVs, the
  paper's) and per-AUV reward side by side, the band a 95 % confidence interval over seeds
  (Student t); a two-AUV team earning ~2x one AUV is the null expectation, the per-AUV panel is
  the one that says whether cooperation helps;
* Fig 7: mean and variance of the total reward over the last ``last`` epochs (50 in the paper),
  per algorithm (mean over seeds, error bar the 95 % CI of that mean);
* :func:`summary`: final-epoch means with 95 % CIs over seeds of every ``eval/`` and ``train/``
  metric (what the README table reports).
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from uwmarl.utils import ConfigError
from uwmarl.utils.stats import mean_ci

ORDER = ("masac", "isac", "sac", "ppo")


def positive_epochs(key: str, value) -> int:
    """``value`` as a number of epochs, or a one-line ConfigError naming ``key``: the check
    of every epoch count the figure commands take (``epochs``, ``last_epochs``,
    ``ALGO_EPOCHS``)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{key}={value}: must be a positive whole number of epochs")
    return value


def load_runs(root: str | Path, epochs: int | None = None) -> dict[str, list[list[dict]]]:
    """{algorithm: [history of each seed]} from every ``run.json`` + ``history.json`` under
    ``root`` (a sweep folder, or one run; runs still in progress count with their epochs).

    ``epochs`` compares every run at one budget: each history is cut to its first ``epochs``
    epochs (a run trained on further is drawn as it stood then), and a run with fewer is a
    :class:`~uwmarl.utils.ConfigError` naming its folder, not a shorter curve."""
    runs: dict[str, list[list[dict]]] = {}
    for m in sorted(Path(root).rglob("run.json")):
        h = m.with_name("history.json")
        meta = json.loads(m.read_text())
        if not h.is_file() or "algorithm" not in meta:
            continue
        history = json.loads(h.read_text())
        if epochs is not None:
            history = [r for r in history if int(r["epoch"]) <= epochs]
            if len(history) < epochs:
                raise ConfigError(f"epochs={epochs}: the run {m.parent} has {len(history)} epochs")
        runs.setdefault(meta["algorithm"], []).append(history)
    return runs


def _curves(histories: list[list[dict]], key: str) -> np.ndarray:
    """(seeds, epochs) array of ``key``, truncated to the shortest run."""
    n = min(len(h) for h in histories)
    return np.array([[r.get(key, np.nan) for r in h[:n]] for h in histories], dtype=float)


def _ordered(runs: dict) -> list[str]:
    return [a for a in ORDER if a in runs] + sorted(a for a in runs if a not in ORDER)


KEYS = (("train/team_reward", "team reward (sum over AUVs)"),
        ("train/agent_reward", "per-AUV reward"))


def fig6(runs: dict, *, keys=KEYS) -> Figure:
    fig = Figure(figsize=(11, 4.2), dpi=110)
    for i, (key, label) in enumerate(keys):
        ax = fig.add_subplot(1, len(keys), i + 1)
        for algo in _ordered(runs):
            c = _curves(runs[algo], key)
            m, h = mean_ci(c)
            ep = np.arange(1, c.shape[1] + 1)
            ax.plot(ep, m, label=f"{algo} ({c.shape[0]} seeds)")
            ax.fill_between(ep, m - h, m + h, alpha=0.25)
        ax.set_xlabel("epoch")
        ax.set_ylabel(f"average total reward per episode: {label}")
        ax.set_title(f"Fig 6: {label} (band: 95 % CI over seeds)", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def convergence_epochs(runs: dict, *, key: str = "train/team_reward", frac: float = 0.9,
                       final_epochs: int = 10, smooth: int = 5) -> dict:
    """{algo: {"epochs": [per seed], "mean", "ci"}}: the first epoch at which a seed's reward
    (moving average over ``smooth`` epochs) has covered ``frac`` of the way from its first epoch
    to its final level (mean of the last ``final_epochs``), the paper's "epochs to converge"."""
    out = {}
    for algo in _ordered(runs):
        c = _curves(runs[algo], key)
        eps = []
        for row in c:
            k = max(1, min(smooth, row.size))
            ma = np.convolve(row, np.ones(k) / k, mode="valid")
            start, final = row[0], row[-min(final_epochs, row.size):].mean()
            thr = start + frac * (final - start)
            hit = np.nonzero(ma >= thr if final >= start else ma <= thr)[0]
            eps.append(int(hit[0]) + k if hit.size else int(row.size))
        m, h = mean_ci(np.array(eps, dtype=float))
        out[algo] = {"epochs": eps, "mean": float(m), "ci": float(h)}
    return out


def last_epochs(runs: dict, *, last: int = 50, key: str = "train/team_reward") -> dict:
    """{algo: {"mean", "mean_ci", "var", "var_ci", "epochs"}} over the last ``last`` epochs."""
    out = {}
    for algo in _ordered(runs):
        c = _curves(runs[algo], key)[:, -last:]
        m, mh = mean_ci(c.mean(1))
        v, vh = mean_ci(c.var(1, ddof=1) if c.shape[1] > 1 else np.zeros(c.shape[0]))
        out[algo] = {"mean": float(m), "mean_ci": float(mh), "var": float(v), "var_ci": float(vh),
                     "epochs": int(c.shape[1])}  # fmt: skip
    return out


def last_epochs_differences(runs: dict, *, last: int = 50,
                            key: str = "train/team_reward") -> dict:
    """{algo: {"vs", "diff", "ci"}}: the first algorithm's (ORDER) mean reward over the last
    ``last`` epochs minus each other algorithm's, with the Welch 95 % CI over seeds (each side
    needs two seeds or more; others are left out): a CI that excludes 0 says they differ."""
    from uwmarl.utils.stats import diff_ci

    names = _ordered(runs)
    if not names:
        return {}
    per_seed = {a: _curves(runs[a], key)[:, -last:].mean(1) for a in names}
    first, out = names[0], {}
    for algo in names[1:]:
        if per_seed[first].size >= 2 and per_seed[algo].size >= 2:
            d, h = diff_ci(per_seed[first], per_seed[algo])
            out[algo] = {"vs": first, "diff": d, "ci": h}
    return out


def fig7(runs: dict, *, last: int = 50, keys=KEYS) -> Figure:
    fig = Figure(figsize=(11, 6.4), dpi=110)
    for j, (key, label) in enumerate(keys):
        s = last_epochs(runs, last=last, key=key)
        names = list(s)
        x = np.arange(len(names))
        for i, (stat, title) in enumerate((("mean", "mean"), ("var", "variance"))):
            ax = fig.add_subplot(len(keys), 2, 2 * j + i + 1)
            ax.bar(x, [s[a][stat] for a in names], yerr=[s[a][f"{stat}_ci"] for a in names],
                   capsize=4, color=["C0", "C1", "C2", "C3", "C4"][: len(names)])  # fmt: skip
            ax.set_xticks(x, names)
            n = min(v["epochs"] for v in s.values()) if s else 0
            ax.set_title(f"Fig 7: {title} of {label}\n(last {n} epochs, 95 % CI over seeds)",
                         fontsize=9)
            ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def summary(runs: dict) -> dict:
    """{algo: {metric: [mean, ci95], "seeds": n}} of the last epoch's ``eval/`` and ``train/``
    values over seeds."""
    out = {}
    for algo in _ordered(runs):
        last = [h[-1] for h in runs[algo]]
        keys = sorted({k for r in last for k in r if k.startswith(("eval/", "train/"))})
        row: dict = {"seeds": len(last), "epochs": min(r["epoch"] for r in last)}
        for k in keys:
            m, h = mean_ci(np.array([r.get(k, np.nan) for r in last], dtype=float))
            row[k] = [float(m), float(h)]
        out[algo] = row
    return out


def eval_vs_wall_time(runs: dict, keys=(("eval/track_ratio", "eval track ratio (any AUV)"),
                                        ("eval/collisions", "eval contacts / episode"),
                                        ("select/score", "selection score (train.select)"))
                      ) -> Figure:
    """In-training evaluation of every seed against its training wall time (collection + updates,
    minutes): where a budget would meet a floor. A key no run logged (``select/score`` without
    ``train.select``) gets no panel."""
    logged = {k for hs in runs.values() for h in hs for r in h for k in r}
    keys = [(k, label) for k, label in keys if k in logged] or list(keys[:1])
    fig = Figure(figsize=(5.5 * len(keys), 4), dpi=110)
    for i, (key, label) in enumerate(keys):
        ax = fig.add_subplot(1, len(keys), i + 1)
        for j, algo in enumerate(_ordered(runs)):
            for k, h in enumerate(runs[algo]):
                t = np.cumsum([r.get("time/collect_s", 0.0) + r.get("time/learn_s", 0.0)
                               for r in h]) / 60.0  # fmt: skip
                pts = [(tt, r[key]) for tt, r in zip(t, h) if key in r]
                if pts:
                    x, y = zip(*pts)
                    ax.plot(x, y, marker="o", ms=3, color=f"C{(3 * j + k) % 10}",
                            label=f"{algo} seed run {k}", alpha=0.8)  # fmt: skip
        ax.set_xlabel("training wall time (min)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def png_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
