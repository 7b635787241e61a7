"""The fusion stage (the paper's Algorithm 1): the localizer feeds the trackers.

* :mod:`.sources` fills the env's ``localizer`` position source: sensors, the HED field table,
  eq 16 noise and an estimator (``ESTIMATORS``: grid match, trained network);
* :mod:`.estimators` holds :class:`TrainedLocalizer`, a ``uwmarl-localize`` checkpoint as an
  estimator;
* :mod:`.pipeline` runs Algorithm 1 end to end (``uwmarl-pipeline`` / ``make run``): train the
  localizer, train the trackers, evaluate the fused policy on the suite.
"""

from uwmarl.fusion.sources import ESTIMATORS, register_estimator

__all__ = ["ESTIMATORS", "register_estimator"]
