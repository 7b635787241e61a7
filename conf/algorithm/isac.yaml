# ISAC: MASAC with decentralised critics Q_i(o_i, a_i), the centralisation ablation.
# Same Table I values and budget as masac.
defaults:
  - algorithm_schema
  - _self_
name: isac
n_agents: null               # the env's (Table I: 2)
centralised_critic: false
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
