"""The scene: every constant tensor an env derives from its :class:`EnvConfig`, computed once.

:class:`Scene` is immutable; the env, the observation functions and the scripted tracker read it.
:func:`observation_layout` is the one formula of the observation's size and layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import torch
from torch import Tensor

from uwmarl.envs import scenario, sonar
from uwmarl.envs.config import EnvConfig

#: The env settings that shape the observation, with the value a checkpoint written before the
#: setting existed was trained with: a trained policy is evaluated, resumed or fused with these.
OBS_LAYOUT_KEYS = {"obs_near_m": 0.0, "obs_mate_velocity": False, "obs_obstacles_sorted": False}


def observation_layout(n_agents: int, n_obstacles: int, *, near: bool = False,
                       mate_velocity: bool = False) -> dict:
    """Slices of AUV i's observation: the one formula of ``D_obs`` (the layout is documented in
    :mod:`uwmarl.envs.observation`)."""
    n, k = n_agents, n_obstacles
    mates = 10 + 3 * (n - 1)
    layout = {
        "own": slice(0, 7),
        "target": slice(7, 10),
        "teammates": slice(10, mates),
        "obstacles": slice(mates, mates + 4 * k),
    }
    end = mates + 4 * k
    if near:
        layout["near"] = slice(end, end + n + k)
        end += n + k
    if mate_velocity and n > 1:
        layout["mate_velocity"] = slice(end, end + 2 * (n - 1))
    return layout


@dataclass(frozen=True)
class Scene:
    """Constants of one env (float32 tensors on its device; lengths in m, N AUVs, K obstacles)."""

    n_agents: int
    n_obstacles: int
    bounds: Tensor            # (2, 2) site corners [[x0, y0], [x1, y1]]
    centres: Tensor           # (K, 2) obstacle centres
    radii: Tensor             # (K,) obstacle radii
    site_centre: Tensor       # (2,)
    half: float               # half the longer site side: the position normaliser
    diagonal: float           # site diagonal
    mass: Tensor              # (3,) rigid-body + added mass, M of eq 2
    lin_damp: Tensor          # (3,) linear damping
    quad_damp: Tensor         # (3,) quadratic damping
    current: Tensor           # (2,) m/s
    force_std: Tensor         # (3,) random force std
    use_current: bool
    use_force_noise: bool
    nu_scale: Tensor          # (3,) velocity normaliser (u, v, r)
    tau_scale: Tensor         # (2,) action -> (surge force N, yaw moment N m)
    dt: float                 # integration step s (control step / substeps)
    control_dt: float         # control step s
    noise_db: float           # ambient noise level (eqs 7-10)
    detection_range_m: float  # eq 6 solved for EM = 0
    link_range_m: float       # eq 12 solved for SNR = DT
    auv_starts: Tensor        # (N, 2) fixed starts
    target_start: Tensor      # (2,)
    eye: Tensor               # (N, N) bool identity
    mate_idx: Tensor          # (N, N-1) long: the team-mates of each AUV in index order
    obs_layout: dict
    mate_velocity: bool       # the team-mate motion block is observed (EnvConfig.obs_mate_velocity)
    obstacles_sorted: bool    # obstacle entries nearest first (EnvConfig.obs_obstacles_sorted)
    obs_dim: int
    state_dim: int
    static_state: Tensor      # (3 K,) normalised obstacle centres and radii for the global state

    @classmethod
    def from_config(cls, cfg: EnvConfig, device) -> Scene:
        n, f32, dev = cfg.n_agents, torch.float32, device
        centres = torch.tensor(cfg.obstacles_m, dtype=f32, device=dev).reshape(-1, 2)
        k = centres.shape[0]
        radii = torch.full((k,), float(cfg.obstacle_radius_m), dtype=f32, device=dev)
        x0, x1, y0, y1 = cfg.site_m
        site_centre = torch.tensor([(x0 + x1) / 2, (y0 + y1) / 2], dtype=f32, device=dev)
        half = max(x1 - x0, y1 - y0) / 2.0
        a, s = cfg.auv, cfg.sonar
        mass = [a.mass_kg + a.added_mass[0], a.mass_kg + a.added_mass[1],
                a.izz_kg_m2 + a.added_mass[2]]  # fmt: skip
        noise_db = sonar.ambient_noise_db(s.freq_khz, s.shipping, s.wind_mps)
        common = dict(f_khz=s.freq_khz, source_level_db=s.source_level_db, noise_db=noise_db,
                      directivity_db=s.directivity_index_db,
                      threshold_db=s.detection_threshold_db)  # fmt: skip
        eye = torch.eye(n, dtype=torch.bool, device=dev)
        mate_idx = (torch.arange(n, device=dev).repeat(n, 1)[~eye].reshape(n, n - 1) if n > 1
                    else torch.zeros(1, 0, dtype=torch.long, device=dev))  # fmt: skip
        layout = observation_layout(n, k, near=cfg.obs_near_m > 0,
                                    mate_velocity=cfg.obs_mate_velocity)

        def t(v):
            return torch.tensor(v, dtype=f32, device=dev)

        return cls(
            n_agents=n, n_obstacles=k, bounds=scenario.site_bounds(cfg.site_m, device=dev),
            centres=centres, radii=radii, site_centre=site_centre, half=half,
            diagonal=math.hypot(x1 - x0, y1 - y0), mass=t(mass), lin_damp=t(a.linear_damping),
            quad_damp=t(a.quadratic_damping), current=t(a.current_mps),
            force_std=t(a.force_noise_std), use_current=any(c != 0 for c in a.current_mps),
            use_force_noise=any(v > 0 for v in a.force_noise_std),
            nu_scale=t([a.max_speed_mps, a.max_speed_mps, a.max_yaw_rate_rps]),
            tau_scale=t([a.max_surge_force_n, a.max_yaw_moment_nm]),
            dt=a.dt_s / a.n_substeps, control_dt=a.dt_s, noise_db=noise_db,
            detection_range_m=sonar.detection_range_m(
                target_strength_db=s.target_strength_db, **common),
            link_range_m=sonar.link_range_m(**common),
            auv_starts=t(cfg.auv_starts_m[:n]).reshape(-1, 2), target_start=t(cfg.target_start_m),
            eye=eye, mate_idx=mate_idx, obs_layout=layout,
            mate_velocity="mate_velocity" in layout,
            obstacles_sorted=cfg.obs_obstacles_sorted and k > 1,
            obs_dim=max(sl.stop for sl in layout.values()), state_dim=7 * n + 6 + 3 * k,
            static_state=_static_state(centres, radii, site_centre, half),
        )  # fmt: skip

    def with_layout(self, centres: Tensor) -> Scene:
        """The same scene with the obstacles moved to ``centres`` (K, 2), K unchanged."""
        if tuple(centres.shape) != tuple(self.centres.shape):
            raise ValueError(f"a layout of shape {tuple(self.centres.shape)} is needed, "
                             f"got {tuple(centres.shape)}")  # fmt: skip
        return replace(self, centres=centres, static_state=_static_state(
            centres, self.radii, self.site_centre, self.half))


def _static_state(centres: Tensor, radii: Tensor, site_centre: Tensor, half: float) -> Tensor:
    """(3 K,) normalised obstacle centres and radii: the obstacle part of the global state."""
    return torch.cat([(centres - site_centre) / half, (radii / half)[:, None]], -1).reshape(-1)
