"""``AUVTrackingEnv``: N AUVs track an underwater target (Sec II-A..C, III; Table I).

A native, vectorised TorchRL ``EnvBase`` with ``batch_size=[B]``. Each step it composes the pure
pieces of this package: AUV dynamics (:mod:`.dynamics`, eqs 1-5, 20), target motion and the target
position source (:mod:`.target_motion`, :mod:`.target_feed`), sonar detection and links
(:mod:`.sonar`, eqs 6-10, 12), graph connectivity (:mod:`.graph`, eqs 11-13) and the reward
(:mod:`.reward`, eqs 21-25).

The spec tree is documented in :mod:`.specs`, the observation layout in :mod:`.observation`; the
constants of a scene in :mod:`.scene`.

Episodes end (``terminated``) on contact with an obstacle or a team-mate, or on leaving the site
(both configurable); the time limit ``max_steps`` sets ``truncated``. The team shares one episode,
so the per-agent done flags copy the root ones and SACLoss can read either level.
Partial resets follow the ``"_reset"`` mask; randomness comes only from the env's own
``torch.Generator`` (``set_seed``). The simulator state (poses, velocities, target motion state,
counters) lives on the env, like a physics engine's, not in the tensordict.
"""

from __future__ import annotations

import warnings

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase

from uwmarl.envs import observation, scenario
from uwmarl.envs.config import EnvConfig
from uwmarl.envs.heuristic import HeuristicTracker
from uwmarl.envs.kernels import Kernels, make_kernels
from uwmarl.envs.scene import Scene, observation_layout
from uwmarl.envs.specs import make_specs
from uwmarl.envs.target_feed import SOURCES, TargetEstimator, TargetSource
from uwmarl.envs.target_motion import TARGET_MOTIONS, Arena
from uwmarl.envs.validate import validate_env_config
from uwmarl.utils import ConfigError, first_compiled_call

EAGER_KERNELS = make_kernels(False)
LAYOUT_TAG = 0x1A70  # the stream of ``obstacle_layout=random`` layouts within an env seed

#: :class:`~uwmarl.envs.scene.Scene` constants that are also plain env attributes
SCENE_ATTRIBUTES = ("bounds", "centres", "radii", "n_obstacles", "site_centre", "half",
                    "diagonal", "noise_db", "detection_range_m", "link_range_m", "obs_layout",
                    "obs_dim", "state_dim")  # fmt: skip


def _holds_entries_of(td: TensorDictBase, ref: TensorDictBase) -> bool:
    """Whether every leaf entry of ``ref`` sits in ``td`` as the identical tensor object."""
    for key, value in ref.items(True, True):
        if td.get(key, None) is not value:
            return False
    return True


class AUVTrackingEnv(EnvBase):
    """Multi-AUV target tracking. The spec tree is documented in :mod:`uwmarl.envs.specs`.

    Args:
        config: an :class:`~uwmarl.envs.config.EnvConfig` (defaults: Table I scenario).
        num_envs: batch size B (overrides ``config.num_envs``).
        device: torch device of every tensor.
        seed: seed of the env's generator (default 0).
        estimator, field_fn, noise_fn: override the ``localizer`` source's estimator, field
            function and eq 16 noise (see :mod:`uwmarl.envs.target_feed`); mainly for tests and for
            plugging in a trained localizer object directly.
    """

    batch_locked = True

    @classmethod
    def _complete_done(cls, done_spec, data):
        """Every step and reset output already holds all done keys at their spec shapes (root
        and per agent), so TorchRL's generic completion pass (a spec traversal per call) is
        skipped; ``check_env_specs`` in the tests guards the contract."""
        return data

    def __init__(
        self,
        config: EnvConfig | None = None,
        *,
        num_envs: int | None = None,
        device: str | torch.device = "cpu",
        seed: int = 0,
        estimator: TargetEstimator | None = None,
        field_fn=None,
        noise_fn=None,
    ) -> None:
        cfg = config if config is not None else EnvConfig()
        b = cfg.num_envs if num_envs is None else num_envs
        validate_env_config(cfg, num_envs=b, estimator_given=estimator is not None)
        super().__init__(batch_size=torch.Size([b]), device=device)
        self.config = cfg
        self.n_agents = n = cfg.n_agents
        self.group_map = {"agents": [f"auv_{i}" for i in range(n)]}
        self._scene = sc = Scene.from_config(cfg, self.device)
        self._kernels = make_kernels(cfg.compile)
        self._compiled_once = False
        for name in SCENE_ATTRIBUTES:  # the scene's constants, readable as env attributes
            setattr(self, name, getattr(sc, name))
        a = cfg.auv

        # --- target motion and position source
        t = cfg.target
        self.arena = Arena(sc.bounds, sc.centres, sc.radii)
        self.motion = TARGET_MOTIONS[t.motion](
            self.arena, speed_mps=t.speed_mps, dt_s=a.dt_s, avoid_distance_m=t.avoid_distance_m,
            clearance_m=t.clearance_m, flee_radius_m=t.flee_radius_m,
            flee_fraction=t.flee_fraction,
            waypoints_m=torch.tensor(t.waypoints_m, dtype=torch.float32,
                                     device=self.device).reshape(-1, 2),
        )  # fmt: skip
        self.source = self._make_source(estimator, field_fn, noise_fn)

        # residual action mode: the scripted tracker's action on the same observation is the base
        self._base_policy = HeuristicTracker(self) if cfg.action_mode == "residual" else None
        self.nonfinite_actions = 0  # (agent, env) actions that held NaN / inf (nonfinite=zero)

        self._make_specs()
        self._alloc_state()
        self.set_seed(seed)

    # ------------------------------------------------------------------ construction helpers

    def _make_source(self, estimator, field_fn, noise_fn) -> TargetSource:
        src = self.config.source
        source = SOURCES[src.kind](src, site=self.config.site_m, diagonal_m=self.diagonal,
                                   dt_s=self.config.auv.dt_s, estimator=estimator,
                                   field_fn=field_fn, noise_fn=noise_fn)  # fmt: skip
        if hasattr(source, "sensors_xyz"):
            self.sensors_xyz = source.sensors_xyz
        return source

    def _make_specs(self) -> None:
        specs = make_specs(self.batch_size[0], self.n_agents, obs_dim=self.obs_dim,
                           state_dim=self.state_dim, device=self.device)  # fmt: skip
        for name, spec in specs.items():
            setattr(self, name, spec)

    def _alloc_state(self) -> None:
        b, n, dev = self.batch_size[0], self.n_agents, self.device
        z = torch.zeros
        self._eta = z(b, n, 3, device=dev)
        self._nu = z(b, n, 3, device=dev)
        self._tgt = {
            "pos": z(b, 2, device=dev),
            "vel": z(b, 2, device=dev),
            "goal": z(b, 2, device=dev),
            "wp": z(b, dtype=torch.long, device=dev),
        }
        self._src = {key: z(b, 2, device=dev) for key in self.source.state_keys}
        self._t = z(b, dtype=torch.long, device=dev)
        self._captures = z(b, dtype=torch.long, device=dev)
        self._was_within = z(b, dtype=torch.bool, device=dev)
        self._held = z(b, dtype=torch.long, device=dev)  # consecutive steps within range
        self._prev_dist = z(b, n, device=dev)
        self._last: TensorDict | None = None  # last observation td (reset / step output)
        self._merge_base: TensorDict | None = None  # _last before a partial reset, see below
        self._pool: dict | None = None  # pre-drawn initial states, see _draw_pool
        self._pool_size = self._pool_ptr = 0
        # a refill costs a fixed overhead (rejection sampling, one geometry pass): amortise it
        self._pool_capacity = max(64, b // 4)

    def _set_seed(self, seed: int | None) -> None:
        seed = int(seed) if seed is not None else 0
        rng = torch.Generator(device=self.device)
        rng.manual_seed(seed)
        self.rng = rng
        self._pool = None  # initial states already drawn came from the old seed
        if self.config.obstacle_layout == "random" and self.n_obstacles:
            self.set_layout(self.draw_layout(seed))

    def draw_layout(self, seed: int) -> list[list[float]]:
        """The ``obstacle_layout=random`` layout of ``seed``: its own stream (``LAYOUT_TAG``), so
        the env's generator and every other draw stay as they are with a fixed layout."""
        cfg = self.config
        rng = np.random.default_rng(np.random.SeedSequence([int(seed) & (2**63 - 1), LAYOUT_TAG]))
        lay = scenario.random_layout(rng, self.n_obstacles, cfg.obstacle_radius_m, cfg.site_m,
                                     cfg.layout_min_gap_m)  # fmt: skip
        if lay is None:
            raise ConfigError(f"env.layout_min_gap_m={cfg.layout_min_gap_m}: no layout of "
                              f"{self.n_obstacles} obstacles fits the site {cfg.site_m}")
        return lay

    def set_layout(self, obstacles_m) -> None:
        """Move the obstacles to ``obstacles_m`` (K (x, y) centres in m, K unchanged); takes effect
        from the next reset (initial states drawn for the old layout are discarded)."""
        centres = torch.tensor(obstacles_m, dtype=torch.float32, device=self.device).reshape(-1, 2)
        self._scene = self._scene.with_layout(centres)
        self.centres = self.arena.centres = self._scene.centres
        self._pool = None

    # ------------------------------------------------------------------ geometry / observation

    def _sim(self, idx: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """The simulator state needed for observations, for all envs or the rows ``idx``."""
        s = {
            "eta": self._eta,
            "nu": self._nu,
            "tgt_pos": self._tgt["pos"],
            "tgt_vel": self._tgt["vel"],
            "est": self._src["est"],
            "captures": self._captures,
        }
        return s if idx is None else {k: v[idx] for k, v in s.items()}

    def _geometry(self, sim: dict[str, torch.Tensor], fn=observation.geometry) -> dict:
        return fn(sim, self._scene, self.config.sonar)

    def _collided(self, geo) -> torch.Tensor:
        r = self.config.auv.radius_m
        return (geo["min_obs"] <= r) | (geo["min_mate"] <= 2 * r)

    def _observe(self, sim, geo, terminated: torch.Tensor, truncated: torch.Tensor,
                 kernels: Kernels = EAGER_KERNELS) -> TensorDict:
        """Observation, state, info and done entries for a (sub-)batch (see :mod:`.observation`)."""
        cfg = self.config
        return observation.step_output(sim, geo, self._scene, near_m=cfg.obs_near_m,
                                       radius_m=cfg.auv.radius_m,
                                       max_speed_mps=cfg.auv.max_speed_mps,
                                       terminated=terminated, truncated=truncated,
                                       obs_fn=kernels.observation,
                                       state_fn=kernels.global_state)  # fmt: skip

    # ------------------------------------------------------------------ reset / step

    def _initial(self, m: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Fresh AUV poses (m, N, 3) and target positions (m, 2) for m envs."""
        cfg, n = self.config, self.n_agents
        if cfg.random_start:
            xy, heading, txy = scenario.sample_random_starts(
                m,
                n,
                self.bounds,
                self.centres,
                self.radii,
                cfg.safe_distance_m + cfg.auv.radius_m,
                cfg.start_spacing_m,
                (cfg.target_start_range_m[0], cfg.target_start_range_m[1]),
                self.rng,
            )
        else:
            xy = self._scene.auv_starts.expand(m, n, 2)
            heading = torch.full((m, n), float(cfg.auv_start_heading_rad), device=self.device)
            txy = self._scene.target_start.expand(m, 2)
        return torch.cat([xy, heading.unsqueeze(-1)], -1), txy.clone()

    def _draw_pool(self, m: int) -> None:
        """Draw m initial states (and their observations) from the env's generator.

        Resets take their next initial states from this pool, so a partial reset of a few envs costs
        a handful of index copies instead of a full geometry and observation pass; the pool is
        refilled in one batched draw when it runs out. The sequence of initial states is a pure
        function of the seed.
        """
        dev = self.device
        eta, txy = self._initial(m)
        tgt = self.motion.reset({"pos": txy}, self.rng)
        src = self.source.reset(txy, self.rng)
        sim = {
            "eta": eta,
            "nu": torch.zeros_like(eta),
            "tgt_pos": tgt["pos"],
            "tgt_vel": tgt["vel"],
            "est": src["est"],
            "captures": torch.zeros(m, dtype=torch.long, device=dev),
        }
        geo = self._geometry(sim)
        z = torch.zeros(m, dtype=torch.bool, device=dev)
        self._pool = {
            "eta": eta,
            "tgt": tgt,
            "src": src,
            "d_tgt": geo["d_tgt"],
            "within": (geo["d_tgt"] <= self.config.target_distance_m).any(-1),
            "obs": self._observe(sim, geo, z, z),
        }
        self._pool_size, self._pool_ptr = m, 0

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        b = self.batch_size[0]
        mask = None
        self._merge_base = None
        if tensordict is not None:
            r = tensordict.get("_reset", None)
            if r is not None:
                mask = r.reshape(b)
            ra = tensordict.get(("agents", "_reset"), None)
            if ra is not None:
                ma = ra.reshape(b, -1).any(-1)
                mask = ma if mask is None else mask | ma
        full = mask is None or self._last is None or bool(mask.all())
        idx = (
            torch.arange(b, device=self.device) if full else mask.nonzero().squeeze(-1)
        )  # only these envs get new state: no loop over envs
        m = idx.numel()
        if m == 0:
            return self._last
        if self._pool is None or self._pool_size - self._pool_ptr < m:
            self._draw_pool(max(m, self._pool_capacity))
        sl = slice(self._pool_ptr, self._pool_ptr + m)
        self._pool_ptr += m
        p = self._pool
        self._eta = self._eta.index_copy(0, idx, p["eta"][sl])
        self._nu = self._nu.index_fill(0, idx, 0.0)
        self._tgt = {key: self._tgt[key].index_copy(0, idx, p["tgt"][key][sl]) for key in self._tgt}
        self._src = {key: self._src[key].index_copy(0, idx, p["src"][key][sl])
                     for key in self._src}  # fmt: skip
        self._t = self._t.index_fill(0, idx, 0)
        self._captures = self._captures.index_fill(0, idx, 0)
        self._was_within = self._was_within.index_copy(0, idx, p["within"][sl])
        self._held = self._held.index_fill(0, idx, 0)
        self._prev_dist = self._prev_dist.index_copy(0, idx, p["d_tgt"][sl])
        part = p["obs"][sl]
        if full:
            out = part
        else:
            # TorchRL keeps the caller's values in rows that are not reset; we fill them with the
            # last observation so the output is well defined.
            out = self._last.apply(lambda whole, new: whole.index_copy(0, idx, new), part)
            self._merge_base = self._last
        self._last = out
        return out

    def _reset_proc_data(self, tensordict, tensordict_reset):
        """TorchRL's merge of a partial reset into the caller's tensordict, short-cut where it
        would redo :meth:`_reset`'s work: when every entry the reset returns is, in the caller's
        tensordict, the very tensor of the env's last output (the case of ``rollout`` and the
        collectors, which pass the previous step's output on), the reset output already holds the
        caller's rows where nothing was reset, and replacing the entries is the merge. Anything
        else (a caller's own tensors, a full reset) takes TorchRL's generic path."""
        base, self._merge_base = self._merge_base, None
        if tensordict is None or base is None or not _holds_entries_of(tensordict, base):
            return super()._reset_proc_data(tensordict, tensordict_reset)
        for key in self.reset_keys:
            tensordict.pop(key, None)
        return tensordict.update(tensordict_reset)

    def _finite_action(self, action: torch.Tensor) -> torch.Tensor:
        """Apply the ``nonfinite_action`` policy to a (B, N, 2) action (see EnvConfig)."""
        bad = ~torch.isfinite(action)
        if not bool(bad.any()):
            return action
        if self.config.nonfinite_action == "error":
            e, i = (int(v) for v in bad.any(-1).nonzero()[0])
            raise ConfigError(
                f"non-finite action {action[e, i].tolist()} for agent auv_{i} in env {e} "
                "(env.nonfinite_action=zero treats such entries as 0)"
            )
        if self.nonfinite_actions == 0:
            warnings.warn("non-finite actions are treated as 0 (env.nonfinite_action=zero); "
                          "AUVTrackingEnv.nonfinite_actions counts them", stacklevel=3)  # fmt: skip
        self.nonfinite_actions += int(bad.any(-1).sum())
        return torch.where(bad, 0.0, action)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        if not self._kernels.compiled or self._compiled_once:
            return self._advance(tensordict)
        # the first compiled step compiles the kernels
        out = first_compiled_call(self._advance, "env.compile", tensordict)
        self._compiled_once = True
        return out

    def _advance(self, tensordict: TensorDictBase) -> TensorDictBase:
        """act -> integrate -> move the target -> geometry -> reward -> respawn -> estimate ->
        done -> observe."""
        cfg, k = self.config, self._kernels
        action = self._action(tensordict)
        eta, exited = self._integrate(action)
        self._t = self._t + 1
        self._tgt = self.motion.step(self._tgt, eta[..., :2], self.rng, steer=k.steer)
        geo = self._geometry(self._sim(), k.geometry)
        collided = self._collided(geo)
        rew = self._reward(geo, self._ended(collided, exited))
        within = self._respawn_captured(eta, geo)
        self._was_within = within
        self._prev_dist = geo["d_tgt"]
        self._src = self.source.step(self._tgt["pos"], self._src, self._t, self.rng)

        term = torch.zeros(self.batch_size[0], dtype=torch.bool, device=self.device)
        if cfg.terminate_on_collision:
            term = term | collided.any(-1)
        if cfg.terminate_on_exit:
            term = term | exited.any(-1)
        trunc = (self._t >= cfg.max_steps) & ~term

        out = self._observe(self._sim(), geo, term, trunc, k)
        self._last = out.copy()  # kept for partial resets: observation entries only
        self._last.set("agents", out.get("agents").copy())
        out.get("agents").set("reward", rew)
        return out

    def _action(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The (B, N, 2) action in the box, after the non-finite policy and (residual mode) the
        scripted tracker's base action."""
        b, n = self.batch_size[0], self.n_agents
        action = tensordict.get(("agents", "action"))
        if action.shape != (b, n, 2):
            raise ConfigError(
                f"action ('agents', 'action') must have shape {(b, n, 2)}, "
                f"got {tuple(action.shape)}"
            )
        action = self._finite_action(action.to(torch.float32)).clamp(-1.0, 1.0)
        if self._base_policy is not None:  # action_mode=residual
            base = self._base_policy.act(tensordict.get(("agents", "observation")))
            action = (base + self.config.residual_scale * action).clamp(-1.0, 1.0)
        return action

    def _integrate(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Eqs 1-5 over one control step (``n_substeps`` integration steps); stores the new
        poses and rates and returns (poses (B, N, 3), left-the-site flags (B, N))."""
        sc, a = self._scene, self.config.auv
        u = action * sc.tau_scale
        tau = torch.stack([u[..., 0], torch.zeros_like(u[..., 0]), u[..., 1]], -1)
        eta, nu = self._eta, self._nu
        for _ in range(a.n_substeps):
            sigma = None
            if sc.use_force_noise:
                sigma = sc.force_std * torch.randn(nu.shape, generator=self.rng,
                                                   device=self.device)  # fmt: skip
            eta, nu = self._kernels.auv_step(
                eta, nu, tau, mass=sc.mass, lin_damping=sc.lin_damp, quad_damping=sc.quad_damp,
                dt=sc.dt, max_speed=a.max_speed_mps, max_accel=a.max_accel_mps2,
                max_yaw_rate=a.max_yaw_rate_rps, sigma=sigma,
                current=sc.current if sc.use_current else None,
                semi_implicit=a.integrator == "semi_implicit",
            )  # fmt: skip
        exited = ~scenario.inside_site(eta[..., :2], sc.bounds)  # (B, N)
        if not self.config.terminate_on_exit:
            held = torch.maximum(torch.minimum(eta[..., :2], sc.bounds[1]), sc.bounds[0])
            eta = torch.cat([held, eta[..., 2:]], -1)
        self._eta, self._nu = eta, nu
        return eta, exited

    def _ended(self, collided: torch.Tensor, exited: torch.Tensor) -> torch.Tensor:
        """(B, N) flags: this AUV's contact or site exit ends the episode this step."""
        cfg = self.config
        ended = torch.zeros_like(collided)
        if cfg.terminate_on_collision:
            ended = ended | collided
        if cfg.terminate_on_exit:
            ended = ended | exited
        return ended

    def _reward(self, geo: dict, ended: torch.Tensor) -> torch.Tensor:
        """Eq 25 per AUV (B, N, 1) (:func:`uwmarl.envs.reward.step_reward`)."""
        cfg = self.config
        return self._kernels.step_reward(
            geo, self._prev_dist, ended, cfg.reward, safe_distance_m=cfg.safe_distance_m,
            target_distance_m=cfg.target_distance_m, radius_m=cfg.auv.radius_m,
            full_step_m=cfg.auv.max_speed_mps * cfg.auv.dt_s)  # fmt: skip

    def _respawn_captured(self, eta: torch.Tensor, geo: dict) -> torch.Tensor:
        """Count captures; with ``capture_reset``, a target held within range for
        ``capture_hold_steps`` respawns at a free point away from the AUVs (``geo["d_tgt"]`` is
        updated). Returns the (B,) within-range flags after any respawn."""
        cfg, b = self.config, self.batch_size[0]
        within = (geo["d_tgt"] <= cfg.target_distance_m).any(-1)  # (B,)
        if not cfg.capture_reset:
            self._captures = self._captures + (within & ~self._was_within).long()
            return within
        self._held = torch.where(within, self._held + 1, 0)
        captured = self._held >= cfg.capture_hold_steps
        idx = captured.nonzero().squeeze(-1)
        if idx.numel():
            sc = self._scene
            new = scenario.sample_free_points(
                idx.numel(), sc.bounds, sc.centres, sc.radii, cfg.target.clearance_m, self.rng,
                away_from=eta[idx, :, :2], min_dist=cfg.respawn_min_dist_m)  # fmt: skip
            fresh = self.motion.reset({"pos": new}, self.rng)
            self._tgt = {key: self._tgt[key].index_copy(0, idx, fresh[key]) for key in fresh}
            new_d = (eta[..., :2] - self._tgt["pos"].unsqueeze(-2)).norm(dim=-1)
            geo["d_tgt"] = torch.where(captured.view(b, 1), new_d, geo["d_tgt"])
            within = (geo["d_tgt"] <= cfg.target_distance_m).any(-1)
            self._held = torch.where(captured, 0, self._held)
        self._captures = self._captures + captured.long()
        return within

    # ------------------------------------------------------------------ conveniences

    def scene(self) -> dict:
        """Static scene description for rendering (python floats / lists, in m)."""
        return {
            "site_m": list(self.config.site_m),
            "obstacles_m": self.centres.tolist(),
            "obstacle_radius_m": float(self.config.obstacle_radius_m),
            "safe_distance_m": float(self.config.safe_distance_m),
            "target_distance_m": float(self.config.target_distance_m),
            "detection_range_m": float(self.detection_range_m),
            "link_range_m": float(self.link_range_m),
            "n_agents": self.n_agents,
        }


def make_env(
    cfg=None,
    *,
    num_envs: int | None = None,
    device: str | torch.device = "cpu",
    seed: int = 0,
    estimator: TargetEstimator | None = None,
) -> AUVTrackingEnv:
    """Build the env from an ``env`` config node (DictConfig or :class:`EnvConfig`) or a root config
    with an ``env`` key. Values are validated here; errors are one-line ``ConfigError``s."""
    from omegaconf import DictConfig, OmegaConf

    if cfg is None:
        cfg = EnvConfig()
    if isinstance(cfg, DictConfig):
        node = cfg.env if "env" in cfg else cfg
        base = OmegaConf.structured(EnvConfig)
        try:
            cfg = OmegaConf.to_object(OmegaConf.merge(base, node))
        except Exception as exc:  # noqa: BLE001 - type errors from OmegaConf become one line
            raise ConfigError(f"env config is invalid: {str(exc).splitlines()[0]}") from None
    if not isinstance(cfg, EnvConfig):
        raise ConfigError(
            f"env config must be an EnvConfig or DictConfig, got {type(cfg).__name__}"
        )
    return AUVTrackingEnv(cfg, num_envs=num_envs, device=device, seed=seed, estimator=estimator)


__all__ = ["AUVTrackingEnv", "make_env", "observation_layout"]
