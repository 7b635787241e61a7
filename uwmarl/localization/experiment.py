"""What ``uwmarl-localize`` does, as plain functions: train a localizer, evaluate a checkpoint.

:func:`train_run` generates (or loads) the three splits, trains with :func:`~.train.train`,
reloads the best checkpoint and measures it on the test split with :func:`evaluate_model`;
:func:`eval_run` does the last step for a saved checkpoint on freshly generated data. Both return
the flat metrics that the entry point writes to ``metrics.json``. The network trains and predicts
on the ``device`` they are given; the data generation, the inversion and the CRLB stay on the CPU.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields
from pathlib import Path

import torch
from torch import nn

from uwmarl.localization.checkpoint import checkpoint_meta, physics_mismatch, read_localizer
from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.dataset import (
    DatasetSpec,
    check_noise,
    generate_split,
    load_split,
    noisy_field,
    stream_seed,
)
from uwmarl.localization.earth import EARTH_PARAMS, EarthModel, with_earth
from uwmarl.localization.evaluate import (
    classification_metrics,
    error_stats,
    latency,
    position_estimates,
    predict_logits,
)
from uwmarl.localization.features import make_features, n_channels
from uwmarl.localization.inversion import (
    BoundForward,
    crlb_rmse,
    invert,
    refine,
    refine_gated,
    weights,
)
from uwmarl.localization.models import build_model
from uwmarl.localization.train import RECIPE_KEYS, train
from uwmarl.physics import data_vector
from uwmarl.utils.errors import ConfigError
from uwmarl.utils.io import load_verified


@dataclass(frozen=True)
class DataPlan:
    """A dataset request: the clean-field spec plus sizes, seed, noise and input representation."""

    spec: DatasetSpec
    n_train: int
    n_val: int
    n_test: int
    seed: int
    noise_eta: float
    noise_floor_v_per_m: float
    representation: str
    resample_noise: bool
    cache_dir: str | None
    resample_positions: bool = False

    @classmethod
    def from_config(cls, data: object, physics: object) -> DataPlan:
        plan = cls(
            spec=DatasetSpec.from_config(data, physics),
            n_train=int(data.n_train),
            n_val=int(data.n_val),
            n_test=int(data.n_test),
            seed=int(data.seed),
            noise_eta=float(data.noise_eta),
            noise_floor_v_per_m=float(data.noise_floor_v_per_m),
            representation=str(data.representation),
            resample_noise=bool(data.resample_noise),
            resample_positions=bool(data.resample_positions),
            cache_dir=data.cache_dir,
        )
        check_noise(plan.noise_eta, plan.noise_floor_v_per_m)
        n_channels(plan.representation)
        return plan

    @property
    def input_shape(self) -> tuple[int, int, int]:
        return (n_channels(self.representation), self.spec.n_lines, self.spec.sensors_per_line)

    def split(self, name: str, *, progress: bool = True) -> dict[str, torch.Tensor]:
        n = {"train": self.n_train, "val": self.n_val, "test": self.n_test}[name]
        return load_split(self.spec, split=name, n=n, seed=self.seed, cache_dir=self.cache_dir,
                          progress=progress)

    def fresh_train(self, epoch: int, *, progress: bool = False) -> dict[str, torch.Tensor]:
        """Epoch ``epoch``'s own clean training split (``resample_positions``; not cached)."""
        seed = stream_seed(self.seed, "train", "positions", epoch)
        return generate_split(self.spec, split="train", n=self.n_train, seed=seed,
                              progress=progress)

    def noisy(self, clean: dict[str, torch.Tensor], name: str, *extra: int) -> torch.Tensor:
        """Noisy field of a split; ``extra`` (e.g. the epoch) selects another noise stream."""
        return noisy_field(
            clean["field"],
            eta=self.noise_eta,
            floor_v_per_m=self.noise_floor_v_per_m,
            seed=stream_seed(self.seed, name, "noise", *extra),
        )

    def inputs(self, field: torch.Tensor) -> torch.Tensor:
        return make_features(
            field,
            representation=self.representation,
            n_lines=self.spec.n_lines,
            sensors_per_line=self.spec.sensors_per_line,
        )


@dataclass(frozen=True)
class EvalOptions:
    """What a localizer's test evaluation measures besides the network itself (the
    ``localizer.*`` keys of the same names): CRLB, multi-start inversion and refinement on the
    first ``n_crlb`` / ``n_inversion`` / ``n_refine`` test samples (0 skips one)."""

    eval_batch_size: int = LocalizerConfig.eval_batch_size
    n_inversion: int = LocalizerConfig.n_inversion
    n_crlb: int = LocalizerConfig.n_crlb
    n_refine: int = LocalizerConfig.n_refine
    refine_iters: int = LocalizerConfig.refine_iters
    refine_cells: int = LocalizerConfig.refine_cells
    refine_grid: int = LocalizerConfig.refine_grid
    refine_gate: float = LocalizerConfig.refine_gate
    refine_retry_iters: int | None = LocalizerConfig.refine_retry_iters
    refine_dipole: bool = LocalizerConfig.refine_dipole
    refine_dipole_iters: int = LocalizerConfig.refine_dipole_iters
    refine_source_depths: tuple[float, ...] | None = None
    refine_seabed_nodes: int = LocalizerConfig.refine_seabed_nodes
    refine_seabed_range_s_per_m: tuple[float, float] = field(
        default_factory=lambda: tuple(LocalizerConfig().refine_seabed_range_s_per_m))
    refine_water_depth_nodes: int = LocalizerConfig.refine_water_depth_nodes
    refine_water_depth_range_m: tuple[float, float] = field(
        default_factory=lambda: tuple(LocalizerConfig().refine_water_depth_range_m))
    refine_source_depth_nodes: int = LocalizerConfig.refine_source_depth_nodes
    refine_source_depth_range_m: tuple[float, float] = field(
        default_factory=lambda: tuple(LocalizerConfig().refine_source_depth_range_m))

    def earth_axes(self) -> dict[str, torch.Tensor]:
        """The estimated earth parameters (:data:`EARTH_PARAMS` names) and their nodes."""
        axes = {}
        for p in EARTH_PARAMS.values():
            n = getattr(self, f"refine_{p.refine}_nodes")
            if n:
                lo, hi = getattr(self, p.range_key)
                lo, hi = (math.log(lo), math.log(hi)) if p.log else (lo, hi)
                axes[p.name] = torch.linspace(lo, hi, n, dtype=torch.float64)
        return axes

    def check(self, plan: DataPlan) -> None:
        """One-line errors for options that do not fit ``plan``'s site (before any work)."""
        top, floor = plan.spec.depth_m[0], plan.spec.seafloor_m
        for i, z in enumerate(self.refine_source_depths or ()):
            if not top < z < floor:
                raise ConfigError(f"localizer.refine_source_depths[{i}]={z} must lie in the "
                                  f"water, between {top} and the seafloor at {floor} m")
        shallowest = (self.refine_water_depth_range_m[0] if self.refine_water_depth_nodes
                      else floor)  # fmt: skip
        deepest_source = (self.refine_source_depth_range_m[1] if self.refine_source_depth_nodes
                          else max(self.refine_source_depths or (plan.spec.source_depth_m,)))
        if (self.refine_water_depth_nodes or self.refine_source_depth_nodes) and not (
                deepest_source < shallowest):
            raise ConfigError(f"localizer.refine_source_depth_range_m / refine_water_depth_range_m"
                              f": a source at {deepest_source} m would lie below a seafloor at "
                              f"{shallowest} m")  # fmt: skip
        if self.refine_water_depth_nodes and len(plan.spec.depth_m) > 2 and not (
                self.refine_water_depth_range_m[1] < plan.spec.depth_m[2]):
            raise ConfigError(f"localizer.refine_water_depth_range_m reaches the next interface "
                              f"at {plan.spec.depth_m[2]} m")  # fmt: skip

    @classmethod
    def from_config(cls, loc) -> EvalOptions:
        """The options of a ``LocalizerConfig``."""
        opts = {f.name: getattr(loc, f.name) for f in fields(cls)}
        depths = opts["refine_source_depths"]
        opts["refine_source_depths"] = None if depths is None else tuple(float(v) for v in depths)
        for p in EARTH_PARAMS.values():
            opts[p.range_key] = tuple(float(v) for v in opts[p.range_key])
        return cls(**opts)


def _meta(plan: DataPlan, name: str, kwargs: dict) -> dict:
    """The checkpoint record of a model trained on ``plan`` (:mod:`.checkpoint`)."""
    return checkpoint_meta(name=name, kwargs=kwargs, input_shape=plan.input_shape,
                           representation=plan.representation, spec=plan.spec,
                           spec_params=plan.spec.cache_params("train", plan.n_train, plan.seed))


def train_run(
    plan: DataPlan,
    *,
    name: str,
    model_kwargs: dict,
    evaluation: EvalOptions,
    seed: int,
    out_dir: Path,
    progress: bool = True,
    device: torch.device | str = "cpu",
    factored_loss: bool = False,
    **recipe: object,
) -> dict[str, float]:
    """Train localizer ``name`` on ``plan``'s data on ``device``; return test metrics of the best
    checkpoint.

    ``recipe``: the training keys of :func:`~.train.train`, :data:`~.train.RECIPE_KEYS`
    (``epochs``, ``batch_size``, ``lr``, ``adam_eps``, ``lr_schedule``, ``weight_decay``).
    """
    evaluation.check(plan)
    if set(recipe) != set(RECIPE_KEYS):
        raise TypeError(f"train_run() takes the recipe keys {RECIPE_KEYS}, got {sorted(recipe)}")
    grid = plan.spec.grid()
    torch.manual_seed(seed)
    model = build_model(name, input_shape=plan.input_shape, n_classes=grid.n_classes,
                        grid_shape=(grid.ny, grid.nx), **model_kwargs)
    t0 = time.perf_counter()
    clean = {s: plan.split(s, progress=progress) for s in ("train", "val", "test")}
    data_s = time.perf_counter() - t0
    x_fixed = plan.inputs(plan.noisy(clean["train"], "train"))
    model.norm.fit(x_fixed)

    def train_data(epoch: int) -> tuple[torch.Tensor, torch.Tensor]:
        if epoch == 1 or not (plan.resample_noise or plan.resample_positions):
            return x_fixed, clean["train"]["label"]
        split = plan.fresh_train(epoch) if plan.resample_positions else clean["train"]
        return plan.inputs(plan.noisy(split, "train", epoch)), split["label"]

    x_val = plan.inputs(plan.noisy(clean["val"], "val"))
    t1 = time.perf_counter()
    history = train(
        model,
        train_data=train_data,
        val_inputs=x_val,
        val_labels=clean["val"]["label"],
        seed=seed,
        out_dir=out_dir,
        checkpoint_meta=_meta(plan, name, model_kwargs),
        eval_batch_size=evaluation.eval_batch_size,
        progress=progress,
        device=device,
        factored_loss=factored_loss,
        **recipe,
    )
    train_s = time.perf_counter() - t1
    best = load_verified(Path(out_dir) / "checkpoints" / "best.pt", what="checkpoint")
    model.load_state_dict(best["state_dict"])
    metrics = {
        "localizer": name,
        "train/epochs": recipe["epochs"],
        "train/best_epoch": int(best["epoch"]),
        "train/final_accuracy": history[-1]["train/accuracy"],
        "val/best_accuracy": float(best["val_accuracy"]),
        "time/data_s": data_s,
        "time/train_s": train_s,
        "model/parameters": sum(p.numel() for p in model.parameters()),
    }
    metrics |= evaluate_model(model, plan, clean["test"], evaluation=evaluation, device=device)
    return metrics


def train_from_config(loc, plan: DataPlan, *, seed: int, out_dir: Path, progress: bool = True,
                      device: torch.device | str = "cpu") -> dict[str, float]:
    """:func:`train_run` with the model and recipe of a ``LocalizerConfig`` (the entry points'
    one mapping from config to arguments)."""
    from uwmarl.localization.models import model_kwargs

    return train_run(
        plan, name=loc.name, model_kwargs=model_kwargs(loc.name, loc),
        evaluation=EvalOptions.from_config(loc), seed=seed, out_dir=out_dir, progress=progress,
        device=device, factored_loss=loc.factored_loss,
        **{key: getattr(loc, key) for key in RECIPE_KEYS},
    )  # fmt: skip


def check_physics(path, trained: dict, plan: DataPlan) -> None:
    """ConfigError naming the first ``physics.*`` value in which the data differ from what the
    checkpoint was trained on (a localizer is only valid for its own earth model)."""
    bad = physics_mismatch(trained, plan.spec.cache_params("train", plan.n_train, plan.seed))
    if bad is not None:
        key, a, b = bad
        raise ConfigError(f"checkpoint {path} was trained with physics.{key}={a}, the data "
                          f"config gives {b} (localizer.allow_physics_mismatch=true evaluates "
                          "it anyway)")  # fmt: skip


def load_localizer(path: str | None, plan: DataPlan, *, name: str | None,
                    allow_physics_mismatch: bool = False,
                    device: torch.device | str = "cpu") -> nn.Module:
    """Rebuild a trained model from ``path`` on ``device`` and check it fits ``plan``'s data.

    Raises ConfigError (naming the file) when it is missing or corrupt, was trained as another
    model than ``name`` (``None`` accepts any), or for another input shape or label grid.
    """
    if not path:
        raise ConfigError("mode=eval needs checkpoint=PATH (a run's checkpoints/best.pt)")
    ckpt, model = read_localizer(path, device=device)
    if name is not None and ckpt["model"] != name:
        raise ConfigError(
            f"checkpoint {path} holds a '{ckpt['model']}' model, localizer is '{name}'"
        )
    if list(ckpt["input_shape"]) != list(plan.input_shape):
        raise ConfigError(
            f"checkpoint {path} expects inputs {tuple(ckpt['input_shape'])}, the data config "
            f"gives {plan.input_shape} (data.representation / n_lines / sensors_per_line)"
        )
    if not allow_physics_mismatch:
        check_physics(path, ckpt.get("spec", {}), plan)
    if ckpt["grid"] != plan.spec.grid().as_dict():
        raise ConfigError(
            f"checkpoint {path} was trained on label grid {ckpt['grid']}, the data config gives "
            f"{plan.spec.grid().as_dict()} (data.site_m / data.cell_m)"
        )
    model.checkpoint_name = ckpt["model"]  # for the metrics
    return model


def eval_run(
    plan: DataPlan,
    *,
    checkpoint: str | None,
    name: str | None,
    evaluation: EvalOptions,
    progress: bool = True,
    allow_physics_mismatch: bool = False,
    device: torch.device | str = "cpu",
) -> dict[str, float]:
    """Evaluate a checkpoint (its network on ``device``) on the test split that ``plan``
    generates (any seed / noise)."""
    evaluation.check(plan)
    model = load_localizer(checkpoint, plan, name=name, device=device,
                           allow_physics_mismatch=allow_physics_mismatch)
    test = plan.split("test", progress=progress)
    out = {"localizer": model.checkpoint_name, "checkpoint": str(checkpoint)}
    out |= evaluate_model(model, plan, test, evaluation=evaluation, device=device)
    return out


def nominal_table(plan: DataPlan, source_depth_m: float | None = None):
    """The fast forward model of the nominal earth (what the inversion and the CRLB assume),
    optionally with another source depth."""
    from uwmarl.physics import FieldTable

    s = plan.spec
    z = s.source_depth_m if source_depth_m is None else float(source_depth_m)
    return FieldTable(s.sensors(), source_depth=z, freq=s.freq_hz, depth=s.depth_m,
                      conductivity=s.conductivity_s_per_m)


def nominal_earth(plan: DataPlan) -> EarthModel:
    """The earth model of ``plan``'s nominal physics."""
    s = plan.spec
    return tuple(s.depth_m), tuple(s.conductivity_s_per_m), s.source_depth_m


def unknown_earth(plan: DataPlan) -> tuple[dict[str, float], dict[str, float]]:
    """The nominal values of the earth parameters ``plan``'s data randomise, and their steps."""
    nominal = nominal_earth(plan)
    unknown = [p for p in EARTH_PARAMS.values() if getattr(plan.spec, p.data_range) is not None]
    return {p.name: p.get(nominal) for p in unknown}, {p.name: p.step for p in unknown}


def earth_table(plan: DataPlan, earth: dict[str, float]):
    """The forward table of the nominal earth with the parameters in ``earth`` replaced (keys of
    :data:`EARTH_PARAMS`); the seafloor sensors move with the water depth, as in the data."""
    from uwmarl.physics import FieldTable

    depth, cond, src = with_earth(nominal_earth(plan), earth)
    s = plan.spec
    return FieldTable(s.sensors(seafloor_m=depth[1]), source_depth=src, freq=s.freq_hz,
                      depth=tuple(depth), conductivity=tuple(cond))


def evaluate_model(
    model: nn.Module,
    plan: DataPlan,
    test: dict[str, torch.Tensor],
    *,
    evaluation: EvalOptions,
    device: torch.device | str = "cpu",
) -> dict[str, float]:
    """Test metrics of ``model`` (on ``device``; the logits come back to the CPU); with
    ``n_crlb`` / ``n_inversion`` / ``n_refine`` > 0 (:class:`EvalOptions`) also the CRLB, the
    multi-start gradient inversion and the refinement of the network's estimate on the first that
    many test samples, and RMSE / CRLB ratios."""
    e = evaluation
    eval_batch_size, n_inversion, n_crlb, n_refine = (e.eval_batch_size, e.n_inversion, e.n_crlb,
                                                      e.n_refine)  # fmt: skip
    refine_iters, refine_cells, refine_grid = e.refine_iters, e.refine_cells, e.refine_grid
    grid = plan.spec.grid()
    noisy = plan.noisy(test, "test")
    x = plan.inputs(noisy)
    t0 = time.perf_counter()
    logits = predict_logits(model, x, batch_size=eval_batch_size, device=device)
    pred_s = time.perf_counter() - t0
    out = classification_metrics(logits, test["label"], test["xy"], grid, prefix="test")
    out["time/latency_b1_ms"] = 1e3 * latency(model, x, batch_size=1, repeats=50, device=device)
    out["time/throughput_b1024_per_s"] = 1024 / latency(model, x, batch_size=1024, repeats=5,
                                                        device=device)  # fmt: skip
    out["time/test_predict_s"] = pred_s
    centre, mean = position_estimates(logits, grid)
    table = nominal_table(plan) if (n_crlb > 0 or n_inversion > 0 or n_refine > 0) else None

    def bound(idx: slice) -> torch.Tensor:
        forward = BoundForward(table, test["moment"][idx], test["heading"][idx])
        return crlb_rmse(forward, test["xy"][idx], eta=plan.noise_eta,
                         floor_v_per_m=plan.noise_floor_v_per_m)

    if n_crlb > 0:
        idx = slice(0, min(n_crlb, len(test["label"])))
        crlb = _rms(bound(idx))
        out["crlb/rmse_m"] = crlb
        out["crlb/n"] = idx.stop
        out["test/crlb_ratio_centre"] = _rms((centre[idx] - test["xy"][idx]).norm(dim=-1)) / crlb
        out["test/crlb_ratio_mean"] = _rms((mean[idx] - test["xy"][idx]).norm(dim=-1)) / crlb
    def problem(n: int):  # (slice, forward model with the samples' nuisances, data, weights)
        idx = slice(0, min(n, len(test["label"])))
        m, h = test["moment"][idx, None], test["heading"][idx, None]
        d = data_vector(noisy[idx])
        w = weights(d, rel_err=max(plan.noise_eta, 1e-3), floor_v_per_m=plan.noise_floor_v_per_m)
        return idx, BoundForward(table, m, h), d, w

    def located(prefix: str, xy: torch.Tensor, idx: slice, seconds: float,
                bound_of=bound) -> dict:
        err = (xy - test["xy"][idx]).norm(dim=-1)
        hit = grid.index(xy) == test["label"][idx]
        res = {f"{prefix}/accuracy": float(hit.double().mean()),
               **error_stats(err, f"{prefix}/err"), f"{prefix}/n": idx.stop,
               f"{prefix}/time_per_sample_s": seconds / idx.stop}
        res[f"{prefix}/crlb_rmse_m"] = _rms(bound_of(idx))
        res[f"{prefix}/crlb_ratio"] = _rms(err) / res[f"{prefix}/crlb_rmse_m"]
        return res

    if n_inversion > 0:
        idx, forward, d, w = problem(n_inversion)
        t0 = time.perf_counter()
        xy_hat, _ = invert(forward, d, w, site_m=plan.spec.site_m)
        out |= located("inversion", xy_hat, idx, time.perf_counter() - t0)
        out["time/speedup_vs_inversion"] = (
            out["inversion/time_per_sample_s"] * out["time/throughput_b1024_per_s"]
        )
    if n_refine > 0:
        idx, forward, d, w = problem(n_refine)
        t0 = time.perf_counter()
        top = logits[idx].topk(refine_cells, dim=-1).indices  # the most probable cells
        starts = torch.cat([mean[idx, None], grid.centres()[top]], 1)  # (n, 1 + cells, 2)
        scan = (refine_grid, float(plan.spec.cell_m), 2) if refine_grid else None
        if e.refine_gate > 0:
            xy_ref, _, n_fallback = refine_gated(forward, d, w, starts[:, 0], starts[:, 1:],
                                                 site_m=plan.spec.site_m, iters=refine_iters,
                                                 gate=e.refine_gate, local_grid=scan,
                                                 retry_iters=e.refine_retry_iters)  # fmt: skip
        else:
            xy_ref, _ = refine(forward, d, w, starts, site_m=plan.spec.site_m, iters=refine_iters,
                               local_grid=scan)  # fmt: skip
        out |= located("refined", xy_ref, idx, time.perf_counter() - t0)
        if e.refine_gate > 0:
            out["refined/fallback_fraction"] = n_fallback / idx.stop
        out["refined/cnn_accuracy"] = float(
            (logits[idx].argmax(-1) == test["label"][idx]).double().mean())
        if n_inversion > 0:  # both batched, per sample
            out["time/refine_speedup_vs_inversion"] = (
                out["inversion/time_per_sample_s"] / out["refined/time_per_sample_s"])
        if e.refine_dipole:
            out |= _refined_dipole(table, test, idx, d, w, starts, plan, e, located)
    return out


def _rms(v: torch.Tensor) -> float:
    return float(v.double().square().mean().sqrt())


def _refined_dipole(table, test, idx: slice, d, w, starts, plan: DataPlan, e: EvalOptions,
                    located) -> dict[str, float]:
    """The refinement with the heading and the moment unknown (``refined_dipole/...``), its
    bound (``crlb_dipole/...``) and the heading and moment errors."""
    from uwmarl.localization.inversion import (
        DipoleBasis,
        EarthGrid,
        crlb_rmse_dipole,
        crlb_rmse_earth,
        refine_dipole,
        refine_earth,
    )

    basis = DipoleBasis(table)

    def bound(i: slice) -> torch.Tensor:
        return crlb_rmse_dipole(basis, test["xy"][i], test["moment"][i], test["heading"][i],
                                eta=plan.noise_eta, floor_v_per_m=plan.noise_floor_v_per_m)

    depths = e.refine_source_depths or (plan.spec.source_depth_m,)
    scan = (e.refine_grid, float(plan.spec.cell_m), 2) if e.refine_grid else None
    t0 = time.perf_counter()
    axes = e.earth_axes()
    if axes:  # earth parameters estimated too (a grid profile + polish), at every source depth

        def node_table(values, z):
            return earth_table(plan, {"source_depth_m": z} | values)

        fits = [refine_earth(EarthGrid(lambda v, z=z: node_table(v, z), axes), d, w, starts,
                             site_m=plan.spec.site_m, iters=e.refine_dipole_iters,
                             local_grid=scan)
                for z in depths]  # fmt: skip
    else:
        fits = [refine_dipole(basis if z == plan.spec.source_depth_m
                              else DipoleBasis(nominal_table(plan, z)), d, w, starts,
                              site_m=plan.spec.site_m, iters=e.refine_dipole_iters,
                              local_grid=scan)
                for z in depths]  # a profile over the source depth  # fmt: skip
    pick = torch.stack([f[-1] for f in fits]).argmin(0)  # the least misfit wins per sample
    ar = torch.arange(pick.numel())
    xy, m, h = (torch.stack([f[j] for f in fits])[pick, ar] for j in range(3))
    z_hat = torch.tensor(depths, dtype=torch.float64)[pick]
    out = located("refined_dipole", xy, idx, time.perf_counter() - t0, bound_of=bound)
    if axes:
        s_hat = torch.stack([f[3] for f in fits])[pick, ar]  # (n, P)
        true = _true_earth(plan, test)
        for k, name in enumerate(axes):
            err = (s_hat[:, k] - true[name][idx]).abs().median()
            out[f"refined_dipole/{EARTH_PARAMS[name].metric}"] = float(err)
    dh = torch.remainder(h - test["heading"][idx] + math.pi, 2 * math.pi) - math.pi
    out["refined_dipole/heading_err_deg_median"] = float(dh.abs().median()) * 180 / math.pi
    rel = (m / test["moment"][idx] - 1).abs()
    out["refined_dipole/moment_rel_err_median"] = float(rel.median())
    out["crlb_dipole/rmse_m"] = out["refined_dipole/crlb_rmse_m"]
    earth, steps = unknown_earth(plan)
    if steps:  # the bound with the randomised earth parameters unknown too (at the nominal earth)
        out["crlb_earth/rmse_m"] = _rms(crlb_rmse_earth(
            lambda e: earth_table(plan, e), earth, steps, test["xy"][idx], test["moment"][idx],
            test["heading"][idx], eta=plan.noise_eta, floor_v_per_m=plan.noise_floor_v_per_m))
        out["crlb_earth/n_unknown"] = float(len(steps))
    if e.refine_source_depths:
        true_z = _true_earth(plan, test)["source_depth_m"][idx]
        metric = EARTH_PARAMS["source_depth_m"].metric
        out[f"refined_dipole/{metric}"] = float((z_hat - true_z).abs().median())
    return out


def _true_earth(plan: DataPlan, test: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Each test sample's true earth parameters (:data:`EARTH_PARAMS` names), from its model."""
    models = plan.spec.earth_models(plan.seed, "test")
    return {name: torch.tensor([p.get(m) for m in models], dtype=torch.float64)[test["earth"]]
            for name, p in EARTH_PARAMS.items()}
