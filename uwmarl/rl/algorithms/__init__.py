"""The registered algorithms, one module per learner family; importing this package fills
:data:`uwmarl.rl.registry.ALGORITHMS` (``uwmarl.rl`` imports it, so the registry is complete as
soon as any part of ``uwmarl.rl`` is imported). The order here is the order of tables and
figures."""

from uwmarl.rl.algorithms import masac, ppo  # noqa: F401 - modules register on import
