"""``AUVTrackingEnv``: N AUVs track an underwater target (Sec II-A..C, III; Table I).

A native, vectorised TorchRL ``EnvBase`` with ``batch_size=[B]``. Each step it composes the pure
pieces of this package: AUV dynamics (:mod:`.dynamics`, eqs 1-5, 20), target motion and the target
position source (:mod:`.target`), sonar detection and links (:mod:`.sonar`, eqs 6-10, 12), graph
connectivity (:mod:`.graph`, eqs 11-13) and the reward (:mod:`.reward`, eqs 21-25).

Spec tree (B envs, N agents, K obstacles; ``D_obs = 10 + 3 (N-1) + 4 K`` (``+ N + K`` with the
near-field block),
``D_state = 7 N + 6 + 3 K``)::

    observation_spec  Composite(B)
      agents          Composite(B, N)
        observation   float32 (B, N, D_obs)   local, partial, normalised (layout: ``obs_layout``)
        info          Composite(B, N)
          dist_target        float32 (B, N, 1)  m, true distance to the target
          min_dist_obstacle  float32 (B, N, 1)  m, to the nearest obstacle surface
          min_dist_teammate  float32 (B, N, 1)  m, centre distance (site diagonal when N = 1)
          detections         int64   (B, N, 1)  obstacles detected by the sonar (eq 6)
          pose               float32 (B, N, 3)  (x m, y m, heading rad)
      state           float32 (B, D_state)    global state for centralised critics
      info            Composite(B)
        lambda2             float32 (B, 1)  algebraic connectivity (eq 24's r_C)
        captures            int64   (B, 1)  captures so far in the episode (one per arrival)
        localization_error  float32 (B, 1)  m, |estimate - truth|
        target_position     float32 (B, 2)  m, true
        target_estimate     float32 (B, 2)  m, what the AUVs were told
    action_spec       agents.action  float32 (B, N, 2) in [-1, 1]: (surge force, yaw moment) / max
                      (``action_mode=residual``: a correction to the scripted tracker's action)
    reward_spec       agents.reward  float32 (B, N, 1)
    done_spec         done, terminated, truncated         bool (B, 1)
                      agents.{done, terminated, truncated} bool (B, N, 1)  (copies of the root)

Observation of AUV i (positions / site half-width, velocities / their limits; vectors to other
things in AUV i's body frame)::

    own:        x, y, cos(theta), sin(theta), u, v, r                                  (7)
    target:     estimate relative (dx, dy), its distance                               (3)
    team-mates: for each j != i (in index order): relative (dx, dy), link flag        (3 (N-1))
                (positions come via the base station; the flag says SNR_ij >= DT, eq 13)
    obstacles:  for each k: detected flag, relative (dx, dy), surface distance        (4 K)
                (zeros unless detected by the sonar, eq 6)
    near field: only with ``obs_near_m > 0``: clip(1 - gap / obs_near_m, 0, 1) to the target,
                each team-mate (hull to hull) and each detected obstacle (hull to surface)  (N + K)

Global state: every AUV's 7 own features, the true target position and velocity, the broadcast
estimate, and each obstacle's centre and radius.

Episodes end (``terminated``) on contact with an obstacle or a team-mate, or on leaving the site
(both configurable); the time limit ``max_steps`` sets ``truncated``. The team shares one episode,
so the per-agent done flags copy the root ones and SACLoss can read either level.
Partial resets follow the ``"_reset"`` mask; randomness comes only from the env's own
``torch.Generator`` (``set_seed``). The simulator state (poses, velocities, target motion state,
counters) lives on the env, like a physics engine's, not in the tensordict.
"""

from __future__ import annotations

import math
import warnings

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from uwmarl.envs import dynamics, graph, reward, scenario, sonar
from uwmarl.envs.config import EnvConfig
from uwmarl.envs.heuristic import HeuristicTracker
from uwmarl.envs.target_feed import SOURCES, TargetEstimator, TargetSource
from uwmarl.envs.target_motion import TARGET_MOTIONS, Arena
from uwmarl.envs.validate import validate_env_config
from uwmarl.utils import ConfigError


def observation_layout(n_agents: int, n_obstacles: int, *, near: bool = False) -> dict:
    """Slices of AUV i's observation (the one formula of ``D_obs``; module docstring)."""
    n, k = n_agents, n_obstacles
    mates = 10 + 3 * (n - 1)
    layout = {
        "own": slice(0, 7),
        "target": slice(7, 10),
        "teammates": slice(10, mates),
        "obstacles": slice(mates, mates + 4 * k),
    }
    if near:
        layout["near"] = slice(mates + 4 * k, mates + 4 * k + n + k)
    return layout


class AUVTrackingEnv(EnvBase):
    """Multi-AUV target tracking. See the module docstring for the spec tree.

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
        dev = self.device
        f32 = torch.float32

        # --- scene constants
        self.bounds = scenario.site_bounds(cfg.site_m, device=dev)  # (2, 2)
        self.centres = torch.tensor(cfg.obstacles_m, dtype=f32, device=dev).reshape(-1, 2)
        self.n_obstacles = k = self.centres.shape[0]
        self.radii = torch.full((k,), float(cfg.obstacle_radius_m), dtype=f32, device=dev)
        x0, x1, y0, y1 = cfg.site_m
        self.site_centre = torch.tensor([(x0 + x1) / 2, (y0 + y1) / 2], dtype=f32, device=dev)
        self.half = max(x1 - x0, y1 - y0) / 2.0
        self.diagonal = math.hypot(x1 - x0, y1 - y0)

        # --- vehicle
        a = cfg.auv
        self.mass = torch.tensor(
            [
                a.mass_kg + a.added_mass[0],
                a.mass_kg + a.added_mass[1],
                a.izz_kg_m2 + a.added_mass[2],
            ],
            dtype=f32,
            device=dev,
        )
        self.lin_damp = torch.tensor(a.linear_damping, dtype=f32, device=dev)
        self.quad_damp = torch.tensor(a.quadratic_damping, dtype=f32, device=dev)
        self.current = torch.tensor(a.current_mps, dtype=f32, device=dev)
        self.force_std = torch.tensor(a.force_noise_std, dtype=f32, device=dev)
        self._use_current = any(c != 0 for c in a.current_mps)
        self._use_force_noise = any(s > 0 for s in a.force_noise_std)
        self._nu_scale = torch.tensor(
            [a.max_speed_mps, a.max_speed_mps, a.max_yaw_rate_rps], dtype=f32, device=dev
        )
        self.tau_scale = torch.tensor(
            [a.max_surge_force_n, a.max_yaw_moment_nm], dtype=f32, device=dev
        )
        self.dt = a.dt_s / a.n_substeps
        self.control_dt = a.dt_s

        # --- sonar: noise level once (it depends only on f, s, w)
        s = cfg.sonar
        self.noise_db = sonar.ambient_noise_db(s.freq_khz, s.shipping, s.wind_mps)
        self.detection_range_m = sonar.detection_range_m(
            f_khz=s.freq_khz,
            source_level_db=s.source_level_db,
            target_strength_db=s.target_strength_db,
            noise_db=self.noise_db,
            directivity_db=s.directivity_index_db,
            threshold_db=s.detection_threshold_db,
        )
        self.link_range_m = sonar.link_range_m(
            f_khz=s.freq_khz,
            source_level_db=s.source_level_db,
            noise_db=self.noise_db,
            directivity_db=s.directivity_index_db,
            threshold_db=s.detection_threshold_db,
        )

        # --- starts
        self.auv_starts = torch.tensor(cfg.auv_starts_m[:n], dtype=f32, device=dev).reshape(-1, 2)
        self.target_start = torch.tensor(cfg.target_start_m, dtype=f32, device=dev)

        # --- target motion and position source
        self.arena = Arena(self.bounds, self.centres, self.radii)
        t = cfg.target
        self.motion = TARGET_MOTIONS[t.motion](
            self.arena,
            speed_mps=t.speed_mps,
            dt_s=a.dt_s,
            avoid_distance_m=t.avoid_distance_m,
            clearance_m=t.clearance_m,
            waypoints_m=torch.tensor(t.waypoints_m, dtype=f32, device=dev).reshape(-1, 2),
            flee_radius_m=t.flee_radius_m,
        )
        self.source = self._make_source(estimator, field_fn, noise_fn)

        # --- index helpers
        eye = torch.eye(n, dtype=torch.bool, device=dev)
        self._eye = eye
        self._mate_idx = (
            torch.arange(n, device=dev).repeat(n, 1)[~eye].reshape(n, n - 1)
            if n > 1
            else torch.zeros(1, 0, dtype=torch.long, device=dev)
        )
        self.obs_layout = observation_layout(n, k, near=cfg.obs_near_m > 0)
        self.obs_dim = max(sl.stop for sl in self.obs_layout.values())
        self.state_dim = 7 * n + 6 + 3 * k
        self._static_state = torch.cat(
            [(self.centres - self.site_centre) / self.half, (self.radii / self.half)[:, None]], -1
        ).reshape(-1)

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
                                   estimator=estimator, field_fn=field_fn,
                                   noise_fn=noise_fn)  # fmt: skip
        if hasattr(source, "sensors_xyz"):
            self.sensors_xyz = source.sensors_xyz
        return source

    def _make_specs(self) -> None:
        b, n = self.batch_size[0], self.n_agents
        dev = self.device
        f32 = torch.float32

        def unb(*shape, dtype=f32):
            return Unbounded(shape=shape, dtype=dtype, device=dev)

        def flag(*shape):
            return Categorical(n=2, shape=shape, dtype=torch.bool, device=dev)

        agent_info = Composite(
            dist_target=unb(b, n, 1),
            min_dist_obstacle=unb(b, n, 1),
            min_dist_teammate=unb(b, n, 1),
            detections=unb(b, n, 1, dtype=torch.int64),
            pose=unb(b, n, 3),
            shape=(b, n),
            device=dev,
        )
        self.observation_spec = Composite(
            agents=Composite(
                observation=unb(b, n, self.obs_dim), info=agent_info, shape=(b, n), device=dev
            ),
            state=unb(b, self.state_dim),
            info=Composite(
                lambda2=unb(b, 1),
                captures=unb(b, 1, dtype=torch.int64),
                localization_error=unb(b, 1),
                target_position=unb(b, 2),
                target_estimate=unb(b, 2),
                shape=(b,),
                device=dev,
            ),
            shape=(b,),
            device=dev,
        )
        self.action_spec = Composite(
            agents=Composite(
                action=Bounded(-1.0, 1.0, shape=(b, n, 2), dtype=f32, device=dev),
                shape=(b, n),
                device=dev,
            ),
            shape=(b,),
            device=dev,
        )
        self.reward_spec = Composite(
            agents=Composite(reward=unb(b, n, 1), shape=(b, n), device=dev), shape=(b,), device=dev
        )
        self.done_spec = Composite(
            done=flag(b, 1),
            terminated=flag(b, 1),
            truncated=flag(b, 1),
            agents=Composite(
                done=flag(b, n, 1),
                terminated=flag(b, n, 1),
                truncated=flag(b, n, 1),
                shape=(b, n),
                device=dev,
            ),
            shape=(b,),
            device=dev,
        )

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
        self._est = z(b, 2, device=dev)
        self._t = z(b, dtype=torch.long, device=dev)
        self._captures = z(b, dtype=torch.long, device=dev)
        self._was_within = z(b, dtype=torch.bool, device=dev)
        self._held = z(b, dtype=torch.long, device=dev)  # consecutive steps within range
        self._prev_dist = z(b, n, device=dev)
        self._last: TensorDict | None = None  # last observation td (reset / step output)
        self._pool: dict | None = None  # pre-drawn initial states, see _draw_pool
        self._pool_size = self._pool_ptr = 0
        # a refill costs a fixed overhead (rejection sampling, one geometry pass): amortise it
        self._pool_capacity = max(64, b // 4)

    def _set_seed(self, seed: int | None) -> None:
        rng = torch.Generator(device=self.device)
        rng.manual_seed(int(seed) if seed is not None else 0)
        self.rng = rng
        self._pool = None  # initial states already drawn came from the old seed

    # ------------------------------------------------------------------ geometry / observation

    def _sim(self, idx: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """The simulator state needed for observations, for all envs or the rows ``idx``."""
        s = {
            "eta": self._eta,
            "nu": self._nu,
            "tgt_pos": self._tgt["pos"],
            "tgt_vel": self._tgt["vel"],
            "est": self._est,
            "captures": self._captures,
        }
        return s if idx is None else {k: v[idx] for k, v in s.items()}

    def _geometry(self, sim: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Distances, sonar detections (eq 6), links (eqs 12-13) and lambda_2 for a (sub-)batch."""
        n = self.n_agents
        xy = sim["eta"][..., :2]
        d_obs = scenario.obstacle_distance(xy, self.centres, self.radii)  # (b, N, K)
        if n > 1:
            d_auv = scenario.pairwise_distance(xy)  # (b, N, N)
            min_mate = d_auv.masked_fill(self._eye, float("inf")).amin(-1)
        else:
            d_auv = torch.zeros(*xy.shape[:-1], 1, device=self.device)
            min_mate = torch.full(xy.shape[:-1], self.diagonal, device=self.device)
        min_obs = d_obs.amin(-1) if self.n_obstacles else torch.full_like(min_mate, self.diagonal)
        d_tgt = (xy - sim["tgt_pos"].unsqueeze(-2)).norm(dim=-1)  # (b, N)
        s = self.config.sonar
        # EM (eq 6) decreases monotonically with range, so EM >= 0 <=> d <= R_det, where R_det is
        # solved from eq 6 once at construction (tests check the equivalence).
        detected = d_obs <= self.detection_range_m
        snr = sonar.link_snr_db(
            d_auv,
            f_khz=s.freq_khz,
            source_level_db=s.source_level_db,
            noise_db=self.noise_db,
            directivity_db=s.directivity_index_db,
        )
        adj = graph.link_adjacency(snr, s.detection_threshold_db)
        lam2 = graph.algebraic_connectivity(graph.laplacian(adj))
        return {
            "d_obs": d_obs,
            "min_obs": min_obs,
            "min_mate": min_mate,
            "d_tgt": d_tgt,
            "d_auv": d_auv,
            "detected": detected,
            "adj": adj,
            "lambda2": lam2,
        }

    def _collided(self, geo) -> torch.Tensor:
        r = self.config.auv.radius_m
        return (geo["min_obs"] <= r) | (geo["min_mate"] <= 2 * r)

    def _observe(
        self,
        sim: dict[str, torch.Tensor],
        geo: dict[str, torch.Tensor],
        terminated: torch.Tensor,
        truncated: torch.Tensor,
    ) -> TensorDict:
        """Observation, state, info and done entries for a (sub-)batch of b envs.

        The simulator state is only ever replaced, never written in place, so its tensors can be
        handed out without copies.
        """
        n, k, dev = self.n_agents, self.n_obstacles, self.device
        eta = sim["eta"]
        b = eta.shape[0]
        xy = eta[..., :2]
        th = eta[..., 2]
        c, s = torch.cos(th).unsqueeze(-1), torch.sin(th).unsqueeze(-1)  # (b, N, 1)
        inv_h = 1.0 / self.half

        def to_body(rel):  # (b, N, M, 2) earth-fixed -> body frame of each agent, / half
            x, y = rel[..., 0], rel[..., 1]
            return torch.stack([c * x + s * y, c * y - s * x], -1) * inv_h

        own = torch.cat(
            [(xy - self.site_centre) * inv_h, c, s, sim["nu"] / self._nu_scale], -1
        )  # (b, N, 7)
        rel_est = sim["est"].unsqueeze(-2) - xy  # (b, N, 2)
        ce, se = c.squeeze(-1), s.squeeze(-1)
        ex, ey = rel_est[..., 0], rel_est[..., 1]
        parts = [
            own,
            torch.stack([ce * ex + se * ey, ce * ey - se * ex, rel_est.norm(dim=-1)], -1) * inv_h,
        ]
        if n > 1:
            rel_m = to_body(xy[:, self._mate_idx] - xy.unsqueeze(-2))  # (b, N, N-1, 2)
            link = geo["adj"].gather(-1, self._mate_idx.expand(b, n, n - 1)) > 0
            parts.append(torch.cat([rel_m, link.unsqueeze(-1).to(own.dtype)], -1).reshape(b, n, -1))
        if k:
            det = geo["detected"].to(own.dtype)  # (b, N, K)
            rel_o = to_body(self.centres - xy.unsqueeze(-2)) * det.unsqueeze(-1)
            dist_o = geo["d_obs"] * inv_h * det
            feats = torch.cat([det.unsqueeze(-1), rel_o, dist_o.unsqueeze(-1)], -1)
            parts.append(feats.reshape(b, n, 4 * k))
        near_m = self.config.obs_near_m
        if near_m > 0:  # the near-field block (see EnvConfig.obs_near_m)
            r = self.config.auv.radius_m
            gaps = [rel_est.norm(dim=-1, keepdim=True)]
            if n > 1:
                d_m = geo["d_auv"].gather(-1, self._mate_idx.expand(b, n, n - 1))
                gaps.append(d_m - 2 * r)
            if k:
                gaps.append(torch.where(geo["detected"], geo["d_obs"] - r, near_m))
            parts.append((1.0 - torch.cat(gaps, -1) / near_m).clamp(0.0, 1.0))
        obs = torch.cat(parts, -1)

        state = torch.cat(
            [
                own.reshape(b, -1),
                (sim["tgt_pos"] - self.site_centre) * inv_h,
                sim["tgt_vel"] / self.config.auv.max_speed_mps,
                (sim["est"] - self.site_centre) * inv_h,
                self._static_state.expand(b, -1),
            ],
            -1,
        )
        done = terminated | truncated
        bn1 = (b, n, 1)
        agents = TensorDict._new_unsafe(
            {
                "observation": obs,
                "info": TensorDict._new_unsafe(
                    {
                        "dist_target": geo["d_tgt"].unsqueeze(-1),
                        "min_dist_obstacle": geo["min_obs"].unsqueeze(-1),
                        "min_dist_teammate": geo["min_mate"].unsqueeze(-1),
                        "detections": geo["detected"].sum(-1, keepdim=True),
                        "pose": eta,
                    },
                    batch_size=(b, n),
                    device=dev,
                ),
                "done": done.view(b, 1, 1).expand(bn1),
                "terminated": terminated.view(b, 1, 1).expand(bn1),
                "truncated": truncated.view(b, 1, 1).expand(bn1),
            },
            batch_size=(b, n),
            device=dev,
        )
        info = TensorDict._new_unsafe(
            {
                "lambda2": geo["lambda2"].unsqueeze(-1),
                "captures": sim["captures"].unsqueeze(-1),
                "localization_error": (sim["est"] - sim["tgt_pos"]).norm(dim=-1, keepdim=True),
                "target_position": sim["tgt_pos"],
                "target_estimate": sim["est"],
            },
            batch_size=(b,),
            device=dev,
        )
        return TensorDict._new_unsafe(
            {
                "agents": agents,
                "state": state,
                "info": info,
                "done": done.unsqueeze(-1),
                "terminated": terminated.unsqueeze(-1),
                "truncated": truncated.unsqueeze(-1),
            },
            batch_size=(b,),
            device=dev,
        )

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
            xy = self.auv_starts.expand(m, n, 2)
            heading = torch.full((m, n), float(cfg.auv_start_heading_rad), device=self.device)
            txy = self.target_start.expand(m, 2)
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
        est = self.source.reset(txy, self.rng)
        sim = {
            "eta": eta,
            "nu": torch.zeros_like(eta),
            "tgt_pos": tgt["pos"],
            "tgt_vel": tgt["vel"],
            "est": est,
            "captures": torch.zeros(m, dtype=torch.long, device=dev),
        }
        geo = self._geometry(sim)
        z = torch.zeros(m, dtype=torch.bool, device=dev)
        self._pool = {
            "eta": eta,
            "tgt": tgt,
            "est": est,
            "d_tgt": geo["d_tgt"],
            "within": (geo["d_tgt"] <= self.config.target_distance_m).any(-1),
            "obs": self._observe(sim, geo, z, z),
        }
        self._pool_size, self._pool_ptr = m, 0

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        b = self.batch_size[0]
        mask = None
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
        self._est = self._est.index_copy(0, idx, p["est"][sl])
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
        self._last = out
        return out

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
        cfg, b, n = self.config, self.batch_size[0], self.n_agents
        action = tensordict.get(("agents", "action"))
        if action.shape != (b, n, 2):
            raise ConfigError(
                f"action ('agents', 'action') must have shape {(b, n, 2)}, "
                f"got {tuple(action.shape)}"
            )
        a = cfg.auv
        action = self._finite_action(action.to(torch.float32)).clamp(-1.0, 1.0)
        if self._base_policy is not None:  # action_mode=residual
            base = self._base_policy.act(tensordict.get(("agents", "observation")))
            action = (base + cfg.residual_scale * action).clamp(-1.0, 1.0)
        u = action * self.tau_scale
        tau = torch.stack([u[..., 0], torch.zeros_like(u[..., 0]), u[..., 1]], -1)
        eta, nu = self._eta, self._nu
        for _ in range(a.n_substeps):
            sigma = None
            if self._use_force_noise:
                sigma = self.force_std * torch.randn(
                    nu.shape, generator=self.rng, device=self.device
                )
            eta, nu = dynamics.auv_step(
                eta,
                nu,
                tau,
                mass=self.mass,
                lin_damping=self.lin_damp,
                quad_damping=self.quad_damp,
                dt=self.dt,
                max_speed=a.max_speed_mps,
                max_accel=a.max_accel_mps2,
                max_yaw_rate=a.max_yaw_rate_rps,
                sigma=sigma,
                current=self.current if self._use_current else None,
                semi_implicit=a.integrator == "semi_implicit",
            )
        exited = ~scenario.inside_site(eta[..., :2], self.bounds)  # (B, N)
        if not cfg.terminate_on_exit:
            held = torch.maximum(torch.minimum(eta[..., :2], self.bounds[1]), self.bounds[0])
            eta = torch.cat([held, eta[..., 2:]], -1)
        self._eta, self._nu = eta, nu
        self._t = self._t + 1
        self._tgt = self.motion.step(self._tgt, eta[..., :2], self.rng)

        sim = self._sim()
        geo = self._geometry(sim)
        rc = cfg.reward
        d_tgt = geo["d_tgt"]
        r_a = reward.collision_reward(
            torch.minimum(geo["min_obs"], geo["min_mate"]),
            cfg.safe_distance_m,
            scale=rc.collision_scale,
            max_ratio=rc.max_ratio,
            variant=rc.variant,
        )
        if rc.mate_margin_m > 0 and n > 1:
            gap = geo["min_mate"] - 2 * a.radius_m
            r_a = r_a + reward.proximity_penalty(gap, rc.mate_margin_m, scale=rc.collision_scale)
        r_t = reward.tracking_reward(
            d_tgt,
            cfg.target_distance_m,
            scale=rc.tracking_scale,
            max_ratio=rc.max_ratio,
            variant=rc.variant,
        )
        r_e = reward.exploration_reward(self._prev_dist, d_tgt, scale=rc.exploration_scale,
                                        mode=rc.exploration_mode,
                                        full_step_m=a.max_speed_mps * a.dt_s)
        rew = reward.total_reward(
            r_a,
            r_t,
            r_e,
            geo["lambda2"],
            eps_a=rc.eps_a,
            eps_t=rc.eps_t,
            eps_e=rc.eps_e,
            eps_c=rc.eps_c,
            team=rc.team,
        )
        rew = (rc.scale * rew).unsqueeze(-1)

        within = (d_tgt <= cfg.target_distance_m).any(-1)  # (B,)
        collided = self._collided(geo)
        if cfg.capture_reset:
            self._held = torch.where(within, self._held + 1, 0)
            captured = self._held >= cfg.capture_hold_steps
            idx = captured.nonzero().squeeze(-1)
            if idx.numel():
                new = scenario.sample_free_points(
                    idx.numel(),
                    self.bounds,
                    self.centres,
                    self.radii,
                    cfg.target.clearance_m,
                    self.rng,
                    away_from=eta[idx, :, :2],
                    min_dist=cfg.respawn_min_dist_m,
                )
                fresh = self.motion.reset({"pos": new}, self.rng)
                self._tgt = {key: self._tgt[key].index_copy(0, idx, fresh[key]) for key in fresh}
                new_d = (eta[..., :2] - self._tgt["pos"].unsqueeze(-2)).norm(dim=-1)
                geo["d_tgt"] = torch.where(captured.view(b, 1), new_d, d_tgt)
                within = (geo["d_tgt"] <= cfg.target_distance_m).any(-1)
                self._held = torch.where(captured, 0, self._held)
        else:
            captured = within & ~self._was_within
        self._captures = self._captures + captured.long()
        self._was_within = within
        self._prev_dist = geo["d_tgt"]
        self._est = self.source.step(self._tgt["pos"], self._est, self._t, self.rng)

        term = torch.zeros(b, dtype=torch.bool, device=self.device)
        if cfg.terminate_on_collision:
            term = term | collided.any(-1)
        if cfg.terminate_on_exit:
            term = term | exited.any(-1)
        trunc = (self._t >= cfg.max_steps) & ~term

        sim = self._sim()
        out = self._observe(sim, geo, term, trunc)
        self._last = out.copy()  # kept for partial resets: observation entries only
        self._last.set("agents", out.get("agents").copy())
        out.get("agents").set("reward", rew)
        return out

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
