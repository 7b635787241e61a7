"""The paper's training curves (Figs 3-5) from run folders' ``history.json`` logs.

Given a run folder or a multirun folder, every run below it that has a ``history.json`` becomes
one curve, labelled by its Hydra overrides (e.g. ``localizer=elman``, ``data.noise_eta=0.2``).
Writes ``accuracy.png`` (validation and training accuracy vs epoch) and ``loss.png``.
"""

from __future__ import annotations

import json
from pathlib import Path

from uwmarl.utils.errors import ConfigError

# Overrides that are the same in every run of an experiment say nothing on a legend.
_IGNORED = ("+experiment", "experiment", "profile")


def find_runs(root: str | Path) -> list[Path]:
    """Localizer run folders (a ``history.json`` whose rows hold ``val/accuracy``) under
    ``root``, sorted by job number / name; other runs (training, evaluation) are passed over."""
    root = Path(root)
    if not root.exists():
        raise ConfigError(f"runs folder not found: {root}")
    runs = sorted({p.parent for p in root.rglob("history.json") if _is_localizer_history(p)},
                  key=_job_key)  # fmt: skip
    if not runs:
        raise ConfigError(f"no localizer run folder (a history.json with val/accuracy) under "
                          f"{root}")
    return runs


def _is_localizer_history(path: Path) -> bool:
    try:
        rows = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return (isinstance(rows, list) and bool(rows) and isinstance(rows[0], dict)
            and "val/accuracy" in rows[0] and "val/loss" in rows[0])


def _job_key(p: Path) -> tuple[int, str]:
    head = p.name.split("_", 1)[0]
    return (int(head) if head.isdigit() else 1 << 30, str(p))


def _overrides(run: Path) -> list[str]:
    f = run / ".hydra" / "overrides.yaml"
    if not f.is_file():
        return []
    items = [ln.strip()[2:] for ln in f.read_text().splitlines() if ln.strip().startswith("- ")]
    return [i for i in items
            if i.split("=", 1)[0] not in _IGNORED and not i.startswith("hydra.")]


def run_labels(runs: list[Path]) -> list[str]:
    """Legend labels: the Hydra overrides in which the runs differ, else the folder names."""
    over = [_overrides(r) for r in runs]
    common = set.intersection(*map(set, over)) if over else set()
    labels = []
    for run, items in zip(runs, over):
        own = [i for i in items if i not in common]
        labels.append(", ".join(own) if own else run.name)
    return labels


def plot_runs(root: str | Path, out_dir: str | Path) -> dict[str, float]:
    """Plot every run under ``root`` into ``out_dir``; return each run's final val accuracy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = find_runs(root)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    hists = {lab: json.loads((r / "history.json").read_text())
             for lab, r in zip(run_labels(runs), runs)}
    summary: dict[str, float] = {}
    for kind in ("accuracy", "loss"):
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for label, h in hists.items():
            ep = [row["epoch"] for row in h]
            ax.plot(ep, [row[f"val/{kind}"] for row in h], label=f"{label} (val)")
            ax.plot(ep, [row[f"train/{kind}"] for row in h], ls="--", lw=0.8, alpha=0.7,
                    color=ax.lines[-1].get_color())
        ax.set_xlabel("epoch")
        ax.set_ylabel(kind)
        if kind == "loss":
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, title="solid: validation, dashed: training", title_fontsize=7)
        fig.tight_layout()
        fig.savefig(out_dir / f"{kind}.png", dpi=120)
        plt.close(fig)
    for label, h in hists.items():
        summary[f"final_val_accuracy/{label}"] = h[-1]["val/accuracy"]
        summary[f"best_val_accuracy/{label}"] = max(row["val/accuracy"] for row in h)
    return summary
