"""The paper's training curves (Figs 3-5) from run folders' ``history.json`` logs, and the
sweep's summary over seeds.

Given a run folder or a multirun folder, every run below it that has a ``history.json`` becomes
one curve, labelled by its Hydra overrides (e.g. ``localizer=elman``, ``data.noise_eta=0.2``).
Writes ``accuracy.png`` (validation and training accuracy vs epoch) and ``loss.png``; then
:func:`summarise_sweep` pools the runs that differ only in ``seed`` (``summary.md`` /
``summary.json``: every seed's value and the mean +- 95 % CI of :data:`SUMMARY_METRICS`, and per
model the setting with the best mean validation accuracy, i.e. a learning-rate search's pick),
and for every numeric setting the sweep varies, :func:`plot_against` draws accuracy and RMSE
against it (``vs_<key>.png``, e.g. the cell size).
"""

from __future__ import annotations

import json
import math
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


def run_settings(run: Path) -> dict[str, str]:
    """A run's Hydra overrides as ``{key: value}`` (the experiment and ``hydra.`` keys left out)."""
    return dict(i.split("=", 1) for i in _overrides(run) if "=" in i)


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
    if any((r / "metrics.json").is_file() for r in runs):
        from uwmarl.utils.io import atomic_write_json, atomic_write_text

        pooled = summarise_sweep(root)
        atomic_write_json(out_dir / "summary.json", pooled)
        atomic_write_text(out_dir / "summary.md", summary_markdown(pooled))
        plot_against(pooled, out_dir)
    return summary


#: metrics of a run's ``metrics.json`` pooled over seeds by :func:`summarise_sweep`: key -> title
SUMMARY_METRICS = {
    "val/best_accuracy": "val. acc. (best epoch)",
    "test/accuracy": "test acc.",
    "test/err_mean_rmse_m": "RMSE, softmax mean (m)",
    "refined/accuracy": "refined acc.",
    "refined/err_rmse_m": "refined RMSE (m)",
    "refined/crlb_ratio": "refined RMSE / CRLB",
    "crlb/rmse_m": "CRLB (m)",
}
SEED_KEY = "seed"
MODEL_KEY = "localizer"


def summarise_sweep(root: str | Path) -> dict:
    """Pool the localizer runs under ``root`` that differ only in ``seed`` (a run without a
    ``metrics.json`` is skipped): ``{"groups": [{"settings", "seeds", <metric>: [per seed],
    <metric>_mean, <metric>_ci95}], "selected": {model: settings}}``; ``selected`` is, per
    ``localizer``, the group with the highest mean ``val/best_accuracy`` (the validation split:
    the test split plays no part in the choice)."""
    from uwmarl.utils.stats import mean_ci

    groups: dict[tuple, dict] = {}
    for run in find_runs(root):
        f = run / "metrics.json"
        if not f.is_file():
            continue
        metrics = json.loads(f.read_text())
        settings = run_settings(run)
        seed = settings.pop(SEED_KEY, "0")
        settings.setdefault(MODEL_KEY, str(metrics.get("localizer", "cnn")))
        g = groups.setdefault(tuple(sorted(settings.items())),
                              {"settings": settings, "seeds": [], "runs": []})  # fmt: skip
        g["seeds"].append(int(seed))
        g["runs"].append(str(run))
        for key in SUMMARY_METRICS:
            g.setdefault(key, []).append(float(metrics.get(key, float("nan"))))
    if not groups:
        raise ConfigError(f"no finished localizer run (a metrics.json) under {root}")
    for g in groups.values():
        for key in SUMMARY_METRICS:
            vals = [v for v in g[key] if not math.isnan(v)]
            m, h = mean_ci(vals) if vals else (math.nan, math.nan)
            g[f"{key}_mean"], g[f"{key}_ci95"] = float(m), float(h)
    selected: dict[str, dict] = {}
    for g in groups.values():
        model = g["settings"][MODEL_KEY]
        best = selected.get(model)
        if best is None or g["val/best_accuracy_mean"] > best["val/best_accuracy_mean"]:
            selected[model] = g
    return {"groups": sorted(groups.values(), key=lambda g: _setting_key(g["settings"])),
            "selected": {m: g["settings"] for m, g in selected.items()}}


def summary_markdown(summary: dict) -> str:
    """The summary as one markdown table (mean +- 95 % CI over the seeds, then each seed)."""
    keys = [k for k in SUMMARY_METRICS
            if any(not all(map(math.isnan, g[k])) for g in summary["groups"])]
    common = _common_settings(summary["groups"])
    head = ["settings", "seeds", *(SUMMARY_METRICS[k] for k in keys)]
    lines = ["Every run: " + (", ".join(f"{k}={v}" for k, v in sorted(common)) or "-"), "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in summary["groups"]:
        own = sorted(i for i in g["settings"].items() if i not in common)
        cells = [", ".join(f"{k}={v}" for k, v in own) or "-", ", ".join(map(str, g["seeds"]))]
        for k in keys:
            each = " / ".join(_fmt(k, v) for v in g[k])
            cells.append(f"{_fmt(k, g[k + '_mean'])} +- {_fmt(k, g[k + '_ci95'])} ({each})"
                         if len(g[k]) > 1 else _fmt(k, g[k][0]))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines += [f"- selected for {m} (best mean validation accuracy): "
              + ", ".join(f"{k}={v}" for k, v in sorted(s.items()))
              for m, s in summary["selected"].items()]
    return "\n".join(lines) + "\n"


def _fmt(key: str, v: float) -> str:
    if math.isnan(v):
        return "-"
    return f"{100 * v:.2f} %" if key.endswith("accuracy") else f"{v:.3g}"


def plot_against(summary: dict, out_dir: str | Path) -> list[str]:
    """For every setting with numeric values that the sweep varies (besides ``seed``): accuracy
    (validation, test, refined) and RMSE (softmax mean, refined, CRLB) against it, one colour per
    combination of the other settings, seed means with 95 % CI bars (``vs_<key>.png``). Returns
    the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = summary["groups"]
    keys = sorted({k for g in groups for k in g["settings"]})
    common = _common_settings(groups)
    panels = ((0, "val/best_accuracy", ":"), (0, "test/accuracy", "-"),
              (0, "refined/accuracy", "--"), (1, "test/err_mean_rmse_m", "-"),
              (1, "refined/err_rmse_m", "--"), (1, "crlb/rmse_m", ":"))  # fmt: skip
    written = []
    for key in keys:
        vals = {g["settings"].get(key) for g in groups}
        if len(vals) < 2 or not all(_is_number(v) for v in vals):
            continue
        lines: dict[str, list] = {}
        for g in groups:
            rest = ", ".join(f"{k}={v}" for k, v in sorted(g["settings"].items())
                             if k != key and (k, v) not in common)
            lines.setdefault(rest, []).append(g)
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for c, (rest, gs) in enumerate(lines.items()):
            gs = sorted(gs, key=lambda g: float(g["settings"][key]))
            x = [float(g["settings"][key]) for g in gs]
            for panel, metric, style in panels:
                y = [g[metric + "_mean"] for g in gs]
                if all(map(math.isnan, y)):
                    continue
                axes[panel].errorbar(x, y, yerr=[g[metric + "_ci95"] for g in gs], ls=style,
                                     marker="o", ms=3, capsize=3, color=f"C{c}",
                                     label=SUMMARY_METRICS[metric] + (f", {rest}" if rest
                                                                      else ""))  # fmt: skip
        for ax, ylabel in zip(axes, ("cell accuracy", "RMSE (m)")):
            ax.set_xscale("log")
            ax.set_xlabel(key)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=6)
        axes[1].set_yscale("log")
        fig.tight_layout()
        path = Path(out_dir) / f"vs_{key}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path.name)
    return written


def _common_settings(groups: list[dict]) -> set:
    """The (key, value) settings every group shares."""
    return set.intersection(*(set(g["settings"].items()) for g in groups))


def _setting_key(settings: dict) -> tuple:
    """Sort key of a group's settings: by key, numbers by value before other strings."""
    return tuple((k, 0, float(v), "") if _is_number(v) else (k, 1, 0.0, str(v))
                 for k, v in sorted(settings.items()))


def _is_number(v) -> bool:
    try:
        float(v)
    except (TypeError, ValueError):
        return False
    return True
