"""Stage 2b: learning to track. MASAC (eqs 36-42), ISAC, single-AUV SAC and PPO on TorchRL.

* :mod:`.registry` maps ``algorithm.name`` to a learner (``masac``, ``isac``, ``sac``, ``ppo``);
* :mod:`.nets` builds every actor and critic; :mod:`.masac` holds the SAC-family learner,
  :mod:`.ppo` the PPO learner;
* :mod:`.train` is the loop (collector, updates, evaluation, checkpoints), :mod:`.evaluate` the
  deterministic episodes and reference policies, :mod:`.metrics` the episode metrics,
  :mod:`.figures` Figs 6-7.
"""

from uwmarl.rl.registry import ALGORITHMS, TrainingDiverged, algorithm_spec, build_learner

__all__ = ["ALGORITHMS", "TrainingDiverged", "algorithm_spec", "build_learner"]
