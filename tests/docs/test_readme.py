"""README.md, checked as a newcomer would use it.

* every ```python block runs (fresh namespace, in a scratch folder);
* every command of a ```bash block, and every command quoted inline (`uwmarl-...`, `make ...`,
  `python ...`, `pytest ...`), is checked by the row of ``TABLE`` it matches: every project
  command is composed and validated by the entry points' own precheck (every job of a sweep),
  and each path it reads (``checkpoint=``, ``runs=``, ``resume=``, ...) must be one that a README
  command writes (its default run or sweep folder, a job folder ``<n>_<overrides>`` of a README
  sweep, or an explicit ``hydra.run.dir`` / ``hydra.sweep.dir``); ``run`` rows then run for real,
  in README order, in one scratch folder standing for the repository root, with small budgets
  appended (``BUDGET``), each finding under the default ``outputs/`` what the earlier ones wrote
  (the README's ``<time>`` and ``...`` placeholders are resolved there);
* every file the README embeds, links or names as a repository path exists.
"""

from __future__ import annotations

import fnmatch
import importlib
import re
import shlex
import sys
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
TEXT = README.read_text()

RUN, SLOW, COMPOSE, SKIP = "run", "run (slow)", "compose", "skip"

# How each README command is checked: the first row whose pattern matches the whole command
# (comment, quotes and the environment prefix removed) decides. Every project command is also
# composed and its paths checked whatever its row; a run row runs the first fenced block
# occurrence of its command (later ones are composed); an inline command is never run.
TABLE = [
    # (pattern, action, why it is skipped or only composed | overrides added to a run)
    (r"make test", SKIP, "runs this test suite"),
    (r"make test-slow", SKIP, "the long tests (about an hour)"),
    (r"make bench", SKIP, "installs the bench extra (downloads vmas), then minutes of benchmarks"),
    (r"make lint", SKIP, "ruff over the tree; the Makefile target is checked to exist"),
    (r"make run.*", COMPOSE, "~1.5 h: ARGS composed for uwmarl-pipeline (quick run: "
                             "tests/cli/test_pipeline_cli.py)"),
    (r"make figures.*", COMPOSE, "its variables checked (run: tests/cli/test_figures_cli.py)"),
    (r"tensorboard .*", SKIP, "starts a web server"),
    (r"python benchmarks/.*", SKIP, "a benchmark: minutes and the bench extra; the script and its "
                                    "flags are checked"),
    (r"pytest .*", COMPOSE, "its test files and -k names exist (make test runs them)"),
    (r"uwmarl-field", RUN, ()),
    (r"uwmarl-train recipe=scratch_v8 env=train seed=0", RUN, ()),
    (r"uwmarl-eval suite=default checkpoint=outputs/train/<time>/checkpoint\.pt", RUN, ()),
    (r"uwmarl-eval suite=default policy=heuristic", RUN, ()),
    (r"uwmarl-localize \+experiment=tracking50m", RUN, ()),
    (r"uwmarl-localize", RUN, ()),
    (r"uwmarl-localize mode=eval checkpoint=outputs/\.\.\./checkpoints/best\.pt .*", RUN, ()),
    (r"uwmarl-localize -m \+experiment=fig3", RUN, ()),
    (r"uwmarl-localize-figures runs=outputs/multirun/localize/<stamp>", RUN, ()),
    (r"uwmarl-train", RUN, ()),
    (r"uwmarl-train resume=outputs/train/<time>/checkpoint\.pt train\.epochs=150", RUN,
     ("train.epochs=3",)),
    (r"uwmarl-eval checkpoint=outputs/train/<time>/checkpoint\.pt .*", RUN, ()),
    (r"uwmarl-eval policy=heuristic", RUN, ()),
    (r"uwmarl-train -m algorithm=masac,isac,sac,ppo seed=0,1,2", SLOW,
     ("train.epochs=1", "train.eval_every=0")),
    (r"uwmarl-train-figures runs=outputs/multirun/train/<time>", SLOW, ()),
    (r"uwmarl-eval checkpoint='outputs/multirun/train/<time>/6_.*", SLOW, ()),
    (r".*hydra/launcher=slurm.*", COMPOSE, "needs a Slurm cluster"),
    (r".*", COMPOSE, "trains or evaluates at full budget (minutes to hours)"),
]

# Small budgets appended to a command that runs (the command line's last value of a key wins).
TINY_LOCALIZER = ("profile=quick", "data.n_train=500", "data.n_val=100", "data.n_test=100",
                  "localizer.epochs=1", "localizer.n_inversion=0", "localizer.n_crlb=10")
BUDGET = {
    "uwmarl-field": ("profile=quick",),
    "uwmarl-localize": TINY_LOCALIZER,
    "uwmarl-localize-figures": (),
    "uwmarl-train": ("profile=quick",),
    "uwmarl-eval": ("profile=quick",),
    "uwmarl-select": ("profile=quick", "eval.seeds=1"),
    "uwmarl-average": (),
    "uwmarl-train-figures": (),
    "uwmarl-pipeline": ("profile=quick", "eval.seeds=1"),
}  # fmt: skip
SUITE_BUDGET = ("suite.episodes=2", "suite.horizon=20", "suite.n_layouts=1")

# Each console script: its Hydra root config and the job name its run folders are named after.
CONFIG = {"uwmarl-train": "uwmarl_train", "uwmarl-eval": "uwmarl_eval",
          "uwmarl-select": "uwmarl_select", "uwmarl-average": "uwmarl_average",
          "uwmarl-pipeline": "uwmarl_pipeline", "uwmarl-train-figures": "uwmarl_train_figures",
          "uwmarl-localize": "uwmarl_localize",
          "uwmarl-localize-figures": "uwmarl_localize_figures"}
JOB = {"uwmarl-field": "field", "uwmarl-localize": "localize",
       "uwmarl-localize-figures": "localize", "uwmarl-train": "train", "uwmarl-eval": "eval",
       "uwmarl-select": "select", "uwmarl-average": "average",
       "uwmarl-train-figures": "train_figures",
       "uwmarl-pipeline": "pipeline"}  # fmt: skip
# What a run folder of each job holds that another command may read, besides the folder itself.
ARTEFACTS = {"train": ("checkpoint.pt", "best.pt", "averaged.pt", "snapshots/epoch_*.pt"),
             "localize": ("checkpoints/best.pt", "checkpoints/last.pt"), "select": ("best.pt",),
             "average": ("averaged.pt",),
             "pipeline": ("policy/checkpoint.pt", "localizer/checkpoints/best.pt")}  # fmt: skip
READ_KEYS = ("checkpoint", "checkpoints", "resume", "runs", "run", "suites", "reference",
             "localizer.checkpoint",
             "localizer.runs", "pipeline.localizer_checkpoint", "pipeline.policy_checkpoint",
             "pipeline.policy_resume",
             "env.source.localizer.checkpoint")  # fmt: skip
PH = "PLACEHOLDER"  # stands for a README placeholder: <time>, <seed 0>, PATH, ...
SCRIPTS = dict(re.findall(r'^(uwmarl-[\w-]+) = "([\w.:]+)"', (REPO / "pyproject.toml").read_text(),
                          re.M))  # [project.scripts]: name -> module:function


# -- the README's blocks and commands -------------------------------------------------------


@dataclass
class Block:
    lang: str
    code: str
    line: int


@dataclass
class Command:
    text: str  # as the table sees it: comment, quotes and environment prefix removed
    argv: list[str]  # program and arguments, placeholders replaced by PH
    line: int
    fenced: bool
    env: dict = field(default_factory=dict)

    @property
    def prog(self) -> str:
        return self.argv[0]

    @property
    def args(self) -> list[str]:
        return self.argv[1:]

    def row(self) -> tuple:
        return next(r for r in TABLE if re.fullmatch(r[0], self.text))

    def __str__(self) -> str:
        return f"README.md:{self.line}: {self.text}"


def fenced_blocks() -> list[Block]:
    return [Block(m[1], m[2], TEXT[: m.start()].count("\n") + 1)
            for m in re.finditer(r"^```(\w*)\n(.*?)^```", TEXT, re.S | re.M)]  # fmt: skip


def _placeholders(s: str) -> str:
    s = re.sub(r"<[^<>\n]+>", PH, s)
    return re.sub(r"(?<=/)\.\.\.(?=/)", PH + "S", s)  # outputs/.../x: any number of folders


def _command(text: str, line: int, fenced: bool) -> Command | None:
    tokens = shlex.split(text, comments=True)
    env = {}
    while tokens and re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", tokens[0]):
        k, v = tokens.pop(0).split("=", 1)
        env[k] = v
    if not tokens:
        return None
    shown = " ".join(shlex.split(text, comments=True)[len(env):])
    return Command(shown, shlex.split(_placeholders(text), comments=True)[len(env):], line,
                   fenced, env)  # fmt: skip


def commands() -> list[Command]:
    """Every command line of the shell blocks, then every command quoted inline."""
    out = []
    for b in fenced_blocks():
        if b.lang not in ("bash", "sh", "console"):
            continue
        for i, ln in enumerate(re.sub(r"\\\n", " ", b.code).splitlines()):
            cmd = _command(ln.removeprefix("$ "), b.line + 1 + i, True)
            if cmd is not None:
                out.append(cmd)
    prose = re.sub(r"^```.*?^```", lambda m: "\n" * m[0].count("\n"), TEXT, flags=re.S | re.M)
    for m in re.finditer(r"`([^`]+)`", prose):
        span = " ".join(m[1].split())
        if re.match(r"([A-Z_]+=\S+ )*(uwmarl-[\w-]+( |$)|make |python |pytest )", span):
            out.append(_command(span, prose[: m.start()].count("\n") + 1, False))
    return out


COMMANDS = commands()


def _ids(cmds):
    return [f"L{c.line}:{c.text[:70]}" for c in cmds]


# -- composing and paths --------------------------------------------------------------------


def _hydra_args(cmd: Command) -> tuple[str, list[str]]:
    """(root config, overrides) of a project command as its entry point sees them."""
    return CONFIG.get(cmd.prog, "config"), list(cmd.args)


def _register() -> None:
    """The config store's schemas, as every entry point registers them before composing (so a
    test here composes the same configs when it runs alone)."""
    import uwmarl.cli.pipeline  # noqa: F401 - registers the pipeline schema
    from uwmarl.config import register_all

    register_all()


@cache
def _precheck(config: str, args: tuple[str, ...]) -> str | None:
    from uwmarl.cli._hydra import precheck

    _register()
    return precheck(config, list(args))


@cache
def _combos(config: str, args: tuple[str, ...]) -> list[list[str]]:
    from hydra import initialize_config_dir

    from uwmarl.cli._hydra import CONF_DIR, sweep_combinations

    _register()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return sweep_combinations(config, list(args))


@cache
def _dirname(config: str, combo: tuple[str, ...]) -> str:
    from hydra import compose, initialize_config_dir

    from uwmarl.cli._hydra import CONF_DIR

    _register()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose(config_name=config, overrides=list(combo), return_hydra_config=True)
        return cfg.hydra.job.override_dirname


def _job_folder(config: str, args: tuple[str, ...]):
    """A pattern segment: is this the folder ``<n>_<overrides>`` of job n of the sweep?"""

    def ok(seg: str) -> bool:
        m = re.match(r"(\d+)_", seg)
        combos = _combos(config, args) if m else []
        return bool(m) and int(m[1]) < len(combos) and seg == (
            f"{m[1]}_{_dirname(config, tuple(combos[int(m[1])]))}")

    return ok


def _time(seg: str) -> bool:
    """The ``${now:%Y-%m-%d_%H-%M-%S}`` folder Hydra names a run or sweep after."""
    return re.fullmatch(r"\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d", seg) is not None


def _value(args: list[str], key: str) -> str | None:
    vals = [a.split("=", 1)[1] for a in args if a.split("=", 1)[0] == key]
    return vals[-1] if vals else None


def _segments(folder: str | None, default: str) -> list:
    return [_time if s == "*" else s for s in (folder or default).split("/")]


def _written() -> list[tuple[list, tuple[str, ...]]]:
    """(folder pattern, artefacts) of every run, sweep or job folder a README command writes:
    a pattern segment is a name or a predicate (the time Hydra names a folder after; a job
    folder of that sweep)."""
    out = []
    for cmd in COMMANDS:
        if cmd.prog == "make" and cmd.args[:1] == ["run"]:
            cmd = Command(cmd.text, ["uwmarl-pipeline", *_make_args(cmd)], cmd.line, False)
        if cmd.prog not in JOB:
            continue
        config, args = _hydra_args(cmd)
        job, arts = JOB[cmd.prog], ("",) + ARTEFACTS.get(JOB[cmd.prog], ())
        if "-m" in args or "--multirun" in args:
            sweep = _segments(_value(args, "hydra.sweep.dir"), f"outputs/multirun/{job}/*")
            out.append((sweep, ("",)))
            out.append(([*sweep, _job_folder(config, tuple(args))], arts))
        else:
            out.append((_segments(_value(args, "hydra.run.dir"), f"outputs/{job}/*"), arts))
    return out


def _match(path: list[str], pattern: list) -> bool:
    """``path`` (a placeholder segment standing for one folder or more) against ``pattern``
    (segments: names, shell patterns like ``epoch_*.pt``, or predicates)."""
    if not path:
        return not pattern
    if PH in path[0] or path[0] == "PATH":
        return any(_match(path[1:], pattern[k:]) for k in range(1, len(pattern) + 1))
    if not pattern:
        return False
    head = pattern[0]
    return ((head(path[0]) if callable(head) else fnmatch.fnmatchcase(path[0], head))
            and _match(path[1:], pattern[1:]))  # fmt: skip


def _read_paths(cmd: Command) -> list[str]:
    if cmd.prog == "make" and cmd.args[:1] == ["figures"]:
        pairs = [a.split("=", 1) for a in cmd.args[1:]]
        return [v for k, v in pairs if k.endswith(("_RUN", "_RUNS"))]
    if cmd.prog not in JOB:
        return []
    _, args = _hydra_args(cmd)
    paths = []
    for a in args:
        key, _, value = a.partition("=")
        if key in READ_KEYS and value:
            paths += [v.strip("'\"") for v in value.strip("[]").split(",")] if value.startswith(
                "[") else [value.strip("'\"")]  # fmt: skip
    return paths


def _make_targets() -> set[str]:
    return set(re.findall(r"^([\w-]+):", (REPO / "Makefile").read_text(), re.M))


def _make_args(cmd: Command) -> list[str]:
    value = _value(cmd.args, "ARGS")
    return shlex.split(value) if value else []


# -- the tests ------------------------------------------------------------------------------


def test_every_block_has_a_known_language():
    langs = {b.lang for b in fenced_blocks()}
    assert langs <= {"bash", "python", "text"}, langs


def test_newcomer_section_comes_first():
    """Before the folder map: the two make commands, activating the venv, a command sheet and
    the glossary of the terms the results use."""
    top = TEXT[: TEXT.index("## Folder map")]
    for needle in ("make run", "make test", "source .venv/bin/activate", "**Command sheet.**",
                   "**Glossary.**", "DSoft", "Separable head", "Residual", "any / all", "λ₂",
                   "Table I start", "Held-out suite", "make figures"):  # fmt: skip
        assert needle in top, needle


@pytest.mark.parametrize("block", [b for b in fenced_blocks() if b.lang == "python"],
                         ids=lambda b: f"L{b.line}")  # fmt: skip
def test_python_block_runs(block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(block.code, f"README.md:{block.line}", "exec"), {"__name__": "__readme__"})


@pytest.mark.parametrize("cmd", COMMANDS, ids=_ids(COMMANDS))
def test_command_is_valid(cmd):
    _, action, why = cmd.row()
    if cmd.prog == "make":
        target = cmd.args[0] if cmd.args else "install"
        assert target in _make_targets(), f"{cmd}: no Makefile target {target}"
        if target == "run":
            assert _precheck("uwmarl_pipeline", tuple(_make_args(cmd))) is None, cmd
        if target == "figures":
            from uwmarl.cli.figures import DEFAULTS

            for a in cmd.args[1:]:
                assert a.split("=", 1)[0] in DEFAULTS, f"{cmd}: unknown variable {a}"
    elif cmd.prog in JOB:
        assert SCRIPTS.get(cmd.prog), f"{cmd}: {cmd.prog} is not a console script"
        msg = _precheck(*(lambda c, a: (c, tuple(a)))(*_hydra_args(cmd)))
        assert msg is None, f"{cmd}: {msg}"
    elif cmd.prog in ("python", "pytest"):
        files = [a for a in cmd.args if a.endswith(".py")]
        assert files and all((REPO / f).is_file() for f in files), cmd
        src = "".join((REPO / f).read_text() for f in files)
        for flag in (a for a in cmd.args if a.startswith("--")):
            assert flag in src, f"{cmd}: {flag} is not an option of {files[0]}"
        if "-k" in cmd.args:
            name = cmd.args[cmd.args.index("-k") + 1]
            assert re.search(rf"def test_\w*{name}", src), f"{cmd}: no test matches -k {name}"
    elif action != SKIP:
        pytest.fail(f"{cmd}: not a project command; give it a row in TABLE")
    if action == SKIP:
        pytest.skip(why)


def test_paths_read_are_paths_written():
    written = _written()
    bad = []
    for cmd in COMMANDS:
        for path in _read_paths(cmd):
            segs = path.strip("/").split("/")
            if all(PH in s or s == "PATH" for s in segs):
                continue  # a bare placeholder says nothing checkable
            if not any(_match(segs, [*w, *a.split("/")] if a else w)
                       for w, arts in written for a in arts):  # fmt: skip
                shown = path.replace(PH + "S", "...").replace(PH, "<...>")
                bad.append(f"{cmd}: no README command writes {shown}")
    assert not bad, "\n".join(bad)


def test_files_the_readme_names_exist():
    prose = re.sub(r"^```.*?^```", "", TEXT, flags=re.S | re.M)
    missing = []
    for target in re.findall(r"\]\(([^)\s]+)\)", prose):  # images and relative links
        if not re.match(r"https?:|#", target) and not (REPO / target).exists():
            missing.append(target)
    for span in re.findall(r"`([^`\s]+)`", prose):  # repository paths quoted inline
        if re.match(r"(conf|uwmarl|tests|benchmarks|docs)/[\w./*-]*$", span) or span in (
                "Makefile", "pyproject.toml"):  # fmt: skip
            if not list(REPO.glob(span.rstrip("/"))):
                missing.append(span)
    assert not missing, missing


def test_table_rows_are_used():
    """Every row but the catch-all matches a README command (the table does not rot)."""
    used = {c.row()[0] for c in COMMANDS}
    assert [r[0] for r in TABLE[:-1] if r[0] not in used] == []


# -- running the run rows -------------------------------------------------------------------


def _resolve(value: str, cwd: Path) -> str:
    """A README path with placeholders: the newest match of what the earlier commands wrote."""
    quote = "'" if value.startswith("'") else ""
    pattern = value.strip("'").replace(PH + "S", "**").replace(PH, "*")
    hits = sorted(cwd.glob(pattern), key=lambda p: p.stat().st_mtime)
    assert hits, f"{value}: nothing under {cwd} matches {pattern}"
    return f"{quote}{hits[-1].relative_to(cwd)}{quote}"


def _run(cmd: Command, cwd: Path, monkeypatch, capsys) -> None:
    extra = list(cmd.row()[2])
    budget = [*BUDGET[cmd.prog], *(SUITE_BUDGET if any(a.startswith("suite=") for a in cmd.args)
                                    else ()), *extra]  # fmt: skip
    args = []
    for a in cmd.args:
        key, sep, value = a.partition("=")
        args.append(f"{key}={_resolve(value, cwd)}" if sep and PH in value else a)
    if "-m" in args:  # job folders keep the README's names
        keys = sorted({b.split("=", 1)[0] for b in budget})
        args.append(f"hydra.job.config.override_dirname.exclude_keys=[{','.join(keys)}]")
    module, func = SCRIPTS[cmd.prog].split(":")
    main = getattr(importlib.import_module(module), func)
    for k, v in cmd.env.items():
        monkeypatch.setenv(k, v)
    monkeypatch.setattr(sys, "argv", [cmd.prog, *args, *budget])
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    assert code == 0, f"{cmd}: exit {code}\n{out.err[-3000:]}"
    last = Path(out.out.strip().splitlines()[-1])  # the run folder is the last line printed
    assert last.is_dir() and last.resolve().is_relative_to((cwd / "outputs").resolve()), (
        f"{cmd}: printed {last}")


def _run_rows(action: str, cwd: Path, monkeypatch, capsys) -> list[str]:
    import torch

    threads = torch.get_num_threads()
    monkeypatch.chdir(cwd)
    done = []
    try:
        for cmd in COMMANDS:
            if cmd.fenced and cmd.row()[1] == action and cmd.text not in done:
                _run(cmd, cwd, monkeypatch, capsys)
                done.append(cmd.text)
    finally:
        torch.set_num_threads(threads)
    return done


def test_run_rows_run(tmp_path, monkeypatch, capsys):
    done = _run_rows(RUN, tmp_path, monkeypatch, capsys)
    assert len(done) == sum(1 for r in TABLE if r[1] == RUN)


@pytest.mark.slow
def test_slow_run_rows_run(tmp_path, monkeypatch, capsys):
    done = _run_rows(SLOW, tmp_path, monkeypatch, capsys)
    assert len(done) == sum(1 for r in TABLE if r[1] == SLOW)
