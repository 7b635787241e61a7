# MASAC (Sec IV-B, eqs 36-42): decentralised actors, one centralised twin critic per AUV.
# Table I: lr 3e-4, gamma 0.99, soft update 0.01, alpha 0.2 (fixed), buffer 5e4, batch 256,
# hidden 256. The rest is ours (see uwmarl/rl/config.py).
defaults:
  - algorithm_schema
  - _self_
name: masac
n_agents: null               # the env's (Table I: 2)
centralised_critic: true
team_critic: false           # true: one shared team critic on the team-mean reward
share_actor_params: false
hidden: 256
depth: 2
lr: 3.0e-4
gamma: 0.99
tau: 0.01
alpha: 0.2
alpha_auto: false
target_entropy: null         # per AUV; null = -2 (action dimensions)
buffer_size: 50000
batch_size: 256
updates_per_frame: 0.03      # gradient updates per env frame
warmup_frames: 2000          # uniform random actions first
grad_clip: 10.0
reward_scale: 1.0e-2         # paper rewards are O(1e3) per step -> O(10)
loss_function: l2
