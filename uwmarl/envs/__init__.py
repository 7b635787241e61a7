"""The multi-AUV tracking environment (Sec II-A..C, III; Table I) and its pure model pieces.

``AUVTrackingEnv`` / ``make_env`` build the TorchRL env; ``HeuristicTracker`` is the scripted
baseline; :mod:`.render` draws episodes. The model pieces live in :mod:`.dynamics`, :mod:`.sonar`,
:mod:`.graph`, :mod:`.reward`, :mod:`.scenario` and :mod:`.target`.
"""

from uwmarl.envs.config import EnvConfig
from uwmarl.envs.env import AUVTrackingEnv, make_env
from uwmarl.envs.heuristic import HeuristicTracker
from uwmarl.envs.target import (
    ESTIMATORS,
    TARGET_MOTIONS,
    TargetEstimator,
    register_estimator,
    register_motion,
)

__all__ = [
    "ESTIMATORS",
    "TARGET_MOTIONS",
    "AUVTrackingEnv",
    "EnvConfig",
    "HeuristicTracker",
    "TargetEstimator",
    "make_env",
    "register_estimator",
    "register_motion",
]
