# PPO for one AUV (N = 1), the on-policy baseline of Fig 6: ClipPPOLoss + GAE.
# lr, gamma and hidden from Table I; PPO's own values are common defaults.
defaults:
  - algorithm_schema
  - _self_
name: ppo
n_agents: 1
centralised_critic: false
share_actor_params: false
hidden: 256
depth: 2
lr: 3.0e-4
gamma: 0.99
batch_size: 256              # minibatch
grad_clip: 1.0
reward_scale: 1.0e-2
clip_epsilon: 0.2
gae_lambda: 0.95
ppo_epochs: 10
entropy_coef: 1.0e-3
critic_coef: 1.0
