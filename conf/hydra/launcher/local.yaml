# Parallel jobs on this machine (hydra-joblib-launcher): two at a time, one per core (each job
# runs one torch thread). `uwmarl-train -m hydra/launcher=local seed=0,1,2`
defaults:
  - joblib
n_jobs: 2                # one job per core (joblib's default -1 takes them all)
