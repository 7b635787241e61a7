"""The multi-AUV tracking environment (Sec II-A..C, III; Table I) and its pure model pieces.

``AUVTrackingEnv`` / ``make_env`` build the TorchRL env; ``HeuristicTracker`` is the scripted
baseline; :mod:`.render` draws episodes. The model pieces live in :mod:`.dynamics`, :mod:`.sonar`,
:mod:`.graph`, :mod:`.reward`, :mod:`.scenario`, :mod:`.target_motion` (how the target moves) and
:mod:`.target_feed` (where the AUVs believe it is; the ``localizer`` source is filled by
:mod:`uwmarl.fusion`).
"""

from uwmarl.envs.config import EnvConfig
from uwmarl.envs.env import AUVTrackingEnv, make_env
from uwmarl.envs.heuristic import HeuristicTracker
from uwmarl.envs.target_feed import SOURCES, TargetEstimator
from uwmarl.envs.target_motion import TARGET_MOTIONS, register_motion

__all__ = [
    "SOURCES",
    "TARGET_MOTIONS",
    "AUVTrackingEnv",
    "EnvConfig",
    "HeuristicTracker",
    "TargetEstimator",
    "make_env",
    "register_motion",
]
