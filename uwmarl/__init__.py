"""uwmarl: multi-AUV tracking of an underwater target.

Stage 1 (``uwmarl.physics``, ``uwmarl.localization``): the shaft-rate electric field of the target,
measured by seafloor sensors, is inverted to the target position.
Stage 2 (``uwmarl.envs``, ``uwmarl.rl``): N AUVs track the target with MASAC.
"""

__version__ = "0.1.0"
