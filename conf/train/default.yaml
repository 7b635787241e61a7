# Training loop. An epoch = num_envs x steps_per_epoch env frames (here 16 x 500 = 8000: one full
# 500-step episode per env), 100 epochs as in Table I.
defaults:
  - train_schema
  - _self_
epochs: 100
num_envs: 16
steps_per_epoch: 500
steps_per_batch: 50
warmup_policy: random    # or heuristic: noisy scripted-tracker warm-up data (off-policy only)
warmup_noise: 0.3
eval_every: 5
figure_every: 5           # a trajectory figure at each evaluation
threads: 1
progress: true
