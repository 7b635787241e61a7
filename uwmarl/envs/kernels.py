"""The env's per-step kernels, eager or compiled (``env.compile``).

A step spends most of its time launching many small tensor operations (distances, sonar
detections, body-frame rotations, reward terms), each over a (B, N, ...) batch. These kernels are
pure functions of tensors and config constants, so with ``env.compile=true`` each is wrapped in
``torch.compile(dynamic=False)`` and fused into a few loops over the batch. Only the full-batch
step uses the compiled kernels (always the same shapes: one compilation each); resets, whose
sub-batch sizes vary, use the eager functions. The maths is the same; results agree with eager
ones to float32 rounding (about 1e-7 relative), not bit for bit, which is why compile is off by
default (exact-resume and determinism tests are stated for the eager path).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from uwmarl.envs import dynamics, observation, reward, target_motion

#: name -> the eager function
EAGER: dict[str, Callable] = {
    "auv_step": dynamics.auv_step,
    "geometry": observation.geometry,
    "observation": observation.observation,
    "global_state": observation.global_state,
    "steer": target_motion.steer,
    "step_reward": reward.step_reward,
}


@dataclass(frozen=True)
class Kernels:
    """The step's kernels (each one of :data:`EAGER`, possibly compiled)."""

    auv_step: Callable
    geometry: Callable
    observation: Callable
    global_state: Callable
    steer: Callable
    step_reward: Callable
    compiled: bool = False


def make_kernels(compile: bool = False) -> Kernels:
    """The eager kernels, or each wrapped in ``torch.compile(dynamic=False)`` (compiled on first
    use; a failure there is reported by the env as a one-line error naming ``env.compile``)."""
    if not compile:
        return Kernels(**EAGER)
    import torch

    return Kernels(**{k: torch.compile(f, dynamic=False) for k, f in EAGER.items()},
                   compiled=True)  # fmt: skip
