"""Held-out suite results against the training budget that produced them.

A checkpoint (``checkpoint.pt``, ``best.pt`` or a snapshot ``snapshots/epoch_<k>.pt``) carries its
epoch and the history rows up to it, so the frames, gradient updates and training wall time
(collection + updates, the ``time/`` columns of ``history.json``) behind each of its suite rows
are known without the run folder. :func:`budget_rows` joins the rows of ``uwmarl-eval suite=...
checkpoints=[...]`` folders with those budgets; :func:`suite_vs_wall_time` draws them per
scenario, one line per training run, with a reference policy's value (``uwmarl-eval suite=...
policy=heuristic``) and the floor ``reference - margin``.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from matplotlib.figure import Figure

from uwmarl.rl.checkpoint import SNAPSHOTS, load_checkpoint
from uwmarl.rl.suite import ROWS, checkpoint_index
from uwmarl.utils import ConfigError

METRICS = ("track_ratio", "track_ratio_all", "collisions", "exits")


def checkpoint_budget(path: str | Path) -> dict:
    """``{"epoch", "frames", "updates", "wall_min", "lineage"}`` of a checkpoint: its epoch, the
    frames and updates after it, the summed collection + update time of its epochs in minutes,
    and the training it belongs to (a digest of its first history row, which a resumed run
    carries over: a run continued into another folder stays one line)."""
    state = load_checkpoint(path)
    epoch, hist = int(state["epoch"]), state["history"][: int(state["epoch"])]
    if not hist or len(hist) < epoch:
        raise ConfigError(f"checkpoint {path} holds {len(hist)} history rows for {epoch} epochs")
    wall = sum(r.get("time/collect_s", 0.0) + r.get("time/learn_s", 0.0) for r in hist)
    first = json.dumps(hist[0], sort_keys=True, default=str).encode()
    return {"epoch": epoch, "frames": int(hist[-1].get("frames", 0)),
            "updates": int(hist[-1].get("updates", 0)), "wall_min": wall / 60.0,
            "lineage": hashlib.sha256(first).hexdigest()[:12]}  # fmt: skip


def run_seed(run: str | Path) -> int | None:
    """The seed in a training run folder's ``run.json`` (``None`` if it has none)."""
    try:
        return int(json.loads((Path(run) / "run.json").read_text())["seed"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def training_run(path: str | Path) -> str:
    """The run folder a checkpoint belongs to (a snapshot's is two levels up)."""
    p = Path(path).resolve().parent
    return str(p.parent if p.name == SNAPSHOTS else p)


def _read_rows(folder: str | Path) -> dict:
    f = Path(folder) / ROWS
    if not f.is_file():
        raise ConfigError(f"{f} not found: give a uwmarl-eval suite=... output folder")
    try:
        return json.loads(f.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{f} is not valid JSON ({exc.msg})") from None


def budget_rows(folders: list[str | Path]) -> list[dict]:
    """One row per (checkpoint, scenario) of the seeds reports in ``folders`` (``checkpoints=
    [...]`` evaluations), with the checkpoint's run, epoch, frames, updates and wall time; the
    across-seeds rows are left out (their checkpoints differ in budget)."""
    out, budgets = [], {}
    for folder in folders:
        data = _read_rows(folder)
        if not isinstance(data, dict) or "checkpoints" not in data:
            raise ConfigError(f"{Path(folder) / ROWS} holds no checkpoints (a reference "
                              "policy's suite): pass it as reference=")  # fmt: skip
        paths = data["checkpoints"]
        for r in data["rows"]:
            i = checkpoint_index(str(r["policy"]))
            if i is None:
                continue  # the mean over checkpoints
            path = paths[i]
            if path not in budgets:
                budgets[path] = checkpoint_budget(path)
            out.append({"checkpoint": path, "run": training_run(path), **budgets[path],
                        "scenario": r["scenario"], "n_agents": r["n_agents"],
                        **{m: r[m] for m in METRICS if m in r}})  # fmt: skip
    return out


def reference_values(folder: str | Path, key: str = "track_ratio") -> dict[str, float]:
    """{scenario: value} of a single-policy suite folder (``policy=heuristic``)."""
    data = _read_rows(folder)
    rows = data if isinstance(data, list) else data["rows"]
    labels = {r["policy"] for r in rows}
    if len(labels) != 1:
        raise ConfigError(f"{Path(folder) / ROWS} holds {len(labels)} policies; a reference "
                          "is one policy's suite (uwmarl-eval suite=... policy=heuristic)")
    return {r["scenario"]: float(r[key]) for r in rows}


def floors_met(rows: list[dict], reference: dict[str, float], *, margin: float,
               max_contacts: float) -> list[dict]:
    """Per checkpoint: whether its track ratio is >= ``reference - margin`` and its contacts per
    episode <= ``max_contacts`` on every scenario the reference has, and the scenarios missed."""
    by_ckpt: dict[str, list[dict]] = {}
    for r in rows:
        by_ckpt.setdefault(r["checkpoint"], []).append(r)
    out = []
    for path, rs in by_ckpt.items():
        missed = sorted({r["scenario"] for r in rs if r["scenario"] in reference and (
            r["track_ratio"] < reference[r["scenario"]] - margin
            or r.get("collisions", 0.0) > max_contacts)})  # fmt: skip
        b = {k: rs[0][k] for k in ("run", "lineage", "epoch", "frames", "updates", "wall_min")}
        out.append({"checkpoint": path, **b, "met": not missed, "missed": missed})
    return out


def suite_vs_wall_time(rows: list[dict], reference: dict[str, float] | None = None, *,
                       margin: float = 0.02, key: str = "track_ratio") -> Figure:
    """One panel per scenario: ``key`` of every checkpoint against its run's training wall time,
    a line per training (``lineage``: a resumed run continues its line; points in wall-time
    order), the reference value dashed and the floor dotted."""
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    runs = list(dict.fromkeys(r["lineage"] for r in rows))
    label = {}
    for r in rows:
        seed = run_seed(r["run"])
        label.setdefault(r["lineage"], f"seed {seed}" if seed is not None else r["lineage"])
    cols = min(len(scenarios), 3) or 1
    nrows = -(-len(scenarios) // cols) or 1
    fig = Figure(figsize=(4.6 * cols, 3.6 * nrows), dpi=110)
    for i, sc in enumerate(scenarios):
        ax = fig.add_subplot(nrows, cols, i + 1)
        for j, run in enumerate(runs):
            pts = sorted({(r["wall_min"], r[key]) for r in rows
                          if r["scenario"] == sc and r["lineage"] == run})  # fmt: skip
            if pts:
                x, y = zip(*pts)
                ax.plot(x, y, marker="o", ms=3, color=f"C{j % 10}", label=label[run])
        if reference and sc in reference:
            ax.axhline(reference[sc], color="k", ls="--", lw=1, label="reference")
            ax.axhline(reference[sc] - margin, color="k", ls=":", lw=1, label="floor")
        ax.set_title(sc, fontsize=9)
        ax.set_xlabel("training wall time (min)")
        ax.set_ylabel(key.replace("_", " "))
        ax.grid(alpha=0.3)
        if i == 0:
            ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
