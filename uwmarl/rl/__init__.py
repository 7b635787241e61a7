"""Stage 2b: learning to track. MASAC (eqs 36-42), ISAC, single-AUV SAC and PPO on TorchRL.

* :mod:`.registry` maps ``algorithm.name`` to a learner (``masac``, ``isac``, ``sac``, ``ppo``);
* :mod:`.nets` builds every actor and critic; :mod:`.learner` holds the SAC-family learner;
  :mod:`.algorithms` registers ``masac`` / ``isac`` / ``sac`` (:mod:`.algorithms.masac`) and
  ``ppo`` (:mod:`.algorithms.ppo`); :mod:`.checkpoint` writes and reads training checkpoints;
* :mod:`.train` is the loop (collector, updates, evaluation, checkpoints), :mod:`.evaluate` the
  deterministic episodes and reference policies, :mod:`.metrics` the episode metrics,
  :mod:`.figures` Figs 6-7.
"""

from uwmarl.rl import algorithms  # noqa: F401 - fills ALGORITHMS
from uwmarl.rl.registry import ALGORITHMS, algorithm_spec, build_learner
from uwmarl.utils import TrainingDiverged

__all__ = ["ALGORITHMS", "TrainingDiverged", "algorithm_spec", "build_learner"]
