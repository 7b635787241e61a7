# The tracking scenario of Table I: 50 m x 50 m site, 2 AUVs from fixed starts, 4 obstacles, the
# target on a scripted loop from (-14.5, 20.5). Vehicle: REMUS 100 (Prestero 2001). Every value is
# the schema default: see uwmarl/envs/config.py for the sources and the choices the paper leaves open.
defaults:
  - env_schema
  - _self_
