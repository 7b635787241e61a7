"""What the AUVs sense: geometry (distances, sonar detections, links, lambda_2) and the
observation, global state and info entries, as pure functions of the simulator state and the
:class:`~uwmarl.envs.scene.Scene`.

Observation of AUV i (positions / site half-width, velocities / their limits; vectors to other
things in AUV i's body frame)::

    own:        x, y, cos(theta), sin(theta), u, v, r                                  (7)
    target:     estimate relative (dx, dy), its distance                               (3)
    team-mates: for each j != i (in index order): relative (dx, dy), link flag        (3 (N-1))
                (positions come via the base station; the flag says SNR_ij >= DT, eq 13)
    obstacles:  for each k: detected flag, relative (dx, dy), surface distance        (4 K)
                (zeros unless detected by the sonar, eq 6; with ``obs_obstacles_sorted``
                entry k is the k-th nearest detected obstacle, undetected ones last)
    near field: only with ``obs_near_m > 0``: clip(1 - gap / obs_near_m, 0, 1) to the target,
                each team-mate (hull to hull) and each detected obstacle (hull to surface)  (N + K)
    mate motion: only with ``obs_mate_velocity``: for each j != i, v_j - v_i (earth-frame
                velocities) in AUV i's body frame / max speed                          (2 (N-1))

Global state: every AUV's 7 own features, the true target position and velocity, the broadcast
estimate, and each obstacle's centre and radius.

``sim`` is a dict of (b, ...) tensors: ``eta`` (b, N, 3) poses, ``nu`` (b, N, 3) body rates,
``tgt_pos`` / ``tgt_vel`` (b, 2), ``est`` (b, 2) the broadcast estimate, ``captures`` (b,).
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from uwmarl.envs import graph, scenario, sonar
from uwmarl.envs.dynamics import to_body, to_earth
from uwmarl.envs.scene import Scene


def geometry(sim: dict, scene: Scene, sonar_cfg) -> dict[str, torch.Tensor]:
    """Distances, sonar detections (eq 6), links (eqs 12-13) and lambda_2 for a (sub-)batch."""
    xy = sim["eta"][..., :2]
    d_obs = scenario.obstacle_distance(xy, scene.centres, scene.radii)  # (b, N, K)
    if scene.n_agents > 1:
        d_auv = scenario.pairwise_distance(xy)  # (b, N, N)
        min_mate = d_auv.masked_fill(scene.eye, float("inf")).amin(-1)
    else:
        d_auv = torch.zeros(*xy.shape[:-1], 1, device=xy.device)
        min_mate = torch.full(xy.shape[:-1], scene.diagonal, device=xy.device)
    min_obs = d_obs.amin(-1) if scene.n_obstacles else torch.full_like(min_mate, scene.diagonal)
    d_tgt = (xy - sim["tgt_pos"].unsqueeze(-2)).norm(dim=-1)  # (b, N)
    # distance of each AUV's centre to the nearest site wall (negative outside the site)
    min_wall = torch.minimum(xy - scene.bounds[0], scene.bounds[1] - xy).amin(-1)  # (b, N)
    s = sonar_cfg
    # EM (eq 6) decreases monotonically with range, so EM >= 0 <=> d <= R_det, where R_det is
    # solved from eq 6 once per scene (tests check the equivalence).
    detected = d_obs <= scene.detection_range_m
    snr = sonar.link_snr_db(d_auv, f_khz=s.freq_khz, source_level_db=s.source_level_db,
                            noise_db=scene.noise_db, directivity_db=s.directivity_index_db)
    adj = graph.link_adjacency(snr, s.detection_threshold_db)
    lam2 = graph.algebraic_connectivity(graph.laplacian(adj))
    return {"d_obs": d_obs, "min_obs": min_obs, "min_mate": min_mate, "min_wall": min_wall,
            "d_tgt": d_tgt, "d_auv": d_auv, "detected": detected, "adj": adj,
            "lambda2": lam2}  # fmt: skip


def observation(sim: dict, geo: dict, scene: Scene, *, near_m: float, radius_m: float):
    """``(obs (b, N, D_obs), own (b, N, 7))``: each AUV's local, partial, normalised view."""
    n, k, mate_idx = scene.n_agents, scene.n_obstacles, scene.mate_idx
    eta = sim["eta"]
    b, xy, th = eta.shape[0], eta[..., :2], eta[..., 2]
    c, s = torch.cos(th).unsqueeze(-1), torch.sin(th).unsqueeze(-1)  # (b, N, 1)
    inv_h = 1.0 / scene.half
    own = torch.cat([(xy - scene.site_centre) * inv_h, c, s, sim["nu"] / scene.nu_scale], -1)
    rel_est = sim["est"].unsqueeze(-2) - xy  # (b, N, 2)
    ce, se = c.squeeze(-1), s.squeeze(-1)
    parts = [own, torch.cat([to_body(rel_est, ce, se),
                             rel_est.norm(dim=-1, keepdim=True)], -1) * inv_h]  # fmt: skip
    if n > 1:
        rel_m = to_body(xy[:, mate_idx] - xy.unsqueeze(-2), c, s) * inv_h  # (b,N,N-1,2)
        link = geo["adj"].gather(-1, mate_idx.expand(b, n, n - 1)) > 0
        parts.append(torch.cat([rel_m, link.unsqueeze(-1).to(own.dtype)], -1).reshape(b, n, -1))
    if k:
        detected, d_obs = geo["detected"], geo["d_obs"]  # (b, N, K)
        rel_o = to_body(scene.centres - xy.unsqueeze(-2), c, s) * inv_h  # (b, N, K, 2)
        if scene.obstacles_sorted:  # nearest detected first (see EnvConfig.obs_obstacles_sorted)
            key = torch.where(detected, d_obs, torch.full_like(d_obs, float("inf")))
            order = key.argsort(dim=-1, stable=True)
            detected, d_obs = detected.gather(-1, order), d_obs.gather(-1, order)
            rel_o = rel_o.gather(-2, order.unsqueeze(-1).expand(b, n, k, 2))
        det = detected.to(own.dtype)
        feats = torch.cat([det.unsqueeze(-1), rel_o * det.unsqueeze(-1),
                           (d_obs * inv_h * det).unsqueeze(-1)], -1)  # fmt: skip
        parts.append(feats.reshape(b, n, 4 * k))
    if near_m > 0:  # the near-field block (see EnvConfig.obs_near_m)
        gaps = [rel_est.norm(dim=-1, keepdim=True)]
        if n > 1:
            gaps.append(geo["d_auv"].gather(-1, mate_idx.expand(b, n, n - 1)) - 2 * radius_m)
        if k:  # in the obstacle entries' order
            gaps.append(torch.where(detected, d_obs - radius_m, near_m))
        parts.append((1.0 - torch.cat(gaps, -1) / near_m).clamp(0.0, 1.0))
    if scene.mate_velocity:  # the team-mate motion block (see EnvConfig.obs_mate_velocity)
        vel = to_earth(sim["nu"][..., :2], ce, se)  # (b, N, 2) earth-frame velocities
        rel_v = to_body(vel[:, mate_idx] - vel.unsqueeze(-2), c, s) / scene.nu_scale[0]
        parts.append(rel_v.reshape(b, n, -1))
    return torch.cat(parts, -1), own


def global_state(sim: dict, own: torch.Tensor, scene: Scene, *, max_speed_mps: float):
    """(b, D_state): every AUV's own features, true target position and velocity, the broadcast
    estimate, and the obstacles."""
    b, inv_h = own.shape[0], 1.0 / scene.half
    return torch.cat([own.reshape(b, -1), (sim["tgt_pos"] - scene.site_centre) * inv_h,
                      sim["tgt_vel"] / max_speed_mps, (sim["est"] - scene.site_centre) * inv_h,
                      scene.static_state.expand(b, -1)], -1)  # fmt: skip


def step_output(sim: dict, geo: dict, scene: Scene, *, near_m: float, radius_m: float,
                max_speed_mps: float, terminated: torch.Tensor, truncated: torch.Tensor,
                obs_fn=None, state_fn=None) -> TensorDict:
    """Observation, state, info and done entries of a (sub-)batch of b envs, as the env's specs
    lay them out. The simulator state is only ever replaced, never written in place, so its
    tensors are handed out without copies. ``obs_fn`` / ``state_fn`` replace :func:`observation`
    / :func:`global_state` (the env's compiled kernels)."""
    obs, own = (obs_fn or observation)(sim, geo, scene, near_m=near_m, radius_m=radius_m)
    eta = sim["eta"]
    b, n, dev = eta.shape[0], scene.n_agents, eta.device
    done = terminated | truncated
    bn1 = (b, n, 1)
    new = TensorDict._new_unsafe
    agent_info = new({
        "dist_target": geo["d_tgt"].unsqueeze(-1),
        "min_dist_obstacle": geo["min_obs"].unsqueeze(-1),
        "min_dist_teammate": geo["min_mate"].unsqueeze(-1),
        "detections": geo["detected"].sum(-1, keepdim=True),
        "pose": eta,
    }, batch_size=(b, n), device=dev)  # fmt: skip
    agents = new({
        "observation": obs,
        "info": agent_info,
        "done": done.view(b, 1, 1).expand(bn1),
        "terminated": terminated.view(b, 1, 1).expand(bn1),
        "truncated": truncated.view(b, 1, 1).expand(bn1),
    }, batch_size=(b, n), device=dev)  # fmt: skip
    info = new({
        "lambda2": geo["lambda2"].unsqueeze(-1),
        "captures": sim["captures"].unsqueeze(-1),
        "localization_error": (sim["est"] - sim["tgt_pos"]).norm(dim=-1, keepdim=True),
        "target_position": sim["tgt_pos"],
        "target_estimate": sim["est"],
    }, batch_size=(b,), device=dev)  # fmt: skip
    return new({
        "agents": agents,
        "state": (state_fn or global_state)(sim, own, scene, max_speed_mps=max_speed_mps),
        "info": info,
        "done": done.unsqueeze(-1),
        "terminated": terminated.unsqueeze(-1),
        "truncated": truncated.unsqueeze(-1),
    }, batch_size=(b,), device=dev)  # fmt: skip
