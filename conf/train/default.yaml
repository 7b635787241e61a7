# Training loop. An epoch = num_envs x steps_per_epoch env frames (16 x 500 = 8000: one full
# 500-step episode per env), 100 epochs as in Table I. Every value is the schema default
# (TrainConfig in uwmarl/rl/config.py).
defaults:
  - train_schema
  - _self_
