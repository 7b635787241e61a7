"""``make figures`` (``python -m uwmarl.cli.figures``): README's figures from run folders.

    python -m uwmarl.cli.figures [FIG_OUT=docs/figures] [PIPELINE_RUN=outputs/pipeline] \\
        [TRAIN_RUNS=outputs/multirun/train] [SUITE_RUN=outputs/eval] [HEURISTIC_RUN=outputs/eval] \\
        [LOC_RUNS=outputs/multirun/localize] [FIELD_RUN=outputs/field] [ALGO_EPOCHS=N]

Each input is a run folder, or a folder of them (its newest run is used: ``outputs/pipeline``
after ``make run``); ``TRAIN_RUNS`` and ``LOC_RUNS`` are a sweep folder or any folder holding the
runs to draw together. Every figure is drawn again by the project's own figure functions from
what the run folder keeps (``history.json``, ``field.npz``, the episodes in ``trajectory*.npz``;
a run folder written before episodes were kept gives its PNG as it is) and written atomically
into ``FIG_OUT``. A missing input skips its figures with one line; an input that exists but holds
no run of its kind is an error (one line, exit status 2) before anything is written.
``ALGO_EPOCHS=N`` draws the algorithm comparison (``ALGO_RUNS``) over every run's first ``N``
epochs (``uwmarl-train-figures epochs=N``: runs trained to different lengths at one budget).
"""

from __future__ import annotations

import json
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from uwmarl.utils.errors import ConfigError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
REFERENCE = ("heuristic", "random")


def _suite_policy(run: Path) -> str | None:
    try:
        return json.loads((run / "suite.json").read_text()).get("policy")
    except (OSError, ValueError):
        return None


def _is_loc_run(run: Path) -> bool:
    try:
        rows = json.loads((run / "history.json").read_text())
    except (OSError, ValueError):
        return False
    return bool(rows) and "val/accuracy" in rows[0]


@dataclass(frozen=True)
class Source:
    """One input: the make variable naming it, its default and what a run folder of it holds."""

    var: str
    default: str
    what: str  # a run folder of this kind, in words (for the error message)
    is_run: Callable[[Path], bool]
    many: bool = False  # several runs drawn together (a sweep folder) instead of one run


SOURCES = {s.var: s for s in (
    Source("PIPELINE_RUN", "outputs/pipeline", "uwmarl-pipeline run (trajectory.npz or .png)",
           lambda p: (p / "trajectory.npz").is_file() or (p / "trajectory.png").is_file()),
    Source("TRAIN_RUNS", "outputs/multirun/train", "uwmarl-train run (run.json + history.json)",
           lambda p: (p / "run.json").is_file() and (p / "history.json").is_file(), many=True),
    Source("ALGO_RUNS", "outputs/multirun/train", "uwmarl-train run (run.json + history.json)",
           lambda p: (p / "run.json").is_file() and (p / "history.json").is_file(), many=True),
    Source("SUITE_RUN", "outputs/eval", "uwmarl-eval suite=... run of a checkpoint (suite.json)",
           lambda p: _suite_policy(p) not in (None, *REFERENCE)),
    Source("HEURISTIC_RUN", "outputs/eval", "uwmarl-eval suite=... policy=heuristic run",
           lambda p: _suite_policy(p) == "heuristic"),
    Source("LOC_RUNS", "outputs/multirun/localize", "uwmarl-localize run (history.json)",
           _is_loc_run, many=True),
    Source("FIELD_RUN", "outputs/field", "uwmarl-field run (field.npz)",
           lambda p: (p / "field.npz").is_file()),
)}  # fmt: skip


def _newest(paths: list[Path]) -> Path | None:
    return max(paths, key=lambda p: (p.stat().st_mtime, p.name), default=None)


def resolve(src: Source, path: str, explicit: bool = True) -> Path | str:
    """The run folder (or, for ``many``, the folder of runs) that ``path`` names, or why there is
    none (a string) if ``path`` does not exist or, for a default, holds no run of ``src``'s kind;
    ConfigError if a ``path`` given explicitly exists but holds no run of that kind."""
    p = Path(path)
    if not p.exists():
        return f"{src.var}={path} not found"
    children = sorted(c for c in p.iterdir() if c.is_dir()) if p.is_dir() else []
    if src.is_run(p):
        return p
    runs = [c for c in children if src.is_run(c)]
    if src.many:
        if runs:  # a sweep folder, or a folder holding the runs
            return p
        sweeps = [c for c in children if any(src.is_run(g) for g in c.iterdir() if g.is_dir())]
        if sweeps:
            return _newest(sweeps)
    elif runs:
        return _newest(runs)
    if not explicit:
        return f"no {src.what} in {src.var}={path}"
    raise ConfigError(f"{src.var}={path} is not a {src.what} nor a folder of them")


# -- drawing: each returns the PNG's bytes --------------------------------------------------


def _png_file(path: Path) -> bytes:
    data = path.read_bytes()
    if not data.startswith(PNG_MAGIC):
        raise ConfigError(f"{path} is not a PNG")
    return data


def _episode(run: Path, stem: str, fig8: bool = False) -> bytes:
    """An episode figure from ``<stem>.npz`` (the episode), else the ``<stem>.png`` the run drew."""
    from uwmarl.envs.render import episode_figure, fig8_figure, load_episode, png_bytes

    npz = run / f"{stem}.npz"
    if not npz.is_file():
        return _png_file(run / f"{stem}.png")
    episode, scene, meta = load_episode(npz)
    if fig8:
        return png_bytes(fig8_figure(scene, episode, dt_s=float(meta["dt_s"]),
                                     **({"title": meta["title"]} if "title" in meta else {})))
    return png_bytes(episode_figure(scene, episode))


def _train(run: Path, which: str, epochs: int | None = None) -> bytes:
    from uwmarl.rl.figures import eval_vs_wall_time, fig6, fig7, load_runs, png_bytes

    runs = load_runs(run, epochs=epochs)
    draw = {"fig6": fig6, "fig7": fig7, "wall": eval_vs_wall_time}[which]
    return png_bytes(draw(runs))


def _localize(run: Path, which: str) -> bytes:
    from uwmarl.localization.figures import plot_runs

    with tempfile.TemporaryDirectory() as tmp:
        plot_runs(run, tmp)
        return _png_file(Path(tmp) / f"{which}.png")


def _field(run: Path) -> bytes:
    import numpy as np

    from uwmarl.localization.field_profile import profile_png

    with np.load(run / "field.npz", allow_pickle=False) as z:
        res = {"xs": z["target_x_m"], "rec": z["sensors_m"], "field": z["field_v_per_m"]}
    return profile_png(res)


@dataclass(frozen=True)
class Figure:
    name: str  # file in FIG_OUT
    var: str  # the input it is drawn from
    needs: str | None  # episode (stem of .npz / .png) the run must hold (else it is skipped)
    draw: Callable[[Path, dict], bytes]  # (run folder, the options: ALGO_EPOCHS) -> PNG bytes


FIGURES = (
    Figure("fig8_fused_make_run.png", "PIPELINE_RUN", None,
           lambda r, o: _episode(r, "trajectory", fig8=True)),
    Figure("fig6_masac_scratch.png", "TRAIN_RUNS", None, lambda r, o: _train(r, "fig6")),
    Figure("scratch_eval_vs_wall_time.png", "TRAIN_RUNS", None, lambda r, o: _train(r, "wall")),
    Figure("fig6_algorithms.png", "ALGO_RUNS", None,
           lambda r, o: _train(r, "fig6", o["ALGO_EPOCHS"])),
    Figure("fig7_algorithms.png", "ALGO_RUNS", None,
           lambda r, o: _train(r, "fig7", o["ALGO_EPOCHS"])),
    Figure("scratch_seed0_table1.png", "SUITE_RUN", "trajectory_table1",
           lambda r, o: _episode(r, "trajectory_table1")),
    Figure("scratch_seed0_evasive.png", "SUITE_RUN", "trajectory_evasive",
           lambda r, o: _episode(r, "trajectory_evasive")),
    Figure("heuristic_evasive.png", "HEURISTIC_RUN", "trajectory_evasive",
           lambda r, o: _episode(r, "trajectory_evasive")),
    Figure("localize_accuracy.png", "LOC_RUNS", None, lambda r, o: _localize(r, "accuracy")),
    Figure("localize_loss.png", "LOC_RUNS", None, lambda r, o: _localize(r, "loss")),
    Figure("field_profile.png", "FIELD_RUN", None, lambda r, o: _field(r)),
)  # fmt: skip


#: options that are not input folders, with their defaults ("": each run as long as it is)
OPTIONS = {"ALGO_EPOCHS": ""}
DEFAULTS = {"FIG_OUT": "docs/figures", **{k: s.default for k, s in SOURCES.items()}, **OPTIONS}


def options(values: dict[str, str]) -> dict:
    """The :data:`OPTIONS` parsed (``ALGO_EPOCHS``: None or a positive whole number)."""
    raw = values["ALGO_EPOCHS"]
    if raw == "":
        return {"ALGO_EPOCHS": None}
    from uwmarl.rl.figures import positive_epochs

    return {"ALGO_EPOCHS": positive_epochs("ALGO_EPOCHS", int(raw) if raw.isdigit() else raw)}


def parse_args(argv: list[str]) -> dict[str, str]:
    """The ``KEY=VALUE`` arguments (the make variables); the others take their defaults."""
    values = {}
    for arg in argv:
        key, sep, value = arg.partition("=")
        if not sep or key not in DEFAULTS:
            raise ConfigError(f"{arg!r}: expected KEY=VALUE with KEY one of {', '.join(DEFAULTS)}")
        values[key] = value
    return values


def make_figures(given: dict[str, str], log: Callable[[str], None] = print) -> list[Path]:
    """Draw every figure whose input exists into ``FIG_OUT`` (``given`` over the defaults); the
    files written. An input other than its default that holds no run of its kind is an error;
    a default one is skipped."""
    from uwmarl.utils.io import atomic_write_bytes

    values = {**DEFAULTS, **{k: v for k, v in given.items() if v != ""}}
    opts = options(values)
    runs = {var: resolve(src, values[var], explicit=values[var] != src.default)
            for var, src in SOURCES.items()}  # fmt: skip - every error before any figure
    if opts["ALGO_EPOCHS"] is not None and not isinstance(runs["ALGO_RUNS"], str):
        from uwmarl.rl.figures import load_runs

        load_runs(runs["ALGO_RUNS"], epochs=opts["ALGO_EPOCHS"])  # a run too short: error now
    out = Path(values["FIG_OUT"])
    written = []
    for var in SOURCES:
        figs = [f for f in FIGURES if f.var == var]
        if isinstance(runs[var], str):
            log(f"skip {', '.join(f.name for f in figs)}: {runs[var]}")
            continue
        for fig in figs:
            if fig.needs and not any((runs[var] / f"{fig.needs}.{ext}").is_file()
                                     for ext in ("npz", "png")):  # fmt: skip
                log(f"skip {fig.name}: {runs[var]} has no {fig.needs}.png")
                continue
            atomic_write_bytes(out / fig.name, fig.draw(runs[var], opts))
            written.append(out / fig.name)
            log(f"{out / fig.name} <- {runs[var]}")
    return written


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return
    try:
        make_figures(parse_args(argv))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
